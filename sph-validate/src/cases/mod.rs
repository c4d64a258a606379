//! The validation and verification cases, and the time loop they share.

pub mod cylinder;
pub mod open_channel;
pub mod step;
pub mod taylor_green;

use crate::health::{Health, HealthState};
use crate::progress::Progress;
use crate::registry::{Check, Cost, Level, Outcome, SMOKE_STEPS};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sph_boundary::{ForceHistory, ForceSample};
use sph_core::checkpoint::Checkpoint;
use sph_core::prelude::*;
use sph_io::scene::BuiltScene;
use sph_io::{read_checkpoint, write_checkpoint, Scene};
use std::error::Error;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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

/// Where a case's run keeps its checkpoint, and how often it writes one.
///
/// A run of `all --level paper` lasts hours (the cylinder at D/Δx = 40
/// alone about 2.5 h on 2 cores): a case's run writes its whole state
/// every [`CHECKPOINT_EVERY`] of wall time and at its end, and `all
/// --resume` continues each case from its checkpoint, bit for bit the run
/// it would have been ([`run_monitored`]).
#[derive(Debug, Clone)]
pub struct Checkpoints {
    /// The checkpoint file.
    pub path: PathBuf,
    /// Wall time between two checkpoints.
    pub every: Duration,
}

/// The checkpoint file in a case's output folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";

/// Wall time between two checkpoints of a case's run: a run stopped at any
/// moment loses at most this much; writing one takes about a second at the
/// paper's resolutions.
pub const CHECKPOINT_EVERY: Duration = Duration::from_secs(600);

impl Checkpoints {
    /// The checkpoints of the case whose output folder is `out`.
    pub fn of_case(out: &Path) -> Self {
        Self {
            path: out.join(CHECKPOINT_FILE),
            every: CHECKPOINT_EVERY,
        }
    }
}

/// A case's run between two steps: the simulation, what its monitor, its
/// bodies' force histories and the case itself have gathered, and the run
/// it belongs to.
#[derive(Serialize, Deserialize)]
struct CaseCheckpoint<S> {
    /// The scene and end time it was written for (a resume into another
    /// is refused).
    scene: Scene,
    end: f64,
    simulation: Checkpoint<2>,
    forces: Vec<Vec<ForceSample<2>>>,
    health: HealthState,
    /// The case's own record (`run_monitored`'s `state`).
    case: S,
    /// Particles at the start of the run, and the wall time of its time
    /// loop so far (s), for its [`Cost`].
    particles: usize,
    wall_time_s: f64,
}

/// Steps the simulation `built` from `scene` until its time reaches `end`
/// (s) or a step fails, each step observed by a [`Health`] monitor and then
/// passed to `after_step` with the case's record `state`, with a progress
/// line headed `label`. A failed step ends the run without an error: it is
/// what a hard case reports.
///
/// With `checkpoints`, the run, the monitor, the force histories of
/// `built` and `state` are written there every `checkpoints.every` and at
/// the end of a run that reached it; where a checkpoint of the same scene
/// and end is already there, the run continues from it instead of from
/// `built`'s start (one of another scene is an error).
pub fn run_monitored<S: Serialize + DeserializeOwned>(
    scene: &Scene,
    built: BuiltScene,
    (end, label): (f64, &str),
    checkpoints: Option<&Checkpoints>,
    state: &mut S,
    mut after_step: impl FnMut(&Simulation<2>, &mut S) -> Result<(), String>,
) -> Result<Monitored, Box<dyn Error>> {
    let forces: Vec<ForceHistory<2>> = built.forces.iter().map(|(_, f)| f.clone()).collect();
    let mut health = Health::new(scene, &built.buffers, &built.simulation, end);
    let mut sim = built.simulation;
    let mut particles = sim.particles().len();
    let mut spent = 0.0;
    if let Some(path) = checkpoints.map(|c| &c.path).filter(|p| p.exists()) {
        let saved: CaseCheckpoint<S> = read_checkpoint(path)?;
        if saved.scene != *scene || saved.end != end || saved.forces.len() != forces.len() {
            return Err(format!(
                "{} was written by a run of another scene or end time than {label}'s: remove it to start afresh",
                path.display()
            )
            .into());
        }
        sim.restore(saved.simulation)?;
        for (history, samples) in forces.iter().zip(saved.forces) {
            *history.lock().expect("force history") = samples;
        }
        health.restore(saved.health);
        *state = saved.case;
        (particles, spent) = (saved.particles, saved.wall_time_s);
        eprintln!(
            "{label}: resumed from {} at step {}, t = {:.6} s",
            path.display(),
            sim.step_count(),
            sim.time()
        );
    }
    let save = |sim: &Simulation<2>, health: &Health, state: &S, wall_time_s: f64| match checkpoints {
        None => Ok(()),
        Some(c) => write_case_checkpoint(
            &c.path,
            &CaseCheckpoint {
                scene: scene.clone(),
                end,
                simulation: sim.checkpoint(),
                forces: forces
                    .iter()
                    .map(|f| f.lock().expect("force history").clone())
                    .collect(),
                health: health.state(),
                case: state,
                particles,
                wall_time_s,
            },
        ),
    };
    let mut progress = Progress::resumed(label, sim.step_count(), sim.time());
    let start = Instant::now();
    let mut saved_at = Instant::now();
    let mut stopped = None;
    while sim.time() < end {
        if let Err(e) = sim.step() {
            stopped = Some(e);
            break;
        }
        health.observe(&sim);
        after_step(&sim, state)?;
        progress.update(sim.step_count(), sim.time(), end, sim.particles().len());
        if checkpoints.is_some_and(|c| saved_at.elapsed() >= c.every) {
            save(&sim, &health, state, spent + start.elapsed().as_secs_f64())?;
            saved_at = Instant::now();
        }
    }
    progress.finish();
    let wall = spent + start.elapsed().as_secs_f64();
    if stopped.is_none() {
        save(&sim, &health, state, wall)?;
    }
    let cost = Cost::new(particles, sim.step_count(), wall);
    Ok(Monitored {
        sim,
        health,
        cost,
        end,
        stopped,
    })
}

