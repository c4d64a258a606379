//! # sph-geometry
//!
//! Implicit surfaces (signed distance, negative inside a solid), CSG, and the
//! generation of fluid and wall particles from them (Bui & Nakata 2020).
//! Depends only on nalgebra, so that it can be used without the solver.

pub mod lattice;
