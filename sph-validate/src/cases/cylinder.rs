//! Case 2 of the paper (§4.2, DESIGN.md §5): flow past a circular cylinder
//! at Re = UD/ν = 200 in the confined channel [0, 15D] × [0, 8D] with
//! free-slip walls, the inflow ramped to U over D/U, the outflow open.
//!
//! Metrics: C_D(t) and C_L(t) = 2F/(ρU²D) (pressure and viscous force on
//! the cylinder, Marrone et al. 2013), and over the periodic state the mean
//! C_D, the C_L amplitude and the Strouhal number, against the grid
//! solution (OpenFOAM, mesh M2; reference-data). The grid run's shedding
//! was triggered by a spin pulse, so only the periodic state is compared.
//!
//! Decision (the quick level): the shedding is reached only at D/Δx ≥ 15
//! and after t U/D ≈ 35 (below), 10–25 min on 2 cores, more than the quick
//! level's budget leaves; the quick level therefore compares the start-up
//! instead, the mean C_D over t U/D ∈ [5, 10] while the wake grows
//! attached and symmetric, with the grid history's mean over the same
//! interval (its spin pulse at t U/D = 2–3 moves its lift, not yet its
//! drag: its C_L stays below 0.1 until t U/D = 8). The paper level compares
//! the shedding (`QUICK`, `PAPER`).
//!
//! Measured at D/Δx = 12 and 15 (`sph-validate run` on the scene to
//! t U/D = 55, one thread each, the build before the trimmed stencil of
//! `sph_core::neighbours`; statistics by `metrics::shedding` from
//! t U/D = 30 on `force_wall_2.csv`): D/Δx = 12 (20 506 particles,
//! 8 801 steps) does not shed periodically: mean C_D 1.035 (−30.7 %
//! against the grid's 1.493), C_L amplitude 0.39 (−51 %), and upward C_L
//! crossings at irregular intervals (0.2–2.8 D/U apart, "St" 0.67).
//! D/Δx = 15 (30 410 particles, 11 000 steps) sheds, irregularly: mean C_D
//! 1.347 (−9.8 %), C_L amplitude 0.676 (−14.7 %), St 0.257 (+23 %) over six
//! periods in t U/D ∈ [30.7, 54.1] (crossings 30.7, 35.6, 38.3, 40.0, 44.8,
//! 49.3, 54.1); its fluid count 30 410 → 30 439.
//!
//! The paper level (D/Δx = 40 to t U/D = 60, 32 001 steps of 203 629
//! particles, 10 340 s on 2 threads, 2026-12-22; run in two parts from its
//! checkpoint) sheds from t U/D ≈ 25 without a trigger. Over its five whole
//! periods t U/D ∈ [34.9, 58.6]: mean C_D 1.4931 (+0.02 % against the
//! grid's 1.4929), C_L amplitude 0.766 by its fundamental (−3.4 %; (max −
//! min)/2 of the smoothed C_L 0.959, +20.8 %, is the pressure noise on the
//! peaks: `metrics::fundamental_amplitude`), St 0.2115 (+1.2 %); the paper's
//! own 1.46 and ±0.73. The shedding still grows through the window's first
//! two periods: period by period the fundamental is 0.630, 0.753, 0.800,
//! 0.816, 0.833 and the mean C_D 1.448, 1.485, 1.505, 1.514, 1.513, so the
//! last three read +1 to +5 % and +0.8 to +1.4 %. Healthy throughout: max
//! |ρ − ρ0|/ρ0 0.49 % (step 533, beside the cylinder), no particle in a
//! solid, the mass balance closed to 1.5e-13; fluid 190 696 → 191 073
//! particles (+0.20 %).
//!
//! The fluid
//! takes the inflow's ramp as a start acceleration (`StartAcceleration`);
//! without it the ramp rang the channel's plane acoustic mode (C_D between
//! −1.5 and 3.8 through tU/D = 3, the mean pressure up to 7 p∞).
//!
//! Measured, C_D averaged over tU/D ∈ [k, k + 1] before the wake sheds,
//! against the grid's average over the same interval:
//!
//! | tU/D | 2–3 | 3–4 | 4–5 | 5–6 | 6–7 | 7–8 | 8–9 | 9–10 |
//! |---|---|---|---|---|---|---|---|---|
//! | D/Δx = 10 | 0.93 | 0.92 | 0.88 | 0.89 | 0.83 | 0.83 | 0.84 | 0.89 |
//! | D/Δx = 20 | 1.52 | 1.40 | 1.35 | 1.29 | 1.25 | 1.22 | 1.18 | 1.24 |
//! | grid (M2) | 1.43 | 1.33 | 1.27 | 1.23 | 1.20 | 1.18 | 1.17 | 1.16 |
//!
//! D/Δx = 20 (52 509 particles; measured before the buffers' difference
//! form below) is 1–7 % above the grid from tU/D = 2 on,
//! at 10 min per 10 D/U on 2 cores; the quick resolution D/Δx = 10 (14 307
//! particles) is 23–31 % below it.
//!
//! Before the buffers took the difference form of the pressure term under
//! a background pressure (`sph_core::momentum`), the forces after
//! tU/D ≈ 10 were the channel's transverse acoustic modes, not shedding:
//! at D/Δx = 10, C_L at St = 1.1–1.2 (the first mode, c0/(2·8D) in units
//! of U/D) grew to ±5 by tU/D = 30 (C_L "amplitude" 5.5, "St" 1.17 over the
//! window); at D/Δx = 20 it grew from tU/D = 9 and the run stopped at
//! tU/D = 12.3, an outflow particle beside the top wall at the far end
//! compressed by 10 %. With the difference form, D/Δx = 10 completes to
//! tU/D = 40 (5334 steps, 12 min on one core beside other jobs) with mean
//! C_D 0.81, C_L amplitude 0.37 and St 0.63 over tU/D ∈ [20.8, 39.9]: the
//! transverse mode no longer grows (C_L standard deviation 0.22–0.25), and
//! the lift has St 0.08–0.2 content under noise at St 2–6, not yet a clean
//! shedding. D/Δx = 20 with it runs to tU/D = 20 (5334 steps, 29 min on
//! 2 cores beside other jobs) with C_D over tU/D ∈ [10, 15] 1.15–1.18
//! against the grid's 1.14–1.18 and C_L noise of standard deviation
//! 0.12–0.22, no growing mode; its drag rises from tU/D ≈ 18 (1.21–1.30
//! by 20), later than the grid's, whose shedding a spin pulse set off.
//!
//! D/Δx = 20 run on to tU/D = 55 (`sph-validate run` on the scene at
//! Δx = D/20, one thread, 14 700 steps, about 2 h 10 min beside other jobs)
//! sheds without a trigger: C_D over tU/D ∈ [20, 25] … [50, 55] = 1.379,
//! 1.433, 1.474, 1.519, 1.531, 1.533, 1.535, and with this case's statistics
//! (the definitions of `metrics::shedding`, smoothing 0.25 D/U, applied to
//! the run's `force_wall_2.csv`) over the four periods
//! tU/D ∈ [35.9, 54.9]: mean C_D 1.531, C_L amplitude 0.864, St 0.210,
//! against the grid's 1.493, 0.793, 0.209 (+2.5 %, +8.9 %, +0.5 %: within
//! the paper-level tolerances 5 %, 10 %, 5 %, at half the paper's resolution);
//! the fluid mass changed by +0.15 % (47 668 → 47 739 particles). With the
//! build of 2026-12-17 that run costs 20–25 min on 2 cores (14 700 steps of
//! 54 000 particles at the bench's 1.52–1.90 µs per particle-step on
//! 2 threads, `bench --scenes cylinder20`), four to five times the 5 min
//! that the other cases leave of the quick level's 15: hence the quick
//! level's start-up protocol.
//!
//! The other reading of the paper's "Quintic" kernel, Wendland C2 at
//! h = 1.5Δx (R = 3Δx, about 28 neighbours against the spline's 64), would
//! be 2.4 times cheaper per particle-step (`bench --scenes cylinder20`,
//! 1 thread: 1.76 µs against 4.28 µs), but it does not hold on this scene
//! (`sph-validate run` with only the kernel changed): the channel's first
//! transverse acoustic mode (St 1.2, c0/(2·8D) in units of U/D) grows in
//! C_L from tU/D ≈ 10 at D/Δx = 10, 15 and 20 (spectral amplitude 0.04 over
//! tU/D ∈ [10, 15] at D/Δx = 15 and 20, 0.1 by [15, 20] at 10 and 15), and
//! a particle's density leaves the 10 % bound at tU/D = 21.3 (D/Δx = 10,
//! step 2846) and 34.2 (D/Δx = 15, step 6840), the shedding (St 0.2)
//! growing beside the mode. The spline's wider support damps the mode;
//! the scene keeps it.

