//! Post-processing of converged states: fields for VTK, the crack state along the interface.

pub mod cli_args;
pub mod compare;
pub mod crack_state;
pub mod field_sampler;
pub mod fields;
pub mod profiles;
pub mod run_dir;
