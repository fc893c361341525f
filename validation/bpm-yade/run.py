#!/usr/bin/env python3
"""fpz's bonded particle model against YADE (an independent DEM code) on the same bonded sample,
and the throughput of both codes side by side on this machine.

    python run.py OUT_DIR [--quick] [--force]

(1) Comparison (always): the notched tension and compression tests of
examples/bpm_yade_case.rs and yade_case.py — 30 × 31 equal disks on the hexagonal lattice,
bonded, the bonds across one lattice plane left out over 1.2 mm from the left edge (the notch),
loaded by two rigid grips at ±1 mm/s with local damping 0.7 — with the contact parameters
mapped as README.md says. fpz runs at the grip speed v and at v/2 (quasi-static check); YADE
(Debian's yade 2023.02a, `-j1`, under `nice`) runs at v. YADE's output is cached in
yade_reference_NAME.json and rerun only when yade_case.py or case_NAME.json changed (or
--force); without a `yade` executable (not root, no apt-get) fpz is compared with the
committed yade_reference_NAME.json. Rows (results.json): the bond count, the sample's modulus,
the stress at the first bond breakage, the peak stress, the broken bonds at the peak and at the
end (in tension also against the lattice count of the bonds across the notch plane), the
quasi-static checks. Plots: compare_NAME.png/svg.

(2) Throughput (skipped with --quick, results_speed.json kept): particle-steps per second
of both codes on bonded hexagonal blocks of 100², 200², 300² disks (3 bonds per disk, 6 per
interior disk), 1 and 2 threads (YADE -j1/-j2, fpz's rayon pool), median of 3 repetitions,
both under `nice`, by wall time and by process CPU time. Goal (issue 14): fpz ≥ 20× YADE per
core, judged on the CPU time of the 1-thread runs (the machine is shared: wall times include
waits for the CPU).
"""
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
V = HERE.parent
sys.path.insert(0, str(V))
from common import REPO, row, write_results  # noqa: E402

CASE_NAME = "bpm-yade"

# The sample (mm, t, s, N, MPa). K_n, K_s, μ: the seed's per-thickness values; n_b chosen for a
# strength of a few MPa (docs/BPM.md), s_b = 10 n_b as in the seed; brittle normal bonds
# (K_np = 1e12 MPa: δ_c = δ_0 (1 + 1e-8), the limit that YADE's fragile bonds express).
RADIUS, DENSITY, KN = 0.075, 2.65e-9, 1.0e4
CASE = dict(
    columns=30, rows=31, radius=RADIUS, density=DENSITY, thickness=0.15,
    kn=KN, ks=2.5e3, normal_strength=0.5, shear_strength=5.0, softening=1e12, friction=0.5,
    damping=0.7,
    # 0.5 Δt_crit, Δt_crit = √(m / 6 K_n) for a disk with 6 bonds (fpz's estimate; the
    # rotational bound √(I / 6 K_s r²) = √(m / 3 K_n) is larger)
    dt=0.5 * math.sqrt(DENSITY * math.pi * RADIUS**2 / (6 * KN)),
    grip_rows=2, notch_row=15, notch_length=1.2, grip_velocity=1.0,
    steps=32000, record_every=20,
)
# The variants: tension (tensile failures only: s_b = 10 n_b, the seed's ratio) and compression
# with a low shear strength s_b = n_b/25 and μ = 0.1, so that the inclined bonds fail in shear
# and the broken contacts slide (Coulomb friction).
CASES = {
    "tension": CASE,
    "compression": dict(CASE, grip_velocity=-1.0, shear_strength=0.02, friction=0.1),
}
SIZES = [(100, 100), (200, 200), (300, 300)]
FPZ_STEPS = {100: 3000, 200: 1000, 300: 500}
YADE_STEPS = {100: 300, 200: 75, 300: 35}   # ≈ 3e6 particle-steps per repetition
REPEATS = 3
TARGET = 20.0


def ensure_yade():
    """Path of the yade executable, installing Debian's package when root; None if absent."""
    if shutil.which("yade"):
        return shutil.which("yade")
    if os.geteuid() == 0 and shutil.which("apt-get"):
        print("installing yade (apt-get; Debian's YADE 2023.02a) ...", flush=True)
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        ok = subprocess.run(["apt-get", "update", "-qq"], env=env, capture_output=True).returncode == 0
        ok = ok and subprocess.run(["apt-get", "install", "-y", "-qq", "yade"], env=env,
                                   capture_output=True).returncode == 0
        if not ok:
            print("bpm-yade: apt-get install yade failed")
    return shutil.which("yade")