use crate::cases::{graded, run_monitored, smoke_steps, write_csv, Checkpoints, Monitored};
use crate::figures::{flow_snapshot, line_chart, Axes, Series};
use crate::metrics::{self, interval_mean, shedding};
use crate::registry::{Case, Check, Cost, Level, Outcome};
use crate::sweep::{Numerics, Sweep};
use plotters::prelude::SeriesLabelPosition;
use reference_data::{cylinder_history, cylinder_statistics, quoted, CylinderMesh};
use sph_core::prelude::*;
use sph_io::Scene;
use std::error::Error;
use std::path::Path;

/// Cylinder diameter D (m) of the scene.
const DIAMETER: f64 = 0.1;
/// Inflow speed U (m/s) of the scene.
const SPEED: f64 = 1.0;

/// What a level runs and must meet.
#[derive(Debug, Clone, Copy)]
struct Settings {
    /// D/Δx.
    across: usize,
    /// End of the run, t U/D.
    end: f64,
    /// What the run is compared with.
    protocol: Protocol,
}

/// What a level compares with the grid solution (mesh M2).
#[derive(Debug, Clone, Copy)]
enum Protocol {
    /// The start-up: the mean C_D over t U/D ∈ `window`, while the wake
    /// grows attached and symmetric, against the grid history's mean over
    /// the same interval, within the relative tolerance `drag`.
    StartUp { window: (f64, f64), drag: f64 },
    /// The periodic state from t U/D = `from`: mean C_D, C_L amplitude and
    /// St against the grid's statistics, within these relative tolerances.
    Shedding {
        from: f64,
        drag: f64,
        lift: f64,
        strouhal: f64,
    },
}

