//! # sph-validate
//!
//! The validation harness: every case against its reference, with its cost.

pub mod cases;
