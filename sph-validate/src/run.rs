//! `sph-validate run SCENE.json`: one scene from its file to the end time,
//! with particle snapshots for ParaView (`NAME.pvd` and its `.vtp` files),
//! the particle count of each kind as a CSV series, and a JSON summary of
//! the run (its cost and the parameters used), all in `OUT/NAME/` and each
//! file written atomically. A run that goes unstable stops with the step,
//! the particle and the quantity, and its summary says so. Snapshots are
//! taken at the start, every `output.snapshot_interval` and at the end
//! (also the end of a run that stopped, to show what went wrong).

use crate::progress::Progress;
use serde::{Deserialize, Serialize};
use sph_core::checkpoint::Checkpoint;
use sph_core::prelude::*;
use sph_io::{write_atomic, Scene, SnapshotSeries};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a run did and what it cost.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// The scene's name.
    pub name: String,
    /// `completed`, or why the run stopped.
    pub status: String,
    /// Steps taken since the start of the run (a resumed run counts on).
    pub steps: u64,
    /// Simulated time reached (s).
    pub time: f64,
    /// Particles at the start and at the end (all kinds but images).
    pub particles: (usize, usize),
    /// Wall-clock time of the stepping (s).
    pub wall_time_s: f64,
    /// Particles × steps (of this invocation) per second of wall time.
    pub particle_steps_per_second: f64,
    /// Snapshots written.
    pub snapshots: usize,
    /// The parameters used.
    pub parameters: Parameters<2>,
}

impl RunSummary {
    /// Whether the run reached its end time.
    pub fn completed(&self) -> bool {
        self.status == "completed"
    }
}

fn io_error(path: &Path, e: std::io::Error) -> String {
    format!("cannot write {}: {e}", path.display())
}

/// Particles of every kind but images.
fn particle_count(p: &Particles<2>) -> usize {
    p.len() - p.count(ParticleKind::Image)
}

/// The particle counts of each kind over time, rewritten whole (it is small).
struct CountSeries {
    path: PathBuf,
    rows: Vec<[f64; 5]>,
}

impl CountSeries {
    fn record(&mut self, p: &Particles<2>, time: f64) -> Result<(), String> {
        let kinds = [
            ParticleKind::Fluid,
            ParticleKind::Inflow,
            ParticleKind::Outflow,
            ParticleKind::Wall,
        ];
        let mut row = [time; 5];
        for (k, kind) in kinds.iter().enumerate() {
            row[k + 1] = p.count(*kind) as f64;
        }
        self.rows.push(row);
        let mut w = csv::Writer::from_writer(Vec::new());
        let header = ["time", "fluid", "inflow", "outflow", "wall"];
        w.write_record(header).map_err(|e| e.to_string())?;
        for r in &self.rows {
            w.write_record(r.iter().map(|v| v.to_string()))
                .map_err(|e| e.to_string())?;
        }
        let bytes = w.into_inner().map_err(|e| e.to_string())?;
        write_atomic(&self.path, &bytes).map_err(|e| io_error(&self.path, e))
    }
}

/// The snapshots and the count series of a run.
struct Outputs {
    snapshots: SnapshotSeries,
    counts: CountSeries,
    folder: PathBuf,
    written: usize,
}

impl Outputs {
    /// The outputs of `folder`, with the snapshots and count rows already written.
    fn new(folder: &Path, snapshots: Vec<(f64, String)>, counts: Vec<[f64; 5]>) -> Self {
        Self {
            written: snapshots.len(),
            snapshots: SnapshotSeries::resume(folder, "particles", snapshots),
            counts: CountSeries {
                path: folder.join("counts.csv"),
                rows: counts,
            },
            folder: folder.to_path_buf(),
        }
    }

    /// Writes a snapshot and a row of counts for the current state.
    fn write(&mut self, sim: &Simulation<2>) -> Result<(), String> {
        let p = sim.particles();
        self.snapshots
            .write(p, sim.time())
            .map_err(|e| io_error(&self.folder, e))?;
        self.written += 1;
        self.counts.record(p, sim.time())
    }

    /// The time of the last snapshot (−∞ before the first).
    fn last_time(&self) -> f64 {
        self.counts.rows.last().map_or(f64::NEG_INFINITY, |r| r[0])
    }
}