/// Start (t U/D) of the paper level's shedding statistics, and the sweep's:
/// the grid's C_L peaks are within 6 % of their final 0.793 from there
/// (0.751 over t U/D ∈ [30, 31]).
pub(crate) const SHEDDING_FROM: f64 = 30.0;

/// Smoothing width (D/U) of the shedding statistics (`metrics::shedding`).
pub(crate) const SMOOTHING: f64 = 0.25;

/// The cylinder case.
pub struct Cylinder;

/// The instance in the registry.
pub static CASE: Cylinder = Cylinder;

/// The quick level: the start-up drag at D/Δx = 15, the coarsest
/// resolution whose start-up and shedding approach the grid's (module doc),
/// 2001 steps of 31 600 particles, 150–250 s on 2 cores.
///
/// Measured, mean C_D over t U/D ∈ [5, 10] against the grid's 1.186, with
/// the fluid packed before the start (the scene's `packing`; 2026-12-21):
/// D/Δx = 12 1.013 (−14.6 %; `sph-validate run`, `force_wall_2.csv`), 15
/// 1.180 (−0.51 %; the gate's run, whose max |ρ − ρ0|/ρ0 fell from 1.31 %
/// at step 23 to 0.50 %; 1.179, −0.59 %, since each particle keeps its
/// density rate, 2026-12-22); D/Δx = 20 not re-run. Unpacked, with
/// the fluid starting at the background pressure (the scene's
/// description; 2026-12-17): D/Δx = 12 1.030 (−13.1 %), 15 1.195 (+0.75 %),
/// 20 1.244 (+4.9 %). Started at p = 0, 1 % rarefied against the
/// outflow's level (which the stability suite's health monitor found: max
/// |ρ − ρ0|/ρ0 1.2 % in the first 30 steps, 0.66 % now), they read 1.024
/// (−13.7 %), 1.170 (−1.3 %) and 1.236 (+4.2 %), and D/Δx = 40 (the
/// paper's, 204 000 particles, one thread, on its way to the paper level's
/// t U/D = 60) 1.1835 (−0.2 %); D/Δx = 10 about 0.85 (−28 %, an earlier
/// build). The window ends at t U/D = 10
/// because the grid's drag rises from t U/D ≈ 12 as its triggered shedding
/// sets in (its mean over [15, 20] is 1.340), which the untriggered SPH
/// wake does not yet do: over [10, 15] D/Δx = 15 read −3.5 %, over
/// [15, 20] −12.3 % (from p = 0). The tolerance, 5 %, is the paper level's
/// for the shedding's mean C_D: the convergence is not monotone (−13.1,
/// +0.75, +4.9 % at 12, 15, 20 unpacked), so the margin over the error at 15 is
/// the spread of the two finest resolutions, not a fifth of the error as
/// for the steps; a change of the solver as large as the step from 12 to
/// 15 (14 %) fails it.
const QUICK: Settings = Settings {
    across: 15,
    end: 10.0,
    protocol: Protocol::StartUp {
        window: (5.0, 10.0),
        drag: 0.05,
    },
};

