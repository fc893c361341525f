#!/usr/bin/env python3
"""Cohesive reference for CN5-1: symmetric half model (x >= 0) in scikit-fem.

Half model Ω⁺ (x ≥ 0, thickness B, plane stress). Unknowns (u, λ); λ is the load on the half
(full-beam load P = 2λ), applied downward at (0, H). Residual

    R(u, λ) = ∫_Ω⁺ σ(u):ε(v) B dΩ  +  Σ_i t(δ_i) w_i B v_x(i)  −  λ q·v  = 0,

where the sum runs over the ligament nodes i (x = 0, a ≤ y ≤ H): the cohesive term with
nodal (Lobatto/trapezoidal) lumping, w_i = tributary length, δ_i = 2 u_x(i) (symmetry: the
opening is twice the half-model displacement). u_x = 0 is NOT imposed on the ligament: the
cohesive springs (penalty K_n in compression and before damage) replace it and also remove
the x rigid-body motion, so no extra constraint on the load node is used. Support: u_y = 0
at (S/2, 0). Below the notch tip there is no material at x = 0 (slot |x| < 1): free.

Path following, CMOD-controlled: constraint g(u) = cᵀu − CMOD_target = 0, cᵀu = 2 u_x(1, 0).
Newton on the bordered system  [K_t  −q; cᵀ  0] [Δu; Δλ] = −[R; g]  by two solves with one
factorization per iteration:  K_t a = −R,  K_t b = q,  Δλ = −(g + cᵀa)/(cᵀb),  Δu = a + Δλ b.

Condensed solver (--condensed; same equations, same Newton iterates): the bulk is linear and the
cohesive term acts on the ligament x-dofs u_l = P u only. With K_d = diag(2 K_n w_i B) (the
undamaged springs) and K_0 = K + Pᵀ K_d P (factored once), the residual is R = K_0 u − λ q − Pᵀ r,
r(u_l) = K_d u_l − f_coh(u_l). Writing u = K_0⁻¹ (λ q + Pᵀ s) satisfies every bulk row exactly for
any s (the ligament reaction), so R = Pᵀ (s − r(u_l)) with u_l = λ g_q + G s, G = P K_0⁻¹ Pᵀ,
g_q = P K_0⁻¹ q, and CMOD = cᵀu = λ c_q + hᵀ s, h = P K_0⁻¹ c. Newton on (s, λ), an affine change
of variables of the bordered Newton above (so the iterates and the test ‖R‖ are the same):
[I − D G, −D g_q; hᵀ, c_q] [Δs; Δλ] = −[s − r; cᵀu − CMOD], D = dr/du_l = diag(2 w B (K_n − dt/dδ))
(zero where the springs are still elastic). G, h come from K_0⁻¹ applied to the m unit vectors
of the ligament dofs (block solves); fields are recovered by one solve K_0⁻¹ (λ q + Pᵀ s) only
where needed (energy, profiles), the curve needs only the rows of K_0⁻¹ at the load and NA nodes.

Traction–separation (intrinsic, per unit area, δ ≥ 0): t = K_n δ up to f_t at δ_0 = f_t/K_n,
then the envelope σ(κ) (linear / exponential / bilinear, see Law); κ = max δ over the history;
unloading secant to the origin t = σ(κ) δ/κ; compression t = K_n δ.

    python reference.py HALF_MESH.msh [--law linear] [--dcmod 1e-4] [-o reference.json]
        [--condensed] [--fixed-step] [--max-seconds T] [--check-condensed]
"""
import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu
from skfem import Basis, BilinearForm, ElementQuad1, ElementTriP1, ElementVector, MeshQuad, MeshTri, asm
from skfem.helpers import ddot, eye, sym_grad, trace

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from common import A, B, E, H, NU, S, node_at, read_mesh  # noqa: E402

# Validation parameters (fpz is run with the same)
FT, GF, KN = 3.0, 0.06, 1.0e4  # MPa, N/mm, MPa/mm
MU, LAM = E / (2 * (1 + NU)), E * NU / (1 - NU**2)  # plane stress
PROFILE_Y = [3.9, 8.7, 15.9, 30.3]


