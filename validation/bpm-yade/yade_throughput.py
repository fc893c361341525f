# YADE side of the throughput comparison: the bonded hexagonal block of
# examples/bpm_yade_throughput.rs (same lattice, bonds, velocities, damping, time step).
#
#   yade -n -x -jTHREADS validation/bpm-yade/yade_throughput.py COLUMNS ROWS STEPS REPEATS OUT.json
#
# Spheres held in the plane (blockedDOFs 'zXY'), CohFrictMat with unbreakable bonds
# (normalCohesion = shearCohesion = 1e9 per r^2), no moment law; units mm, t, s, N; thickness B = 1 mm.
# Written: the wall time and the process CPU time (all threads) of each repetition.
import json
import math
import sys
import time

from yade import *  # noqa: F401,F403

cols, rows, steps, repeats = (int(a) for a in sys.argv[1:5])
out_path = sys.argv[5]
r, rho, B, kn, ks = 0.075, 2.65e-9, 1.0, 1e4, 2.5e3
d = 2.0 * r
dy = d * math.sqrt(3.0) / 2.0
mat = O.materials.append(CohFrictMat(
    young=kn * B / r, poisson=ks / kn, density=1.0, frictionAngle=math.atan(0.5),
    isCohesive=True, fragile=True, normalCohesion=1e9 * B / r**2, shearCohesion=1e9 * B / r**2,
    momentRotationLaw=False, alphaKr=0.0, alphaKtw=0.0))
mass = rho * math.pi * r * r * B
inertia = 0.5 * mass * r * r
t0 = time.time()
q = 0
for k in range(rows):
    for col in range(cols):
        b = sphere((col * d + (0.5 * d if k % 2 == 1 else 0.0), k * dy, 0.0), r, material=mat)
        O.bodies.append(b)
        b.state.mass = mass
        b.state.inertia = Vector3(inertia, inertia, inertia)
        b.state.blockedDOFs = "zXY"
        b.state.vel = Vector3((q * 7919) % 13 - 6.0, (q * 104729) % 11 - 5.0, 0.0)
        q += 1
bo1 = Bo1_Sphere_Aabb(aabbEnlargeFactor=1.01)
ig2 = Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.01)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([bo1]),
    InteractionLoop([ig2], [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True)],
                    [Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
    NewtonIntegrator(damping=0.7, gravity=(0, 0, 0)),
]
# fpz's 0.5 Δt_crit, Δt_crit = √(m / 6 K_n) for a disk with 6 bonds (the rotational bound
# √(I / 6 K_s r²) = √(m / 3 K_n) is larger)
O.dt = 0.5 * math.sqrt(mass / (6 * kn * B))
O.step()
bo1.aabbEnlargeFactor = -1.0
ig2.interactionDetectionFactor = 1.0
for i in O.interactions:
    i.phys.cohesionDisablesFriction = True
O.run(49, wait=True)
setup = time.time() - t0
bonds = sum(1 for i in O.interactions if i.isReal and not i.phys.cohesionBroken)
seconds, cpu = [], []
for _ in range(repeats):
    t, c = time.time(), time.process_time()
    O.run(steps, wait=True)
    seconds.append(time.time() - t)
    cpu.append(time.process_time() - c)
out = {"code": "YADE", "threads": O.numThreads, "particles": len(O.bodies), "bonds": bonds,
       "steps": steps, "dt": O.dt, "seconds": seconds, "cpu_seconds": cpu, "setup_s": setup}
json.dump(out, open(out_path, "w"))
print("yade_throughput:", json.dumps(out))