/// The coarse level: the quick level's start-up at D/Δx = 8 (its 15
/// halved, rounded up), its checks reported.
const COARSE: Settings = Settings { across: 8, ..QUICK };

/// What `level` runs and must meet.
fn settings(level: Level) -> Settings {
    match level {
        Level::Quick => QUICK,
        Level::Paper => PAPER,
        Level::Coarse => COARSE,
    }
}

/// The paper level: the shedding at the paper's resolution, within the
/// paper-level tolerances of DESIGN.md §5.
const PAPER: Settings = Settings {
    across: 40,
    end: 60.0,
    protocol: Protocol::Shedding {
        from: SHEDDING_FROM,
        drag: 0.05,
        lift: 0.10,
        strouhal: 0.05,
    },
};

impl Cylinder {
    /// The scene at D/Δx = `across`, run to t U/D = `end`.
    pub fn scene(&self, across: usize, end: f64) -> Result<Scene, Box<dyn Error>> {
        let text = include_str!("../../../scenes/cylinder_re200.json");
        scaled(Scene::from_json(text, "cylinder_re200.json")?, across, end)
    }
}

/// A scene of the cylinder's channel at D/Δx = `across`, run to t U/D = `end`.
pub(crate) fn scaled(scene: Scene, across: usize, end: f64) -> Result<Scene, Box<dyn Error>> {
    let mut scene = scene.with_particle_spacing(DIAMETER / across as f64);
    scene.run.end_time = end * DIAMETER / SPEED;
    Ok(scene)
}

impl Case for Cylinder {
    fn name(&self) -> &'static str {
        "cylinder-re200"
    }

    fn description(&self) -> &'static str {
        "Flow past a cylinder, Re = 200 (§4.2): the start-up C_D (quick level); mean C_D, C_L amplitude and St of the shedding (paper level), against the grid solution"
    }

    fn run(&self, level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let lv = settings(level);
        let scene = self.scene(lv.across, lv.end)?;
        let label = format!("{} D/Δx = {}", self.name(), lv.across);
        let Forces { t, cd, cl, run } = simulate(&scene, &label, Some(&Checkpoints::of_case(out)))?;
        if let Some(stopped) = run.coarse_stop(level, out)? {
            return Ok(stopped);
        }
        let run = run.completed()?;
        std::fs::create_dir_all(out)?;
        let rows = (0..t.len()).map(|k| (t[k], cd[k], cl[k]));
        write_csv(&out.join("forces.csv"), &["t_star", "C_D", "C_L"], rows)?;
        let mut figures = figures(out, &run.sim, &t, &cd, &cl)?;
        figures.push(run.health.write(out)?);
        let checks = match lv.protocol {
            Protocol::StartUp { window, drag } => start_up_checks(&t, &cd, window, drag)?,
            Protocol::Shedding {
                from,
                drag,
                lift,
                strouhal,
            } => shedding_checks(&shedding(&t, &cd, &cl, from, SMOOTHING)?, [drag, lift, strouhal]),
        };
        Ok(Outcome {
            checks: graded(level, checks, &run),
            cost: run.cost,
            figures,
        })
    }

    fn smoke(&self, level: Level) -> Result<(), Box<dyn Error>> {
        let lv = settings(level);
        smoke_steps(self.scene(lv.across, lv.end)?.build()?.simulation)
    }
}

/// Where the grid solution comes from, for the checks.
const GRID: &str = "OpenFOAM, mesh M2 (reference-data)";

/// The start-up check: mean C_D over `window` (t U/D) against the grid
/// history's mean over the same interval.
fn start_up_checks(t: &[f64], cd: &[f64], window: (f64, f64), tolerance: f64) -> Result<Vec<Check>, String> {
    let (from, to) = window;
    let reference = cylinder_history(CylinderMesh::M2);
    let (grid_t, grid_cd): (Vec<f64>, Vec<f64>) = reference.iter().map(|r| (r.t_star, r.drag)).unzip();
    let grid = interval_mean(&grid_t, &grid_cd, from, to)
        .ok_or("the grid history has no samples in the start-up window")?;
    let drag = interval_mean(t, cd, from, to)
        .ok_or_else(|| format!("the run has no force samples in t U/D ∈ [{from}, {to}]"))?;
    Ok(vec![
        Check::new(
            &format!("mean C_D / reference − 1, tU/D ∈ [{from}, {to}] (start-up)"),
            drag / grid - 1.0,
            0.0,
            tolerance,
            GRID,
        ),
        Check::reported(&format!("mean C_D, tU/D ∈ [{from}, {to}]"), drag, grid, GRID),
    ])
}

