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
use sph_boundary::{BufferLog, BufferSample, ForceHistory, ForceSample};
use sph_core::checkpoint::Checkpoint;
use sph_core::interpolation::{interpolate, Sample};
use sph_core::prelude::*;
use sph_io::scene::BuiltScene;
use sph_io::{read_checkpoint, write_atomic, write_checkpoint, Scene, SnapshotSeries};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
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

/// A CSV series, rewritten whole (atomically) at every output.
struct Series {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Series {
    fn write(&self) -> Result<(), String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.header).map_err(|e| e.to_string())?;
        for r in &self.rows {
            w.write_record(r.iter().map(|v| v.to_string()))
                .map_err(|e| e.to_string())?;
        }
        let bytes = w.into_inner().map_err(|e| e.to_string())?;
        write_atomic(&self.path, &bytes).map_err(|e| io_error(&self.path, e))
    }
}

const COUNT_HEADER: &[&str] = &["time", "fluid", "inflow", "outflow", "wall", "fluid_mass"];
const FORCE_HEADER: &[&str] = &["time", "pressure_x", "pressure_y", "viscous_x", "viscous_y"];
const BUFFER_HEADER: &[&str] = &[
    "time",
    "buffer_particles",
    "mass_flux",
    "created",
    "filled",
    "deleted",
    "skipped",
    "crowded",
    "to_fluid",
    "from_fluid",
    "mass_created",
    "mass_deleted",
    "mass_to_fluid",
    "mass_from_fluid",
];

/// The particle count of each kind and the fluid mass.
fn count_row(p: &Particles<2>, time: f64) -> Vec<f64> {
    let mut row = vec![time];
    for kind in [
        ParticleKind::Fluid,
        ParticleKind::Inflow,
        ParticleKind::Outflow,
        ParticleKind::Wall,
    ] {
        row.push(p.count(kind) as f64);
    }
    row.push(crate::metrics::fluid_mass(p));
    row
}

fn force_row(f: &ForceSample<2>) -> Vec<f64> {
    vec![f.time, f.pressure.x, f.pressure.y, f.viscous.x, f.viscous.y]
}

fn buffer_row(b: &BufferSample) -> Vec<f64> {
    let t = &b.totals;
    vec![
        b.time,
        b.buffer_particles as f64,
        b.mass_flux,
        t.created as f64,
        t.filled as f64,
        t.deleted as f64,
        t.skipped as f64,
        t.crowded as f64,
        t.to_fluid as f64,
        t.from_fluid as f64,
        t.mass_created,
        t.mass_deleted,
        t.mass_to_fluid,
        t.mass_from_fluid,
    ]
}

/// Moves what `log` recorded since the last call into rows.
fn drain<T>(log: &Arc<Mutex<Vec<T>>>, row: impl Fn(&T) -> Vec<f64>) -> Vec<Vec<f64>> {
    let taken = std::mem::take(&mut *log.lock().expect("series lock"));
    taken.iter().map(row).collect()
}

/// The snapshots and the CSV series of a run: the counts, the force on
/// each recorded wall, the bookkeeping of each open boundary, the probes
/// (if any), then each profile.
struct Outputs {
    snapshots: SnapshotSeries,
    series: Vec<Series>,
    forces: Vec<ForceHistory<2>>,
    buffers: Vec<BufferLog>,
    probes: Vec<Vector<2>>,
    profiles: Vec<Vec<Vector<2>>>,
    folder: PathBuf,
    written: usize,
}

