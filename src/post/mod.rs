//! Post-processing while a run is going: the fields of a live, converged state written to VTK
//! ([`fields`]), the crack state along the interface ([`crack_state`]), and the peak located
//! between the steps of a load–CMOD curve ([`peak_between_steps`], a pure function of the rows
//! that the run's summary, the states of `fpz compare` and the calibration share). Reading
//! what a run left on disk is [`crate::results`].

pub mod crack_state;
pub mod fields;
pub mod peak_between_steps;
