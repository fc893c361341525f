#!/usr/bin/env python3
"""Speed of the whole CN5-1 load–CMOD curve against mesh size: fpz (condensed solver) against two
scikit-fem references on the SAME half mesh, with the SAME fixed CMOD steps and the same stop
(load below 20 % of the peak after the peak), run one after the other (2 shared cores: noisy).

    python curve_scaling.py OUTDIR [--sizes 50k,200k,1M] [--max-minutes 15] [--dcmod 1e-3] [--no-copy]
                            [--only fpz,b,a] [--blas-threads 1] [--table-only]

  fpz  `fpz solve` of a half-model scene (interface.symmetry = true, q4, lobatto, linear law
       f_t 3 MPa, G_F 60 N/m, K_n 1e4 MPa/mm, step = min_step = max_step = DCMOD, solver =
       "condensed", no VTK), --threads 2. The binary target/release/fpz is copied to
       /tmp/fpz-bench/fpz at the start (another engineer rebuilds target/) and that copy is run.
  (b)  ../cn5-1-cohesive/reference.py --condensed --fixed-step: K_0 (bulk + undamaged springs)
       factored once (CHOLMOD), condensed onto the ligament x-dofs by block solves, dense Newton
       on the ligament unknowns.
  (a)  ../cn5-1-cohesive/reference.py --fixed-step: bordered Newton on all dofs, splu every
       iteration (the reference as it is).

Meshes: uniform Q4 half meshes from `fpz mesh 3pb --half --growth 1 --h-min h --h-max h`
(validation/meshgen.py only makes h = 2/m graded meshes), cached in OUTDIR/meshes; h = 0.445,
0.2225, 0.1 mm give 52 003, 204 165 and 1 003 753 free dofs (the full beam has about twice).

Times are whole processes (start-up, mesh reading, assembly, solve, output; wait4). A reference
run whose stepping exceeds --max-minutes is stopped (reference.py --max-seconds) and its time is
EXTRAPOLATED: measured process time + (its time per Newton iteration) × (iterations still
missing), the full count taken from (b) when (b) finished (same equations and Newton iterates,
checked by --check-condensed), else from fpz. Such rows say "extrapolated from N steps".
Iterations of the references = tangent solves (Newton updates); fpz's as it reports them.

--only re-runs some of the three and keeps the others from OUTDIR/records.json; a kept (a) or (b)
keeps the fpz run made just before it ("paired"), and its ratio uses that one. The references run
with OPENBLAS_NUM_THREADS = --blas-threads (default 1: with 2 threads their small dense solves
spun for ~100 ms instead of ~2 ms on this busy box). SuperLU and CHOLMOD (Debian, reference BLAS)
are single-threaded anyway.

Writes OUTDIR/SIZE/{scene.toml,fpz/,ref_a.json,ref_b.json,*.log}, OUTDIR/records.json, and
validation/speed/results_curve.json (rows as speed.py; records of earlier sizes are kept, so
sizes can be run in separate calls); prints a markdown table. Targets (issue 7): fpz ≥ 100×
faster than (a), ≥ 10× faster than (b).
"""
import argparse
import csv
import hashlib
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
V = HERE.parent
REPO = V.parent
sys.path.insert(0, str(V))
from common import row  # noqa: E402

PY = sys.executable
REF = V / "cn5-1-cohesive" / "reference.py"
FPZ_SRC = REPO / "target" / "release" / "fpz"
FPZ = Path("/tmp/fpz-bench/fpz")
SIZES = {"10k": 1.0, "50k": 0.445, "200k": 0.2225, "1M": 0.1}  # uniform h (mm) of the half mesh (10k: smoke test)
TARGET = {"a": 100.0, "b": 10.0}
NAME = {"a": "scikit-fem bordered Newton (splu every iteration)", "b": "scikit-fem condensed (CHOLMOD once, dense Newton)"}

