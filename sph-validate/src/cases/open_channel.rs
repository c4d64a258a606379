//! Case 1 of the paper (§4.1, DESIGN.md §5): viscous flow in an open channel
//! of depth H = 1 and length L = 2H on a bed of slope s0 = 0.001, with a
//! free surface, between an inflow and an outflow (the paper imposes u and p
//! at the inflow, Eq. 12, and evolves the outflow; what the scenes impose is
//! decided at [`RE10`] and [`RE100`]). The exact profile is Eq. 9,
//! u(y) = g s0 (2Hy − y²)/(2ν).
//!
//! Metrics: the MSEP of Eq. 13 at x = H every t√(g/H) = 1 up to 100 (the
//! paper's Figs. 5 and 6), the profiles at x = 0, H, 2H at the end (Fig. 4),
//! the fluid particle count and mass over time.
//!
//! Decision (the sampling of Eq. 13): the paper evaluates the MSEP "at
//! x = H with a resolution of 4Δx" at Δx = H/31.25. Here u is interpolated
//! (the kernel-weighted linear fit of `sph_core::interpolation`, the run's
//! kernel) at the centres of 8 equal bins of the depth,
//! 4Δx apart at the paper's resolution, and the same 8 points at every
//! resolution, so that the levels measure the same quantity. The profiles
//! are sampled at 16 bin centres.

use crate::cases::{graded, run_monitored, smoke_steps, write_csv, Monitored};
use crate::figures::{flow_snapshot, line_chart, Axes, Series};
use crate::metrics::{fluid_mass, relative_change, relative_l2, streamwise_velocity, vertical_line};
use crate::registry::{Case, Check, Cost, Level, Outcome};
use crate::sweep::{Numerics, Sweep};
use plotters::prelude::SeriesLabelPosition;
use reference_data::quoted;
use sph_core::prelude::*;
use sph_io::Scene;
use std::error::Error;
use std::path::Path;

/// Depth H (m) of the scenes.
const DEPTH: f64 = 1.0;
/// Channel length L = 2H between the thresholds.
const LENGTH: f64 = 2.0 * DEPTH;
/// The run length in t√(g/H), the paper's.
const END: f64 = 100.0;
/// Points of the MSEP: 4Δx apart at the paper's resolution.
const MSEP_POINTS: usize = 8;
/// Points of each profile at the end.
const PROFILE_POINTS: usize = 16;

/// The open channel at one Reynolds number.
pub struct OpenChannel {
    name: &'static str,
    description: &'static str,
    /// The scene file's text (the repository's `scenes/`).
    scene: &'static str,
    /// The paper's MSEP at x = H (reported, not gated).
    paper_msep: f64,
    /// Tolerances at the quick and the paper level.
    quick: Tolerances,
    paper: Tolerances,
}

/// What a level must meet.
#[derive(Debug, Clone, Copy)]
struct Tolerances {
    /// Particles across the depth.
    across: usize,
    /// Largest MSEP at x = H over the run (a fraction: 0.0015 is 0.15 %).
    msep: f64,
    /// Largest relative L2 of a profile at the end, in units of u(H).
    profile: f64,
}

/// The paper's resolution, 32 across (Δx = H/32, its H/31.25 rounded to
/// whole rows), with the paper-level tolerances: MSEP ≤ 0.15 % at x = H, every
/// profile within 5 % of u(H).
const THE_PAPERS: Tolerances = Tolerances {
    across: 32,
    msep: 0.0015,
    profile: 0.05,
};

/// The largest relative change of the fluid count and mass over the run:
/// 1 %, the open boundaries' bookkeeping (the level sinks by less
/// than 0.2 % of H with the walls keeping their volume).
const COUNT_TOLERANCE: f64 = 0.01;