class Law:
    """Softening envelope σ(κ) for κ ≥ δ_0, its slope, and the dissipated energy D(κ)."""

    def __init__(self, kind, ft=FT, gf=GF, kn=KN, psi=1 / 3, r=0.8):
        self.kind, self.ft, self.gf, self.kn = kind, ft, gf, kn
        self.d0 = d0 = ft / kn
        if kind == "linear":
            self.dc = 2 * gf / ft
        elif kind == "exponential":
            self.gs = gf - 0.5 * ft * d0
            self.dc = d0 + self.gs * math.log(1000.0) / ft  # where σ = 1e-3 f_t (as fpz)
        elif kind == "bilinear":  # as src/cohesive/bilinear.rs: kink (δ_1, ψ f_t), area G_F
            self.s1 = psi * ft
            self.d1 = d0 + r * gf / ft
            self.dc = d0 + (2 * gf / ft - d0 - r * gf / ft) / psi
        else:
            raise ValueError(kind)

    def stress(self, k):
        ft, d0, dc = self.ft, self.d0, self.dc
        if self.kind == "linear":
            return np.where(k < dc, ft * (dc - k) / (dc - d0), 0.0)
        if self.kind == "exponential":
            return ft * np.exp(-ft * (k - d0) / self.gs)
        return np.where(k <= self.d1, ft - (ft - self.s1) * (k - d0) / (self.d1 - d0),
                        np.where(k < dc, self.s1 * (dc - k) / (dc - self.d1), 0.0))

    def slope(self, k):
        ft, d0, dc = self.ft, self.d0, self.dc
        if self.kind == "linear":
            return np.where(k < dc, -ft / (dc - d0), 0.0)
        if self.kind == "exponential":
            return -ft * ft / self.gs * np.exp(-ft * (k - d0) / self.gs)
        return np.where(k <= self.d1, -(ft - self.s1) / (self.d1 - d0),
                        np.where(k < dc, -self.s1 / (dc - self.d1), 0.0))

    def dissipated(self, k):
        """Energy per unit area dissipated at κ: envelope area up to κ minus the secant triangle."""
        k = np.maximum(k, self.d0)
        if self.kind == "linear":
            kc = np.minimum(k, self.dc)
            soft = 0.5 * (self.ft + self.stress(kc)) * (kc - self.d0)
        elif self.kind == "exponential":
            soft = self.gs * (1 - np.exp(-self.ft * (k - self.d0) / self.gs))
        else:
            kc = np.minimum(k, self.dc)
            first = 0.5 * (self.ft + self.stress(np.minimum(kc, self.d1))) * (np.minimum(kc, self.d1) - self.d0)
            second = np.where(kc > self.d1, 0.5 * (self.s1 + self.stress(kc)) * (kc - self.d1), 0.0)
            soft = first + second
        return 0.5 * self.ft * self.d0 + soft - 0.5 * self.stress(k) * k

    def traction(self, delta, kappa):
        """t(δ), dt/dδ and the trial κ, given the committed κ (arrays over ligament nodes)."""
        k_new = np.maximum(kappa, delta)
        t, dt = self.kn * delta, np.full_like(delta, self.kn)  # elastic / compression
        soft = (delta > 0) & (k_new > self.d0)
        loading = soft & (delta >= kappa)  # on the envelope
        unload = soft & ~loading  # secant to the origin
        t[loading], dt[loading] = self.stress(delta[loading]), self.slope(delta[loading])
        sec = self.stress(kappa[unload]) / kappa[unload]
        t[unload], dt[unload] = sec * delta[unload], sec
        return t, dt, k_new


@BilinearForm
def stiffness(u, v, w):
    eu = sym_grad(u)
    return B * ddot(2 * MU * eu + LAM * eye(trace(eu), 2), sym_grad(v))


