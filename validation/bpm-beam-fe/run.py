#!/usr/bin/env python3
"""The elastic bonded-particle beam of a regular hexagonal lattice (r = 0.2 mm, flat faces)
against fpz's FE beam of the same geometry with the lattice's closed-form E and ν (plane stress).

fpz side: `cargo run --release --example bpm_beam_stiffness -- hex 48 24 44 0.2` (the BPM beam
loaded by the pin, the bodies seated, held and damped to rest; the FE beam on fpz's generated
mesh at the seated span). Reference: the FE slopes with E = 2√3 k_n (k_n + k_s)/(3k_n + k_s),
ν = (k_n − k_s)/(3k_n + k_s). Rows: load–CMOD and load–δ_NA slopes (tolerance 3.5 %: the
lattice's discreteness, r/H = 1/120; the CMOD read as the FE reads it, at the mouth: u_x of the
innermost bottom disks, right − left; the gauge's band fit as information), the pin-travel slope (information: it includes the
indentation under the bodies) and the bodies' horizontal forces at rest.

Usage: run.py OUT [--quick] [--from STDOUT]
  --quick keeps the committed results.json (the run takes minutes on 2 cores);
  --from reads the example's output saved earlier instead of running it.
"""
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
CASE = "bpm-beam-fe (hexagonal lattice, r = 0.2 mm)"
TOL = 0.035


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / ".out"
    if "--quick" in sys.argv[2:] and (HERE / "results.json").is_file():
        print("bpm-beam-fe: --quick keeps the committed results.json")
        return 0
    out.mkdir(parents=True, exist_ok=True)
    start = time.time()
    if "--from" in sys.argv:
        text = Path(sys.argv[sys.argv.index("--from") + 1]).read_text()
        returncode, stderr, wall = 0, "", None
    else:
        cmd = ["cargo", "run", "--quiet", "--release", "--example", "bpm_beam_stiffness", "--",
               "hex", "48", "24", "44", "0.2"]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        (out / "stdout.txt").write_text(proc.stdout + proc.stderr)
        text, returncode, stderr, wall = proc.stdout, proc.returncode, proc.stderr, time.time() - start
    line = next((l for l in text.splitlines() if l.startswith("JSON ")), None)
    if returncode != 0 or line is None:
        res = {"rows": [], "error": f"bpm_beam_stiffness failed (exit {returncode}): {stderr[-400:]}"}
        (HERE / "results.json").write_text(json.dumps(res, indent=1) + "\n")
        return 1
    d = json.loads(line[5:])
    note = (f"{d['disks']} disks, E = {d['E_MPa']:.1f} MPa, ν = {d['nu']:.4f} (closed form); "
            f"seated span {d['span_seated_mm']:.4f} mm, pin at x = {d['pin_x_mm']:.4f} mm; FE with the "
            f"notch as cut, {d['notch_cut_mm'][0]:.4f} × {d['notch_cut_mm'][1]:.4f} mm")
    rows = []

    def row(quantity, ref, fpz, tol, extra=""):
        rel = None if ref in (None, 0) else (fpz - ref) / ref
        status = "info" if tol is None else ("pass" if abs(rel) <= tol else "FAIL")
        rows.append({"case": CASE, "quantity": quantity, "unit": "N/mm", "reference": ref, "fpz": fpz,
                     "rel_diff": rel, "tolerance": tol, "status": status,
                     "note": (note + extra) if not rows else extra or None})

    bpm, fe = d["bpm_slopes"], d["fe_slopes"]
    row("load–CMOD slope P/CMOD (N/mm): BPM mouth opening (innermost bottom disks) against FE (CMOD at the mouth's corner nodes)",
        fe[0], d["bpm_mouth_slope"], TOL)
    row("load–CMOD slope with the BPM's CMOD gauge (information: a line fit of u_x over the disks 0–6 r_max beside "
        "each flank, which reads a larger opening than the mouth's corners)", fe[0], bpm[0], None)
    row("load–δ_NA slope P/δ_NA (N/mm): BPM against FE", fe[1], bpm[1], TOL)
    row("load–pin-travel slope (information: includes the indentation under the bodies)", fe[2], bpm[2], None)
    nom = d["fe_nominal_notch_slopes"]
    row("load–CMOD slope against FE with the nominal notch 3.44 × 2 mm (information)", nom[0], bpm[0], None)
    row("load–δ_NA slope against FE with the nominal notch (information)", nom[1], bpm[1], None)
    rows.append({"case": CASE, "quantity": "max |F_x|/P of the seated bodies at rest (limit 1e-3)",
                 "unit": "", "reference": 0.0, "fpz": d["horizontal_ratio"], "rel_diff": None,
                 "tolerance": None, "status": "pass" if d["horizontal_ratio"] <= 1e-3 else "FAIL",
                 "note": f"anchor force {d['anchor_to_load']:.2e} P, unbalanced ratio {d['unbalanced_ratio']:.1e}, "
                         f"P = {d['load_N']:.4g} N, ΣR = {d['reactions_N']:.4g} N"
                         + ("" if wall is None else f", wall {wall:.0f} s")})
    (HERE / "results.json").write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    failed = [r for r in rows if r["status"] == "FAIL"]
    for r in rows:
        print(f"{r['quantity']}: reference {r['reference']}, fpz {r['fpz']}, {r['status']}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
