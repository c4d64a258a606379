//! The points of a time step at which boundary conditions act.
//!
//! The core knows particle kinds but no wall or inlet: a boundary implements
//! [`Boundary`] and is called at three fixed points of every step,
//!
//! ```text
//!   ┌─ rate evaluation (twice per leapfrog step, five times per RK4 step) ───────┐
//!   │  equation of state → before_neighbours → sort by cell → neighbour list →     │
//!   │  before_rates → renormalization → rates → after_rates                        │
//!   └──────────────────────────────────────────────────────────────────────────────┘
//!   kick/drift (integrator) → after_drift → shifting → after_shifting
//! ```
//!
//! so that, e.g., a wall sets its particles' pressure from the fluid before the
//! rates, an inflow cancels the rates of the quantities it prescribes, and an
//! open boundary turns buffer particles into fluid after shifting.

use crate::eos::EquationOfState;
use crate::neighbours::{NeighbourList, Periodicity};
use crate::params::Parameters;
use crate::particles::Particles;
use crate::rates::{Rates, Terms};
use crate::timers::Phase;
use std::fmt;

/// What a boundary may read about the run when it is called.
#[derive(Debug, Clone, Copy)]
pub struct HookContext<'a, const D: usize> {
    /// Simulated time at the state the boundary sees (s).
    pub time: f64,
    /// Completed steps.
    pub step: u64,
    /// The run's parameters.
    pub parameters: &'a Parameters<D>,
    /// The equation of state in force.
    pub eos: EquationOfState,
    /// The periodic axes of the domain.
    pub periodicity: &'a Periodicity<D>,
    /// The time step of the step in progress (s).
    pub dt: f64,
    /// In `before_rates`, the terms the evaluation is about to compute (a
    /// body force is measured at momentum evaluations); all false elsewhere.
    pub terms: Terms,
}

/// A boundary found the state unacceptable (a particle inside a solid, a
/// buffer that cannot place a particle).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryError {
    /// The boundary's name.
    pub boundary: String,
    /// Stable id of the particle concerned, if any.
    pub id: Option<u64>,
    /// What is wrong, with the values involved.
    pub message: String,
}

impl fmt::Display for BoundaryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.id {
            Some(id) => write!(f, "{}: particle {id}: {}", self.boundary, self.message),
            None => write!(f, "{}: {}", self.boundary, self.message),
        }
    }
}

impl std::error::Error for BoundaryError {}

/// What a hook returns.
pub type HookResult = Result<(), BoundaryError>;

/// A boundary condition: walls, open boundaries, prescribed motion.
///
/// Every method has an empty default, so a boundary implements only the
/// points it needs. Particles are addressed by slot within one call only: the
/// core re-sorts them by cell at every step; use [`Particles::id`] to follow a
/// particle from one call to the next.
pub trait Boundary<const D: usize>: Send {
    /// A short name for logs and error messages.
    fn name(&self) -> &str;

    /// The phase of the step timers its hooks count towards.
    fn phase(&self) -> Phase {
        Phase::OtherBoundaries
    }

    /// The boundary's state between two steps, for a checkpoint
    /// ([`crate::checkpoint`]); default none. What a boundary keeps from one
    /// step to the next beyond the particles belongs here, or a restarted run
    /// would not continue exactly.
    fn save_state(&self) -> serde_json::Value {
        serde_json::Value::Null
    }

    /// Takes back what [`Boundary::save_state`] gave.
    fn restore_state(&mut self, _state: &serde_json::Value) -> HookResult {
        Ok(())
    }

    /// Called at every rate evaluation after the equation of state, before
    /// the neighbour search: a boundary places the particles it owns but the
    /// integrator does not move (an open boundary's images). Must not add or
    /// remove particles.
    fn before_neighbours(&mut self, _particles: &mut Particles<D>, _ctx: &HookContext<D>) -> HookResult {
        Ok(())
    }

    /// Called at every rate evaluation after the neighbour list is built and
    /// the equation of state applied to integrated particles, before any
    /// neighbour sum. `neighbours` matches the current slots. Must not add or
    /// remove particles.
    fn before_rates(
        &mut self,
        _particles: &mut Particles<D>,
        _neighbours: &NeighbourList<D>,
        _ctx: &HookContext<D>,
    ) -> HookResult {
        Ok(())
    }

    /// Called at every rate evaluation right after the rates are computed,
    /// with the same slots as `before_rates`: a boundary that prescribes a
    /// quantity of its particles zeroes its rate here, so that no integrator
    /// changes it.
    fn after_rates(
        &mut self,
        _particles: &Particles<D>,
        _rates: &mut [Rates<D>],
        _ctx: &HookContext<D>,
    ) -> HookResult {
        Ok(())
    }

    /// Called once per step after the positions have been advanced, before
    /// shifting. Must not add or remove particles (the shifting vectors of the
    /// step are indexed by slot).
    fn after_drift(&mut self, _particles: &mut Particles<D>, _ctx: &HookContext<D>) -> HookResult {
        Ok(())
    }

    /// Called once per step after shifting, before the next rate evaluation.
    /// May add and remove particles.
    fn after_shifting(&mut self, _particles: &mut Particles<D>, _ctx: &HookContext<D>) -> HookResult {
        Ok(())
    }
}