/// The shedding checks: mean C_D, C_L amplitude and St relative to the
/// grid's statistics within `tolerances` (in that order), and the values
/// beside the paper's own, reported.
fn shedding_checks(s: &metrics::Shedding, tolerances: [f64; 3]) -> Vec<Check> {
    let window = format!(
        "tU/D ∈ [{:.1}, {:.1}], {} periods",
        s.window.0, s.window.1, s.periods
    );
    let metrics = ["mean C_D", "C_L amplitude (its fundamental's)", "St"];
    let mut checks: Vec<Check> = relative_shedding_errors(s)
        .iter()
        .zip(metrics)
        .zip(tolerances)
        .map(|((&error, metric), tolerance)| {
            Check::new(
                &format!("{metric} / reference − 1, {window}"),
                error,
                0.0,
                tolerance,
                GRID,
            )
        })
        .collect();
    checks.extend([
        Check::reported("mean C_D", s.drag_mean, quoted::PAPER_CYLINDER_DRAG, "the paper"),
        Check::reported(
            "C_L amplitude (its fundamental's)",
            s.lift_fundamental,
            quoted::PAPER_CYLINDER_LIFT_AMPLITUDE,
            "the paper",
        ),
        Check::reported(
            "C_L amplitude, (max − min)/2 of C_L smoothed over 0.25 D/U",
            s.lift_amplitude,
            cylinder_statistics(CylinderMesh::M2).lift_amplitude,
            GRID,
        ),
        Check::reported(
            "St",
            s.frequency,
            cylinder_statistics(CylinderMesh::M2).strouhal,
            GRID,
        ),
    ]);
    checks
}

/// What a run of the scene leaves: the force coefficients over t U/D, and
/// the run (its cost, health and final state, or where it stopped).
pub(crate) struct Forces {
    /// t U/D of each sample.
    pub t: Vec<f64>,
    /// C_D of each sample.
    pub cd: Vec<f64>,
    /// C_L of each sample.
    pub cl: Vec<f64>,
    /// The run.
    pub run: Monitored,
}

/// Runs `scene` to its end (or a failed step), watched by a [`crate::health::Health`]
/// monitor, and reads C_D(t) and C_L(t) = 2F/(ρU²D) off the force history
/// of its cylinder.
pub(crate) fn simulate(
    scene: &Scene,
    label: &str,
    checkpoints: Option<&Checkpoints>,
) -> Result<Forces, Box<dyn Error>> {
    let density = scene.parameters.reference_density;
    let built = scene.build()?;
    let history = built
        .forces
        .first()
        .ok_or("the cylinder scene records the force on its cylinder")?
        .1
        .clone();
    let end = scene.run.end_time;
    let run = run_monitored(scene, built, (end, label), checkpoints, &mut (), |_, _| Ok(()))?;
    let samples = history.lock().expect("force history").clone();
    let (mut t, mut cd, mut cl) = (Vec::new(), Vec::new(), Vec::new());
    for s in &samples {
        let c = s.coefficients(density, SPEED, DIAMETER);
        t.push(s.time * SPEED / DIAMETER);
        cd.push(c.x);
        cl.push(c.y);
    }
    Ok(Forces { t, cd, cl, run })
}

impl Sweep for Cylinder {
    fn resolution_unit(&self) -> &'static str {
        "particles across the diameter"
    }

    /// D/Δx = 10, 15 and 20: 20 is the coarsest that sheds as the grid does
    /// (module doc), 20–25 min on 2 cores with the quintic spline and the
    /// leapfrog to t U/D = 55; the paper's 40 costs eight times that.
    fn default_resolutions(&self) -> Vec<usize> {
        vec![10, 15, 20]
    }

    fn error_metric(&self) -> &'static str {
        "largest relative error of mean C_D, C_L amplitude and St (t U/D ≥ 30, to 60)"
    }

    /// The paper level's run (to t U/D = 60, statistics from 30) at D/Δx =
    /// `resolution`; a run that does not shed periodically is a failure of
    /// the sweep's row, not an error of 100 %.
    fn measure(&self, resolution: usize, numerics: Numerics) -> Result<(f64, Cost), Box<dyn Error>> {
        let mut scene = self.scene(resolution, PAPER.end)?;
        numerics.apply(&mut scene.parameters);
        let label = format!("{} D/Δx = {resolution}, {}", self.name(), numerics.label());
        let Forces { t, cd, cl, run } = simulate(&scene, &label, None)?;
        let cost = run.completed()?.cost;
        let s = shedding(&t, &cd, &cl, SHEDDING_FROM, SMOOTHING)?;
        Ok((largest_shedding_error(&s), cost))
    }
}

