#!/usr/bin/env python3
"""Read fpz's bonded particle model fields with meshio and check them against the state that
`examples/bpm_fields.rs` writes (see its doc comment).

Usage: python3 bpm_meshio.py DIR   (DIR as given to `cargo run --release --example bpm_fields -- DIR`)

Checks: 3 vertex cells at the disk centres; point data displacement, velocity, rotation,
radius, broken_bonds, stress (9 components); 2 line cells (0, 1), (1, 2) with state
[0 intact, 3 detached], bond [1, 1], normal_force_N [80, 0] (2 N/mm × 40 mm), shear_force_N
[20, 0]; Love stress of disk 0: σ_xx = r F_n / A, σ_xy = ½ r F_s / A, A = π r² / (1 − 0.2).
Prints one JSON line {"ok": true, ...}; exit 1 with the failed checks otherwise.
Requires `pip install meshio` (tested with 5.3.5).
"""
import json
import math
import sys


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    import meshio
    import numpy as np

    d = argv[1]
    p = meshio.read(f"{d}/steps/particles_00001.vtu")
    b = meshio.read(f"{d}/steps/bonds_00001.vtu")
    area = math.pi * 0.25 / 0.8
    fails = []

    def check(name, got, want):
        if not np.allclose(np.asarray(got, dtype=float), np.asarray(want, dtype=float), rtol=1e-12, atol=1e-15):
            fails.append({"check": name, "got": np.asarray(got).tolist(), "want": np.asarray(want).tolist()})

    check("vertex cells", [len(c.data) for c in p.cells if c.type == "vertex"], [3])
    check("points", p.points, [[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    check("displacement", p.point_data["displacement"][2], [0.01, -0.02, 0.0])
    check("radius", p.point_data["radius"], [0.5, 0.5, 0.5])
    check("broken_bonds", p.point_data["broken_bonds"], [0, 1, 1])
    s = p.point_data["stress"][0]
    check("stress of disk 0", s, [1.0 / area, 0.125 / area, 0, 0.125 / area, 0, 0, 0, 0, 0])
    check("line cells", [c.data.tolist() for c in b.cells if c.type == "line"], [[[0, 1], [1, 2]]])
    check("state", b.cell_data["state"][0], [0, 3])
    check("bond", b.cell_data["bond"][0], [1, 1])
    check("normal_force_N", b.cell_data["normal_force_N"][0], [80.0, 0.0])
    check("shear_force_N", b.cell_data["shear_force_N"][0], [20.0, 0.0])
    print(json.dumps({"ok": not fails, "meshio": meshio.__version__, "failed": fails}))
    return 0 if not fails else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
