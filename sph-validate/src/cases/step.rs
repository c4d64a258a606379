//! Case 3 of the paper (§4.3, DESIGN.md §5): flow over a backward-facing
//! step in Armaly's geometry (step S = 4.9, inlet channel h1 = 5.2, H = S + h1
//! downstream; x from the step face, y from the downstream bottom wall), at
//! Re = 389 with the inflow velocity prescribed at the start only (§4.3.1)
//! and at Re = 100 driven by a body force, the inflow never prescribed
//! (§4.3.2).
//!
//! Metrics, against the OpenFOAM grid solutions (mesh S/40, reference-data):
//! the reattachment length x_r/S, where the bottom-wall shear changes sign
//! (u sampled one Δx above the wall, [`reattachment`]); the profiles u(y) at
//! x/S = 2.55, 3.57, 4.80, 7.14 (the paper's Figs. 13 and 17), as relative L2
//! in units of the reference maximum; the fluid mass from the start to the
//! end, with the fluid count over time (Figs. 14 and 18).
//!
//! A candidate (`registry::candidate_cases`), not yet in the gate: at
//! Re = 100 the fluid beside the walls enters them at the outflow, and at
//! Re = 389 the quick level misses the grid by 12–27 % (the end of this
//! comment). The history, measured at the quick resolution Δx = S/10 (guided
//! buffers, `sph_boundary::OpenBoundary::guided`): at Re = 389 the mean
//! velocity downstream of the step falls from 0.355 to 0.045 by t = 160 and
//! reverses by t = 200 while the inflow level stays above the outflow's; at
//! Re = 100 it stays at 0.01–0.04 against U_avg = 0.14 up to t = 980, with
//! a pressure rising from the inflow to the outflow that balances the body
//! force. What the candidates printed (`all --candidates step`, with the
//! non-reflecting level at the threshold and relaxed over the simulated
//! time, before the buffers' clearance and gap filling below): Re = 389 runs
//! to t = 600 (8164 steps) with the flow died away
//! (nowhere reversed one Δx above the bottom wall, so x_r is undefined;
//! profiles 68–80 % off; mass error 1.82 %). The inflow whose velocity
//! evolves is what fails: with the parabola prescribed throughout, the
//! Re = 389 channel keeps its flux.
//!
//! Re = 100 with its inflow pressure evolved stopped at t = 850.5 (step
//! 2430), a particle entering the bed at the outflow (x = 97.5), the flow
//! at 0.01–0.04 of U_avg = 0.14: the inflow's pressure had fallen until the
//! gradient balanced the body force. With the outflow's non-reflecting level
//! p_b at the inflow too (the scene now), the flow develops: the mean
//! velocity entering the inflow, averaged over t ∈ [k, k + 100], is 0.022,
//! 0.022, 0.027, 0.040, 0.046, 0.054, 0.059, 0.065, 0.071, 0.076, 0.082,
//! 0.087 for k = 0 … 1100; the case stops at t = 1583.75 (step 4525), a
//! fluid particle entering the top wall at x = 97.1, beside the outflow.
//! The spin-up is slow because the levels resist an accelerating flow:
//! ũ_n lags ū_n by τ dū/dt, so each level sits ρ0c0τ dū/dt against the
//! acceleration, as if the channel carried 2c0τ/L = 2.1 times its own
//! inertia (measured at t = 500: the fluid beside the inflow at 0.087, the
//! outflow's at 0.105, for p_b = 0.1; the body force's gL = 0.037). With
//! τ = 30 it reached 0.080 by t = 700 and stopped at t = 807 (a particle
//! into the bed at x = 97.5); with τ = 10, 0.099 by t = 500, and at
//! t = 651.7 two outflow particles stood at the same position (density not
//! finite; measured with a build whose non-reflecting level grouped its
//! sum differently by rounding). Re-run with the present build
//! (`sph-validate run` on the scene with τ = 10 at both ends, one thread,
//! 1131 s): no such fault; the mean u of the inlet channel's fluid
//! (x ∈ [−20, −5]) at t = 100, 200, … 800 is 0.029, 0.052, 0.071, 0.091,
//! 0.101, 0.113, 0.122, 0.132 (U_avg = 0.14), and the run stops at
//! t = 958.9 (step 6486), a particle 0.055 inside the top wall at
//! x = 97.81, just past the outflow threshold. With the buffers'
//! difference form of the pressure term, a density 10 % off at step 328.
//! The outflow beside its walls is what stops every variant.
//!
//! The measurements above predate the buffers' Δx/4 clearance
//! (`sph_boundary::OpenBoundary`, its crowding rule; without it two outflow
//! particles of one guided row reached one position at t = 677 with τ = 10
//! at the quick resolution). With it (one thread, quick resolution): the
//! scene (τ = 60, `all --candidates step-re100`) stops at t = 2437.4 (step
//! 6964), a fluid particle 0.127 inside the top wall at x = 96.96; with
//! τ = 10 the run reaches t = 2000 (189 s) but its flow dies: the mean u of
//! the inlet channel's fluid peaks at 0.128 near t = 1000 and falls to 0.026
//! by t = 2000 (with τ = 60, 0.103 at t = 1600, 0.094 at 2000). What goes
//! wrong, in both: the guided inflow loses particles and does not regain
//! them (τ = 10: 50 → 42, from 18 skipped spawns, 14 removed for crowding
//! and 7 deleted at its far end against 31 fluid particles that entered
//! it), so the fluid it feeds is 16–22 % short of particles at ρ ≈ ρ0
//! (Σ m/ρ over the inlet channel 0.78–0.84 of its area by t = 2000); the
//! outflow buffer holds 112–117 particles against its lattice's 100, the
//! fluid before it 2–3 % more than its area, and that fluid's particles
//! beside the walls close in on them (0.08–0.14 from the wall over
//! x ∈ [85, 97] by t = 1800, against 0.25–0.4 upstream) until one enters.
//! The pressure across the outflow buffer falls from the fluid's level to
//! 0.04–0.08 at its far end, where the images copied from the threshold
//! move faster than the particles they face, and the walls beside it take
//! that low pressure. Tried and dropped: shifting a guided buffer's
//! particles along n (its rows stayed regular, but fluid entered the bed at
//! the outflow at t = 240 with τ = 10 and at t = 314 with τ = 60); the
//! guided buffers' pressure set to the level plus the fluid's own gradient
//! along n, p_b + G s, with no evolved part (the fluid before the outflow
//! sat 0.01–0.015 above the buffer, and a particle entered the top wall at
//! t = 1276 with τ = 60).
//!
//! With the gaps of a buffer's tracks filled as well
//! (`sph_boundary::OpenBoundary`, a spawn that opens a gap fills it), the
//! inflows hold their particles: Re = 100 with τ = 10 reaches t = 2000 with
//! the inlet channel's mean u at 0.162 (t = 1200) and 0.155 (t = 2000)
//! against U_avg = 0.14, and with τ = 60 (`all --candidates step-re100`)
//! the case stops at t = 2622.55 (step 7493), a particle 0.123 inside the
//! bed at x = 97.90, just past the outflow threshold. The scene now takes
//! τ = 10, and the case runs to its end (one thread, 255 s, 8572 steps to
//! t = 3000): x_r/S = 2.53 against the grid's 2.85 (−11.3 %), profiles
//! 11.6, 12.7, 13.2 and 12.7 % off at x/S = 2.55, 3.57, 4.80, 7.14, the
//! shapes right but each carrying 18–21 % more flux than the grid's (∫u dy
//! over the profile; the body force drives more than U_avg = 0.14 through
//! the channel at this resolution), mass error 0.89 % (the paper's
//! 0.46 %; a gain and a loss that cancel, below). Re = 389 (`all
//! --candidates step-re389`, one thread, 184 s) now keeps its flow to
//! t = 600 (8164 steps): x_r/S = 5.81 against the grid's 7.94 (−27 %),
//! profiles 12, 12, 15 and 21 % off at x/S = 2.55, 3.57, 4.80, 7.14, the
//! jet meandering downstream, and the fluid mass 6.85 % below its start
//! (4790 particles, 4405 at t = 420, 4462 at t = 600).
//!
//! At the paper's resolution, h1/25 (`all --candidates --level paper
//! step-re100`, one thread, 34 min), the case stops at t = 1252.9 (step
//! 8433), a particle 0.056 inside the bed at x = 97.45 beside the outflow.
//! At Δx = S/15 (the quick level's spacing changed in a scratch build; one
//! thread beside another run, 1099 s, 12 858 steps): x_r/S = 2.61 (−8.5 %),
//! profiles 3.9, 4.7, 5.8 and 5.9 % off, their flux 7–8 % above the grid's;
//! from S/10 the profiles converge at about second order (12.7 → 5.1 % on
//! average), x_r/S at about 0.7. The mass error grows, to 3.95 %: the fluid
//! gains particles from 10 110 to 10 509, nearly all by t = 1500. That gain
//! is the lattice filling a gap it starts with: fluid particles stand at
//! least Δx/2 from a wall and on one lattice from the bed, but the walls'
//! heights above the bed are not all whole numbers of spacings (S/Δx and
//! H/Δx are 10 and 20.6 at S/10, 15 and 30.9 at S/15, 23.6 and 48.6 at the
//! paper's h1/25), so the fluid starts 1.06–1.42Δx from the top wall
//! instead of Δx/2 (at h1/25 also 0.94Δx from the step's top), 1–6 % of
//! the channels' cross-sections short of particles. The
//! mass error of the issue (start to steady state) cannot be measured
//! honestly until the fluid starts full: the walls that the lattice does
//! not fit need the conforming layers the cylinder has
//! (`sph_geometry::generate::conforming_fluid_particles`), whose doc
//! assumed that these walls fit. A diagnostic run with the top wall moved
//! to fit the lattice at S/10 (H = 9.8, so not the case's geometry; `run`,
//! τ = 10, one thread beside another job, 407 s to t = 3000) confirms it
//! and shows what else there is: no early gain (4480 fluid particles at
//! t = 0, 4494 at t = 600), the inlet channel's mean u at 0.13–0.144
//! instead of 0.148–0.168 (the gap beside the top wall had let the flow
//! slip), but a steady loss after t ≈ 900, to 4320 at t = 3000 (−3.6 %):
//! the inflow buffer holds 46–47 particles against its lattice's 50 (a
//! track stretched evenly, four particles 1.25Δx apart, has no gap that
//! `gap_behind` fills), and the inlet channel's Σ m/ρ falls to 0.93 of its
//! area. The 0.89 % of the committed scene is that loss cancelling the
//! early gain, not a mass balance that holds.
//!
//! With a spawn's track kept at R/Δx particles (`sph_boundary::OpenBoundary`,
//! the gap filling in its present form), the same fitted-wall diagnostic
//! keeps the inflow at its 50 particles and the fluid within 0.3 % (4480 →
//! 4493 by t = 3000, 434 s), while the case's own geometry, where the fluid
//! starts short beside the top wall, now gains 4.44 % and runs 22–25 % off
//! in its profiles (x_r/S = 2.91, +1.9 %; 444 s beside other runs), a gain
//! of the size of the gap beside the top wall (not yet traced further).
//! Re = 389 under it stops at t = 511.7 (step 6962), a particle 0.145
//! inside the bed at x = 104.13, just before the outflow.
//!
//! The scenes now fit their fluid across both channels (`fill`
//! `fitted_along` y, `sph_geometry::fitted_fluid_particles`: each column's
//! rows spread evenly from wall to wall, Σ m/ρ the channels' area). Re = 100
//! at S/10 (`all --candidates step-re100`, one thread beside another run,
//! 342 s, 8572 steps, 7537 particles): mass error 0.13 % (the paper's
//! 0.46 %; the fluid gains no early mass), x_r/S = 2.64 (−7.5 %), profiles
//! 14.3, 15.4, 16.4 and 16.4 % off, each carrying 24–25 % more flux than
//! the grid's. So the excess flux was not the gap beside the top wall: the
//! flow's driving pressure drop is g·L = 0.0367, 0.8 % of ρ0c0², and a bias
//! of a quarter of it between the buffers' levels and the fluid beside them
//! drives the excess (with the lattice fill it was 18–21 % at S/10 and
//! 7–8 % at S/15; not yet traced). Re = 389 (`all --candidates step-re389`) stops at
//! t = 214.25 (step 2915), a particle 0.130 inside the bed at x = 103.97,
//! carried back along it from the outflow: the outflow buffer's tracks
//! drift apart from t ≈ 30 (u = 0.10–0.62 across the buffer in waves of
//! about eight rows while the fluid at x = 100 still holds its parabola),
//! because fluid particles join a guided buffer at whatever height they
//! cross and the buffer never spreads them across (bins of one row hold
//! 0 to 8 particles against 5), and by t = 200 the tracks beside the bed
//! flow back at −0.5 to −1 (694 particles back through the threshold by
//! t = 214, against 3927 out), the middle ones out at 2.5, the fluid's
//! pressure at 1.9 against the levels' 1.0 and 1.27. Tried and dropped:
//! making a guided buffer's evolved pressure uniform across it (each
//! particle the mean of the buffer's pressures at its own s); a track then
//! no longer resists its own emptying, and the inflow of Re = 389 ran
//! into a jet of 2.2 with backflow beside its walls by t = 50 (a particle
//! into the top wall at t = 148), Re = 100 into the top wall beside the
//! outflow at t = 1077.
//!
//! The outflows now take the developed flow from the fluid beside them
//! (`velocity` `developed`, `sph_boundary::Prescription::Developed`; the
//! inflows stay guided). Re = 389 (one thread beside another run, 334 s)
//! runs to its end, t = 600 (8164 steps, 8028 particles): x_r/S = 6.27
//! (−21.6 %), profiles 19.1, 18.9, 21.6 and 27.6 % off, each carrying
//! 39–42 % more flux than the grid's, mass error 2.09 % (the paper's
//! 2.13 %; 5056 fluid particles at the start, 5019 at the end). Re = 100
//! (321 s): x_r/S = 2.47 (−13.4 %), profiles 6.3, 6.7, 7.4 and 8.2 % off
//! (from 14–16 %), flux 11 % high (from 25 %), mass error 0.11 %.
//! Measured, not taken: the inflows developed as well (both buffers
//! without dynamics of their own). Re = 100 then carries the grid's flux
//! within 2.4 % and its profiles come within 3.4–4.4 % of the grid's, but
//! its fluid mass grows steadily, by 2.66 % at t = 3000 (1112.3 → 1142.0,
//! 4729 → 4924 particles; not levelling off), and x_r/S = 2.36 (−17.4 %);
//! Re = 389, driven by its levels' difference alone, carries 61–65 % more
//! flux than the grid's (profiles 29–36 % off, x_r/S 7.13, mass 0.22 %).
//! So the guided inflows' own dynamics carry Re = 100's remaining 11 %
//! excess, and something in the pressure the fluid sees at the levels
//! (not yet traced) lets Re = 389 run 40–65 % fast: the Poiseuille losses
//! of its two channels alone at the flux it reaches exceed the 0.2673
//! between its levels.
//!
//! The quick tolerances below are the paper-level ones until a run
//! measures the convergence they must be derived from.

