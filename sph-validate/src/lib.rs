//! # sph-validate
//!
//! The validation harness: every case against its reference, with its cost,
//! a report, the throughput benchmark, the sweeps of error against cost and the time-step stability search.

pub mod bench;
pub mod cases;
pub mod cfl;
pub mod figures;
pub mod health;
pub mod jobs;
pub mod metrics;
pub mod progress;
pub mod registry;
pub mod report;
pub mod run;
pub mod snapshot;
pub mod stability;
pub mod sweep;
