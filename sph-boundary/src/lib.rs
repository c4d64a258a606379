//! # sph-boundary
//!
//! Boundary conditions plugged into `sph_core::hooks::Boundary`: the
//! generalized wall boundary (Adami, Hu & Adams 2012), the open inflow and
//! outflow buffers of Bui, Fujita & Nakata (2021), and forces on bodies.
