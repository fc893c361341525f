//! What the test binaries (and the benches, through `#[path]`) share: the CN5-1 scene
//! builder, the small particle scene, the small bonded beam, a lattice tangent's central
//! differences and the scratch directory.
//!
//! Each test binary compiles this module on its own and uses a subset of it, so the items
//! another binary uses would be reported as dead code in this one: hence the allow.
#![allow(dead_code)]

pub mod cn5_1;
pub mod directional;
pub mod particle_run;
pub mod particle_scene;
pub mod scratch;
pub mod small_beam;