def run(mesh_path, law, dcmod, stop_fraction=0.2, max_steps=5000, verbose=True,
        condensed=False, fixed_step=False, max_seconds=None):
    """condensed: solve by condensation onto the ligament (module docstring); fixed_step: every
    step is dcmod (no growth on the tail); max_seconds: stop stepping after this much time."""
    t_start = time.perf_counter()
    msh = read_mesh(mesh_path)
    p, g = msh["p"], msh["groups"]
    if p[:, 0].min() < -1e-9:
        raise SystemExit(f"{mesh_path}: not a half mesh (x >= 0); make one with meshgen.py H OUT --half")
    mesh = (MeshQuad if msh["kind"] == "quad" else MeshTri)(p.T.copy(), msh["cells"].T.copy())
    basis = Basis(mesh, ElementVector(ElementQuad1() if msh["kind"] == "quad" else ElementTriP1()))
    sbasis = Basis(mesh, ElementQuad1() if msh["kind"] == "quad" else ElementTriP1())
    ux, uy = basis.nodal_dofs
    K = asm(stiffness, basis).tocsr()
    n = basis.N

    # ligament nodes and their tributary lengths (trapezoidal / Lobatto lumping)
    edges = msh["ligament_edges"]
    lig = np.unique(edges)
    w = np.zeros(len(p))
    for i, j in edges:
        le = np.hypot(*(p[i] - p[j]))
        w[i] += le / 2
        w[j] += le / 2
    w = w[lig]
    y_lig = p[lig, 1]
    dof_lig = ux[lig]

    load_node = g["load"][0]
    q = np.zeros(n)
    q[uy[load_node]] = -1.0  # unit downward load on the half model
    c = np.zeros(n)
    c[ux[g["notch_mouth_right"]][0]] = 2.0  # CMOD = 2 u_x(1, 0)
    fixed = uy[g["support_right"]]
    free = np.setdiff1d(np.arange(n), fixed)
    Kff = K[free][:, free]
    qf, cf = q[free], c[free]
    lig_f = np.searchsorted(free, dof_lig)  # positions of ligament ux dofs among free dofs
    i_na = [node_at(p, S / 2, H / 2), node_at(p, 0.0, H / 2)]
    t_condense = time.perf_counter()
    if condensed:
        kd = 2 * law.kn * w * B  # undamaged springs on the ligament x-dofs
        m = len(lig_f)
        K0 = (Kff + sp.csr_matrix((kd, (lig_f, lig_f)), shape=Kff.shape)).tocsc()
        try:  # K0 is SPD: CHOLMOD (scikit-sparse) when installed, ~3-5x faster here than SuperLU
            from sksparse.cholmod import cholesky
            solve0, factorization = cholesky(K0), "CHOLMOD (scikit-sparse)"
        except ImportError:
            solve0, factorization = splu(K0, permc_spec="MMD_AT_PLUS_A", options=dict(SymmetricMode=True)).solve, "SuperLU"
        out_dofs = [uy[load_node], uy[i_na[0]], uy[i_na[1]]]  # rows of u the curve needs
        assert np.isin(out_dofs, free).all()
        out_f = np.searchsorted(free, out_dofs)
        G, h, Wo = np.empty((m, m)), np.empty(m), np.empty((len(out_f), m))
        for k0 in range(0, m, 64):  # Z = K0⁻¹ Pᵀ by blocks of 64 right-hand sides
            cols = np.arange(k0, min(m, k0 + 64))
            E_ = np.zeros((len(free), len(cols)))
            E_[lig_f[cols], np.arange(len(cols))] = 1.0
            Z = solve0(E_)
            G[:, cols], h[cols], Wo[:, cols] = Z[lig_f], cf @ Z, Z[out_f]
        del E_, Z
        zq = solve0(qf)
        gq, cq, oq = zq[lig_f], cf @ zq, zq[out_f]

        def recover(y):  # y = [λ, s]  ->  u = K0⁻¹ (λ q + Pᵀ s)
            rhs = y[0] * qf
            rhs[lig_f] += y[1:]
            return solve0(rhs)
    else:
        def recover(y):  # state vector -> free dofs (identity for the default solver)
            return y
    t_condense = time.perf_counter() - t_condense

    kappa = np.zeros(len(lig))
    u = np.zeros(m + 1) if condensed else np.zeros(len(free))  # condensed: u holds [λ, s]
    lam, target = 0.0, 0.0
    hist = {k: [0.0] for k in ("cmod_mm", "load_N", "deflection_mm", "deflection_na_mm", "external_work_J", "dissipated_J")}
    hist["newton_iterations"] = [0]
    states = [(0.0, u.copy(), kappa.copy())]  # (full load, u, κ) kept until past the peak
    peak = 0.0
    it_total = 0
    stopped_by = "max_steps"
    t_loop = time.perf_counter()
    setup_s = t_loop - t_start
    step_end_s = [0.0]  # loop time at the end of each step (speed runs: cost per step)
    for step in range(1, max_steps + 1):
        # step size: fine up to and around the peak, growing on the tail
        d = dcmod
        if not fixed_step and peak > 0 and hist["load_N"][-1] < 0.9 * peak:
            d = dcmod * min(10.0, max(1.0, target / hist["cmod_mm"][int(np.argmax(hist["load_N"]))]))
        for cut in range(6):
            tgt = target + d
            uu, ll = u.copy(), lam
            for it in range(1, 31):
                if condensed:  # Newton on (s, λ), dense, m + 1 unknowns
                    ss = uu[1:]
                    ul = ll * gq + G @ ss
                    t, dt, k_trial = law.traction(2 * ul, kappa)
                    Rl = ss - (kd * ul - t * w * B)  # = R on the ligament rows; 0 on the bulk rows
                    gres = ll * cq + h @ ss - tgt
                    rn = np.linalg.norm(Rl)
                    if it > 1 and rn <= 1e-9 * max(1.0, abs(ll)) and abs(gres) <= 1e-12:
                        break
                    Dg = kd - 2 * dt * w * B  # dr/du_l
                    J = np.empty((m + 1, m + 1))
                    J[:m, :m] = -Dg[:, None] * G
                    J[np.arange(m), np.arange(m)] += 1.0
                    J[:m, m], J[m, :m], J[m, m] = -Dg * gq, h, cq
                    dx = np.linalg.solve(J, -np.r_[Rl, gres])
                    ss += dx[:m]
                    ll += dx[m]
                    uu[0] = ll
                    continue
                delta = 2 * uu[lig_f]
                t, dt, k_trial = law.traction(delta, kappa)
                R = Kff @ uu - ll * qf
                R[lig_f] += t * w * B
                gres = cf @ uu - tgt
                rn = np.linalg.norm(R)
                if it > 1 and rn <= 1e-9 * max(1.0, abs(ll)) and abs(gres) <= 1e-12:
                    break
                Kt = Kff + sp.csr_matrix((2 * dt * w * B, (lig_f, lig_f)), shape=Kff.shape)
                lu = splu(Kt.tocsc())
                a_, b_ = lu.solve(-R), lu.solve(qf)
                dl = -(gres + cf @ a_) / (cf @ b_)
                del lu  # free this factor before the next one is made (memory at 1 M dofs)
                uu += a_ + dl * b_
                ll += dl
            else:
                d /= 2
                continue
            break
        else:
            raise RuntimeError(f"step {step}: Newton failed after 5 step cuts at CMOD {target:.4g}")
        it_total += it
        target, u, lam = tgt, uu, ll
        if condensed:
            kappa = np.maximum(kappa, 2 * (lam * gq + G @ u[1:]))
            u_out = lam * oq + Wo @ u[1:]  # u_y at the load node and the two NA nodes
        else:
            kappa = np.maximum(kappa, 2 * u[lig_f])
            ufull = np.zeros(n)
            ufull[free] = u
            u_out = ufull[[uy[load_node], uy[i_na[0]], uy[i_na[1]]]]
        P_full = 2 * lam
        defl = -u_out[0]
        hist["cmod_mm"].append(target)
        hist["load_N"].append(P_full)
        hist["deflection_mm"].append(defl)
        hist["deflection_na_mm"].append(u_out[1] - u_out[2])
        hist["external_work_J"].append(hist["external_work_J"][-1]
                                       + 0.5 * (P_full + hist["load_N"][-2]) * (defl - hist["deflection_mm"][-2]) / 1000)
        hist["dissipated_J"].append(float(np.sum(law.dissipated(kappa) * (kappa > law.d0) * w * B)) / 1000)
        hist["newton_iterations"].append(int(it))
        step_end_s.append(time.perf_counter() - t_loop)
        if P_full > peak:
            peak = P_full
        if P_full >= 0.95 * peak or P_full >= hist["load_N"][-2]:
            states.append((P_full, u.copy(), kappa.copy()))
        if verbose and step % 50 == 0:
            print(f"  step {step}: CMOD {target:.5f} mm, P {P_full:.1f} N, {it} it", flush=True)
        if P_full < stop_fraction * peak:
            stopped_by = "stop_fraction"
            break
        if max_seconds is not None and time.perf_counter() - t_loop > max_seconds:
            stopped_by = "max_seconds"
            break
    wall = time.perf_counter() - t_start
    steps_s = time.perf_counter() - t_loop
    u = recover(u)

    # energy balance of the full beam at the last step (J): W_ext = U_bulk + U_interface + D
    uf = np.zeros(n)
    uf[free] = u
    delta = 2 * u[lig_f]
    t_end, _, _ = law.traction(delta, kappa)
    U_bulk = 2 * 0.5 * uf @ (K @ uf) / 1000  # two halves
    U_int = float(np.sum(0.5 * t_end * delta * w * B)) / 1000  # recoverable (secant) part

    # ---- peak, its state, and the incremental profile from 90 % of peak (pre-peak) to peak
    P_arr, C_arr = np.array(hist["load_N"]), np.array(hist["cmod_mm"])
    ip = int(np.argmax(P_arr))
    # parabola through the three points around the discrete maximum
    if 0 < ip < len(P_arr) - 1:
        cc, pp = C_arr[ip - 1:ip + 2], P_arr[ip - 1:ip + 2]
        a2, a1, a0 = np.polyfit(cc, pp, 2)
        c_par = -a1 / (2 * a2) if a2 < 0 else C_arr[ip]
        p_par = np.polyval([a2, a1, a0], c_par)
    else:
        c_par, p_par = C_arr[ip], P_arr[ip]
    loads = np.array([s[0] for s in states])
    kp = int(np.argmax(loads))
    P_pk, u_pk, kap_pk = states[kp]
    u_pk = recover(u_pk)
    j = int(np.nonzero(loads[:kp + 1] <= 0.9 * P_pk)[0][-1])
    f = (0.9 * P_pk - loads[j]) / (loads[j + 1] - loads[j])
    u_90 = recover((1 - f) * states[j][1] + f * states[j + 1][1])  # recover is linear
    x = np.linspace(0.0, 10.0, 101)
    dux = np.zeros(n)
    dux[free] = u_pk - u_90
    probes = {yv: sbasis.probes(np.vstack([np.clip(x, 1e-9, None), np.full_like(x, yv)])) for yv in PROFILE_Y}
    prof = {}
    for yv in PROFILE_Y:
        vals = probes[yv] @ dux[ux]
        prof[f"{yv}"] = {"x_mm": np.r_[-x[::-1], x].tolist(), "dux_mm": np.r_[-vals[::-1], vals].tolist()}
    # The same increment between two converged steps (no interpolation), for a comparison at
    # identical CMOD steps: pre-peak, every step is kept in `states` (states[i] is step i), so
    # step_90 = the last step with P <= 0.9 P_peak, step_peak = the discrete maximum.
    prof_steps = {}
    if kp == ip:  # the discrete maximum is a pre-peak state, so states[i] is step i up to it
        dux[free] = u_pk - recover(states[j][1])
        prof_steps = {"step_90": j, "cmod_90_mm": float(C_arr[j]), "load_90_N": float(P_arr[j]),
                      "step_peak": ip, "cmod_peak_mm": float(C_arr[ip]), "load_peak_N": float(P_arr[ip])}
        for yv in PROFILE_Y:
            vals = probes[yv] @ dux[ux]
            prof_steps[f"{yv}"] = {"x_mm": np.r_[-x[::-1], x].tolist(), "dux_mm": np.r_[-vals[::-1], vals].tolist()}

    def lengths(kap):
        tf = float(np.sum(w[kap >= law.dc]))
        pz = float(np.sum(w[(kap > law.d0) & (kap < law.dc)]))
        return tf, pz

    tf, pz = lengths(kap_pk)
    order = np.argsort(y_lig)
    return {
        "law": {"kind": law.kind, "f_t_MPa": law.ft, "G_F_N_per_mm": law.gf, "K_n_MPa_per_mm": law.kn,
                "delta_0_mm": law.d0, "delta_c_mm": law.dc},
        "mesh": str(mesh_path), "half_model": {"nodes": len(p), "cells": len(msh["cells"]), "dofs": int(n),
                                               "ligament_nodes": int(len(lig)), "ligament_h_mm": float(np.median(np.diff(np.sort(y_lig))))},
        "integration": "nodal (Lobatto/trapezoidal) on the ligament",
        "control": {"dcmod_mm": dcmod, "stop_fraction_of_peak": stop_fraction, "steps": int(len(P_arr) - 1),
                    "newton_iterations": int(it_total),
                    "solver": f"condensed onto the ligament x-dofs, K0 by {factorization}" if condensed
                    else "bordered Newton, splu every iteration",
                    "fixed_step": bool(fixed_step), "stopped_by": stopped_by,
                    "rigid_body": "no extra constraint: ligament springs fix u_x; u_y = 0 at (S/2, 0)"},
        "peak": {"load_N": float(P_arr[ip]), "cmod_mm": float(C_arr[ip]), "step": ip,
                 "load_N_parabola": float(p_par), "cmod_mm_parabola": float(c_par),
                 "traction_free_length_mm": tf, "process_zone_length_mm": pz,
                 "kappa_profile": {"y_mm": y_lig[order].tolist(), "kappa_mm": kap_pk[order].tolist()}},
        "energy": {"external_work_J": hist["external_work_J"][-1], "dissipated_J": hist["dissipated_J"][-1],
                   "G_F_times_ligament_area_J": law.gf * (H - A) * B / 1000,
                   "stored_bulk_J": U_bulk, "stored_interface_J": U_int,
                   "balance_error_J": hist["external_work_J"][-1] - U_bulk - U_int - hist["dissipated_J"][-1]},
        "profiles_90_to_peak": {"note": "u_x(peak) - u_x(0.9 peak, pre-peak), full beam (mirrored: u_x(-x) = -u_x(x))",
                                "load_90_N": 0.9 * P_pk, **prof},
        "profiles_steps": prof_steps,
        "curve": hist,
        "wall_s": wall,
        "timing": {"setup_s": setup_s, "condense_s": t_condense, "steps_s": steps_s, "step_end_s": step_end_s,
                   "post_s": time.perf_counter() - t_start - wall},
    }