use crate::cases::{run_to_end, smoke_steps, write_csv};
use crate::figures::{flow_snapshot, line_chart, Axes, Series};
use crate::metrics::{fluid_mass, reattachment, relative_change, relative_l2, streamwise_velocity};
use crate::registry::{Case, Check, Level, Outcome};
use plotters::prelude::SeriesLabelPosition;
use reference_data::{quoted, step_profile, step_reattachment, StepReynolds, STEP_STATIONS};
use sph_core::prelude::*;
use sph_io::Scene;
use std::error::Error;
use std::path::Path;

/// Step height S.
const STEP: f64 = 4.9;
/// Inlet channel height h1.
const INLET: f64 = 5.2;
/// The top of the snapshot's colour scale, |u|/U_avg: the inlet parabola
/// peaks at 1.5.
const SNAPSHOT_TOP: f64 = 1.6;
/// How far downstream of the step the wall line reaches, in S (the outflow
/// thresholds stand at 19.9 S and 21.3 S).
const WALL_LINE: f64 = 18.0;
/// Samples of the fluid count and mass over a run.
const HISTORY_SAMPLES: usize = 200;

/// What a level runs and must meet.
#[derive(Debug, Clone, Copy)]
struct Settings {
    /// Δx, or `None` for the scene's own (the paper's).
    spacing: Option<f64>,
    /// Largest |x_r/x_r,ref − 1|.
    reattachment: f64,
    /// Largest relative L2 of a profile, in units of the reference maximum.
    profile: f64,
    /// Largest |M_fluid(end)/M_fluid(0) − 1|.
    mass: f64,
}

