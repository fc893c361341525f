# YADE side of the fpz/YADE comparison: the notched tension test of examples/bpm_yade_case.rs
# in YADE 2023.02a (Debian package `yade`), with the contact parameters mapped as README.md says.
#
#   yade -n -x -j1 validation/bpm-yade/yade_case.py CASE.json OUT.json
#
# Units: mm, t, s, N (YADE has no units of its own; gravity is zero). Spheres of radius r held in
# the plane (blockedDOFs 'zXY': no z translation, rotation about z only) play fpz's disks; the
# out-of-plane thickness B turns fpz's per-thickness quantities into YADE's per-contact ones:
#   mass      m = rho pi r^2 B,  inertia I = m r^2 / 2        (set on each body's state)
#   kn = 2 E r1 r2/(r1 + r2) = E r (equal radii)  ->  young = K_n B / r
#   ks = poisson * kn                             ->  poisson = K_s / K_n
#   normalAdhesion = normalCohesion * min(r)^2     ->  normalCohesion = n_b B / r^2
#   shearAdhesion  = shearCohesion  * min(r)^2     ->  shearCohesion  = s_b B / r^2
#   friction tan(phi) = mu; fragile bonds (break at n_b: fpz's brittle limit K_np -> infinity);
#   cohesionDisablesFriction = True (fpz's bond shear strength is s_b, not s_b + mu F_n);
#   momentRotationLaw = False (fpz has no rolling or twisting stiffness).
import json
import math
import sys
import time

from yade import *  # noqa: F401,F403  (O, Body, engines, utils)
from yade import utils

case_path, out_path = sys.argv[1], sys.argv[2]
c = json.load(open(case_path))
t0 = time.time()
r, B = c["radius"], c["thickness"]
d = 2.0 * r
dy = d * math.sqrt(3.0) / 2.0
cols, rows, grip_rows = c["columns"], c["rows"], c["grip_rows"]

mat = O.materials.append(CohFrictMat(
    young=c["kn"] * B / r, poisson=c["ks"] / c["kn"], density=1.0,
    frictionAngle=math.atan(c["friction"]), isCohesive=True, fragile=True,
    normalCohesion=c["normal_strength"] * B / r**2, shearCohesion=c["shear_strength"] * B / r**2,
    momentRotationLaw=False, alphaKr=0.0, alphaKtw=0.0))

# The lattice of fpz::bpm::lattice::hexagonal, row by row.
mass = c["density"] * math.pi * r * r * B
inertia = 0.5 * mass * r * r
y_low = (grip_rows - 1) * dy
y_high = (rows - grip_rows) * dy
y_c, h = 0.5 * (y_low + y_high), y_high - y_low
v = c["grip_velocity"]
top, bottom = [], []
for k in range(rows):
    for col in range(cols):
        x = col * d + (0.5 * d if k % 2 == 1 else 0.0)
        y = k * dy
        b = sphere((x, y, 0.0), r, material=mat)
        i = O.bodies.append(b)
        b.state.mass = mass
        b.state.inertia = Vector3(inertia, inertia, inertia)
        if k < grip_rows or k >= rows - grip_rows:
            b.state.blockedDOFs = "xyzXYZ"
            b.state.vel = Vector3(0.0, -v if k < grip_rows else v, 0.0)
            (bottom if k < grip_rows else top).append(i)
        else:
            b.state.blockedDOFs = "zXY"
            b.state.vel = Vector3(0.0, v * (y - y_c) / (0.5 * h), 0.0)

records = {"step": [], "strain": [], "stress_top_MPa": [], "stress_bottom_MPa": [],
           "broken": [], "kinetic": []}
width = cols * d
bonds0 = [None]


def bonded():
    return sum(1 for i in O.interactions if i.isReal and not i.phys.cohesionBroken)


def record():
    # Runs after the InteractionLoop, before NewtonIntegrator: the forces of x_n.
    n = O.iter
    if n % c["record_every"] != 0 or bonds0[0] is None:
        return
    ft = sum(O.forces.f(i, sync=True)[1] for i in top)
    fb = sum(O.forces.f(i, sync=True)[1] for i in bottom)
    records["step"].append(n)
    records["strain"].append(2.0 * v * n * O.dt / h)
    records["stress_top_MPa"].append(-ft / (width * B))
    records["stress_bottom_MPa"].append(fb / (width * B))
    records["broken"].append(bonds0[0] - bonded())
    records["kinetic"].append(utils.kineticEnergy() / B)


bo1 = Bo1_Sphere_Aabb(aabbEnlargeFactor=1.01)
ig2 = Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.01)
ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False)
law = Law2_ScGeom6D_CohFrictPhys_CohesionMoment()
O.engines = [
    ForceResetter(),
    InsertionSortCollider([bo1]),
    InteractionLoop([ig2], [ip2], [law]),
    PyRunner(command="record()", iterPeriod=1),
    NewtonIntegrator(damping=c["damping"], gravity=(0, 0, 0)),
]
O.dt = c["dt"]

# Step 0 creates the interactions of the touching pairs (detection within 1 % of r1 + r2) and
# bonds them; the factors go back to 1 afterwards (bonded interactions stay until they break).
O.step()
bo1.aabbEnlargeFactor = -1.0
ig2.interactionDetectionFactor = 1.0
y_cut = (c["notch_row"] + 0.5) * dy
for i in O.interactions:
    if not i.isReal:
        continue
    i.phys.cohesionDisablesFriction = True
    p1, p2 = O.bodies[i.id1].state.pos, O.bodies[i.id2].state.pos
    mid = 0.5 * (p1 + p2)
    if abs(mid[1] - y_cut) < 0.25 * dy and mid[0] < c["notch_length"]:
        # the notch: no bond (a frictional contact, detached in tension)
        i.phys.cohesionBroken = True
        i.phys.normalAdhesion = 0.0
        i.phys.shearAdhesion = 0.0
bonds0[0] = bonded()
# Step 0 was at x_0 (no deformation, zero forces): record it by hand, then run on.
records["step"].append(0)
records["strain"].append(0.0)
records["stress_top_MPa"].append(0.0)
records["stress_bottom_MPa"].append(0.0)
records["broken"].append(0)
records["kinetic"].append(None)
O.run(c["steps"], wait=True)
out = {
    "code": "YADE " + str(yade.config.version) if hasattr(yade, "config") else "YADE",
    "particles": len(O.bodies),
    "bonds": bonds0[0],
    "dt": O.dt,
    "gauge_length_mm": h,
    "width_mm": width,
    "wall_s": time.time() - t0,
    "records": records,
}
json.dump(out, open(out_path, "w"))
print("yade_case: wrote", out_path, "in %.1f s" % out["wall_s"])
