//! `fpz mesh 3pb`: generate the notched three-point-bending beam and write it as Gmsh 4.1.

use fpz::error::Result;
use fpz::mesh::generate::{three_point_bending, BeamSpec, GeneratedKind};
use std::path::PathBuf;

#[derive(clap::Args)]
#[command(after_help = "Examples:
  fpz mesh 3pb -o beam.msh
  fpz mesh 3pb --h-min 0.25 --kind t3 -o fine.msh")]
pub struct MeshArgs {
    #[command(subcommand)]
    kind: MeshCommand,
}

#[derive(clap::Subcommand)]
enum MeshCommand {
    /// The notched three-point-bending beam (defaults: CN5-1), written as Gmsh 4.1.
    #[command(
        name = "3pb",
        after_help = "Examples:
  fpz mesh 3pb -o beam.msh
  fpz mesh 3pb --h-min 0.25 --h-max 2 --kind t3 -o fine.msh"
    )]
    ThreePointBending(BeamArgs),
}

#[derive(clap::Args)]
struct BeamArgs {
    #[arg(long, default_value_t = 62.46)]
    height: f64,
    #[arg(long, default_value_t = 146.8)]
    span: f64,
    #[arg(long, default_value_t = 160.0)]
    length: f64,
    #[arg(long, default_value_t = 3.44)]
    notch_length: f64,
    #[arg(long, default_value_t = 2.0)]
    notch_width: f64,
    /// Element size at the centre line and along the ligament (mm).
    #[arg(long, default_value_t = 0.5)]
    h_min: f64,
    /// Largest element size away from the centre line (mm).
    #[arg(long, default_value_t = 4.0)]
    h_max: f64,
    /// Growth ratio of neighbouring column widths (1 = uniform).
    #[arg(long, default_value_t = 1.15)]
    growth: f64,
    #[arg(long, value_enum, default_value = "q4")]
    kind: Kind,
    /// Width of the loading pin (edge group `load_patch`), 0 = none.
    #[arg(long, default_value_t = 0.0)]
    load_width: f64,
    /// Mesh only the half x ≥ 0 (for a symmetric model).
    #[arg(long)]
    half: bool,
    /// Output .msh file.
    #[arg(short, long)]
    out: PathBuf,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Kind {
    Q4,
    T3,
}

pub fn execute(args: MeshArgs) -> Result<()> {
    let MeshCommand::ThreePointBending(b) = args.kind;
    let spec = BeamSpec {
        height: b.height,
        span: b.span,
        length: b.length,
        notch_length: b.notch_length,
        notch_width: b.notch_width,
        h_min: b.h_min,
        h_max: b.h_max,
        growth: b.growth,
        kind: match b.kind {
            Kind::Q4 => GeneratedKind::Q4,
            Kind::T3 => GeneratedKind::T3,
        },
        load_width: b.load_width,
        half: b.half,
    };
    let mesh = three_point_bending(&spec)?;
    fpz::mesh::gmsh::write(&b.out, &mesh)?;
    println!(
        "{}: {} nodes, {} cells",
        b.out.display(),
        mesh.nodes.len(),
        mesh.cells.len()
    );
    Ok(())
}
