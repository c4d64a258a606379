//! Per-phase wall-clock counters of a run, for the benchmark and the run summary.

use serde::Serialize;
use std::time::{Duration, Instant};

/// The phases of a step that are timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Cell grid, sort by cell and pair list (without a free surface, the
    /// list of the particles not integrated only).
    Neighbours,
    /// Renormalization matrices, density gradient, free-surface detection
    /// (with the forming of the pairs the pass streams).
    Renormalisation,
    /// Continuity and momentum (and the shifting sums fused into that
    /// pass), with the forming of the pairs the pass streams.
    Rates,
    /// Applying the shift and its Taylor correction.
    Shifting,
    /// Kicks, drifts and time-step selection.
    Integration,
    /// The hooks of the walls (their particles' pressure and velocity from
    /// the fluid, the checks for particles inside solids, forces).
    Walls,
    /// The hooks of the open boundaries (images, the non-reflecting level,
    /// creation, deletion and change of kind of buffer particles).
    OpenBoundaries,
    /// The hooks of any other boundary.
    OtherBoundaries,
}

/// Accumulated time per [`Phase`].
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct PhaseTimers {
    /// Time in [`Phase::Neighbours`].
    pub neighbours: Duration,
    /// Time in [`Phase::Renormalisation`].
    pub renormalisation: Duration,
    /// Time in [`Phase::Rates`].
    pub rates: Duration,
    /// Time in [`Phase::Shifting`].
    pub shifting: Duration,
    /// Time in [`Phase::Integration`].
    pub integration: Duration,
    /// Time in [`Phase::Walls`].
    pub walls: Duration,
    /// Time in [`Phase::OpenBoundaries`].
    pub open_boundaries: Duration,
    /// Time in [`Phase::OtherBoundaries`].
    pub other_boundaries: Duration,
}

impl PhaseTimers {
    /// Runs `f`, adding its duration to `phase`.
    #[inline]
    pub fn time<T>(&mut self, phase: Phase, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        *self.slot(phase) += start.elapsed();
        out
    }

    /// Adds the time elapsed since `start` to `phase`.
    #[inline]
    pub fn record(&mut self, phase: Phase, start: Instant) {
        *self.slot(phase) += start.elapsed();
    }

    fn slot(&mut self, phase: Phase) -> &mut Duration {
        match phase {
            Phase::Neighbours => &mut self.neighbours,
            Phase::Renormalisation => &mut self.renormalisation,
            Phase::Rates => &mut self.rates,
            Phase::Shifting => &mut self.shifting,
            Phase::Integration => &mut self.integration,
            Phase::Walls => &mut self.walls,
            Phase::OpenBoundaries => &mut self.open_boundaries,
            Phase::OtherBoundaries => &mut self.other_boundaries,
        }
    }

    /// Every phase with its name, in step order.
    pub fn entries(&self) -> [(&'static str, Duration); 8] {
        [
            ("neighbours", self.neighbours),
            ("renormalisation", self.renormalisation),
            ("rates", self.rates),
            ("shifting", self.shifting),
            ("integration", self.integration),
            ("walls", self.walls),
            ("open boundaries", self.open_boundaries),
            ("other boundaries", self.other_boundaries),
        ]
    }

    /// The time accumulated since `earlier`, a copy taken before.
    pub fn since(&self, earlier: &PhaseTimers) -> PhaseTimers {
        PhaseTimers {
            neighbours: self.neighbours - earlier.neighbours,
            renormalisation: self.renormalisation - earlier.renormalisation,
            rates: self.rates - earlier.rates,
            shifting: self.shifting - earlier.shifting,
            integration: self.integration - earlier.integration,
            walls: self.walls - earlier.walls,
            open_boundaries: self.open_boundaries - earlier.open_boundaries,
            other_boundaries: self.other_boundaries - earlier.other_boundaries,
        }
    }

    /// Sum over phases.
    pub fn total(&self) -> Duration {
        self.entries().iter().map(|e| e.1).sum()
    }
}
