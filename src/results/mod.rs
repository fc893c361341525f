//! Reading finished runs and measured data: what `fpz profile` and `fpz compare` (and the DIC
//! synthesis from a run) work on. Nothing here touches a live solver state; post-processing of
//! a converged state while a run is going is [`crate::post`].
//!
//! * [`run_dir`] — a run directory: `curve.csv`, `summary.json`, the steps with fields;
//! * [`step_field`] — one state's mesh, displacement and interface cell arrays from its `.vtu`;
//! * [`states`] — the states a user names (`peak`, `0.9pre`, `step:N`, …) and the increment
//!   Δu = u(B) − u(A) between two;
//! * [`field_sampler`] — a stored nodal field sampled at any point inside its cell;
//! * [`profiles`] — `fpz profile`: Δu along lines;
//! * [`measured`] — measured displacement fields (DIC, BPM) read into the model frame;
//! * [`compare`] — `fpz compare`: the model against measured fields;
//! * [`systems`] — `fpz systems`: an FE run, a BPM run and DIC data of one specimen side by
//!   side, and each one's verdict on a cohesionless crack at peak;
//! * [`particle_run`] — a bonded particle model run's particle steps: profiles, and the run as a
//!   measured source of `fpz compare`.

pub mod compare;
pub mod field_sampler;
pub mod measured;
pub mod particle_run;
pub mod profiles;
pub mod run_dir;
pub mod states;
pub mod step_field;
pub mod systems;
