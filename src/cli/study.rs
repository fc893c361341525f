//! `fpz study`: the options of a speed–accuracy study, its four modes (run the ladder,
//! `--emit-jobs`, `--merge`, `--exec` one emitted job) and the summary table on stdout.

use super::threads_or_all_cores;
use fpz::error::{Error, Result};
use fpz::study::richardson::Estimate;
use fpz::study::table::Table;
use fpz::study::{execute, jobs, ladder, recommend, BaseScene};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Arguments of `fpz study`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:
  fpz study --quick -o study               # CN5-1, h = 4, 2, 1 mm, 6 series
  fpz study --target 0.5% --jobs 2         # the full ladder, h down to 0.25 mm
  fpz study --emit-jobs sweep/jobs.txt     # then: parallel < sweep/jobs.txt
  fpz study --merge sweep/runs -o study    # the table from their outputs")]
pub struct StudyArgs {
    /// Scene file (TOML with [mesh.beam] and an [interface]) or builtin:cn5-1 (default).
    scene: Option<String>,
    /// The short ladder: h_min = 4, 2, 1 mm (a few minutes on 2 cores at most).
    #[arg(long)]
    quick: bool,
    /// Accuracy asked for: "1%" or a fraction "0.01" (peak load and post-peak curve RMS).
    #[arg(long, default_value = "1%")]
    target: String,
    /// Output directory (table, plot, run scenes and run outputs).
    #[arg(short, long, default_value = "study")]
    out: PathBuf,
    /// Runs at a time (default: the number of cores); each run uses one thread.
    #[arg(long)]
    jobs: Option<usize>,
    /// h_min ladder in mm, e.g. "4,2,1" (overrides the default and --quick).
    #[arg(long)]
    h: Option<String>,
    /// Only these series, e.g. "qm6-lobatto-s1,t3-lobatto-s1" (ELEMENT-INTEGRATION-sFACTOR).
    #[arg(long)]
    series: Option<String>,
    /// Write one command per run into FILE (scenes in scenes/ next to it) instead of running.
    #[arg(long, value_name = "FILE", conflicts_with = "merge")]
    emit_jobs: Option<PathBuf>,
    /// Build the table from the run directories under these directories instead of running.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    merge: Vec<PathBuf>,
    /// Run one emitted job: a measured `fpz solve SCENE -o OUT --threads 1`.
    #[arg(long, value_name = "SCENE", conflicts_with_all = ["merge", "emit_jobs"])]
    exec: Option<PathBuf>,
}