SCENE = """# speed (validation/speed/curve_scaling.py): CN5-1 cohesive, linear law, Q4, symmetric half model,
# the mesh and the fixed CMOD steps of the scikit-fem references (reference.py --fixed-step)
title = "speed: CN5-1 curve, half model, h = {h} mm"
thickness = "30.9 mm"

[mesh.file]
path = "{mesh}"

[[material]]
group = "bulk"
E = "7 GPa"
nu = 0.25
plane = "stress"
formulation = "q4"

[[support]]
group = "support_right"
y = 0.0

[[load]]
group = "load"
fy = "-1000 N"

[interface]
curve = "ligament"
symmetry = true
integration = "lobatto"
law = {{ type = "linear", ft = "3.0 MPa", gf = "60 N/m", penalty = "1e4 MPa/mm" }}

[analysis]
control = "cmod"
step = {d}
min_step = {d}
max_step = {d}
stop_load_fraction = 0.2
solver = "condensed"

[output]
vtk_every = 0
"""


def run_timed(cmd, log, mem_limit=None, env=None):
    """Run cmd, stdout+stderr to log; wall time and the child's own rusage (wait4)."""
    def limit():
        if mem_limit:
            resource.setrlimit(resource.RLIMIT_AS, (mem_limit, mem_limit))
    cmd = [str(c) for c in cmd]
    print("+", " ".join(cmd), flush=True)
    load = os.getloadavg()[0]
    with open(log, "w") as fh:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, preexec_fn=limit, env=env)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
    rc = os.waitstatus_to_exitcode(status)
    return dict(wall_s=wall, user_s=ru.ru_utime, sys_s=ru.ru_stime, maxrss_MB=ru.ru_maxrss / 1024, rc=rc,
                load_avg_1min_at_start=load, cmd=" ".join(cmd))


def mem_available():
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) * 1024
    return None


def make_mesh(outdir, h):
    mesh = outdir / "meshes" / f"half_uniform_h{h}.msh"
    if not mesh.is_file():
        mesh.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([str(FPZ), "mesh", "3pb", "--half", "--growth", "1", "--h-min", str(h), "--h-max", str(h),
                        "-o", str(mesh)], check=True)
    return mesh


def run_fpz(sdir, mesh, h, d):
    scene = sdir / "scene.toml"
    scene.write_text(SCENE.format(h=h, mesh=mesh, d=d))
    od = sdir / "fpz"
    shutil.rmtree(od, ignore_errors=True)
    t = run_timed([FPZ, "solve", scene, "--threads", "2", "-o", od], sdir / "fpz.log")
    if t["rc"] != 0:
        return dict(process=t, error=(sdir / "fpz.log").read_text()[-2000:])
    s = json.loads((od / "summary.json").read_text())
    with open(od / "curve.csv", newline="") as fh:
        cv = list(csv.DictReader(fh))
    return dict(process=t, free_dofs=s["mesh"]["free_dofs"], steps=s["solver"]["steps"],
                iterations=s["solver"]["newton_iterations"], cutbacks=s["solver"]["cutbacks"],
                interface_unknowns=s["solver"]["interface_unknowns"], solver_kind=s["solver"]["kind"],
                solver_wall_s=s["solver"]["wall_s"], peak_N=s["peak"]["load_N"], peak_step=s["peak"]["step"],
                status=s["status"], complete=s["status"].startswith("completed"),
                load_N=[float(r["load_N"]) for r in cv], cmod_mm=[float(r["cmod_mm"]) for r in cv])


def run_ref(sdir, mesh, d, kind, budget_s, blas_threads):
    out = sdir / f"ref_{kind}.json"
    out.unlink(missing_ok=True)
    cmd = [PY, REF, mesh, "--law", "linear", "--dcmod", d, "--fixed-step", "--max-seconds", budget_s, "-o", out]
    if kind == "b":
        cmd.insert(3, "--condensed")
    avail = mem_available()
    lim = None if avail is None else int(min(20e9, avail - 1e9))  # fail with MemoryError, not the OOM killer
    env = dict(os.environ, OPENBLAS_NUM_THREADS=str(blas_threads), OMP_NUM_THREADS=str(blas_threads))
    t = run_timed(cmd, sdir / f"ref_{kind}.log", mem_limit=lim, env=env)
    t.update(blas_threads=blas_threads, budget_s=budget_s)
    if t["rc"] != 0 or not out.is_file():
        return dict(process=t, error=(sdir / f"ref_{kind}.log").read_text()[-2000:])
    r = json.loads(out.read_text())
    its = r["curve"]["newton_iterations"][1:]
    return dict(process=t, dofs=r["half_model"]["dofs"], ligament_dofs=r["half_model"]["ligament_nodes"],
                steps=r["control"]["steps"], newton_evaluations=int(sum(its)),
                iterations=int(sum(i - 1 for i in its)),  # tangent solves (the last evaluation only tests)
                peak_N=r["peak"]["load_N"], peak_step=r["peak"]["step"], stopped_by=r["control"]["stopped_by"],
                complete=r["control"]["stopped_by"] == "stop_fraction", solver=r["control"]["solver"],
                solver_wall_s=r["wall_s"], timing=r["timing"],
                load_N=r["curve"]["load_N"], cmod_mm=r["curve"]["cmod_mm"])


