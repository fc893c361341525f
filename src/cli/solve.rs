//! `fpz solve`: run (or resume) a scene, print its summary JSON on stdout.

use super::scene_arg::load_any_scene;
use super::threads_or_all_cores as threads;
use fpz::error::Result;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
#[command(after_help = "Examples:
  fpz solve                                # the built-in CN5-1 fracture run, into out/
  fpz solve builtin:cn5-1-elastic -o el    # the elastic CN5-1 beam under P = 1000 N
  fpz solve scenes/cn5-1.toml -o run1 --threads 2
  fpz solve scenes/cn5-1-bpm.toml -o bpm       # the bonded particle model of CN5-1")]
pub struct SolveArgs {
    /// Scene file (TOML: a finite-element scene, or a particle scene with a [particles]
    /// table), or builtin:cn5-1 / builtin:cn5-1-elastic. Default: builtin:cn5-1.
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
}

/// Exit code 1 when the run stopped on a numerical failure (its converged steps are kept).
pub fn execute(args: SolveArgs) -> Result<ExitCode> {
    let SolveArgs {
        scene,
        out,
        threads: t,
        resume,
    } = args;
    let scene = load_any_scene(scene.as_deref())?;
    let outcome = fpz::run::solve(&scene, &out, threads(t), resume)?;
    for w in &outcome.warnings {
        eprintln!("fpz: warning: {w}");
    }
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
