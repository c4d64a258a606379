//! # sph-core
//!
//! The numerics of a weakly compressible δ⁺-SPH solver (Sun et al. 2017) as
//! used by Bui, Fujita & Nakata (2021) for open-boundary flows: particles,
//! smoothing kernels, neighbour search, the δ⁺-SPH rates (paper Eq. 3),
//! particle shifting with its Taylor correction (Eq. 6–8), and leapfrog and
//! RK4 time integration with the time step of Eq. 5.
//!
//! The crate knows nothing of files, geometry or particular boundaries: a
//! boundary condition implements [`hooks::Boundary`] and is called at fixed
//! points of a step. Everything is generic over the dimension `D` (2 or 3).
//!
//! ```
//! use sph_core::prelude::*;
//!
//! // A 20 × 20 block of fluid at rest in a periodic box stays at rest.
//! let dx = 0.05;
//! let mut particles = Particles::<2>::new();
//! for a in 0..20 {
//!     for b in 0..20 {
//!         particles.push(Particle {
//!             position: Vector::<2>::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx),
//!             velocity: Vector::zeros(),
//!             density: 1000.0,
//!             pressure: 0.0,
//!             mass: 1000.0 * dx * dx,
//!             kind: ParticleKind::Fluid,
//!             group: 0,
//!         });
//!     }
//! }
//! let parameters = Parameters::<2>::new(dx, 10.0, 1.0, 1e-3);
//! let periodic = Periodicity::all(Vector::zeros(), Vector::repeat(1.0));
//! let mut sim = Simulation::new(particles, parameters, periodic).unwrap();
//! sim.step().unwrap();
//! assert!(sim.particles().velocity.iter().all(|u| u.norm() < 1e-12));
//! ```

pub mod checkpoint;
pub mod continuity_delta;
pub mod eos;
pub mod free_surface;
pub mod hooks;
pub mod interpolation;
pub mod kernel;
pub mod math;
pub mod momentum;
pub mod neighbours;
pub mod params;
pub mod particles;
pub mod random;
pub mod rates;
pub mod renormalisation;
pub mod shifting_delta_plus;
pub mod simulation;
pub mod timers;

/// The names most runs need.
pub mod prelude {
    pub use crate::eos::EquationOfState;
    pub use crate::hooks::{Boundary, BoundaryError, HookContext, HookResult};
    pub use crate::kernel::{CubicSpline, Kernel, KernelChoice, QuinticSpline, ScaledKernel, WendlandC2};
    pub use crate::math::{Matrix, Vector};
    pub use crate::neighbours::{NeighbourList, Periodicity};
    pub use crate::params::{
        FreeSurfaceParameters, IntegratorChoice, Oscillation, Parameters, ShiftingParameters,
        StartAcceleration,
    };
    pub use crate::particles::{Particle, ParticleKind, Particles, ShiftConstraint};
    pub use crate::rates::Terms;
    pub use crate::simulation::{SetupError, Simulation, StepError, StepReport};
    pub use crate::timers::Phase;
}
