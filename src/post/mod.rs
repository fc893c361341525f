//! Post-processing of a live, converged state while a run is going: the fields written to VTK
//! ([`fields`]) and the crack state along the interface ([`crack_state`]). Reading what a run
//! left on disk is [`crate::results`]. (`cli_args`: the clap arguments of `fpz profile` and
//! `fpz compare`, on their way to the binary.)

pub mod cli_args;
pub mod crack_state;
pub mod fields;