/// Writes `checkpoint` to `path` (atomically), creating its folder.
fn write_case_checkpoint<S: Serialize>(
    path: &Path,
    checkpoint: &CaseCheckpoint<&S>,
) -> Result<(), Box<dyn Error>> {
    if let Some(folder) = path.parent() {
        std::fs::create_dir_all(folder)?;
    }
    write_checkpoint(path, checkpoint).map_err(|e| format!("cannot write {}: {e}", path.display()).into())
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
pub fn smoke_steps(mut sim: Simulation<2>) -> Result<(), Box<dyn Error>> {
    for _ in 0..SMOKE_STEPS {
        sim.step()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::cylinder::CASE as CYLINDER;

    /// Steps after which the test's runs stop: the interrupted run after
    /// the first, the others after the second.
    const STOPS: [u64; 2] = [6, 12];

    /// Step, time and a hash of the bits of every position and density.
    type Digest = (u64, u64, u64);

    /// The digest of a step: two runs agree only if they agree bit for bit.
    fn digest(sim: &Simulation<2>) -> Digest {
        let p = sim.particles();
        let bits = (0..p.len()).fold(0u64, |h, i| {
            let x = p.position[i];
            [x.x, x.y, p.density[i]].iter().fold(h, |h, v| {
                h.rotate_left(7) ^ v.to_bits().wrapping_mul(0x9e37_79b9_7f4a_7c15)
            })
        });
        (sim.step_count(), sim.time().to_bits(), bits)
    }

    /// Runs the cylinder at D/Δx = 8 until step `stop` (the case's record
    /// being the digest of every step) with `checkpoints`; returns the
    /// record, the force history and whether the run ended with the stop.
    fn run_until(
        scene: &Scene,
        stop: u64,
        checkpoints: Option<&Checkpoints>,
    ) -> (Vec<Digest>, Vec<ForceSample<2>>, Result<(), String>) {
        let built = scene.build().expect("the scene builds");
        let forces = built.forces[0].1.clone();
        let mut record = Vec::new();
        let span = (scene.run.end_time, "resume test");
        let ended = run_monitored(scene, built, span, checkpoints, &mut record, |sim, record| {
            record.push(digest(sim));
            if sim.step_count() == stop {
                return Err(format!("stopped at step {stop}"));
            }
            Ok(())
        });
        let forces = forces.lock().expect("force history").clone();
        (record, forces, ended.map(|_| ()).map_err(|e| e.to_string()))
    }

    #[test]
    fn a_run_resumed_from_its_checkpoint_is_the_run_it_would_have_been() {
        let scene = CYLINDER.scene(8, 10.0).expect("the cylinder scene");
        let folder = std::env::temp_dir().join(format!("sph-resume-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&folder);
        let checkpoints = Checkpoints {
            path: folder.join(CHECKPOINT_FILE),
            every: Duration::ZERO,
        };
        let (straight, straight_forces, _) = run_until(&scene, STOPS[1], None);
        // Interrupted after STOPS[0]: its checkpoint is the step before.
        let (first, _, ended) = run_until(&scene, STOPS[0], Some(&checkpoints));
        assert_eq!(ended, Err(format!("stopped at step {}", STOPS[0])));
        assert_eq!(first[..], straight[..STOPS[0] as usize]);
        let (resumed, resumed_forces, _) = run_until(&scene, STOPS[1], Some(&checkpoints));
        assert_eq!(resumed.len(), straight.len());
        assert_eq!(resumed, straight);
        assert!(!straight_forces.is_empty());
        assert_eq!(resumed_forces, straight_forces);
        // A checkpoint of another scene is refused, not resumed from.
        let other = CYLINDER.scene(8, 11.0).expect("the cylinder scene");
        let (_, _, refused) = run_until(&other, STOPS[1], Some(&checkpoints));
        let message = refused.expect_err("another scene's checkpoint");
        assert!(message.contains("another scene"), "{message}");
        std::fs::remove_dir_all(&folder).expect("the test's folder");
    }
}