def build_examples():
    subprocess.run(["cargo", "build", "--quiet", "--release", "--example", "bpm_yade_case",
                    "--example", "bpm_yade_throughput"], cwd=REPO, check=True)
    return REPO / "target" / "release" / "examples"


def run_yade(yade, threads, script, args):
    cmd = ["nice", yade, "-n", "-x", f"-j{threads}", str(HERE / script)] + [str(a) for a in args]
    print("+", " ".join(cmd), flush=True)
    p = subprocess.run(cmd, cwd=HERE, text=True, capture_output=True)
    if p.returncode != 0:
        raise RuntimeError(f"yade {script} exited with {p.returncode}:\n" + (p.stdout + p.stderr)[-2000:])


def analyse(res, sign):
    """Modulus, first breakage, peak and broken counts of one run (fpz or YADE JSON); sign = +1
    in tension, −1 in compression (σ and ε are then taken as sign · value)."""
    r = res["records"]
    eps = [sign * x for x in r["strain"]]
    sig = [sign * x for x in r["stress_top_MPa"]]
    bot = [sign * x for x in r["stress_bottom_MPa"]]
    brk = r["broken"]
    k = max(range(len(sig)), key=lambda i: sig[i])
    first = next(i for i, b in enumerate(brk) if b > 0)
    # E: least squares of σ = a + E ε over 10–50 % of the peak, before any breakage
    pts = [(eps[i], sig[i]) for i in range(first) if 0.1 * sig[k] <= sig[i] <= 0.5 * sig[k]]
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    e = sum((p[0] - mx) * (p[1] - my) for p in pts) / sum((p[0] - mx) ** 2 for p in pts)
    shear = r.get("broken_shear")
    return dict(E=e, fit_points=n, first_step=r["step"][first], first_stress=sig[first],
                peak=sig[k], peak_strain=eps[k], peak_step=r["step"][k], broken_peak=brk[k],
                broken_end=brk[-1], broken_shear_end=None if shear is None else shear[-1],
                top_bottom=abs(sig[k] - bot[k]) / sig[k],
                bonds=res["bonds"], particles=res["particles"], wall_s=res["wall_s"])


def lattice_count(case):
    """Bonds across the notch plane (rows m, m + 1) outside the notch: the count a straight
    crack along that plane breaks (lattice of fpz::bpm::lattice::hexagonal)."""
    d = 2 * case["radius"]
    xs = lambda k: [col * d + (0.5 * d if k % 2 else 0.0) for col in range(case["columns"])]  # noqa: E731
    lo, hi = xs(case["notch_row"]), xs(case["notch_row"] + 1)
    return sum(1 for a in lo for b in hi
               if abs(abs(a - b) - 0.5 * d) < 1e-9 * d and 0.5 * (a + b) >= case["notch_length"])


