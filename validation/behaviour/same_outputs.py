#!/usr/bin/env python3
"""Same commands, same files, same numbers: run two fpz binaries side by side and compare.

A restructuring of fpz must not change what it computes. This script runs the same set of
commands with a baseline binary and a new one (each in its own scratch directory, from the
repository root so relative scene and mesh paths resolve) and compares:

- text outputs byte for byte (curve.csv, crack_state.csv, profile/compare/DIC CSVs, .vtu fields,
  Gmsh files written by `fpz mesh`, the stdout of `fpz check` and every `--help`);
- JSON outputs (summary.json, calibration.json, comparison.json, …) value for value after
  dropping timing fields (keys ending in `_s`, wall and CPU times), which vary run to run;
- exit codes and stderr of bad-input cases.

SVG and HTML files are figures and pages (their bytes may change with the chart layer); they
are only required to exist in both.

Usage:
    validation/behaviour/same_outputs.py --base-bin OLD/fpz [--new-bin target/release/fpz]
    validation/behaviour/same_outputs.py --base-rev aefacd1     # builds that revision first
Exit status 0 when everything matches; otherwise every difference is listed.
"""
import argparse, json, os, re, shutil, subprocess, sys, tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TIMING = re.compile(r"(_s$|^wall|^cpu|seconds|elapsed|^build_s$)")

# Scene variants made from scenes/cn5-1.toml by text substitution (coarse mesh: fast).
def variant(name, subs):
    text = (ROOT / "scenes/cn5-1.toml").read_text()
    for a, b in subs:
        assert a in text, f"{a!r} not in scenes/cn5-1.toml"
        text = text.replace(a, b)
    return name, text

VARIANTS = [
    variant("dissipation.toml", [('h_min = "0.5 mm"', 'h_min = "2 mm"'), ('control = "cmod"', 'control = "dissipation"'),
                                 ("stop_load_fraction = 0.2", "stop_load_fraction = 0.2\nmax_steps = 400")]),
    variant("arc_length.toml", [('h_min = "0.5 mm"', 'h_min = "2 mm"'), ('control = "cmod"', 'control = "arc_length"'),
                                ("step = 0.001", "step = 0.01"), ("max_step = 0.002", "max_step = 0.05")]),
    variant("stop_early.toml", [("stop_load_fraction = 0.2", "stop_load_fraction = 0.2\nmax_steps = 20")]),
]

# (name, argv, files to compare) — argv in terms of {out} (this command's scratch dir) and {run}
# (the default solve's output dir, made by the first command).
COMMANDS = [
    ("solve", ["solve", "-o", "{out}"], "*"),
    ("solve-half", ["solve", "scenes/cn5-1-half.toml", "-o", "{out}"], "*"),
    ("solve-elastic", ["solve", "builtin:cn5-1-elastic", "-o", "{out}"], "*"),
    ("solve-from-file", ["solve", "scenes/cn5-1-from-file.toml", "-o", "{out}"], "*"),
    ("solve-dissipation", ["solve", "{scenes}/dissipation.toml", "-o", "{out}"], "*"),
    ("solve-arc-length", ["solve", "{scenes}/arc_length.toml", "-o", "{out}"], "*"),
    ("resume-stop", ["solve", "{scenes}/stop_early.toml", "-o", "{out}"], "*"),
    ("resume-continue", ["solve", "scenes/cn5-1.toml", "-o", "{prev}", "--resume"], None),
    ("profile", ["profile", "{run}", "-o", "{out}"], "*"),
    ("compare", ["compare", "{run}", "--measured", "DIC=tests/data/measured/header_mm.csv", "-o", "{out}"], "*"),
    ("mesh", ["mesh", "3pb", "--h-min", "2", "-o", "{out}/beam.msh"], "*"),
    ("mesh-t3", ["mesh", "3pb", "--h-min", "2", "--kind", "t3", "-o", "{out}/beam.msh"], "*"),
    ("check-scene", ["check", "scenes/cn5-1.toml"], None),
    ("check-mesh", ["check", "meshes/cn5-1-medium.msh"], None),
    ("check-table", ["check", "tests/data/measured/header_mm.csv"], None),
    ("dic-synth", ["dic", "synth", "--translate", "0.25,0.1", "--noise", "0.01", "--width", "400", "--height", "300",
                   "--ref", "{out}/ref.png", "--cur", "{out}/cur.png"], "*"),
    ("dic", ["dic", "{prev}/ref.png", "{prev}/cur.png", "-o", "{out}/dic.csv", "--threads", "1"], "*"),
    ("calibrate", ["calibrate", "--target-peak", "1473", "--h-min", "2", "--max-iterations", "2", "-o", "{out}"], "*"),
    # bad input: the message and exit code must not change
    ("bad-scene", ["solve", "tests/data/measured/plain.txt", "-o", "{out}/x"], None),
    ("bad-mesh", ["check", "tests/data/measured/bad_text.csv"], None),
    ("bad-flag", ["solve", "--no-such-flag"], None),
    ("missing-file", ["solve", "no/such/scene.toml", "-o", "{out}/x"], None),
]
HELP = ["", "solve", "profile", "compare", "dic", "dic synth", "check", "calibrate", "mesh", "mesh 3pb", "study"]


