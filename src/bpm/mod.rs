//! The bonded particle model (BPM) of the seed, section 4.1: 2D disks joined at their contacts
//! by springs and breakable bonds, moved by explicit central differences.
//!
//! The model is 2D per unit thickness: every force is in N per mm of thickness (N/mm), every
//! contact stiffness in N/mm per mm of thickness (N/mm² = MPa), masses in t per mm of
//! thickness; the beam's thickness B scales loads and energies afterwards, as FE does.
//!
//! Parts, one concept per file:
//! * [`particles`]: the disks (structure of arrays).
//! * [`contact`]: the contact and bond law, a pure function of (u_n, u_s, committed history).
//! * [`neighbours`]: the contact list: a cell grid with a skin (Verlet list), each pair's
//!   history carried across rebuilds, the per-particle adjacency used to sum forces.
//! * [`lattice`]: the regular hexagonal packing (closed-form elastic constants).
//! * [`ordering`]: the Morton (Z-order) order of the disks, near in the plane → near in memory
//!   (measured against the fill's order by `cargo bench --bench bpm -- order`; not applied).
//! * [`integrator`]: leapfrog steps with local non-viscous damping, the critical time step,
//!   the energy ledger; deterministic for any thread count.
//! * [`random`]: SplitMix64, the seeded generator of genesis.
//! * [`genesis`]: a packed cell at a target pressure (radius expansion between flat walls).
//! * [`love_stress`]: the stress of each disk by Love's formula, σ̄_p = (1/A_p) Σ_c ℓ_c ⊗ f_c.
//! * [`crack_state`]: the broken-bond crack from the notch and the softening bonds ahead of
//!   it, measured as the FE interface's crack state.
//! * [`specimen`]: the beam (or the lab rectangle) filled with mirror copies of the cell, floaters removed, bonds
//!   installed, the counts reported.
//! * [`supports`]: rigid cylinders (supports, loading pin) with a frictionless penalty contact,
//!   exact or vertical (an ideal roller, frozen when the loading starts).
//! * [`gauges`]: CMOD and neutral-axis deflection from particle groups (the FE probes' match).
//! * [`schedule`]: the loading's rate schedule: a latched switch from a fast rate to the
//!   nominal one (tangent, dissipation or load trigger), and a post-peak rate.
//! * [`servo`]: the PI servo that drives the pin so that the CMOD follows its commanded ramp.
//! * [`settling`]: explicit steps from a static state to rest across a snap-through: the whole
//!   beam under a pushed and held pin, or the damaged zone alone, the rest held.
//! * [`static_lattice`]: the beam test as a static system: the unknowns, the tangent's
//!   pattern, f_int(Δ) and K(Δ) of the contacts and bodies, linear in the increment.
//! * [`static_step`]: the implicit quasi-static increment: Newton on f_int = λ q bordered by
//!   the CMOD (or pin) control, with halving and growth of the increment.
//! * [`beam_test`]: the three-point bending test: bodies, control, the state of each step
//!   with its energies and quasi-static evidence, breakages, checkpoints.
//! * [`checkpoint`]: the exact binary encoding of checkpoints.
//! * [`lab`]: lab tests of a bonded sample between grips: E, ν, UCS, σ_t.
//!
//! ## Glossary of the BPM symbols
//!
//! | symbol | code | meaning | unit |
//! |---|---|---|---|
//! | x, v | `x`, `v` | disk centre and velocity | mm, mm/s |
//! | θ, ω | `theta`, `omega` | rotation and angular velocity (counter-clockwise) | rad, rad/s |
//! | r | `radius` | disk radius | mm |
//! | m, I | `mass`, `inertia` | mass ρπr² and moment of inertia ½ m r², per unit thickness | t/mm, t·mm |
//! | n, t | — | contact normal (from i to j) and tangent t = (−n_y, n_x) | – |
//! | u_n | `opening` | normal opening \|x_j − x_i\| − r_i − r_j (< 0: overlap) | mm |
//! | u_s | `shear` | tangential displacement of j relative to i at the contact, accumulated | mm |
//! | u_p | `slip` | frictional (plastic) part of u_s after bond failure | mm |
//! | K_n, K_s | `kn`, `ks` | contact normal and shear stiffness per unit thickness | MPa |
//! | n_b, s_b | `normal_strength`, `shear_strength` | bond strengths per unit thickness | N/mm |
//! | K_np | `softening` | slope of the normal bond's linear softening | MPa |
//! | κ | `kappa` | largest normal opening reached by the bond | mm |
//! | δ_c | — | opening where the normal bond force reaches zero, n_b/K_n + n_b/K_np | mm |
//! | F_n, F_s | `normal`, `shear` | contact forces (F_n > 0 tension) per unit thickness | N/mm |
//! | μ | `friction` | Coulomb coefficient after bond failure | – |
//! | δ_0 | `softening_onset` | opening where the normal bond starts to soften, n_b/K_n | mm |
//! | g_b | `gap_tolerance` | pairs with a gap ≤ g_b are bonded at genesis; g_b ≤ ½ δ_0 (`MAX_GAP_FRACTION`) | mm |
//! | x_c | `contact_point` | contact point, x_i + (r_i + ½ u_n) n | mm |
//! | σ̄_p, A_p | `love_stress` | Love stress of a disk and its area π r²/(1 − porosity) | MPa, mm² |
//! | α | `damping` | local non-viscous damping coefficient | – |
//! | Δt | `dt` | time step | s |
//! | S, H, w | `span`, `height`, `notch_width` | support span, beam height, notch width | mm |
//! | R_p, R_s | `pin_radius`, `support_radius` | radii of the rigid pin and supports | mm |
//! | k_b | `body_stiffness` | penalty stiffness of a body–disk contact (K_n by default) | MPa |
//! | δ | — | overlap of a disk and a body, R + r − \|x − c\| | mm |
//! | h_p | `contact_heights` | a body's vertical contact with disk p: δ = h_p − \|y_p − c_y\| (`supports`, "Vertical contact") | mm |
//! | P, R_k | `load`, `reactions` | pin force and support reactions × B | N |
//! | δ_pin | `pin_displacement` | the pin's travel (down positive) | mm |
//! | CMOD | `cmod` | α_right − α_left: the notch flanks' u_x lines at y = 0 | mm |
//! | δ_NA | `deflection` | mid-span neutral-axis deflection relative to the supports' | mm |
//! | τ, g | `time_constant`, `gain` | CMOD servo time constant and CMOD per pin travel | s, – |
//! | K, U, W | `kinetic`, `stored`, `external_work` | kinetic, stored energy, external work × B | N·mm |
//! | Δ | `delta` | a static increment: the disks' (Δu_x, Δu_y, Δθ) and the bodies' Δc | mm, rad |
//! | f_int, K | `f_int`, `values` | internal force of the lattice and its tangent | N/mm, MPa |
//! | λ, q | `lambda`, `q` | the pin's load per unit thickness P/B and its direction (−e_y of the pin) | N/mm, – |
//! | c, s | `c`, `s` | gradient of the controlled quantity (CMOD weights or −e_y of the pin) and its increment | –, mm |
//! | k, k₀ | `last_tangent`, `elastic_tangent` | load–CMOD tangent ΔP/ΔCMOD over a window of τ, the first window's | N/mm |
//! | r, β, ρ_p | `ks_ratio`, `sb_ratio`, `knp_ratio` | the ratios K_s/K_n, s_b/n_b, K_n/K_np the calibration (`crate::calibrate_bpm`) varies | – |
//! | M, q | `Property`, `Parameter` | a macro-property of the lab tests (E, ν, σ_t, UCS) and a micro-parameter (K_n, r, n_b, β) | MPa or –, MPa or N/mm or – |
//! | S_ij | `sensitivity` | ∂ ln M_i/∂ ln q_j at the calibrated point, the other q held | – |

pub mod beam_test;
pub mod checkpoint;
pub mod condensed_beam;
pub mod contact;
pub mod crack_state;
pub mod far_field;
pub mod foundation;
pub mod gauges;
pub mod genesis;
pub mod integrator;
pub mod lab;
pub mod lattice;
pub mod love_stress;
pub mod neighbours;
pub mod ordering;
pub mod particles;
pub mod random;
pub mod schedule;
pub mod servo;
pub mod settling;
pub mod specimen;
pub mod static_lattice;
pub mod static_step;
pub mod supports;
pub mod tangent_solver;
