#!/usr/bin/env python3
"""Speed: fpz against the scikit-fem references on the same meshes, run one after the other on
the same machine (2 shared cores: times are noisy; fpz with --threads 2).

    python speed.py FPZ_OUT_DIR [--large]

Cases: (1) elastic CN5-1, P = 1000 N, mesh ../cn5-1-elastic/mesh_dev.msh (14 146 dofs):
fpz `solve ../cn5-1-elastic/scene.toml` against `../cn5-1-elastic/reference.py` (no Richardson);
(2) the full cohesive curve (linear law, to 20 % of the peak after it): fpz on the full beam
mesh_full_h1.msh against `../cn5-1-cohesive/reference.py` on the half mesh (the reference has
half the unknowns, which favours it); (3) with --large: the elastic case again on the meshgen
level h = 0.125 (about 0.9 M dofs). Measured: the wall time of each whole process (start-up,
mesh reading, assembly, solve, output), the same fpz run with its output directory on tmpfs
(/dev/shm: no disk waits), and each code's own solver time (fpz summary
solver.wall_s; reference: wall_s of its JSON) for information. Targets from issue 4: fpz
≥ 10× faster (elastic), ≥ 30× (cohesive curve). Rows: reference = target ratio, fpz = the
measured ratio; status "target met" or "below target" (a performance target, not a
correctness check: it does not fail validation/run).
"""
import json
import sys
import tempfile
import time
from pathlib import Path
import subprocess

HERE = Path(__file__).resolve().parent
V = HERE.parent
sys.path.insert(0, str(V))
from common import load_summary, row, run_fpz, write_results  # noqa: E402

PY = sys.executable


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main():
    out = Path(sys.argv[1]).resolve()
    tmp = Path(tempfile.mkdtemp())
    cases = {
        "elastic CN5-1 (14 146 dofs)": dict(
            scene=V / "cn5-1-elastic" / "scene.toml", target=10.0,
            ref=[PY, V / "cn5-1-elastic" / "reference.py", V / "cn5-1-elastic" / "mesh_dev.msh", "-o", tmp / "el.json"],
            ref_json=tmp / "el.json"),
        "cohesive CN5-1 full curve, linear (h = 1)": dict(
            scene=V / "cn5-1-cohesive" / "scene.toml", target=30.0,
            ref=[PY, V / "cn5-1-cohesive" / "reference.py", V / "cn5-1-cohesive" / "mesh_half_h1.msh", "--law", "linear",
                 "-o", tmp / "co.json"],
            ref_json=tmp / "co.json"),
    }
    if "--large" in sys.argv:
        # (3) the elastic solve at about 1 M dofs: meshgen level h = 0.125 (nested halvings of
        # mesh_dev's h = 1), the same scene pointing at it.
        big = out / "large"
        big.mkdir(parents=True, exist_ok=True)
        mesh = big / "mesh_h0.125.msh"
        if not mesh.exists():
            subprocess.run([PY, V / "meshgen.py", "0.125", mesh], check=True, capture_output=True)
        scene = big / "scene.toml"
        scene.write_text((V / "cn5-1-elastic" / "scene.toml").read_text().replace("mesh_dev.msh", str(mesh)))
        cases["elastic CN5-1 (h = 0.125, about 0.9 M dofs)"] = dict(
            scene=scene, target=10.0,
            ref=[PY, V / "cn5-1-elastic" / "reference.py", mesh, "-o", tmp / "el_large.json"],
            ref_json=tmp / "el_large.json")
    rows = []
    for name, c in cases.items():
        od = out / ("large-elastic" if "0.9 M" in name else name.split()[0])
        t_fpz = timed(lambda: run_fpz(["solve", c["scene"], "--threads", "2", "-o", od]))
        s = load_summary(od)
        t_ref = timed(lambda: subprocess.run([str(x) for x in c["ref"]], check=True, capture_output=True))
        rj = json.loads(Path(c["ref_json"]).read_text())
        w = rj["wall_s"]
        w_ref_solver = sum(w.values()) if isinstance(w, dict) else w
        w_fpz_solver = s["solver"]["wall_s"] if "solver" in s else float("nan")
        ratio = t_ref / t_fpz
        r = row("speed", f"{name}: wall time ratio scikit-fem / fpz (whole processes)", c["target"], ratio, None,
                note=f"fpz {t_fpz:.2f} s, scikit-fem {t_ref:.2f} s; target ≥ {c['target']:g}×")
        r.update(status="target met" if ratio >= c["target"] else "below target", rel_diff=None)
        rows.append(r)
        rows.append(row("speed", f"{name}: solver-only ratio (information)", c["target"], w_ref_solver / w_fpz_solver, None,
                        note=f"fpz solver.wall_s {w_fpz_solver:.3g} s, scikit-fem {w_ref_solver:.3g} s"))
        shm = Path("/dev/shm")
        if shm.is_dir():  # the same fpz run with its output on tmpfs: how much of the wall time is file I/O
            od2 = Path(tempfile.mkdtemp(dir=shm))
            t_shm = timed(lambda: run_fpz(["solve", c["scene"], "--threads", "2", "-o", od2]))
            subprocess.run(["rm", "-rf", str(od2)], check=False)
            rows.append(row("speed", f"{name}: ratio with fpz's output on tmpfs (information)", c["target"], t_ref / t_shm,
                            None, note=f"fpz {t_shm:.2f} s with -o under /dev/shm: the rest of {t_fpz:.2f} s is "
                                       "waiting for per-step file writes"))
        print(f"{name}: fpz {t_fpz:.2f} s (solver {w_fpz_solver:.3g}), scikit-fem {t_ref:.2f} s (solver {w_ref_solver:.3g}), "
              f"ratio {ratio:.1f}")
    for r in rows:  # ratios against a target: no relative difference
        r["rel_diff"] = None
    write_results(HERE, rows)
    sys.exit(0)


if __name__ == "__main__":
    main()