def plot(ref, out_stem):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    cv = ref["curve"]
    ax[0].plot(cv["cmod_mm"], cv["load_N"], "k-", lw=1, label=f"reference ({ref['law']['kind']})")
    ax[0].plot(ref["peak"]["cmod_mm"], ref["peak"]["load_N"], "ro")
    ax[0].set(xlabel="CMOD (mm)", ylabel="load P (N)", title="CN5-1, half model, scikit-fem")
    ax[0].legend()
    for k, v in ref["profiles_90_to_peak"].items():
        if isinstance(v, dict):
            ax[1].plot(v["x_mm"], np.array(v["dux_mm"]) * 1000, label=f"y = {k} mm")
    ax[1].set(xlabel="x (mm)", ylabel="Δu_x (µm), 90 % → peak", title="incremental u_x profiles")
    ax[1].legend()
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{out_stem}.{ext}", dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mesh", help="half mesh (x >= 0), e.g. from meshgen.py 1 OUT.msh --half")
    ap.add_argument("--law", default="linear", choices=["linear", "exponential", "bilinear"])
    ap.add_argument("--dcmod", type=float, default=1e-4, help="CMOD increment up to and around the peak (mm)")
    ap.add_argument("--max-steps", type=int, default=5000, help="stop after this many steps (e.g. just past the peak)")
    ap.add_argument("-o", "--out", default=str(HERE / "reference.json"))
    ap.add_argument("--condensed", action="store_true", help="solve by condensation onto the ligament (same equations)")
    ap.add_argument("--fixed-step", action="store_true", help="every step is --dcmod (no growth on the tail)")
    ap.add_argument("--max-seconds", type=float, default=None, help="stop stepping after this much time (speed runs)")
    ap.add_argument("--check-condensed", action="store_true",
                    help="run both solvers, print the largest relative load difference (≤ 1e-8 expected), write nothing")
    a = ap.parse_args()
    opts = dict(max_steps=a.max_steps, fixed_step=a.fixed_step, max_seconds=a.max_seconds)
    if a.check_condensed:
        r0 = run(a.mesh, Law(a.law), a.dcmod, verbose=False, **opts)
        r1 = run(a.mesh, Law(a.law), a.dcmod, verbose=False, condensed=True, **opts)
        c0, c1 = r0["curve"], r1["curve"]
        same_steps = len(c0["cmod_mm"]) == len(c1["cmod_mm"]) and np.array_equal(c0["cmod_mm"], c1["cmod_mm"])
        P0, P1 = np.array(c0["load_N"][1:]), np.array(c1["load_N"][1:len(c0["load_N"])])
        rel = float(np.max(np.abs(P1 - P0) / np.abs(P0))) if same_steps else float("inf")
        ok = same_steps and rel <= 1e-8
        print(f"check --condensed on {a.mesh} ({a.law}, dcmod {a.dcmod:g}{', fixed steps' if a.fixed_step else ''}): "
              f"{r0['control']['steps']} / {r1['control']['steps']} steps (same CMOD sequence: {same_steps}), "
              f"{r0['control']['newton_iterations']} / {r1['control']['newton_iterations']} Newton iterations, "
              f"max |ΔP|/|P| = {rel:.2e} (≤ 1e-8: {'yes' if ok else 'NO'}), peak {r0['peak']['load_N']:.9f} / "
              f"{r1['peak']['load_N']:.9f} N, wall {r0['wall_s']:.1f} s / {r1['wall_s']:.1f} s (default / condensed)")
        sys.exit(0 if ok else 1)
    ref = run(a.mesh, Law(a.law), a.dcmod, condensed=a.condensed, **opts)
    pk = ref["peak"]
    print(f"{a.law}: peak {pk['load_N']:.2f} N at CMOD {pk['cmod_mm']:.5f} mm "
          f"(parabola {pk['load_N_parabola']:.2f} N at {pk['cmod_mm_parabola']:.5f} mm); "
          f"traction-free {pk['traction_free_length_mm']:.2f} mm, process zone {pk['process_zone_length_mm']:.2f} mm; "
          f"{ref['control']['steps']} steps, {ref['control']['newton_iterations']} Newton iterations, {ref['wall_s']:.1f} s")
    print(f"  energy: external {ref['energy']['external_work_J']:.5f} J, dissipated {ref['energy']['dissipated_J']:.5f} J "
          f"(G_F x area = {ref['energy']['G_F_times_ligament_area_J']:.5f} J), "
          f"stored {ref['energy']['stored_bulk_J'] + ref['energy']['stored_interface_J']:.5f} J, "
          f"balance error {ref['energy']['balance_error_J']:.2e} J")
    Path(a.out).write_text(json.dumps(ref))
    plot(ref, str(Path(a.out).with_suffix("")))
    print("wrote", a.out)


if __name__ == "__main__":
    main()
