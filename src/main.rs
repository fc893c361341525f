//! The `fpz` command line: parse, call the library, print, exit (0 ok, 1 failed run, 2 bad input).

use clap::{Parser, Subcommand};
use fpz::error::{Error, Result};
use fpz::mesh::generate::{three_point_bending, BeamSpec, GeneratedKind};
use fpz::scene::Scene;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fpz",
    version,
    about = "Cohesive-zone finite elements for rock fracture in notched beams"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve a scene and write fields, curve and summary into OUT.
    #[command(after_help = "Examples:
  fpz solve                                # the built-in CN5-1 fracture run, into out/
  fpz solve builtin:cn5-1-elastic -o el    # the elastic CN5-1 beam under P = 1000 N
  fpz solve scenes/cn5-1.toml -o run1 --threads 2")]
    Solve {
        /// Scene file (TOML), or builtin:cn5-1 / builtin:cn5-1-elastic. Default: builtin:cn5-1.
        scene: Option<String>,
        /// Output directory.
        #[arg(short, long, default_value = "out")]
        out: PathBuf,
        /// Threads for assembly, element kernels and the dense interface work (default: all
        /// cores); the sparse factorization uses one below 2 M unknowns.
        #[arg(long)]
        threads: Option<usize>,
        /// Continue the stopped run in OUT from its last converged step (OUT/checkpoint.bin).
        #[arg(long)]
        resume: bool,
    },
    /// Incremental displacement profiles u(B) − u(A) of a finished run along lines (CSV, SVG).
    Profile(fpz::post::cli_args::ProfileArgs),
    /// Compare a finished run with measured displacement fields (DIC, BPM): RMS, jumps, classes.
    Compare(fpz::post::cli_args::CompareArgs),
    /// Digital image correlation: displacement fields from speckle images (`fpz dic REF CUR`),
    /// or synthetic speckle image pairs (`fpz dic synth`).
    Dic(Box<fpz::dic::cli::DicArgs>),
    /// Validate a scene (and its mesh), a mesh file or a measured-data table without solving.
    #[command(after_help = "Examples:
  fpz check scenes/cn5-1.toml
  fpz check meshes/cn5-1-medium.msh
  fpz check dic_points.csv")]
    Check {
        /// A scene (.toml) or a mesh (.msh, .vtu, .vtk).
        file: String,
    },
    /// Fit the cohesive law (f_t, G_F, shape) to a peak load and/or a measured load–CMOD curve.
    #[command(after_help = "Examples:
  fpz calibrate --target-peak 1473                       # CN5-1, l_ch kept at the scene's
  fpz calibrate --target-peak 1473 --fix gf=0.052        # G_F fixed, f_t fitted
  fpz calibrate scenes/cn5-1.toml --curve measured.csv --laws linear,bilinear --h-min 2")]
    Calibrate {
        /// Scene file (TOML) or builtin:cn5-1. Default: builtin:cn5-1.
        scene: Option<String>,
        /// Target peak load (N).
        #[arg(long)]
        target_peak: Option<f64>,
        /// Measured load–CMOD curve: CSV with columns load_N, cmod_mm (fpz's curve.csv).
        #[arg(long)]
        curve: Option<PathBuf>,
        /// Law shapes to try, comma separated (linear, bilinear, exponential). Default: the scene's.
        #[arg(long, value_delimiter = ',')]
        laws: Vec<String>,
        /// Tie one parameter: gf=VALUE (N/mm or with unit), ft=VALUE (MPa), or lch.
        #[arg(long)]
        fix: Option<String>,
        /// Element size on the ligament for the forward runs (generated meshes).
        #[arg(long)]
        h_min: Option<f64>,
        /// Mesh file for the forward runs instead of the scene's mesh.
        #[arg(long)]
        mesh: Option<PathBuf>,
        /// CMOD step of the forward runs (mm). Default: the scene's analysis.step.
        #[arg(long)]
        step: Option<f64>,
        /// Levenberg–Marquardt iterations per law shape.
        #[arg(long, default_value_t = 12)]
        max_iterations: usize,
        /// Output directory (calibration.json, calibration.svg).
        #[arg(short, long, default_value = "calibration")]
        out: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Generate a mesh.
    #[command(after_help = "Examples:
  fpz mesh 3pb -o beam.msh
  fpz mesh 3pb --h-min 0.25 --kind t3 -o fine.msh")]
    Mesh {
        #[command(subcommand)]
        kind: MeshCommand,
    },
    /// The speed–accuracy trade: a ladder of runs, errors vs. time, a recommendation.
    #[command(after_help = "Examples:
  fpz study --quick -o study               # CN5-1, h = 4, 2, 1 mm, 6 series
  fpz study --target 0.5% --jobs 2         # the full ladder, h down to 0.25 mm
  fpz study --emit-jobs sweep/jobs.txt     # then: parallel < sweep/jobs.txt
  fpz study --merge sweep/runs -o study    # the table from their outputs")]
    Study(fpz::study::StudyArgs),
}