/// A run's checkpoint file: the simulation's state and where its outputs
/// stood, so that a resumed run goes on writing the same series.
#[derive(Serialize, Deserialize)]
struct RunCheckpoint {
    simulation: Checkpoint<2>,
    snapshots: Vec<(f64, String)>,
    counts: Vec<[f64; 5]>,
    next_snapshot: f64,
}

fn save(path: &Path, sim: &Simulation<2>, outputs: &Outputs, next_snapshot: f64) -> Result<(), String> {
    let state = RunCheckpoint {
        simulation: sim.checkpoint(),
        snapshots: outputs.snapshots.entries().to_vec(),
        counts: outputs.counts.rows.clone(),
        next_snapshot,
    };
    let bytes = serde_json::to_vec(&state).map_err(|e| e.to_string())?;
    write_atomic(path, &bytes).map_err(|e| io_error(path, e))
}

fn load(path: &Path) -> Result<RunCheckpoint, String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("no checkpoint to resume from at {}: {e}", path.display()))?;
    serde_json::from_slice(&bytes)
        .map_err(|e| format!("{} is not a checkpoint of a run: {e}", path.display()))
}

/// Runs the scene in `scene_path` with its outputs under `out` (or, with
/// `resume`, continues it from its last checkpoint there); returns the
/// summary (also written as `summary.json`), or why the scene could not
/// start.
///
/// A checkpoint (`checkpoint.json`) is written every
/// `output.checkpoint_interval` and at the end of a completed run, so that a
/// run can be stopped at any moment and resumed, or extended by raising its
/// end time; a run that goes unstable keeps its last good checkpoint.
pub fn run_scene(scene_path: &Path, out: &Path, resume: bool) -> Result<RunSummary, String> {
    let scene = Scene::read(scene_path).map_err(|e| e.to_string())?;
    let mut sim = scene.build().map_err(|e| e.to_string())?.simulation;
    let folder = out.join(&scene.name);
    let checkpoint_path = folder.join("checkpoint.json");
    let interval = scene.output.snapshot_interval;
    let mut outputs = Outputs::new(&folder, Vec::new(), Vec::new());
    let mut next_snapshot = interval.unwrap_or(f64::INFINITY);
    if resume {
        let saved = load(&checkpoint_path)?;
        sim.restore(saved.simulation).map_err(|e| e.to_string())?;
        outputs = Outputs::new(&folder, saved.snapshots, saved.counts);
        next_snapshot = saved.next_snapshot;
    } else if interval.is_some() {
        outputs.write(&sim)?;
    }
    let every = scene.output.checkpoint_interval.unwrap_or(f64::INFINITY);
    let mut next_checkpoint = sim.time() + every;
    let (start_count, start_step) = (particle_count(sim.particles()), sim.step_count());
    let mut progress = Progress::new(&scene.name);
    let started = Instant::now();
    let mut status = "completed".to_string();
    while sim.time() < scene.run.end_time {
        if let Err(e) = sim.step() {
            status = format!("stopped: {e}");
            break;
        }
        progress.update(
            sim.step_count(),
            sim.time(),
            scene.run.end_time,
            sim.particles().len(),
        );
        if sim.time() >= next_snapshot {
            next_snapshot += interval.unwrap_or(f64::INFINITY);
            outputs.write(&sim)?;
        }
        if sim.time() >= next_checkpoint {
            next_checkpoint += every;
            save(&checkpoint_path, &sim, &outputs, next_snapshot)?;
        }
    }
    progress.finish();
    let wall = started.elapsed().as_secs_f64();
    // The final state, if the last snapshot was taken before it.
    if interval.is_some() && outputs.last_time() < sim.time() {
        outputs.write(&sim)?;
    }
    if status == "completed" {
        save(&checkpoint_path, &sim, &outputs, next_snapshot)?;
    }
    let steps = sim.step_count();
    let end_count = particle_count(sim.particles());
    let summary = RunSummary {
        name: scene.name.clone(),
        status,
        steps,
        time: sim.time(),
        particles: (start_count, end_count),
        wall_time_s: wall,
        particle_steps_per_second: end_count as f64 * (steps - start_step) as f64 / wall.max(1e-9),
        snapshots: outputs.written,
        parameters: scene.parameters.clone(),
    };
    let path = folder.join("summary.json");
    let json = serde_json::to_vec_pretty(&summary).map_err(|e| e.to_string())?;
    write_atomic(&path, &json).map_err(|e| io_error(&path, e))?;
    Ok(summary)
}