fn header(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// The velocity and pressure of `sim`'s flow at `points`, by the
/// kernel-weighted linear fit of `sph_core::interpolation` with the run's
/// own kernel; NaN where no particle is near.
pub fn samples(sim: &Simulation<2>, points: &[Vector<2>]) -> Result<Vec<Sample<2>>, String> {
    let prm = sim.parameters();
    interpolate(
        sim.particles(),
        points,
        prm.kernel,
        prm.smoothing_length(),
        sim.periodicity(),
    )
    .map_err(|e| format!("cannot sample the flow: {e}"))
}

impl Outputs {
    /// The outputs of `built` in `folder`, with the snapshots and series
    /// rows already written (empty for a new run).
    fn new(
        folder: &Path,
        scene: &Scene,
        built: &BuiltScene,
        snapshots: Vec<(f64, String)>,
        rows: Vec<Vec<Vec<f64>>>,
    ) -> Self {
        let mut rows = rows.into_iter();
        let mut next_rows = || rows.next().unwrap_or_default();
        let mut series = vec![Series {
            path: folder.join("counts.csv"),
            header: header(COUNT_HEADER),
            rows: next_rows(),
        }];
        for (name, _) in &built.forces {
            series.push(Series {
                path: folder.join(format!("force_{}.csv", name.replace(' ', "_"))),
                header: header(FORCE_HEADER),
                rows: next_rows(),
            });
        }
        for (name, _) in &built.buffers {
            series.push(Series {
                path: folder.join(format!("boundary_{}.csv", name.replace(' ', "_"))),
                header: header(BUFFER_HEADER),
                rows: next_rows(),
            });
        }
        let probes: Vec<Vector<2>> = scene
            .output
            .probes
            .iter()
            .map(|p| Vector::<2>::new(p[0], p[1]))
            .collect();
        if !probes.is_empty() {
            let mut names = vec!["time".to_string()];
            for k in 0..probes.len() {
                names.extend([format!("u_{k}"), format!("v_{k}"), format!("p_{k}")]);
            }
            series.push(Series {
                path: folder.join("probes.csv"),
                header: names,
                rows: next_rows(),
            });
        }
        for profile in &scene.output.profiles {
            series.push(Series {
                path: folder.join(format!("profile_{}.csv", profile.name)),
                header: header(&["time", "s", "x", "y", "u", "v", "p"]),
                rows: next_rows(),
            });
        }
        Self {
            written: snapshots.len(),
            snapshots: SnapshotSeries::resume(folder, "particles", snapshots),
            series,
            forces: built.forces.iter().map(|(_, f)| f.clone()).collect(),
            buffers: built.buffers.iter().map(|(_, b)| b.clone()).collect(),
            probes,
            profiles: scene.output.profiles.iter().map(|p| p.positions()).collect(),
            folder: folder.to_path_buf(),
        }
    }

    /// Writes a snapshot and every series up to the current state.
    fn write(&mut self, sim: &Simulation<2>) -> Result<(), String> {
        let p = sim.particles();
        self.snapshots
            .write(p, sim.time())
            .map_err(|e| io_error(&self.folder, e))?;
        self.written += 1;
        self.series[0].rows.push(count_row(p, sim.time()));
        let forces = self.forces.iter().map(|f| drain(f, force_row));
        let buffers = self.buffers.iter().map(|b| drain(b, buffer_row));
        let mut next = 1;
        for rows in forces.chain(buffers).collect::<Vec<_>>() {
            self.series[next].rows.extend(rows);
            next += 1;
        }
        let t = sim.time();
        if !self.probes.is_empty() {
            let mut row = vec![t];
            for s in samples(sim, &self.probes)? {
                row.extend([s.velocity.x, s.velocity.y, s.pressure]);
            }
            self.series[next].rows.push(row);
            next += 1;
        }
        for points in &self.profiles {
            let first = points[0];
            for (x, s) in points.iter().zip(samples(sim, points)?) {
                let along = (x - first).norm();
                self.series[next]
                    .rows
                    .push(vec![t, along, x.x, x.y, s.velocity.x, s.velocity.y, s.pressure]);
            }
            next += 1;
        }
        self.series.iter().try_for_each(Series::write)
    }

    /// The time of the last snapshot (−∞ before the first).
    fn last_time(&self) -> f64 {
        self.series[0].rows.last().map_or(f64::NEG_INFINITY, |r| r[0])
    }

    /// Every series' rows, for a checkpoint.
    fn rows(&self) -> Vec<Vec<Vec<f64>>> {
        self.series.iter().map(|s| s.rows.clone()).collect()
    }
}

/// A run's checkpoint file: the simulation's state and where its outputs
/// stood, so that a resumed run goes on writing the same series.
#[derive(Serialize, Deserialize)]
struct RunCheckpoint {
    simulation: Checkpoint<2>,
    snapshots: Vec<(f64, String)>,
    series: Vec<Vec<Vec<f64>>>,
    next_snapshot: f64,
}

fn save(path: &Path, sim: &Simulation<2>, outputs: &Outputs, next_snapshot: f64) -> Result<(), String> {
    let state = RunCheckpoint {
        simulation: sim.checkpoint(),
        snapshots: outputs.snapshots.entries().to_vec(),
        series: outputs.rows(),
        next_snapshot,
    };
    write_checkpoint(path, &state).map_err(|e| io_error(path, e))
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
    let mut scene = Scene::read(scene_path).map_err(|e| e.to_string())?;
    if resume {
        // The checkpoint holds the packed positions.
        scene.packing = None;
    }
    let mut built = scene.build().map_err(|e| e.to_string())?;
    if let Some(last) = built.packing.last() {
        eprintln!(
            "{}: fluid packed by {} shifts, the last at most {} Δx",
            scene.name,
            built.packing.len(),
            crate::report::number(*last)
        );
    }
    let folder = out.join(&scene.name);
    let checkpoint_path = folder.join("checkpoint.json");
    let interval = scene.output.snapshot_interval;
    let mut outputs = Outputs::new(&folder, &scene, &built, Vec::new(), Vec::new());
    let mut next_snapshot = interval.unwrap_or(f64::INFINITY);
    if resume {
        let saved: RunCheckpoint = read_checkpoint(&checkpoint_path)?;
        built
            .simulation
            .restore(saved.simulation)
            .map_err(|e| e.to_string())?;
        outputs = Outputs::new(&folder, &scene, &built, saved.snapshots, saved.series);
        next_snapshot = saved.next_snapshot;
    }
    let mut sim = built.simulation;
    let every_steps = scene.output.snapshot_every_steps;
    let snapshots_wanted = interval.is_some() || every_steps.is_some();
    if !resume && snapshots_wanted {
        outputs.write(&sim)?;
    }
    let every = scene.output.checkpoint_interval.unwrap_or(f64::INFINITY);
    let mut next_checkpoint = sim.time() + every;
    let (start_count, start_step) = (particle_count(sim.particles()), sim.step_count());
    let mut progress = Progress::resumed(&scene.name, start_step, sim.time());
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
        let by_step = every_steps.is_some_and(|n| sim.step_count() % n == 0);
        if sim.time() >= next_snapshot || by_step {
            while next_snapshot <= sim.time() {
                next_snapshot += interval.unwrap_or(f64::INFINITY);
            }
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
    if snapshots_wanted && outputs.last_time() < sim.time() {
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
