//! BPM kernel step against an older build of it, side by side: the same bonded hexagonal
//! blocks (10 000, 40 000 and 90 000 disks, unbreakable bonds, α = 0.7, the start velocities
//! of `examples/bpm_yade_throughput.rs`), 1 and 2 threads. Each case runs the baseline and the
//! current program alternately, `ROUNDS` processes each (so both see the same load), each
//! process timing `REPEATS` repetitions; the rate of a process is the median of its
//! repetitions' process CPU time, in particle-steps per second, and the table gives the median
//! over the rounds. The baseline is the throughput example built at an older commit, given as
//! its path; building that commit with the current `examples/bpm_yade_throughput.rs` (it uses
//! only the public kernel API) makes it print the hash of its final state too, so the table
//! also says whether both kernels computed the same bits:
//!
//! ```sh
//! git worktree add /tmp/fpz-base 2ff5f62
//! cp examples/bpm_yade_throughput.rs /tmp/fpz-base/examples/
//! (cd /tmp/fpz-base && cargo build --release --example bpm_yade_throughput)
//! cargo build --release --example bpm_yade_throughput
//! BPM_BASELINE=/tmp/fpz-base/target/release/examples/bpm_yade_throughput \
//!     cargo bench --bench bpm_kernel
//! ```
//!
//! Without `BPM_BASELINE` only the current kernel is measured. Prints a Markdown table with the
//! ratio current/baseline, the current rate over YADE's per-core rate on the same block (the
//! 1-thread rows of `validation/bpm-yade/results_speed.json`, measured earlier; the goal is
//! ≥ 20), and the load average before and after.

use std::process::Command;

/// (columns, rows, timed steps).
const CASES: [(usize, usize, usize); 3] = [(100, 100, 300), (200, 200, 100), (300, 300, 50)];
const REPEATS: usize = 3;
const ROUNDS: usize = 3;

/// One process of the throughput example: (particles, median particle-steps per CPU second,
/// the state hash if it prints one).
fn throughput(
    program: &str,
    (columns, rows, steps): (usize, usize, usize),
    threads: usize,
) -> (usize, f64, Option<String>) {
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
    let rates: Vec<f64> = json["cpu_seconds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (n * steps) as f64 / c.as_f64().unwrap())
        .collect();
    let state = json["state"].as_str().map(str::to_owned);
    (n, median(rates), state)
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// YADE's particle-steps per CPU second on one thread for a block of `n` disks, from the
/// validation's speed rows ("… YADE 6.736e+05; …" in the note), if recorded.
fn yade_per_core(n: usize) -> Option<f64> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/validation/bpm-yade/results_speed.json"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    let head = format!("throughput {n} disks (");
    let row = json["rows"].as_array()?.iter().find(|r| {
        r["quantity"]
            .as_str()
            .is_some_and(|q| q.starts_with(&head) && q.contains("1 thread each"))
    })?;
    let note = row["note"].as_str()?;
    let after = &note[note.find("YADE ")? + 5..];
    after[..after.find(';')?].trim().parse().ok()
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn main() {
    let current = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/target/release/examples/bpm_yade_throughput"
    );
    let baseline = std::env::var("BPM_BASELINE").ok();
    println!("load average before: {}", load_average());
    println!(
        "| threads | particles | baseline (particle-steps/s) | current (particle-steps/s) | \
         ratio | same bits | current / YADE per core |"
    );
    println!("|---|---|---|---|---|---|---|");
    for threads in [1, 2] {
        for case in CASES {
            let (mut now, mut before) = (Vec::new(), Vec::new());
            let (mut n, mut same) = (0, None);
            for _ in 0..ROUNDS {
                if let Some(b) = &baseline {
                    let (_, rate, state) = throughput(b, case, threads);
                    before.push((rate, state));
                }
                let (particles, rate, state) = throughput(current, case, threads);
                n = particles;
                if let Some((_, Some(old))) = before.last() {
                    let equal = state.as_deref() == Some(old.as_str());
                    same = Some(same.unwrap_or(true) && equal);
                }
                now.push(rate);
            }
            let now = median(now);
            let yade = match (threads, yade_per_core(n)) {
                (1, Some(y)) => format!("{:.1}", now / y),
                _ => "–".into(),
            };
            let same = match same {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "–",
            };
            if before.is_empty() {
                println!("| {threads} | {n} | – | {now:.3e} | – | – | {yade} |");
            } else {
                let before = median(before.into_iter().map(|(r, _)| r).collect());
                println!(
                    "| {threads} | {n} | {before:.3e} | {now:.3e} | {:.2} | {same} | {yade} |",
                    now / before
                );
            }
        }
    }
    println!("load average after: {}", load_average());
}
