#!/usr/bin/env python3
"""The packed bonded-particle CN5-1 beam, elastic, against fpz's FE beam with the E and ν
measured on the same packing.

BPM: `fpz solve scenes/cn5-1-bpm.toml` stopped at CMOD = 3 µm (the static solver: three
increments of 1 µm, each a static equilibrium; no bond softens yet), the slope P/CMOD of the
least-squares line through the three rows (its intercept takes the pin's first seating).
Lab: `cargo run --release --example bpm_lab` on the scene's packing (the 500-disk cell, seed
1, at 0.92 MPa, tiled into the seed's 40 × 80 mm sample; K_n, K_s/K_n and the bond gap of the
scene), uniaxial stress relaxed to rest: E (Love's stress of the central window) and ν.
FE: the scene's beam (scenes/cn5-1.toml without its interface, h_min = 0.25 mm, QM6, plane
stress) with those E and ν, a linear solve: P/CMOD at the mouth's corner nodes.

Row: P/CMOD of the BPM (its CMOD gauge: a line fit of u_x over the disks beside each flank)
against FE, tolerance 3 % (issue 14). Information: the same with the lab's grip E.

Usage: run.py OUT [--quick]   (--quick keeps the committed results.json; a run is ~3 minutes)
"""
import json
import re
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
CASE = "bpm-packed-beam (scaled CN5-1, packed, elastic)"
TOL = 0.03


def fpz(*args):
    exe = ROOT / "target" / "release" / "fpz"
    cmd = [str(exe), *args] if exe.exists() else ["cargo", "run", "--quiet", "--release", "--", *args]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"fpz {' '.join(args)} failed (exit {proc.returncode}): {proc.stderr[-400:]}")
    return proc


def scene_value(text, key):
    m = re.search(rf'^{key}\s*=\s*"?([0-9.e+-]+)', text, re.M)
    return float(m.group(1))


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / ".out"
    if "--quick" in sys.argv[2:] and (HERE / "results.json").is_file():
        print("bpm-packed-beam: --quick keeps the committed results.json")
        return 0
    out.mkdir(parents=True, exist_ok=True)
    start = time.time()
    scene = (ROOT / "scenes" / "cn5-1-bpm.toml").read_text()
    # The BPM beam: three static increments of CMOD.
    short = re.sub(r'^max_cmod = .*$', '', scene, flags=re.M)
    short = short.replace('[analysis]\n', '[analysis]\nmax_cmod = "0.003 mm"\n', 1)
    (out / "bpm.toml").write_text(short)
    fpz("solve", str(out / "bpm.toml"), "-o", str(out / "bpm"))
    rows = [l.split(",") for l in (out / "bpm" / "curve.csv").read_text().splitlines()[1:]]
    pts = [(float(r[2]), float(r[1])) for r in rows if int(r[0]) >= 1][:3]
    n = len(pts)
    mx, my = sum(p[0] for p in pts) / n, sum(p[1] for p in pts) / n
    slope_bpm = sum((x - mx) * (y - my) for x, y in pts) / sum((x - mx) ** 2 for x, _ in pts)
    summary = json.loads((out / "bpm" / "summary.json").read_text())
    softening = summary.get("peak", {}).get("process_zone_length_mm", 0.0)
    # The lab: E and ν of the same packing.
    kn = scene_value(scene, "kn")
    ks = scene_value(scene, "ks")
    gap = scene_value(scene, "gap_tolerance")
    env = {"KN": str(1e3 * kn), "KS_RATIO": str(ks / kn), "GAP": str(gap), "TESTS": "none"}
    import os
    lab = subprocess.run(["cargo", "run", "--quiet", "--release", "--example", "bpm_lab", "--",
                          "500", "0.92", "40", "80", "0.3", "0.4", "4.3"],
                         cwd=ROOT, capture_output=True, text=True, env={**os.environ, **env})
    (out / "lab.txt").write_text(lab.stdout + lab.stderr)
    m = re.search(r"E = ([0-9.]+) MPa \(window\), ([0-9.]+) MPa \(grips\), ν = ([0-9.]+)", lab.stdout)
    if lab.returncode != 0 or m is None:
        raise RuntimeError(f"bpm_lab failed (exit {lab.returncode}): {lab.stderr[-400:]}")
    e_window, e_grip, nu = map(float, m.groups())
    # FE: the linear beam with the lab's constants.
    fe_scene = (ROOT / "scenes" / "cn5-1.toml").read_text()
    fe_scene = fe_scene[:fe_scene.index("[interface]")] + fe_scene[fe_scene.index("[analysis]"):]
    fe_scene = re.sub(r'^E = .*$', f'E = "{e_window} MPa"', fe_scene, flags=re.M)
    fe_scene = re.sub(r'^nu = .*$', f'nu = {nu}', fe_scene, flags=re.M)
    fe_scene = re.sub(r'^h_min = .*$', 'h_min = "0.25 mm"', fe_scene, flags=re.M)
    (out / "fe.toml").write_text(fe_scene)
    fpz("solve", str(out / "fe.toml"), "-o", str(out / "fe"))
    fe = json.loads((out / "fe" / "summary.json").read_text())
    slope_fe = fe["load_N"] / fe["cmod_mm"]
    wall = time.time() - start
    note = (f"{summary['genesis']['particles']} disks; lab (40 × 80 mm, same cell): E = {e_window:.0f} MPa "
            f"(window), {e_grip:.0f} MPa (grips), ν = {nu:.4f}; BPM rows at CMOD "
            f"{', '.join(f'{x * 1e3:.1f}' for x, _ in pts)} µm (process zone {softening:.2f} mm); wall {wall:.0f} s")
    res = []

    def row(quantity, ref, val, tol, note=None):
        rel = (val - ref) / ref
        status = "info" if tol is None else ("pass" if abs(rel) <= tol else "FAIL")
        res.append({"case": CASE, "quantity": quantity, "unit": "N/mm", "reference": ref, "fpz": val,
                    "rel_diff": rel, "tolerance": tol, "status": status, "note": note})

    row("load–CMOD slope P/CMOD (N/mm): the packed BPM beam (static, CMOD gauge) against FE with the lab's "
        "E (window) and ν", slope_fe, slope_bpm, TOL, note)
    row("the same against FE with the lab's grip E (information)", slope_fe * e_grip / e_window, slope_bpm, None)
    (HERE / "results.json").write_text(json.dumps({"rows": res}, indent=1) + "\n")
    for r in res:
        print(f"{r['quantity']}: reference {r['reference']:.6g}, fpz {r['fpz']:.6g}, "
              f"{100 * r['rel_diff']:+.2f} %, {r['status']}")
    return 1 if any(r["status"] == "FAIL" for r in res) else 0


if __name__ == "__main__":
    sys.exit(main())
