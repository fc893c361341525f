//! # fpz — cohesive-zone finite elements for rock fracture
//!
//! fpz solves notched beams in three-point bending (the seed specimen: Berea sandstone CN5-1)
//! with linear elastic Q4/QM6/T3 continuum cells and zero-thickness cohesive interface cells
//! along the crack path, under load, displacement, CMOD, arc-length or dissipation control,
//! and reports the load–CMOD curve, the crack state at peak and VTK fields.
//!
//! Data flow: [`scene::Scene`] → [`model::Model::build`] (mesh read or generated, interface
//! inserted, dofs, bulk stiffness) → [`solver::path::run`] (Newton with a path constraint) →
//! [`run`] (recorder: curve, VTK, summary, checkpoints); [`results`] reads finished runs back
//! (`fpz profile`, `fpz compare`). The parts and which may use which: `docs/ARCHITECTURE.md`.
//!
//! ## Glossary of symbols
//!
//! | symbol | code | meaning | unit |
//! |---|---|---|---|
//! | u | `u` | displacements of the free dofs | mm |
//! | Δu | `du` (step) | increment of u in the current step, from the committed state | mm |
//! | δu | `d` (iteration) | Newton correction of one iteration | mm |
//! | λ | `lambda` | load factor: the external load is λ q | – |
//! | q | `q` | reference load vector (the scene's `[[load]]`) | N |
//! | ⟦u⟧ | jump | u⁺ − u⁻ across an interface | mm |
//! | δ = (δ_n, δ_t) | `jump` (local) | opening and sliding: ⟦u⟧ in the normal/tangent frame | mm |
//! | t = (t_n, t_t) | `traction` | cohesive traction | MPa |
//! | κ | `kappa` | largest effective opening reached (damage history) | mm |
//! | f_t, G_F | `strength`, `fracture_energy` | tensile strength, work of separation | MPa, N/mm |
//! | K_n, K_s | penalty | initial normal / shear stiffness of the interface | MPa/mm |
//! | K_t | `values` | tangent stiffness ∂r/∂u | N/mm |
//! | f_int | `f` | internal force K_bulk u + f_coh | N |
//! | r | `r` | residual f_int − λ q | N |
//! | g | constraint | path constraint g(Δu, Δλ) = 0 | – |
//! | B | `thickness` | out-of-plane thickness | mm |
//! | CMOD | `cmod` | crack mouth opening: u_x(right mouth) − u_x(left mouth) | mm |
//! | x*, P* | `PeakBetweenSteps` | the peak between steps: vertex of the parabola through the peak row and its neighbours of P(CMOD) (`post::peak_between_steps`) | mm, N |
//! | σ, σ_P | `noise_mm`, `load_noise_n` | standard deviation of a measured displacement component and of a measured load (`calibrate::fields`, `calibrate::target`) | mm, N |
//! | r, J, C (calibration) | `residuals`, `jac`, `cov` | noise-weighed residuals r = (model − measured)/σ, their Jacobian ∂r/∂x in the log-parameters, C = (JᵀJ)⁻¹ (`calibrate::uncertainty`) | – |
//! | χ², ν | `chi_square`, `degrees_of_freedom` | Σ r² at the fit, and m − n | – |
//! | I, B | `dofs`, rest | interface dofs (of the cohesive cells) and the others | – |
//! | K_e | `k_elastic` | undamaged interface tangent (penalty branch) | N/mm |
//! | K₀ | `k0` | K_bulk + K_e, factored once by the condensed solver | N/mm |
//! | S, A₀ | — , `low_rank` | Schur complement of the bulk on I; A₀ = S + K_e = L_II L_IIᵀ | N/mm |
//! | g (condensed) | `pending` | f_coh − K_e u_I: the interface forces of a pending state | N |
//! | ℓ̃, ℓ_λ | `Reduced` | a linear functional ℓᵀu reduced to ℓ̃ᵀu_I + ℓ_λ λ | – |
//! | x, v, θ, ω (BPM) | `bpm::particles` | disk centre, velocity, rotation, angular velocity | mm, mm/s, rad, rad/s |
//! | u_n, u_s (BPM) | `opening`, `shear` | contact opening (< 0: overlap) and accumulated shear | mm |
//! | K_n, K_s (BPM) | `kn`, `ks` | contact stiffness per unit thickness | MPa |
//! | n_b, s_b, K_np (BPM) | `bpm::contact` | bond strengths (N/mm) and softening slope (MPa) | – |
//! | α, Δt (BPM) | `damping`, `dt` | local damping coefficient, time step | –, s |
//! | K_sym (BPM) | `Matrix::SymmetricTangent` | the lattice tangent without the sliding contacts' coupling | N/mm |
//! | B (multigrid) | `modes` | near-null space: the rigid motions, n × 3 | mm, rad |
//! | P_tent, P | `aggregation::tentative`, `Level::p` | tentative and smoothed prolongator, P = (I − ω D⁻¹A) P_tent | – |
//! | A_c, D, ρ | `Level::a`, `Smoother` | Galerkin operator Pᵀ A P; A's node-block diagonal; ρ(D⁻¹A) | – |
//! | δ_0, δ_c | `delta_0`, `delta_c` | opening at which a law starts to soften / at which its traction is zero (FE law; BPM normal bond) | mm |
//! | s | `std_error` | standard error of a measured jump or opening (side line fits) | mm |
//! | z | `Verdict::z` | (δ − δ_c)/s: the opening at the lowest line past δ_c in standard errors (`fpz systems`) | – |
//! | RMS(a − b) | `rms_dux_mm` | √(Σ (a_i − b_i)²/n) over the DIC points of a line | mm |
//!
//! The BPM's full glossary is in [`bpm`].
//!
//! Units throughout: mm, N, MPa (N/mm²); energies internally in N·mm, reported in J.

pub mod atomic_file;
pub mod bpm;
pub mod calibrate;
pub mod calibrate_bpm;
pub mod cohesive;
pub mod dic;
pub mod dofs;
pub mod element;
pub mod error;
pub mod material;
pub mod mesh;
pub mod model;
pub mod output;
pub mod post;
pub mod results;
pub mod run;
pub mod scene;
pub mod shape;
pub mod solver;
pub mod sparse;
pub mod study;
pub mod units;