/// Re = 10. Both levels run the paper's resolution, 32 across (Δx = H/32,
/// the paper's H/31.25 rounded to whole rows), to t√(g/H) = 100: 3008
/// particles, 16 800 steps, about 110 s on 2 cores. Coarser is not
/// cheaper-but-looser here, it fails: measured (with u and p imposed at the
/// inflow) at 16 across a particle enters the bed at t√(g/H) = 95.5; at 24
/// across the MSEP reaches 2.05 % (t√(g/H) = 97) and is 0.107 % at t = 0,
/// where the bed is within the kernel of the lowest sampling point. (With
/// u only imposed, 16 across runs to its end, max MSEP 2.3 %: the
/// stability suite's `coarse-open-channel-re10`.)
///
/// The sound speed is 10.5√(gH) (the scene's description): at 10√(gH),
/// Eq. 4 at equality, the pressure's fluctuations took the bed's density to
/// 1.003 % of ρ0, past the weakly compressible 1 % (the health monitor's
/// check); at 10.5√(gH) 0.909 %. The measurements below were made at
/// 10√(gH); at 10.5√(gH) (2026-12-17) max MSEP 0.102 %, profiles
/// 0.47 / 0.45 / 0.42 %, count within 0.24 % (Re = 100: 0.015 %, 0.49 %,
/// 0.44 %).
///
/// Decision (the scene's inflow): Eq. 12's velocity is imposed, its
/// pressure evolves. A subcritical channel takes one condition at its
/// inflow (the flux) and one at its outflow; imposing the level as well
/// (the paper's Eq. 12) reflects the long surface waves that the outflow
/// sends back. Measured at 32 across: with u only, max MSEP 0.10 %
/// (mean 0.02 %), profiles 0.49 / 0.42 / 0.42 % of u(H) at x = 0, H, 2H,
/// fluid count within 0.24 %; with u and p imposed, max MSEP 0.27 %
/// (spikes of one sample at t√(g/H) = 30 and 96, mean 0.05 %), profiles
/// 0.51 / 1.12 / 1.63 %, count within 0.39 %; with u only and the outflow
/// holding the non-reflecting level of Re = 100, max MSEP 0.09 %, profiles
/// 0.49 / 0.70 / 0.64 %, count within 0.39 %: no better, so the outflow here
/// stays evolved. Both levels keep the 0.15 % tolerance (the paper reports
/// about 0.1 %). Those numbers were read with the Shepard average; with the
/// linear fit of `sph_core::interpolation` that replaced it (2026-12-22)
/// the gate's runs read max MSEP 0.068 % (Re = 100: 0.012 %), profiles
/// 0.19 / 0.30 / 0.26 % (0.10 / 0.23 / 0.22 %).
pub static RE10: OpenChannel = OpenChannel {
    name: "open-channel-re10",
    description: "Open-channel flow, Re = 10 (§4.1): MSEP at x = H over time, profiles at x = 0, H, 2H \
                  against Eq. 9",
    scene: include_str!("../../../scenes/open_channel_re10.json"),
    paper_msep: quoted::PAPER_OPEN_CHANNEL_MSEP_RE10,
    quick: THE_PAPERS,
    paper: THE_PAPERS,
};

/// Re = 100. Both levels run the paper's resolution, 32 across, to
/// t√(g/H) = 100 (3008 particles, 16 800 steps), with the paper-level
/// tolerances, as Re = 10 does (whose coarser resolutions fail).
///
/// Decision (the scene's ends): u imposed at the inflow, its pressure
/// evolved, as at Re = 10, and the outflow holds the non-reflecting
/// free-surface level η∞ = H (`sph_boundary::NonReflectingSurface`,
/// τ = 5 s, about 1.6 periods of the channel's quarter-wave seiche). At
/// Re = 10 the viscosity damps the long surface waves that the ends
/// reflect; at Re = 100 it does not. Measured at 32 across, to
/// t√(g/H) = 100 (max MSEP at x = H; profile errors at x = 0, H, 2H in units
/// of u(H); largest change of the fluid count):
///
/// | inflow | outflow | max MSEP | profiles | count |
/// |---|---|---|---|---|
/// | u | non-reflecting level, τ = 5 s | 0.02 % | 0.49 / 0.49 / 0.50 % | 0.44 % |
/// | u | the level η∞ held (τ → 0) | 3.05 % (seiche from t√(g/H) ≈ 40) | 0.52 / 2.68 / 5.89 % | 2.05 % |
/// | u and p (Eq. 12) | non-reflecting level, τ = 5 s | 3.39 % (from ≈ 50) | 1.15 / 4.21 / 2.81 % | 1.90 % |
/// | u and p (Eq. 12) | evolved (the paper's) | a quarter-wave seiche from t√(g/H) ≈ 20 (0.77 % at 30); a particle enters the bed at 53 | – | – |
/// | u | evolved | the level drifts: the fluid count changes by 78 % by 100 | – | – |
pub static RE100: OpenChannel = OpenChannel {
    name: "open-channel-re100",
    description: "Open-channel flow, Re = 100 (§4.1): MSEP at x = H over time, profiles at x = 0, H, 2H \
                  against Eq. 9",
    scene: include_str!("../../../scenes/open_channel_re100.json"),
    paper_msep: quoted::PAPER_OPEN_CHANNEL_MSEP_RE100,
    quick: THE_PAPERS,
    paper: THE_PAPERS,
};