/// The tolerances at the paper level: x_r/S within 5 % of the grid
/// solution, every profile within 5 % of its maximum, mass error ≤ 2 %.
const PAPER: Settings = Settings {
    spacing: None,
    reattachment: 0.05,
    profile: 0.05,
    mass: 0.02,
};

/// The quick level: Δx = S/10 (10.6 particles across the inlet channel).
const QUICK: Settings = Settings {
    spacing: Some(STEP / 10.0),
    ..PAPER
};

/// The step at one Reynolds number.
pub struct BackwardFacingStep {
    name: &'static str,
    description: &'static str,
    /// The scene file's text (the repository's `scenes/`).
    scene: &'static str,
    reynolds: StepReynolds,
    /// Values quoted in the literature, reported beside the gated checks:
    /// (metric, value, source).
    quoted: &'static [(&'static str, f64, &'static str)],
}

/// Re = 389, the inflow prescribed at the start only (§4.3.1).
pub static RE389: BackwardFacingStep = BackwardFacingStep {
    name: "backward-facing-step-re389",
    description:
        "Backward-facing step, Re = 389 (§4.3.1): x_r/S, profiles and mass against the grid solution",
    scene: include_str!("../../../scenes/backward_facing_step_re389.json"),
    reynolds: StepReynolds::Re389,
    quoted: &[
        ("x_r/S", quoted::PAPER_STEP_REATTACHMENT_RE389, "the paper"),
        (
            "x_r/S",
            quoted::ARMALY_STEP_REATTACHMENT_RE389,
            "Armaly et al. (1983), as the paper quotes it",
        ),
        ("mass error", quoted::PAPER_STEP_MASS_ERROR_RE389, "the paper"),
    ],
};