/// `fpz study …`; the solves are child processes of this executable. `--exec` exits with
/// its child's exit code.
pub fn execute(args: StudyArgs) -> Result<ExitCode> {
    let exe = std::env::current_exe()
        .map_err(|e| Error::input(format!("cannot locate the fpz executable: {e}")))?;
    let target = recommend::parse_target(&args.target)?;
    if let Some(scene) = &args.exec {
        let m = execute::solve_measured(&exe, scene, &args.out)?;
        println!("{}", serde_json::to_string(&m).expect("measure serializes"));
        return Ok(ExitCode::from(m.exit_code.clamp(0, 255) as u8));
    }
    if !args.merge.is_empty() {
        let t = fpz::study::merge(&args.merge, target, &args.out)?;
        print_summary(&t, &args.out);
        return Ok(ExitCode::SUCCESS);
    }
    let h = match &args.h {
        Some(t) => ladder::parse_h_list(t)?,
        None => ladder::default_h(args.quick),
    };
    let series = match &args.series {
        Some(t) => ladder::parse_series_list(t)?,
        None => ladder::default_series(),
    };
    let base = base_scene(args.scene.as_deref())?;
    let runs = fpz::study::plan(&base, &series, &h)?;
    if let Some(file) = &args.emit_jobs {
        let n = jobs::emit(&exe, file, &runs)?;
        println!(
            "{}: {n} commands (then: fpz study --merge {})",
            file.display(),
            file.parent()
                .map(|p| p.join("runs"))
                .unwrap_or_else(|| PathBuf::from("runs"))
                .display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let total = runs.len();
    let done = AtomicUsize::new(0);
    let report = |i: usize, r: &Result<execute::ChildCost>| {
        let k = done.fetch_add(1, Ordering::SeqCst) + 1;
        let id = runs[i].0.id();
        match r {
            Ok(m) => eprintln!(
                "fpz study: [{k}/{total}] {id}: {:.2} s{}",
                m.wall_s,
                if m.exit_code == 0 {
                    String::new()
                } else {
                    format!(", exit {} (see solve.log)", m.exit_code)
                }
            ),
            Err(e) => eprintln!("fpz study: [{k}/{total}] {id}: {e}"),
        }
    };
    let jobs_n = threads_or_all_cores(args.jobs);
    let t = fpz::study::run(&exe, &runs, &args.out, jobs_n, target, report)?;
    print_summary(&t, &args.out);
    Ok(ExitCode::SUCCESS)
}

/// The base scene: builtin:cn5-1 (default) or a scene file.
fn base_scene(arg: Option<&str>) -> Result<BaseScene> {
    match arg.unwrap_or("builtin:cn5-1") {
        "builtin:cn5-1" => Ok(BaseScene {
            text: fpz::scene::CN5_1.to_string(),
            origin: "builtin:cn5-1".into(),
            dir: PathBuf::from("."),
        }),
        s if s.starts_with("builtin:") => Err(Error::input(format!(
            "unknown built-in fracture scene '{s}'; fpz study takes builtin:cn5-1 or a scene file"
        ))),
        path => {
            let p = Path::new(path);
            let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
            let dir = p.parent().unwrap_or(Path::new(".")).to_path_buf();
            Ok(BaseScene {
                text,
                origin: path.to_string(),
                dir,
            })
        }
    }
}

/// The reference values, one line per run and the recommendations on stdout.
fn print_summary(t: &Table, out: &Path) {
    let r = &t.reference;
    let show = |e: &Estimate| match e.order {
        Some(p) => format!("{:.6} ({}, order {p:.2})", e.value, e.method),
        None => format!("{:.6} ({})", e.value, e.method),
    };
    println!(
        "reference ({} over h = {:?} mm): peak {} N, CMOD at peak {} mm, traction-free {} mm",
        r.series,
        r.h_min_mm,
        show(&r.peak_load_n),
        show(&r.cmod_at_peak_mm),
        show(&r.traction_free_mm)
    );
    println!(
        "{:<24} {:>8} {:>11} {:>11} {:>9} {:>8} {:>7}",
        "run", "dofs", "peak err", "curve rms", "wall s", "MB", "pareto"
    );
    for row in &t.rows {
        println!(
            "{:<24} {:>8} {:>+11.3e} {:>11} {:>9} {:>8} {:>7}",
            row.id,
            row.free_dofs,
            row.peak_load_err,
            row.curve_rms.map_or("–".into(), |v| format!("{v:.3e}")),
            row.wall_s.map_or("–".into(), |v| format!("{v:.3}")),
            row.peak_mem_mb.map_or("–".into(), |v| format!("{v:.0}")),
            match (row.pareto_peak, row.pareto_curve) {
                (true, true) => "both",
                (true, false) => "peak",
                (false, true) => "curve",
                _ => "",
            }
        );
    }
    for rec in &t.recommendations {
        match &rec.run {
            Some(id) => println!(
                "cheapest within {:.3} % on {}: {id} ({:.3} s)",
                100.0 * rec.target,
                rec.criterion,
                rec.wall_s.unwrap_or(f64::NAN)
            ),
            None => println!(
                "no run is within {:.3} % on {}: refine the ladder (--h)",
                100.0 * rec.target,
                rec.criterion
            ),
        }
    }
    eprintln!("fpz: wrote {}", out.display());
}
