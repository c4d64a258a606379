//! The validation and verification cases, and the time loop they share.

pub mod cylinder;
pub mod open_channel;
pub mod step;
pub mod taylor_green;

use crate::health::Health;
use crate::progress::Progress;
use crate::registry::{Check, Cost, Level, Outcome, SMOKE_STEPS};
use sph_core::prelude::*;
use sph_io::scene::BuiltScene;
use sph_io::Scene;
use std::error::Error;
use std::path::Path;
use std::time::Instant;

/// What a run watched by a [`Health`] monitor leaves.
pub struct Monitored {
    /// The state at the end, or at the failed step.
    pub sim: Simulation<2>,
    /// The monitor, with every step observed.
    pub health: Health,
    /// What the time loop cost.
    pub cost: Cost,
    /// The end it was run to (s).
    pub end: f64,
    /// The failure that stopped the run before its end, with its step and
    /// mechanism.
    pub stopped: Option<StepError>,
}

impl Monitored {
    /// The run's failure as an error, for a case that cannot report without
    /// its end.
    pub fn completed(self) -> Result<Self, StepError> {
        match self.stopped {
            Some(e) => Err(e),
            None => Ok(self),
        }
    }

    /// The gated check that the run reached its end, naming the step and
    /// the mechanism where it stopped.
    pub fn reached(&self) -> Check {
        let metric = match &self.stopped {
            None => "simulated time reached, of the end".to_string(),
            Some(e) => format!("simulated time reached, of the end: stopped at {e}"),
        };
        let reached = match self.stopped {
            None => 1.0,
            Some(_) => self.sim.time() / self.end,
        };
        Check::new(&metric, reached, 1.0, 0.0, "the run's end")
    }

    /// At the coarse level, the outcome of a run that stopped: that it did
    /// not reach its end, with the step and the mechanism, and its health
    /// up to there (`health.csv`, `health.png` in `out`). None for a run
    /// that reached its end, or at another level (where a stop is an error:
    /// [`Monitored::completed`]).
    pub fn coarse_stop(&self, level: Level, out: &Path) -> Result<Option<Outcome>, Box<dyn Error>> {
        if level != Level::Coarse || self.stopped.is_none() {
            return Ok(None);
        }
        std::fs::create_dir_all(out)?;
        let mut checks = vec![self.reached()];
        checks.extend(self.health.checks());
        Ok(Some(Outcome {
            checks,
            cost: self.cost,
            figures: vec![self.health.write(out)?],
        }))
    }
}

/// A case's `checks` at `level`, with the `health` of its run: at the
/// coarse level the checks are reported and the run's health gated (with
/// the check that it reached its end); at the others the health is
/// reported beside the checks.
pub fn graded(level: Level, checks: Vec<Check>, run: &Monitored) -> Vec<Check> {
    let health = std::iter::once(run.reached()).chain(run.health.checks());
    if level == Level::Coarse {
        let own = checks.into_iter().map(Check::into_reported);
        health.chain(own).collect()
    } else {
        checks
            .into_iter()
            .chain(health.map(Check::into_reported))
            .collect()
    }
}

/// Steps the simulation `built` from `scene` until its time reaches `end`
/// (s) or a step fails, each step observed by a [`Health`] monitor and then
/// passed to `after_step`, with a progress line headed `label`. A failed
/// step ends the run without an error: it is what a hard case reports.
pub fn run_monitored(
    scene: &Scene,
    built: BuiltScene,
    end: f64,
    label: &str,
    mut after_step: impl FnMut(&Simulation<2>) -> Result<(), String>,
) -> Result<Monitored, Box<dyn Error>> {
    let mut health = Health::new(scene, &built.buffers, &built.simulation, end);
    let mut sim = built.simulation;
    let mut progress = Progress::new(label);
    let particles = sim.particles().len();
    let start = Instant::now();
    let mut stopped = None;
    while sim.time() < end {
        if let Err(e) = sim.step() {
            stopped = Some(e);
            break;
        }
        health.observe(&sim);
        after_step(&sim)?;
        progress.update(sim.step_count(), sim.time(), end, sim.particles().len());
    }
    progress.finish();
    let cost = Cost::new(particles, sim.step_count(), start.elapsed().as_secs_f64());
    Ok(Monitored {
        sim,
        health,
        cost,
        end,
        stopped,
    })
}

/// Writes `rows` as a CSV file (atomically), headed by `header`, or by the
/// rows' field names where `header` is empty (rows that are structs).
pub fn write_csv<T: serde::Serialize>(
    path: &std::path::Path,
    header: &[&str],
    rows: impl IntoIterator<Item = T>,
) -> Result<(), Box<dyn Error>> {
    let mut csv = csv::Writer::from_writer(Vec::new());
    if !header.is_empty() {
        csv.write_record(header)?;
    }
    for row in rows {
        csv.serialize(row)?;
    }
    sph_io::write_atomic(path, &csv.into_inner()?)?;
    Ok(())
}

/// The smoke run of a hard case: a few steps of `scene` watched by a
/// [`Health`] monitor, whose checks must evaluate to numbers (whether they
/// pass is the case's run to decide: a start-up transient may fail one).
pub fn smoke_monitored(scene: &Scene) -> Result<(), Box<dyn Error>> {
    let built = scene.build()?;
    let mut health = Health::new(scene, &built.buffers, &built.simulation, scene.run.end_time);
    let mut sim = built.simulation;
    for _ in 0..SMOKE_STEPS {
        sim.step()?;
        health.observe(&sim);
    }
    match health.checks().into_iter().find(|c| !c.value.is_finite()) {
        Some(c) => Err(format!("{} = {} after {SMOKE_STEPS} steps", c.metric, c.value).into()),
        None => Ok(()),
    }
}

/// The smoke run of `Case::smoke`: a few steps of `sim`.
pub fn smoke_steps<const D: usize>(mut sim: Simulation<D>) -> Result<(), Box<dyn Error>> {
    for _ in 0..SMOKE_STEPS {
        sim.step()?;
    }
    Ok(())
}