#[derive(Subcommand)]
enum MeshCommand {
    /// The notched three-point-bending beam (defaults: CN5-1), written as Gmsh 4.1.
    #[command(
        name = "3pb",
        after_help = "Examples:
  fpz mesh 3pb -o beam.msh
  fpz mesh 3pb --h-min 0.25 --h-max 2 --kind t3 -o fine.msh"
    )]
    ThreePointBending {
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
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Kind {
    Q4,
    T3,
}

fn load_scene(arg: Option<&str>) -> Result<Scene> {
    let here = Path::new(".");
    match arg.unwrap_or("builtin:cn5-1") {
        "builtin:cn5-1" => Scene::parse(fpz::scene::CN5_1, "builtin:cn5-1", here),
        "builtin:cn5-1-elastic" => {
            Scene::parse(fpz::scene::CN5_1_ELASTIC, "builtin:cn5-1-elastic", here)
        }
        s if s.starts_with("builtin:") => Err(Error::input(format!(
            "unknown built-in scene '{s}'; built-in scenes: builtin:cn5-1, builtin:cn5-1-elastic"
        ))),
        path => Scene::load(Path::new(path)),
    }
}

fn threads(arg: Option<usize>) -> usize {
    arg.filter(|&t| t > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn execute(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Solve {
            scene,
            out,
            threads: t,
            resume,
        } => {
            let scene = load_scene(scene.as_deref())?;
            let outcome = if resume {
                fpz::run::resume(&scene, &out, threads(t))?
            } else {
                fpz::run::run(&scene, &out, threads(t))?
            };
            let s = &outcome.summary;
            println!("{}", serde_json::to_string_pretty(s).expect("json"));
            eprintln!("fpz: wrote {}", out.display());
            if let Some(why) = outcome.failed {
                eprintln!("fpz: run failed: {why}");
                eprintln!("fpz: every converged step is kept in {}", out.display());
                return Ok(ExitCode::from(1));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Study(args) => {
            let exe = std::env::current_exe()
                .map_err(|e| Error::input(format!("cannot locate the fpz executable: {e}")))?;
            fpz::study::main(&args, &exe)
        }
        Command::Profile(args) => args.execute().map(|()| ExitCode::SUCCESS),
        Command::Compare(args) => args.execute().map(|()| ExitCode::SUCCESS),
        Command::Dic(args) => fpz::dic::cli::run(*args).map(|()| ExitCode::SUCCESS),
        Command::Check { file } => {
            if file.ends_with(".toml") || file.starts_with("builtin:") {
                let scene = load_scene(Some(&file))?;
                let model = fpz::model::Model::build(&scene, 1)?;
                println!(
                    "{file}: valid scene — {} nodes, {} cells ({} interface), {} free dofs",
                    model.mesh.nodes.len(),
                    model.mesh.cells.len(),
                    model.interfaces.len(),
                    model.dofs.n_free
                );
            } else if [".csv", ".txt", ".dat", ".tsv"]
                .iter()
                .any(|e| file.to_lowercase().ends_with(e))
            {
                // Measured displacements (DIC / BPM tables).
                let raw = fpz::results::measured::read_raw(Path::new(&file))?;
                println!(
                    "{file}: valid measured data — {} points{}",
                    raw.xy.len(),
                    if raw.strain.is_some() {
                        ", with strains"
                    } else {
                        ""
                    }
                );
            } else {
                let mesh = fpz::mesh::read(Path::new(&file))?;
                fpz::mesh::check(&mesh).map_err(|e| Error::input(format!("{file}: {e}")))?;
                println!(
                    "{file}: valid mesh — {} nodes, {} cells; groups: {}",
                    mesh.nodes.len(),
                    mesh.cells.len(),
                    mesh.group_names().join(", ")
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Calibrate {
            scene,
            target_peak,
            curve,
            laws,
            fix,
            h_min,
            mesh,
            step,
            max_iterations,
            out,
            threads: t,
        } => {
            let mut scene = load_scene(scene.as_deref())?;
            fpz::calibrate::mesh_choice::choose_mesh(&mut scene, h_min, mesh)?;
            let target = fpz::calibrate::Target {
                peak_n: target_peak,
                curve: match curve {
                    Some(p) => Some((
                        fpz::calibrate::target::read_curve(&p)?,
                        p.display().to_string(),
                    )),
                    None => None,
                },
            };
            let opts = fpz::calibrate::Options {
                target,
                laws,
                fix: fix
                    .as_deref()
                    .map(fpz::calibrate::assumption::Assumption::parse)
                    .transpose()?,
                step,
                max_iterations,
                threads: threads(t),
            };
            let cal = fpz::calibrate::calibrate(&scene, &opts)?;
            cal.write(
                &out,
                &format!("{}: calibrated load–CMOD curve", scene.title),
            )?;
            println!(
                "{}",
                serde_json::to_string_pretty(&cal.to_json()).expect("json")
            );
            eprintln!("fpz: wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Mesh {
            kind:
                MeshCommand::ThreePointBending {
                    height,
                    span,
                    length,
                    notch_length,
                    notch_width,
                    h_min,
                    h_max,
                    growth,
                    kind,
                    load_width,
                    half,
                    out,
                },
        } => {
            let spec = BeamSpec {
                height,
                span,
                length,
                notch_length,
                notch_width,
                h_min,
                h_max,
                growth,
                kind: match kind {
                    Kind::Q4 => GeneratedKind::Q4,
                    Kind::T3 => GeneratedKind::T3,
                },
                load_width,
                half,
            };
            let mesh = three_point_bending(&spec)?;
            fpz::mesh::gmsh::write(&out, &mesh)?;
            println!(
                "{}: {} nodes, {} cells",
                out.display(),
                mesh.nodes.len(),
                mesh.cells.len()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("fpz: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
