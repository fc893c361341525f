//! What the test binaries share: the scratch directory.
//!
//! Each test binary compiles this module on its own and uses a subset of it, so the items
//! another binary uses would be reported as dead code in this one: hence the allow.
#![allow(dead_code)]

pub mod scratch;