/// The flow of a scene: its viscosity and body force give the exact profile.
struct Flow {
    /// Kinematic viscosity ν = μ/ρ0.
    nu: f64,
    /// g s0, the body force along the bed.
    drive: f64,
    /// √(H/g), the time unit.
    time_unit: f64,
}

impl Flow {
    fn of(parameters: &Parameters<2>) -> Self {
        let g = -parameters.body_force.y;
        Self {
            nu: parameters.dynamic_viscosity / parameters.reference_density,
            drive: parameters.body_force.x,
            time_unit: (DEPTH / g).sqrt(),
        }
    }

    /// Eq. 9.
    fn velocity(&self, y: f64) -> f64 {
        self.drive * (2.0 * DEPTH * y - y * y) / (2.0 * self.nu)
    }

    /// The relative errors (u_SPH − u)/u of Eq. 13's terms at the points
    /// `ys` with the measured `u`.
    fn relative_errors(&self, ys: &[f64], u: &[f64]) -> Vec<f64> {
        ys.iter()
            .zip(u)
            .map(|(&y, &u)| (u - self.velocity(y)) / self.velocity(y))
            .collect()
    }
}

/// Eq. 13: the mean of the squared relative `errors` (a fraction).
fn msep(errors: &[f64]) -> f64 {
    errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64
}

/// One sample of the run's history.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub(crate) struct HistoryRow {
    /// t√(g/H).
    pub(crate) t: f64,
    /// MSEP at x = H (fraction).
    pub(crate) msep: f64,
    /// y/H of the point with the largest term of the MSEP: where a spike
    /// comes from.
    pub(crate) worst_y: f64,
    /// That point's relative error (u_SPH − u)/u, signed.
    pub(crate) worst_error: f64,
    /// Fluid particles.
    pub(crate) fluid: usize,
    /// Fluid mass (kg/m).
    pub(crate) fluid_mass: f64,
}

impl OpenChannel {
    fn tolerances(&self, level: Level) -> Tolerances {
        match level {
            Level::Quick => self.quick,
            Level::Paper => self.paper,
            Level::Coarse => Tolerances {
                across: self.quick.across / 2,
                ..self.quick
            },
        }
    }

    /// The case's scene at `across` particles over the depth, run to
    /// t√(g/H) = `end` (exposed for the smoke test).
    pub fn scene(&self, across: usize, end: f64) -> Result<Scene, Box<dyn Error>> {
        let mut scene = Scene::from_json(self.scene, self.name)?.with_particle_spacing(DEPTH / across as f64);
        scene.run.end_time = end * Flow::of(&scene.parameters).time_unit;
        Ok(scene)
    }

    /// The case's scene at the paper's resolution run to t√(g/H) = `end`
    /// (or to a failed step), watched by a [`crate::health::Health`] monitor, with the
    /// MSEP history every t√(g/H) = 1: the long run of the stability suite.
    pub(crate) fn monitored_run(
        &self,
        end: f64,
        label: &str,
    ) -> Result<(Monitored, Vec<HistoryRow>), Box<dyn Error>> {
        let scene = self.scene(THE_PAPERS.across, end)?;
        let flow = Flow::of(&scene.parameters);
        self.simulate(&scene, &flow, label, end)
    }

    /// Runs `scene` to t√(g/H) = `end` (or to a failed step), watched by a
    /// [`crate::health::Health`] monitor, sampling the MSEP history every t√(g/H) = 1 (the
    /// first row at t = 0).
    fn simulate(
        &self,
        scene: &Scene,
        flow: &Flow,
        label: &str,
        end: f64,
    ) -> Result<(Monitored, Vec<HistoryRow>), Box<dyn Error>> {
        let built = scene.build()?;
        let msep_points = vertical_line(DEPTH, 0.0, DEPTH, MSEP_POINTS);
        let mut history = vec![self.history_row(&built.simulation, flow, &msep_points)?];
        // Samples at t√(g/H) = 1, 2, …, end, each taken at the first step at
        // or after it (to rounding); the run ends with the last.
        let sampled = |t: f64| t * flow.time_unit * (1.0 - 1e-12);
        let mut next = 1.0;
        let run = run_monitored(scene, built, (sampled(end), label), None, &mut (), |sim, _| {
            if sim.time() >= sampled(next) {
                history.push(self.history_row(sim, flow, &msep_points)?);
                next += 1.0;
            }
            Ok(())
        })?;
        Ok((run, history))
    }