def plot(curves, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for label, res, style in curves:
        r = res["records"]
        e = [1e3 * x for x in r["strain"]]
        ax[0].plot(e, r["stress_top_MPa"], style, label=label, lw=1)
        ax[1].plot(e, r["broken"], style, label=label, lw=1)
    ax[0].set_xlabel("grip strain (‰)")
    ax[0].set_ylabel("stress on the top grip (MPa)")
    ax[1].set_xlabel("grip strain (‰)")
    ax[1].set_ylabel("broken bonds")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend()
    fig.suptitle(title)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(path.with_suffix("." + ext), dpi=120)


def comparison(name, case, out, exe, yade, force):
    """One variant: fpz at v and v/2, YADE at v (cached); its rows."""
    sign = 1.0 if case["grip_velocity"] > 0 else -1.0
    case_json = HERE / f"case_{name}.json"
    text = json.dumps(case, indent=1) + "\n"
    if not case_json.is_file() or case_json.read_text() != text:
        case_json.write_text(text)
    half = dict(case, grip_velocity=0.5 * case["grip_velocity"], steps=2 * case["steps"],
                record_every=2 * case["record_every"])
    half_json = out / f"case_{name}_half.json"
    half_json.write_text(json.dumps(half, indent=1))
    runs = {}
    for key, path in (("fpz", case_json), ("fpz_half", half_json)):
        t = time.time()
        p = subprocess.run([str(exe / "bpm_yade_case"), str(path)], text=True, capture_output=True, check=True)
        runs[key] = json.loads(p.stdout)
        print(f"{name}, {key}: {time.time() - t:.1f} s", flush=True)
    ref = HERE / f"yade_reference_{name}.json"
    stale = force or not ref.is_file() or any(f.stat().st_mtime > ref.stat().st_mtime
                                               for f in (HERE / "yade_case.py", case_json))
    note = "YADE 2023.02a run now"
    if stale and yade:
        run_yade(yade, 1, "yade_case.py", [case_json, out / f"yade_{name}.json"])
        shutil.copy(out / f"yade_{name}.json", ref)
    elif stale:
        if not ref.is_file():
            raise RuntimeError(f"no yade executable and no {ref.name}")
        note = f"no yade executable: the committed {ref.name} (may be stale)"
    else:
        note = f"YADE 2023.02a, cached {ref.name} (inputs unchanged)"
    runs["yade"] = json.loads(ref.read_text())
    f, y, fh = (analyse(runs[k], sign) for k in ("fpz", "yade", "fpz_half"))
    v = abs(case["grip_velocity"])
    plot([(f"fpz, v = {v:g} mm/s", runs["fpz"], "-"), (f"YADE, v = {v:g} mm/s", runs["yade"], "--"),
          (f"fpz, v = {v / 2:g} mm/s", runs["fpz_half"], ":")], HERE / f"compare_{name}",
         f"notched {name} of a bonded hexagonal packing ({f['particles']} disks): fpz and YADE")
    c = f"{CASE_NAME} ({name})"
    rows = [
        row(c, f"bonds installed (same sample: {f['particles']} disks; YADE {y['particles']})",
            y["bonds"], f["bonds"], 0.0, note=note),
        row(c, "sample modulus dσ/dε, 10–50 % of the peak (MPa)", y["E"], f["E"], 0.01,
            note=f"least squares over {f['fit_points']} records"),
        row(c, "stress at the first bond breakage (MPa)", y["first_stress"], f["first_stress"], 0.005,
            note=f"step {f['first_step']} (fpz), {y['first_step']} (YADE)"),
        row(c, "peak stress on the top grip (MPa)" if sign > 0 else
            "largest |stress| on the top grip (MPa) (at the end: no softening in this run)",
            y["peak"], f["peak"], 0.02, note=f"step {f['peak_step']} (fpz), {y['peak_step']} (YADE)"),
        row(c, "grip strain at the peak (information)", y["peak_strain"], f["peak_strain"], None),
    ]
    if sign > 0:
        rows += [
            row(c, "broken bonds at the peak (tolerance ±3 bonds)", y["broken_peak"], f["broken_peak"],
                3.0 / max(y["broken_peak"], 1)),
            row(c, "broken bonds at the end (tolerance ±3 bonds)", y["broken_end"], f["broken_end"],
                3.0 / max(y["broken_end"], 1), note=f"fpz: {f['broken_shear_end']} of them in shear"),
        ]
    else:
        # an avalanche of simultaneous failures in a perfect lattice: the order of breakage
        # follows round-off, the counts agree within a few per cent through the run
        rows.append(row(c, "broken bonds at the end (tolerance 2 %)", y["broken_end"], f["broken_end"], 0.02,
                        note=f"fpz: {f['broken_shear_end']} of them in shear"))
        kn, ks = case["kn"], case["ks"]
        closed = 2 * math.sqrt(3) * kn * (kn + ks) / (3 * kn + ks)
        rows.append(row(c, "modulus vs the lattice's closed form 2√3 K_n(K_n + K_s)/(3K_n + K_s) (information: "
                        "the notch is closed in compression; the grips hold the lateral contraction)",
                        closed, f["E"], None, note=f"YADE {y['E']:.6g} MPa"))
    if sign > 0:
        cut = lattice_count(case)
        rows.append(row(c, "broken bonds at the end vs the bonds across the notch plane (lattice count)",
                        cut, f["broken_end"], 0.0, note=f"YADE {y['broken_end']}"))
    rows += [
        row(c, "quasi-static: fpz peak at v/2 vs at v (MPa)", f["peak"], fh["peak"], 0.01,
            note=f"reference = fpz at v = {v:g} mm/s"),
        row(c, "quasi-static: |σ_top − σ_bottom|/σ at the peak (information)", 0.0, f["top_bottom"], None,
            note=f"YADE {y['top_bottom']:.3g}"),
        info(row(c, "wall time of the run (s) (information: reference = YADE)", y["wall_s"], f["wall_s"], None,
                 note=f"{case['steps']} steps, YADE -j1 under nice, fpz on 2 threads")),
    ]
    return rows, dict(fpz=f, yade=y, fpz_half=fh)


def info(r):
    """An information row whose reference is not a value to be matched: no relative difference."""
    r.update(rel_diff=None)
    return r


def rate(res, key):
    """Particle-steps per second from the median of the repetitions' `key` times."""
    return res["particles"] * res["steps"] / statistics.median(res[key])


def speed(out_dir, exe, yade):
    """Throughput rows and table; both codes under `nice`, one process at a time."""
    rows, table = [], []
    for cols, nrows in SIZES:
        entry = {}
        for threads in (1, 2):
            cmd = ["nice", str(exe / "bpm_yade_throughput"), str(cols), str(nrows), str(FPZ_STEPS[cols]),
                   str(REPEATS), str(threads)]
            fr = json.loads(subprocess.run(cmd, text=True, capture_output=True, check=True).stdout)
            out = out_dir / "yade_throughput.json"
            run_yade(yade, threads, "yade_throughput.py", [cols, nrows, YADE_STEPS[cols], REPEATS, out])
            yr = json.loads(out.read_text())
            out.unlink()
            if yr["bonds"] != fr["bonds"] or yr["particles"] != fr["particles"]:
                raise RuntimeError(f"throughput: different samples: fpz {fr}, YADE {yr}")
            for code, res in (("fpz", fr), ("yade", yr)):
                entry[f"{code}_{threads}thread_wall"] = rate(res, "seconds")
                entry[f"{code}_{threads}thread_cpu"] = rate(res, "cpu_seconds")
            entry["particles"], entry["bonds"] = fr["particles"], fr["bonds"]
            entry["steps"] = dict(fpz=fr["steps"], yade=yr["steps"])
            print(f"throughput {fr['particles']} disks, {threads} thread(s): particle-steps/s (wall, CPU) "
                  f"fpz {entry[f'fpz_{threads}thread_wall']:.3e}, {entry[f'fpz_{threads}thread_cpu']:.3e}; "
                  f"YADE {entry[f'yade_{threads}thread_wall']:.3e}, {entry[f'yade_{threads}thread_cpu']:.3e}",
                  flush=True)
        table.append(entry)
        n, e = entry["particles"], entry
        r1 = e["fpz_1thread_cpu"] / e["yade_1thread_cpu"]
        r = row(CASE_NAME, f"throughput {n} disks ({e['bonds']} bonds), 1 thread each: fpz / YADE "
                f"particle-steps per CPU second", TARGET, r1, None,
                note=f"fpz {e['fpz_1thread_cpu']:.3e}, YADE {e['yade_1thread_cpu']:.3e}; median of {REPEATS}; "
                     f"target ≥ {TARGET:g}× per core")
        r.update(status="target met" if r1 >= TARGET else "below target", rel_diff=None)
        rows.append(r)
        for t in (1, 2):
            rows.append(info(row(
                CASE_NAME, f"throughput {n} disks, {t} thread(s) each, wall time: fpz / YADE (information)",
                TARGET, e[f"fpz_{t}thread_wall"] / e[f"yade_{t}thread_wall"], None,
                note=f"fpz {e[f'fpz_{t}thread_wall']:.3e}, YADE {e[f'yade_{t}thread_wall']:.3e} particle-steps/s")))
    return rows, table


def main():
    out = Path(sys.argv[1]).resolve()
    out.mkdir(parents=True, exist_ok=True)
    quick, force = "--quick" in sys.argv, "--force" in sys.argv
    yade = ensure_yade()
    exe = build_examples()
    t = time.time()
    rows, detail = [], {}
    for name, case in CASES.items():
        r, detail[name] = comparison(name, case, out, exe, yade, force)
        rows += r
    print(json.dumps(detail, indent=1))
    (out / "comparison.json").write_text(json.dumps(detail, indent=1))
    write_results(HERE, rows)
    print(f"bpm-yade comparison: {time.time() - t:.0f} s", flush=True)
    if not quick:
        if yade is None:
            print("bpm-yade: no yade executable: throughput not measured (results_speed.json kept)")
        else:
            t = time.time()
            srows, table = speed(out, exe, yade)
            (out / "speed_table.json").write_text(json.dumps(table, indent=1))
            print(json.dumps(table, indent=1))
            (HERE / "results_speed.json").write_text(json.dumps({"rows": srows}, indent=1))
            print(f"bpm-yade throughput: {time.time() - t:.0f} s", flush=True)
    failed = [r for r in rows if r["status"] in ("FAIL", "missing")]
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
