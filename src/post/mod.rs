//! Post-processing of a live, converged state while a run is going: the fields written to VTK
//! ([`fields`]) and the crack state along the interface ([`crack_state`]). Reading what a run
//! left on disk is [`crate::results`].

pub mod crack_state;
pub mod fields;