/// Re = 100, driven by a body force, the inflow never prescribed (§4.3.2).
pub static RE100: BackwardFacingStep = BackwardFacingStep {
    name: "backward-facing-step-re100",
    description:
        "Backward-facing step, Re = 100 (§4.3.2): x_r/S, profiles and mass against the grid solution",
    scene: include_str!("../../../scenes/backward_facing_step_re100.json"),
    reynolds: StepReynolds::Re100,
    quoted: &[("mass error", quoted::PAPER_STEP_MASS_ERROR_RE100, "the paper")],
};

/// One sample of the run's history.
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct HistoryRow {
    /// Time (s).
    t: f64,
    /// Fluid particles.
    fluid: usize,
    /// Fluid mass (kg/m).
    fluid_mass: f64,
}

impl HistoryRow {
    fn of(sim: &Simulation<2>) -> Self {
        Self {
            t: sim.time(),
            fluid: sim.particles().count(ParticleKind::Fluid),
            fluid_mass: fluid_mass(sim.particles()),
        }
    }
}

/// A profile at one station x/S: (y/S, u/U_avg of this run, of the grid).
type Profile = (f64, Vec<(f64, f64, f64)>);

/// The near-wall line: (x/S, u/U_avg) one Δx above the bottom wall.
type WallLine = Vec<(f64, f64)>;

