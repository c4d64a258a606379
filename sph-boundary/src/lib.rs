//! # sph-boundary
//!
//! Boundary conditions plugged into `sph_core::hooks::Boundary`: the
//! generalized wall boundary (Adami, Hu & Adams 2012) with no-slip,
//! free-slip and moving walls, the force on a body (Marrone et al. 2013),
//! and the open inflow and outflow buffers of Bui, Fujita & Nakata (2021).

pub mod open;
pub mod walls;

pub use open::{
    BufferLog, BufferRole, BufferSample, BufferTotals, NonReflecting, NonReflectingSurface, OpenBoundary,
    Prescription, Threshold,
};
pub use walls::{wall_particles, ForceHistory, ForceSample, Wall, WallCondition, PENETRATION_DEPTH};
