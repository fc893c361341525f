//! TEST GOAL: the layering that docs/ARCHITECTURE.md states holds in the code.
//!
//! SETUP: every `.rs` file under `src/` is read as text (comments removed); a *part* is a
//! top-level module (`src/solver/…` → `solver`, `src/scene.rs` → `scene`); a `crate::X` path
//! in part P is an arrow P → X.
//!
//! REFERENCES: docs/ARCHITECTURE.md, "Which part may use which":
//! - the arrows between parts form no cycle;
//! - the solver imports no output, run (checkpoint), results, post or command-line code;
//! - the command line (clap, stdout, `ExitCode`, user messages on stderr) is the binary's
//!   alone: `src/main.rs` and `src/cli/`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src/ is readable") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The source without `//` comments (doc links name other parts without using them).
fn code_of(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) if !l[..i].contains('"') => &l[..i],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

struct Source {
    /// Path relative to `src/`, with `/` separators.
    rel: String,
    code: String,
}

fn library_sources() -> Vec<Source> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files
        .into_iter()
        .map(|p| Source {
            rel: p
                .strip_prefix(&src)
                .expect("under src/")
                .to_string_lossy()
                .replace('\\', "/"),
            code: code_of(&std::fs::read_to_string(&p).expect("source is UTF-8")),
        })
        .collect()
}

fn is_binary(rel: &str) -> bool {
    rel == "main.rs" || rel.starts_with("cli/")
}

fn part_of(rel: &str) -> String {
    rel.split('/')
        .next()
        .expect("non-empty path")
        .trim_end_matches(".rs")
        .to_string()
}

/// part → the parts it names through `crate::…` paths.
fn arrows() -> BTreeMap<String, BTreeSet<String>> {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for s in library_sources() {
        if is_binary(&s.rel) || s.rel == "lib.rs" {
            continue;
        }
        let from = part_of(&s.rel);
        let uses = g.entry(from.clone()).or_default();
        for (i, _) in s.code.match_indices("crate::") {
            let to: String = s.code[i + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !to.is_empty() && to != from {
                uses.insert(to);
            }
        }
    }
    g
}

#[test]
fn parts_import_each_other_one_way_only() {
    let g = arrows();
    // Depth-first search for a back edge; report the cycle it closes.
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = stack.iter().position(|s| s == n) {
            let mut cycle = stack[i..].to_vec();
            cycle.push(n.to_string());
            return Some(cycle);
        }
        if done.contains(n) {
            return None;
        }
        stack.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, g, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for n in g.keys() {
        if let Some(cycle) = visit(n, &g, &mut Vec::new(), &mut done) {
            panic!("import cycle between parts: {}", cycle.join(" → "));
        }
    }
}

#[test]
fn the_solver_imports_no_output_checkpoint_or_command_line_code() {
    let g = arrows();
    let solver = &g["solver"];
    for forbidden in [
        "output",
        "run",
        "results",
        "post",
        "study",
        "atomic_file",
        "cli",
    ] {
        assert!(
            !solver.contains(forbidden),
            "solver imports crate::{forbidden}: {solver:?}"
        );
    }
}

#[test]
fn only_the_binary_parses_arguments_or_prints() {
    let mut offenders = Vec::new();
    for s in library_sources() {
        if is_binary(&s.rel) {
            continue;
        }
        for token in [
            "clap",
            "println!",
            "print!(",
            "eprintln!",
            "eprint!(",
            "ExitCode",
        ] {
            if s.code.contains(token) {
                offenders.push(format!("src/{}: {token}", s.rel));
            }
        }
    }
    assert!(offenders.is_empty(), "outside the binary: {offenders:?}");
}