impl BackwardFacingStep {
    fn settings(level: Level) -> Settings {
        match level {
            Level::Quick => QUICK,
            Level::Paper => PAPER,
        }
    }

    /// The case's scene at `level`'s resolution.
    pub fn scene(&self, level: Level) -> Result<Scene, Box<dyn Error>> {
        let scene = Scene::from_json(self.scene, self.name)?;
        Ok(match Self::settings(level).spacing {
            Some(dx) => scene.with_particle_spacing(dx),
            None => scene,
        })
    }

    /// U_avg = Re ν / (2 h1), the mean inlet velocity of Armaly's Re.
    fn mean_inlet_velocity(&self, parameters: &Parameters<2>) -> f64 {
        let nu = parameters.dynamic_viscosity / parameters.reference_density;
        self.reynolds.value() * nu / (2.0 * INLET)
    }

    /// The profiles at the stations, written to `profiles.csv`.
    fn profiles(&self, sim: &Simulation<2>, u_avg: f64, out: &Path) -> Result<Vec<Profile>, Box<dyn Error>> {
        let mut profiles = Vec::new();
        for station in STEP_STATIONS {
            let grid = step_profile(self.reynolds, station);
            let points: Vec<Vector<2>> = grid
                .iter()
                .map(|g| Vector::<2>::new(station * STEP, g.y_over_s * STEP))
                .collect();
            let u = streamwise_velocity(sim, &points)?;
            let rows: Vec<_> = grid
                .iter()
                .zip(u)
                .map(|(g, u)| (g.y_over_s, u / u_avg, g.u_over_u_avg))
                .collect();
            profiles.push((station, rows));
        }
        let table = profiles
            .iter()
            .flat_map(|(x, rows)| rows.iter().map(move |r| (*x, r.0, r.1, r.2)));
        write_csv(
            &out.join("profiles.csv"),
            &["x_over_S", "y_over_S", "u_over_Uavg_sph", "u_over_Uavg_grid"],
            table,
        )?;
        Ok(profiles)
    }