/// Mean C_D, C_L amplitude and St relative to the grid's statistics (mesh
/// M2), less one; t U/D is in units of D/U, so the lift frequency is St.
fn relative_shedding_errors(s: &metrics::Shedding) -> [f64; 3] {
    let reference = cylinder_statistics(CylinderMesh::M2);
    [
        s.drag_mean / reference.drag_mean - 1.0,
        s.lift_fundamental / reference.lift_amplitude - 1.0,
        s.frequency / reference.strouhal - 1.0,
    ]
}

/// The sweep's error: the largest of the three relative errors in magnitude.
fn largest_shedding_error(s: &metrics::Shedding) -> f64 {
    relative_shedding_errors(s)
        .iter()
        .map(|e| e.abs())
        .fold(0.0, f64::max)
}

/// C_D(t), C_L(t) against the grid history, each also as the running mean
/// the shedding's checks read (its pressure noise, at St 2–6, hides the
/// raw series' shape), and a snapshot coloured by |u|.
fn figures(
    out: &Path,
    sim: &Simulation<2>,
    t: &[f64],
    cd: &[f64],
    cl: &[f64],
) -> Result<Vec<String>, Box<dyn Error>> {
    let reference = cylinder_history(CylinderMesh::M2);
    let end = t.last().copied().unwrap_or(0.0);
    let shown = |f: fn(&reference_data::ForceCoefficients) -> f64| {
        reference
            .iter()
            .filter(|r| r.t_star <= end)
            .map(|r| (r.t_star, f(r)))
            .collect::<Vec<_>>()
    };
    for (file, name, values, grid) in [
        ("drag.png", "C_D", cd, shown(|r| r.drag)),
        ("lift.png", "C_L", cl, shown(|r| r.lift)),
    ] {
        line_chart(
            &out.join(file),
            Axes {
                title: &format!("cylinder, Re = 200: {name}(t)"),
                x: "t U/D",
                y: name,
                legend: SeriesLabelPosition::UpperRight,
            },
            &[
                Series::line(
                    "this solver",
                    t.iter().copied().zip(values.iter().copied()).collect(),
                ),
                Series::line(
                    &format!("this solver, running mean over {SMOOTHING} D/U"),
                    t.iter()
                        .copied()
                        .zip(metrics::running_mean(t, values, SMOOTHING))
                        .collect(),
                ),
                Series::line("OpenFOAM M2 (spin-triggered onset)", grid),
            ],
        )?;
    }
    flow_snapshot(
        &out.join("snapshot.png"),
        &format!("cylinder, Re = 200: t U/D = {end:.0} (x/D, y/D)"),
        sim.particles(),
        (DIAMETER, SPEED),
        1.6,
    )?;
    Ok(["drag.png", "lift.png", "snapshot.png"]
        .map(String::from)
        .to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_error_is_the_largest_relative_miss_of_the_three_statistics() {
        let grid = cylinder_statistics(CylinderMesh::M2);
        let at = |drag: f64, lift: f64, st: f64| metrics::Shedding {
            drag_mean: drag * grid.drag_mean,
            // (max − min)/2 reads the noise as well; the fundamental is compared.
            lift_amplitude: 2.0 * lift * grid.lift_amplitude,
            lift_fundamental: lift * grid.lift_amplitude,
            frequency: st * grid.strouhal,
            periods: 4,
            window: (30.0, 50.0),
        };
        assert!(largest_shedding_error(&at(1.0, 1.0, 1.0)) < 1e-12);
        let e = largest_shedding_error(&at(1.02, 0.9, 1.05));
        assert!((e - 0.1).abs() < 1e-12, "{e}");
        let e = largest_shedding_error(&at(1.3, 1.0, 1.0));
        assert!((e - 0.3).abs() < 1e-12, "{e}");
    }
}