    fn history_row(
        &self,
        sim: &Simulation<2>,
        flow: &Flow,
        points: &[Vector<2>],
    ) -> Result<HistoryRow, String> {
        let ys: Vec<f64> = points.iter().map(|p| p.y).collect();
        let u = streamwise_velocity(sim, points)?;
        let errors = flow.relative_errors(&ys, &u);
        let worst = (0..errors.len())
            .max_by(|&a, &b| errors[a].abs().total_cmp(&errors[b].abs()))
            .expect("the MSEP has points");
        Ok(HistoryRow {
            t: sim.time() / flow.time_unit,
            msep: msep(&errors),
            worst_y: ys[worst] / DEPTH,
            worst_error: errors[worst],
            fluid: sim.particles().count(ParticleKind::Fluid),
            fluid_mass: fluid_mass(sim.particles()),
        })
    }
}

impl Case for OpenChannel {
    fn name(&self) -> &'static str {
        self.name
    }

    fn description(&self) -> &'static str {
        self.description
    }

    fn run(&self, level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let tol = self.tolerances(level);
        let scene = self.scene(tol.across, END)?;
        let flow = Flow::of(&scene.parameters);
        let label = format!("{} {}×", self.name, tol.across);
        let (run, history) = self.simulate(&scene, &flow, &label, END)?;
        if let Some(stopped) = run.coarse_stop(level, out)? {
            return Ok(stopped);
        }
        let run = run.completed()?;
        std::fs::create_dir_all(out)?;
        write_csv(&out.join("history.csv"), &[], &history)?;
        let profiles = self.profiles(&run.sim, &flow, out)?;
        let mut figures = self.figures(out, &run.sim, &flow, &history, &profiles)?;
        figures.push(run.health.write(out)?);
        Ok(Outcome {
            checks: graded(level, self.checks(tol, &history, &profiles, &flow), &run),
            cost: run.cost,
            figures,
        })
    }

    fn smoke(&self, level: Level) -> Result<(), Box<dyn Error>> {
        smoke_steps(
            self.scene(self.tolerances(level).across, END)?
                .build()?
                .simulation,
        )
    }
}

impl Sweep for OpenChannel {
    fn resolution_unit(&self) -> &'static str {
        "particles across the depth"
    }

    /// Half, three quarters and all of the paper's 32 across.
    fn default_resolutions(&self) -> Vec<usize> {
        vec![16, 24, 32]
    }

    fn error_metric(&self) -> &'static str {
        "max MSEP at x = H (t√(g/H) ≤ 100)"
    }

    fn measure(&self, resolution: usize, numerics: Numerics) -> Result<(f64, Cost), Box<dyn Error>> {
        let mut scene = self.scene(resolution, END)?;
        numerics.apply(&mut scene.parameters);
        let flow = Flow::of(&scene.parameters);
        let label = format!("{} {resolution}×, {}", self.name, numerics.label());
        let (run, history) = self.simulate(&scene, &flow, &label, END)?;
        Ok((max_msep(&history[1..]), run.completed()?.cost))
    }
}

/// The largest MSEP of `samples`: the case's gated error and its sweep's.
fn max_msep(samples: &[HistoryRow]) -> f64 {
    samples.iter().map(|r| r.msep).fold(0.0, f64::max)
}

/// A profile at one station: (y, u_SPH, u_exact).
type Profile = (f64, Vec<(f64, f64, f64)>);

impl OpenChannel {
    /// The profiles at x = 0, H, 2H, written to `profiles.csv`.
    fn profiles(&self, sim: &Simulation<2>, flow: &Flow, out: &Path) -> Result<Vec<Profile>, Box<dyn Error>> {
        let mut profiles = Vec::new();
        for station in [0.0, DEPTH, LENGTH] {
            let points = vertical_line(station, 0.0, DEPTH, PROFILE_POINTS);
            let u = streamwise_velocity(sim, &points)?;
            let rows: Vec<_> = points
                .iter()
                .zip(u)
                .map(|(p, u)| (p.y, u, flow.velocity(p.y)))
                .collect();
            profiles.push((station, rows));
        }
        let table = profiles
            .iter()
            .flat_map(|(x, rows)| rows.iter().map(move |r| (x / DEPTH, r.0 / DEPTH, r.1, r.2)));
        write_csv(
            &out.join("profiles.csv"),
            &["x_over_H", "y_over_H", "u_sph", "u_exact"],
            table,
        )?;
        Ok(profiles)
    }