    /// u/U_avg one Δx above the bottom wall, every Δx/2 from the step face
    /// to [`WALL_LINE`] S, written to `wall.csv`.
    fn wall_line(&self, sim: &Simulation<2>, u_avg: f64, out: &Path) -> Result<WallLine, Box<dyn Error>> {
        let dx = sim.parameters().particle_spacing;
        let count = (WALL_LINE * STEP / (0.5 * dx)) as usize;
        let points: Vec<Vector<2>> = (0..=count)
            .map(|k| Vector::<2>::new(k as f64 * 0.5 * dx, dx))
            .collect();
        let u = streamwise_velocity(sim, &points)?;
        let line: WallLine = points
            .iter()
            .zip(u)
            .map(|(p, u)| (p.x / STEP, u / u_avg))
            .collect();
        write_csv(&out.join("wall.csv"), &["x_over_S", "u_over_Uavg"], &line)?;
        Ok(line)
    }

    fn checks(
        &self,
        lv: Settings,
        xr: Option<f64>,
        profiles: &[Profile],
        history: &[HistoryRow],
    ) -> Vec<Check> {
        let grid = "OpenFOAM, mesh S/40 (reference-data)";
        let reference = step_reattachment(self.reynolds).xr_over_s;
        let xr = xr.unwrap_or(f64::NAN);
        let mut checks = vec![Check::new(
            "x_r/S / reference − 1 (bottom-wall shear sign change)",
            xr / reference - 1.0,
            0.0,
            lv.reattachment,
            grid,
        )];
        for (station, rows) in profiles {
            let (u, exact): (Vec<f64>, Vec<f64>) = rows.iter().map(|r| (r.1, r.2)).unzip();
            let scale = exact.iter().copied().fold(0.0, f64::max);
            checks.push(Check::new(
                &format!("profile at x/S = {station:.2}: relative L2 / max u_ref"),
                relative_l2(&u, &exact, scale),
                0.0,
                lv.profile,
                grid,
            ));
        }
        let (first, last) = (history[0], history[history.len() - 1]);
        let mass = relative_change(last.fluid_mass, first.fluid_mass);
        checks.push(Check::new(
            "|M_fluid(end)/M_fluid(0) − 1|",
            mass,
            0.0,
            lv.mass,
            "mass bookkeeping",
        ));
        checks.push(Check::reported("x_r/S", xr, reference, grid));
        for &(metric, value, source) in self.quoted {
            let measured = if metric == "x_r/S" { xr } else { mass };
            checks.push(Check::reported(metric, measured, value, source));
        }
        checks
    }

