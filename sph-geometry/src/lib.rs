//! # sph-geometry
//!
//! Implicit surfaces (signed distance, negative inside a solid), CSG, and the
//! generation of fluid and wall particles from them (Bui & Nakata 2020; paper
//! §4.2, Eq. 14). Depends only on nalgebra, so that it can be used without
//! the solver.

pub mod channels;
pub mod contour;
pub mod csg;
pub mod generate;
pub mod implicit;
pub mod lattice;
pub mod shapes;

pub use csg::{Difference, Intersection, Solid, Union};
pub use generate::{
    conforming_fluid_particles, fitted_fluid_particles, fluid_particles, layer_count, wall_lattice_band,
    wall_layers, FluidParticle, Lattice, WallParticle,
};
pub use implicit::{Aabb, Implicit, Point};
pub use shapes::{AxisBox, Ball, HalfSpace, Polygon, RotatedBox};