def max_rel(x, y):
    """Largest |Δload| / |load| over the steps both curves have (step 0 excluded)."""
    n = min(len(x["load_N"]), len(y["load_N"]))
    if n < 2:
        return None
    if max(abs(a - b) for a, b in zip(x["cmod_mm"][:n], y["cmod_mm"][:n])) > 1e-12:
        return float("inf")  # not the same CMOD steps
    return max(abs(a - b) / abs(b) for a, b in zip(x["load_N"][1:n], y["load_N"][1:n]))


def extrapolate(rec):
    """Fill rec['a'/'b']['estimate'] for runs stopped by the time budget."""
    f, b = rec["fpz"], rec.get("b", {})
    for k in ("b", "a"):
        r = rec.get(k)
        if not r or "error" in r or r["complete"]:
            continue
        if k == "a" and b.get("complete"):
            n_full, src = b["iterations"], "(b), same equations and Newton iterates"
            steps_full = b["steps"]
        else:
            n_full, src = f["iterations"], "fpz (its own count)"
            steps_full = f["steps"]
        t_it = r["timing"]["steps_s"] / max(r["iterations"], 1)
        missing = max(n_full - r["iterations"], 0)
        r["estimate"] = dict(wall_s=r["process"]["wall_s"] + t_it * missing, solver_wall_s=r["solver_wall_s"] + t_it * missing,
                             time_per_iteration_s=t_it, iterations_full=n_full, iterations_from=src,
                             steps_full=steps_full, measured_steps=r["steps"], measured_iterations=r["iterations"])


def one_size(outdir, size, d, budget_s, blas_threads, only=("fpz", "b", "a"), prev=None):
    """Run fpz, (b), (a) (those in `only`; the others are kept from `prev`, an earlier record)."""
    h = SIZES[size]
    sdir = outdir / size
    sdir.mkdir(parents=True, exist_ok=True)
    mesh = make_mesh(outdir, h)
    rec = dict(prev or {})
    if prev and set(only) != {"fpz", "b", "a"}:
        rec.setdefault("history", []).append({k: prev.get(k, {}).get("process", {}).get("wall_s") for k in ("fpz", "b", "a")}
                                             | {"date": prev.get("date"), "replaced": list(only)})
    rec.update(size=size, h_mm=h, mesh=str(mesh), dcmod_mm=d,
               date=time.strftime("%Y-%m-%d %H:%M:%S"), fpz_sha256=hashlib.sha256(FPZ.read_bytes()).hexdigest()[:16])
    if "fpz" in only:
        for k in ("b", "a"):  # a kept reference run keeps the fpz run it was paired with (same conditions)
            if k not in only and k in rec and "paired_fpz" not in rec[k]:
                rec[k]["paired_fpz"] = {x: rec["fpz"][x] for x in ("process", "solver_wall_s")}
        rec["fpz"] = run_fpz(sdir, mesh, h, d)
    if "error" in rec["fpz"]:
        raise SystemExit(f"fpz failed at {size}:\n{rec['fpz']['error']}")
    print(f"  fpz: {rec['fpz']['process']['wall_s']:.1f} s, {rec['fpz']['steps']} steps, peak {rec['fpz']['peak_N']:.4f} N", flush=True)
    for k in [k for k in ("b", "a") if k in only]:
        rec[k] = run_ref(sdir, mesh, d, k, budget_s, blas_threads)
        r = rec[k]
        if "error" in r:
            print(f"  ({k}) FAILED (rc {r['process']['rc']}): {r['error'][-300:]}", flush=True)
        else:
            print(f"  ({k}): {r['process']['wall_s']:.1f} s, {r['steps']} steps ({r['stopped_by']}), "
                  f"{r['iterations']} iterations, peak so far {r['peak_N']:.4f} N", flush=True)
    extrapolate(rec)
    rec["agreement"] = {f"{x}_vs_{y}": max_rel(rec[x], rec[y]) for x, y in (("fpz", "b"), ("a", "b"), ("fpz", "a"))
                        if "error" not in rec[x] and "error" not in rec[y]}
    return rec