def strip_timing(v):
    if isinstance(v, dict):
        return {k: strip_timing(x) for k, x in v.items() if not TIMING.search(k)}
    if isinstance(v, list):
        return [strip_timing(x) for x in v]
    return v


def run_all(binary, work):
    """Run every command with `binary`; return {name: (exit code, stdout, stderr, out dir)}."""
    scenes = work / "scenes"
    scenes.mkdir(parents=True)
    for name, text in VARIANTS:
        (scenes / name).write_text(text)
    results, prev, run_dir = {}, None, None
    for name, argv, _ in COMMANDS:
        out = work / name
        out.mkdir()
        args = [a.format(out=out, run=run_dir, prev=prev, scenes=scenes) for a in argv]
        p = subprocess.run([str(binary)] + args, cwd=ROOT, capture_output=True, text=True)
        results[name] = (p.returncode, p.stdout.replace(str(work), "WORK"), p.stderr.replace(str(work), "WORK"), out)
        if name == "solve":
            run_dir = out
        prev = out if name not in ("resume-continue",) else prev
        if name == "resume-stop":
            prev = out
    for h in HELP:
        p = subprocess.run([str(binary)] + h.split() + ["--help"], cwd=ROOT, capture_output=True, text=True)
        results["help " + h] = (p.returncode, p.stdout, p.stderr, None)
    return results


def compare_dirs(a, b, problems, label):
    fa = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    fb = {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    for f in sorted(fa ^ fb):
        problems.append(f"{label}: {f} only in {'base' if f in fa else 'new'}")
    for f in sorted(fa & fb):
        pa, pb = a / f, b / f
        if f.suffix in (".svg", ".html"):
            continue
        if f.suffix == ".json":
            ja, jb = (strip_timing(json.loads(p.read_text().replace(str(p.parents[len(f.parts)]), "OUT"))) for p in (pa, pb))
            if ja != jb:
                problems.append(f"{label}: {f} differs (timings aside)")
        elif f.name == "checkpoint.bin" or f.suffix in (".png", ".tif", ".tiff"):
            if pa.read_bytes() != pb.read_bytes():
                problems.append(f"{label}: {f} differs (bytes)")
        elif pa.read_bytes().replace(bytes(a), b"OUT") != pb.read_bytes().replace(bytes(b), b"OUT"):
            problems.append(f"{label}: {f} differs")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base-bin", type=Path)
    ap.add_argument("--base-rev")
    ap.add_argument("--new-bin", type=Path, default=ROOT / "target/release/fpz")
    ap.add_argument("--keep", action="store_true", help="keep the scratch directories")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="fpz-same-"))
    if a.base_bin is None:
        if a.base_rev is None:
            sys.exit("give --base-bin or --base-rev")
        tree = tmp / "base-tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), a.base_rev], check=True)
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=tree, check=True)
        a.base_bin = tree / "target/release/fpz"
    base = run_all(a.base_bin.resolve(), tmp / "base")
    new = run_all(a.new_bin.resolve(), tmp / "new")
    problems = []
    for (name, argv, files) in COMMANDS:
        cb, ob, eb, db = base[name]
        cn, on, en, dn = new[name]
        if cb != cn:
            problems.append(f"{name}: exit code {cb} → {cn}")
        if ob != on and name not in ("solve", "solve-half", "solve-elastic", "solve-from-file", "solve-dissipation",
                                     "solve-arc-length", "resume-stop", "resume-continue", "calibrate"):
            problems.append(f"{name}: stdout differs")
        if eb != en and cb != 0:
            problems.append(f"{name}: stderr differs:\n  base: {eb.strip()}\n  new:  {en.strip()}")
        if files:
            compare_dirs(db, dn, problems, name)
    for h in HELP:
        if base["help " + h][:3] != new["help " + h][:3]:
            problems.append(f"`fpz {h} --help` differs")
    counted = len(COMMANDS) + len(HELP)
    if not a.keep:
        if a.base_rev:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tmp / "base-tree")])
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        print(f"scratch: {tmp}")
    if problems:
        print("\n".join(problems))
        print(f"same_outputs: {len(problems)} difference(s) in {counted} commands")
        sys.exit(1)
    print(f"same_outputs: {counted} commands, identical outputs (timings aside)")


if __name__ == "__main__":
    main()