    fn figures(
        &self,
        out: &Path,
        sim: &Simulation<2>,
        u_avg: f64,
        (profiles, wall, history): (&[Profile], &WallLine, &[HistoryRow]),
    ) -> Result<Vec<String>, Box<dyn Error>> {
        let mut figures = Vec::new();
        for (station, rows) in profiles {
            let file = format!("profile_x{station:.2}.png");
            line_chart(
                &out.join(&file),
                Axes {
                    title: &format!("{}: u(y) at x/S = {station:.2}", self.name),
                    x: "u / U_avg",
                    y: "y / S",
                    legend: SeriesLabelPosition::UpperLeft,
                },
                &[
                    Series::line("this solver", rows.iter().map(|r| (r.1, r.0)).collect()),
                    Series::points("OpenFOAM S/40", rows.iter().map(|r| (r.2, r.0)).collect()),
                ],
            )?;
            figures.push(file);
        }
        line_chart(
            &out.join("wall.png"),
            Axes {
                title: &format!("{}: u one Δx above the bottom wall", self.name),
                x: "x / S",
                y: "u / U_avg",
                legend: SeriesLabelPosition::LowerRight,
            },
            &[Series::line("this solver", wall.clone())],
        )?;
        line_chart(
            &out.join("count.png"),
            Axes {
                title: &format!("{}: fluid particles", self.name),
                x: "t (s)",
                y: "N_fluid",
                legend: SeriesLabelPosition::LowerRight,
            },
            &[Series::line(
                "fluid particles",
                history.iter().map(|r| (r.t, r.fluid as f64)).collect(),
            )],
        )?;
        flow_snapshot(
            &out.join("snapshot.png"),
            &format!("{}: t = {:.0} s (x/S, y/S)", self.name, sim.time()),
            sim.particles(),
            (STEP, u_avg),
            SNAPSHOT_TOP,
        )?;
        figures.extend(["wall.png", "count.png", "snapshot.png"].map(String::from));
        Ok(figures)
    }
}

impl Case for BackwardFacingStep {
    fn name(&self) -> &'static str {
        self.name
    }

    fn description(&self) -> &'static str {
        self.description
    }

    fn run(&self, level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let lv = Self::settings(level);
        let scene = self.scene(level)?;
        let u_avg = self.mean_inlet_velocity(&scene.parameters);
        let end = scene.run.end_time;
        let mut sim = scene.build()?.simulation;
        let mut history = vec![HistoryRow::of(&sim)];
        let interval = end / HISTORY_SAMPLES as f64;
        let label = format!("{} Δx = {:.3}", self.name, sim.parameters().particle_spacing);
        let cost = run_to_end(&mut sim, end, &label, |sim| {
            if sim.time() >= history.len() as f64 * interval * (1.0 - 1e-12) {
                history.push(HistoryRow::of(sim));
            }
            Ok(())
        })?;
        std::fs::create_dir_all(out)?;
        write_csv(&out.join("history.csv"), &[], &history)?;
        let profiles = self.profiles(&sim, u_avg, out)?;
        let wall = self.wall_line(&sim, u_avg, out)?;
        let (xs, u): (Vec<f64>, Vec<f64>) = wall.iter().copied().unzip();
        // Bridged over a quarter step height: a sample near zero inside the
        // bubble does not split it; the corner eddy ends by x/S ≈ 0.5.
        let xr = reattachment(&xs, &u, 0.25);
        let figures = self.figures(out, &sim, u_avg, (&profiles, &wall, &history))?;
        Ok(Outcome {
            checks: self.checks(lv, xr, &profiles, &history),
            cost,
            figures,
        })
    }

    fn smoke(&self) -> Result<(), Box<dyn Error>> {
        smoke_steps(self.scene(Level::Quick)?.build()?.simulation)
    }
}
