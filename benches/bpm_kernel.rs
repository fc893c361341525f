//! BPM kernel step against the kernel before its speed-up, side by side: the same bonded
//! hexagonal blocks (10 000, 40 000 and 90 000 disks, unbreakable bonds, α = 0.7, the start
//! velocities of `examples/bpm_yade_throughput.rs`), 1 and 2 threads, median of 3 repetitions
//! of the process CPU time, in particle-steps per second. The baseline is the build of
//! `examples/bpm_yade_throughput.rs` at an older commit, given as its path:
//!
//! ```sh
//! git worktree add /tmp/fpz-base 058167f && (cd /tmp/fpz-base && cargo build --release \
//!     --example bpm_yade_throughput)
//! cargo build --release --example bpm_yade_throughput
//! BPM_BASELINE=/tmp/fpz-base/target/release/examples/bpm_yade_throughput \
//!     cargo bench --bench bpm_kernel
//! ```
//!
//! Without `BPM_BASELINE` only the current kernel is measured. Prints a Markdown table with
//! the ratio current/baseline.

use std::process::Command;

/// (columns, rows, timed steps).
const CASES: [(usize, usize, usize); 3] = [(100, 100, 300), (200, 200, 100), (300, 300, 50)];
const REPEATS: usize = 3;

/// Median particle-steps per CPU second of one run of the throughput example.
fn throughput(
    program: &str,
    (columns, rows, steps): (usize, usize, usize),
    threads: usize,
) -> (usize, f64) {
    let out = Command::new(program)
        .args([columns, rows, steps, REPEATS, threads].map(|a| a.to_string()))
        .output()
        .unwrap_or_else(|e| panic!("{program}: {e}"));
    assert!(
        out.status.success(),
        "{program}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let n = json["particles"].as_u64().unwrap() as usize;
    let mut rates: Vec<f64> = json["cpu_seconds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (n * steps) as f64 / c.as_f64().unwrap())
        .collect();
    rates.sort_by(f64::total_cmp);
    (n, rates[rates.len() / 2])
}

fn main() {
    let current = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/target/release/examples/bpm_yade_throughput"
    );
    let baseline = std::env::var("BPM_BASELINE").ok();
    println!("| threads | particles | baseline (particle-steps/s) | current (particle-steps/s) | ratio |");
    println!("|---|---|---|---|---|");
    for threads in [1, 2] {
        for case in CASES {
            let (n, now) = throughput(current, case, threads);
            match &baseline {
                Some(b) => {
                    let (_, before) = throughput(b, case, threads);
                    println!(
                        "| {threads} | {n} | {before:.3e} | {now:.3e} | {:.2} |",
                        now / before
                    );
                }
                None => println!("| {threads} | {n} | – | {now:.3e} | – |"),
            }
        }
    }
}