    fn checks(
        &self,
        tol: Tolerances,
        history: &[HistoryRow],
        profiles: &[Profile],
        flow: &Flow,
    ) -> Vec<Check> {
        let sampled = &history[1..];
        let worst = max_msep(sampled);
        let mean = sampled.iter().map(|r| r.msep).sum::<f64>() / sampled.len() as f64;
        let (n0, m0) = (history[0].fluid as f64, history[0].fluid_mass);
        let count = history
            .iter()
            .map(|r| relative_change(r.fluid as f64, n0))
            .fold(0.0, f64::max);
        let mass = history
            .iter()
            .map(|r| relative_change(r.fluid_mass, m0))
            .fold(0.0, f64::max);
        let u_max = flow.velocity(DEPTH);
        let mut checks = vec![Check::new(
            &format!(
                "max MSEP at x = H, t√(g/H) ≤ {END}, {} across (fraction)",
                tol.across
            ),
            worst,
            0.0,
            tol.msep,
            "analytic, Eq. 9",
        )];
        for (station, rows) in profiles {
            let (u, exact): (Vec<f64>, Vec<f64>) = rows.iter().map(|r| (r.1, r.2)).unzip();
            checks.push(Check::new(
                &format!(
                    "profile at x = {:.0}H, t√(g/H) = {END}: relative L2 / u(H)",
                    station / DEPTH
                ),
                relative_l2(&u, &exact, u_max),
                0.0,
                tol.profile,
                "analytic, Eq. 9",
            ));
        }
        checks.extend([
            Check::new(
                "max |N_fluid/N_fluid(0) − 1|",
                count,
                0.0,
                COUNT_TOLERANCE,
                "particle bookkeeping",
            ),
            Check::new(
                "max |M_fluid/M_fluid(0) − 1|",
                mass,
                0.0,
                COUNT_TOLERANCE,
                "mass bookkeeping",
            ),
            Check::reported(
                "mean MSEP at x = H (fraction)",
                mean,
                self.paper_msep,
                "the paper's max MSEP",
            ),
            Check::reported(
                "max MSEP at x = H (fraction)",
                worst,
                self.paper_msep,
                "the paper (Δx = H/31.25)",
            ),
        ]);
        checks
    }

    fn figures(
        &self,
        out: &Path,
        sim: &Simulation<2>,
        flow: &Flow,
        history: &[HistoryRow],
        profiles: &[Profile],
    ) -> Result<Vec<String>, Box<dyn Error>> {
        let t = |f: fn(&HistoryRow) -> f64| history.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>();
        line_chart(
            &out.join("msep.png"),
            Axes {
                title: &format!("{}: MSEP at x = H (Eq. 13)", self.name),
                x: "t √(g/H)",
                y: "MSEP (%)",
                legend: SeriesLabelPosition::UpperRight,
            },
            &[
                Series::line("this solver", t(|r| 100.0 * r.msep)[1..].to_vec()),
                Series::line(
                    "the paper's maximum",
                    vec![(0.0, 100.0 * self.paper_msep), (END, 100.0 * self.paper_msep)],
                ),
            ],
        )?;
        let mut series = Vec::new();
        for (station, rows) in profiles {
            let label = format!("x = {:.0}H", station / DEPTH);
            series.push(Series::line(&label, rows.iter().map(|r| (r.1, r.0)).collect()));
        }
        let exact = (0..=40)
            .map(|k| k as f64 / 40.0 * DEPTH)
            .map(|y| (flow.velocity(y), y))
            .collect();
        series.push(Series::points("Eq. 9", exact));
        line_chart(
            &out.join("profiles.png"),
            Axes {
                title: &format!("{}: u(y) at t √(g/H) = {END}", self.name),
                x: "u (m/s)",
                y: "y (m)",
                legend: SeriesLabelPosition::UpperLeft,
            },
            &series,
        )?;
        line_chart(
            &out.join("count.png"),
            Axes {
                title: &format!("{}: fluid particles", self.name),
                x: "t √(g/H)",
                y: "N_fluid",
                legend: SeriesLabelPosition::LowerRight,
            },
            &[Series::line("fluid particles", t(|r| r.fluid as f64))],
        )?;
        flow_snapshot(
            &out.join("snapshot.png"),
            &format!(
                "{}: particles at t √(g/H) = {END}, U = u(H) (x/H, y/H)",
                self.name
            ),
            sim.particles(),
            (DEPTH, flow.velocity(DEPTH)),
            1.0,
        )?;
        Ok(["msep.png", "profiles.png", "count.png", "snapshot.png"]
            .map(String::from)
            .to_vec())
    }
}