def passed_peak(r):
    """The discrete peak is final: the run is complete or went on for steps after its maximum."""
    return r["complete"] or r["peak_step"] < r["steps"]


def time_of(r):
    """(whole-process seconds, solver-only seconds, extrapolated?) of a reference record."""
    if "estimate" in r:
        return r["estimate"]["wall_s"], r["estimate"]["solver_wall_s"], True
    return r["process"]["wall_s"], r["solver_wall_s"], False


def rows_and_table(records):
    rows = []
    head = ("| size | free dofs | lig. dofs (b) / fpz interface | steps fpz / (b) / (a) | Newton its fpz / refs | "
            "fpz (s) | (b) (s) | (a) (s) | (b) / fpz | (a) / fpz | peak fpz / (b) / (a) (N) | max ΔP/P fpz–(b), (a)–(b) |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for size in [s for s in SIZES if s in records]:
        rec = records[size]
        f, a, b = rec["fpz"], rec.get("a", {}), rec.get("b", {})
        dofs = f["free_dofs"]
        cells = {}
        for k, r in (("a", a), ("b", b)):
            if not r or "error" in r:
                cells[k] = ("failed", "—", "—")
                continue
            w, ws, ext = time_of(r)
            fp = r.get("paired_fpz", f)  # the fpz run made just before this reference run
            ratio, ratio_s = w / fp["process"]["wall_s"], ws / fp["solver_wall_s"]
            if ext:
                e = r["estimate"]
                tag = f" — extrapolated from {e['measured_steps']} steps"
                note = (f"EXTRAPOLATED: {NAME[k]} ran {e['measured_steps']} of {e['steps_full']} steps "
                        f"({e['measured_iterations']} iterations) in {r['process']['wall_s']:.0f} s; "
                        f"{e['time_per_iteration_s']:.3g} s/iteration × {e['iterations_full']} iterations (count from "
                        f"{e['iterations_from']}) → {w:.0f} s; fpz {fp['process']['wall_s']:.2f} s (measured)")
                cells[k] = (f"~{w:.0f} (extrap. from {e['measured_steps']} steps)", f"~{ratio:.0f}", "")
            else:
                tag = ""
                note = (f"measured: fpz {fp['process']['wall_s']:.2f} s, {NAME[k]} {w:.1f} s; {f['steps']} steps; "
                        f"target ≥ {TARGET[k]:g}×")
                cells[k] = (f"{w:.1f}", f"{ratio:.1f}", "")
            q = f"CN5-1 curve, half model, {dofs} free dofs, {f['steps']} CMOD steps: wall time ratio ({k}) {NAME[k]} / fpz (whole processes){tag}"
            r_ = row("speed", q, TARGET[k], ratio, None, note=note)
            r_.update(status=("target met" if ratio >= TARGET[k] else "below target") + (" (extrapolated)" if ext else ""),
                      rel_diff=None)
            rows.append(r_)
            r_ = row("speed", f"CN5-1 curve, {dofs} free dofs: solver-only ratio ({k}) / fpz (information){tag}", TARGET[k],
                     ratio_s, None, note=f"fpz solver.wall_s {fp['solver_wall_s']:.3g} s, ({k}) wall_s {ws:.4g} s"
                                         + (" (extrapolated)" if ext else ""))
            r_["rel_diff"] = None
            rows.append(r_)
        ag = rec["agreement"]
        pk_a = a.get("peak_N") if a and "error" not in a and passed_peak(a) else None
        if b and "error" not in b:
            rows.append(row("speed", f"CN5-1 curve, {dofs} free dofs: peak load (N), fpz vs (b) (equal work)", b["peak_N"],
                            f["peak_N"], None, note=f"(a): {pk_a if pk_a is not None else 'stopped before the end'}; "
                                                    f"max |ΔP|/P over the curve fpz–(b) {ag.get('fpz_vs_b', float('nan')):.2g}, "
                                                    f"(a)–(b) {ag.get('a_vs_b') if ag.get('a_vs_b') is not None else float('nan'):.2g}"))

        def st(r):
            return "—" if not r or "error" in r else f"{r['steps']}" + ("" if r["complete"] else " (stopped)")

        def its(r):
            return "—" if not r or "error" in r else f"{r['iterations']}"

        def pk(r):
            if not r or "error" in r:
                return "—"
            if r["complete"]:
                return f"{r['peak_N']:.3f}"
            return f"{r['peak_N']:.3f} (step {r['peak_step']})" if passed_peak(r) else "(not reached)"

        fmt = lambda x: "—" if x is None else f"{x:.1e}"  # noqa: E731
        fpz_cell = f"{f['process']['wall_s']:.2f}" + "".join(
            f" ({r['paired_fpz']['process']['wall_s']:.2f} paired with ({k}))" for k, r in (("b", b), ("a", a))
            if r and "paired_fpz" in r)
        lines.append(f"| {size} | {dofs} | {b.get('ligament_dofs', '—')} / {f['interface_unknowns']} | {f['steps']} / {st(b)} / {st(a)} | "
                     f"{f['iterations']} / {its(b)} (b), {its(a)} (a) | {fpz_cell} | {cells['b'][0]} | "
                     f"{cells['a'][0]} | {cells['b'][1]} | {cells['a'][1]} | {f['peak_N']:.3f} / {pk(b)} / {pk(a)} | "
                     f"{fmt(ag.get('fpz_vs_b'))}, {fmt(ag.get('a_vs_b'))} |")
    return rows, "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir")
    ap.add_argument("--sizes", default="50k,200k,1M")
    ap.add_argument("--max-minutes", type=float, default=15.0, help="stepping budget of each reference run")
    ap.add_argument("--dcmod", type=float, default=1e-3, help="fixed CMOD step (mm) of all three")
    ap.add_argument("--no-copy", action="store_true", help=f"reuse {FPZ} (same binary as an earlier call)")
    ap.add_argument("--table-only", action="store_true", help="run nothing: rows and table from OUTDIR/records.json")
    ap.add_argument("--only", default="fpz,b,a", help="re-run only these of fpz,b,a (the rest kept from OUTDIR/records.json)")
    ap.add_argument("--blas-threads", type=int, default=1,
                    help="OPENBLAS_NUM_THREADS of the references (1: their small dense solves do not spin on a busy box)")
    a = ap.parse_args()
    outdir = Path(a.outdir).resolve()
    outdir.mkdir(parents=True, exist_ok=True)
    if not a.table_only and (not a.no_copy or not FPZ.is_file()):
        FPZ.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(FPZ_SRC, FPZ)
    recf = outdir / "records.json"
    records = json.loads(recf.read_text()) if recf.is_file() else {}
    t0 = time.perf_counter()
    for size in ([] if a.table_only else a.sizes.split(",")):
        print(f"== {size} (h = {SIZES[size]} mm), {time.perf_counter() - t0:.0f} s so far", flush=True)
        records[size] = one_size(outdir, size, a.dcmod, a.max_minutes * 60, a.blas_threads,
                                 only=tuple(a.only.split(",")), prev=records.get(size))
        recf.write_text(json.dumps(records, indent=1))
    slim = {s: {k: ({kk: vv for kk, vv in v.items() if kk not in ("load_N", "cmod_mm")} if isinstance(v, dict) else v)
                for k, v in r.items()} for s, r in records.items()}
    rows, table = rows_and_table(records)
    res = HERE / "results_curve.json"
    res.write_text(json.dumps({"rows": rows, "table_md": table, "records": slim}, indent=1))
    (outdir / "table.md").write_text(table + "\n")
    print(table)
    print(f"wrote {res} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
