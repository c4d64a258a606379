//! Checkpoints: everything a run carries from one step to the next, so that
//! a run restarted from one continues bit for bit as if it had never
//! stopped.
//!
//! Between two steps a run holds its particles (in their current order,
//! with the counter of stable ids, and each with the density rate of the
//! last continuity evaluation: the leapfrog's first half-kick of the density
//! uses it, and it was taken before shifting, so recomputing it after a
//! restart would differ), the time and step count, the last time step, the
//! largest acceleration of the last momentum evaluation (the next time step
//! depends on it), and whatever each boundary keeps
//! ([`crate::hooks::Boundary::save_state`]).
//! Everything else is rebuilt within a step.

use crate::particles::Particles;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The format version written in every checkpoint (2: the density rates
/// are the particles' own, no longer a list of rates beside them).
pub const CHECKPOINT_FORMAT: u32 = 2;

/// The state of a run between two steps (module doc).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint<const D: usize> {
    /// [`CHECKPOINT_FORMAT`] of the writer.
    pub format: u32,
    /// Simulated time (s).
    pub time: f64,
    /// Steps completed.
    pub step: u64,
    /// The last time step (s).
    pub dt: f64,
    /// max |du/dt| of the last momentum evaluation.
    pub max_acceleration: f64,
    /// The particles, in their current order.
    pub particles: Particles<D>,
    /// Whether the particles' density rates are those of the last step's end.
    pub rates_current: bool,
    /// (name, state) of each boundary, in the order they were added.
    pub boundaries: Vec<(String, serde_json::Value)>,
}

/// A checkpoint that does not fit the run it is restored into.
#[derive(Debug, Clone, PartialEq)]
pub enum RestoreError {
    /// Written by another format version.
    Format {
        /// The version found.
        found: u32,
    },
    /// The run's boundaries are not those of the checkpoint.
    Boundaries {
        /// The checkpoint's boundary names.
        saved: Vec<String>,
        /// The run's.
        run: Vec<String>,
    },
    /// The density rates do not match the particles.
    Rates {
        /// Density rates found.
        rates: usize,
        /// Particles.
        particles: usize,
    },
    /// A boundary refused its state.
    Boundary(crate::hooks::BoundaryError),
}

impl fmt::Display for RestoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RestoreError::Format { found } => write!(
                f,
                "checkpoint format {found}; this build reads format {CHECKPOINT_FORMAT}"
            ),
            RestoreError::Boundaries { saved, run } => write!(
                f,
                "the checkpoint's boundaries {saved:?} are not the run's {run:?}: restore into the scene it was written from"
            ),
            RestoreError::Rates { rates, particles } => {
                write!(f, "the checkpoint holds {rates} density rates for {particles} particles")
            }
            RestoreError::Boundary(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RestoreError {}
