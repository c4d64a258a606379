//! The largest stable Courant number of each integrator on the cylinder at
//! Re = 200, by bisection ([`crate::cfl::bisect`]).
//!
//! A trial runs the cylinder scene at D/Δx = 10 to t U/D = 5 (through the
//! inflow's ramp, over t U/D ∈ [0, 1], into the start-up) with the Courant
//! number fixed; it is stable when it reaches the end and every gated
//! check of its [`crate::health::Health`] monitor passes with the density's limit at 5 %
//! (no particle in the cylinder or the walls, the mass balance closed),
//! the Taylor–Green search's criterion (`crate::cfl`): an unstable time
//! step grows the density past it, where the 1 % of the weakly
//! compressible limit caught the start's transient beside the cylinder
//! before the scene packed its fluid (1.2–1.3 % within 30 steps at any
//! Courant number, from the background pressure's push on the lattice's
//! irregularity beside the cylinder's rings; `Scene::packing`). The runs
//! at the default Courant numbers are gated on the 1 % besides. The
//! time step's acoustic bound Δt = CFL h/c0 scales with h, so the limit
//! found at D/Δx = 10 holds at the finer resolutions within the step's
//! other bounds; t U/D = 5 is some 300 steps at the defaults, long enough
//! for an acoustic instability to grow from round-off past 1 %.
//!
//! The case passes when each integrator's default Courant number
//! (`IntegratorChoice::default_cfl`) is stable here, i.e. at most the
//! largest stable one found; the bracket is reported.

use crate::cases::cylinder::CASE as CYLINDER;
use crate::cases::{run_monitored, smoke_monitored, write_csv};
use crate::cfl::bisect;
use crate::figures::{line_chart, Axes, Series};
use crate::registry::{Case, Check, Cost, Level, Outcome};
use plotters::prelude::SeriesLabelPosition;
use sph_core::params::IntegratorChoice;
use std::error::Error;
use std::path::Path;

/// D/Δx of the trials.
const ACROSS: usize = 10;
/// End of a trial, t U/D.
const END: f64 = 5.0;
/// The density's limit of a stable trial: five times the weakly
/// compressible 1 %.
const GROWTH_LIMIT: f64 = 0.05;
/// Halvings of each bracket: 2.5/2⁵ ≈ 0.08 for the leapfrog.
const ITERATIONS: usize = 5;
/// The brackets searched: (integrator, stable guess, unstable guess), the
/// upper end at most 3, the largest Courant number the parameters accept.
/// The Taylor–Green search (`sph-validate cfl`) found the leapfrog's limit
/// between 1.52 and 1.59 and the RK4's between 2.69 and 2.75.
const BRACKETS: [(IntegratorChoice, f64, f64); 2] = [
    (IntegratorChoice::Leapfrog, 0.5, 3.0),
    (IntegratorChoice::RungeKutta4, 1.0, 3.0),
];

/// The stability search on the cylinder.
pub struct CylinderCfl;

/// The instance in the registry.
pub static CASE: CylinderCfl = CylinderCfl;

/// One trial of the search.
#[derive(Debug, Clone, serde::Serialize)]
struct Trial {
    integrator: String,
    cfl: f64,
    stable: bool,
    /// max |ρ − ρ0|/ρ0 over the fluid, every step.
    density_variation: f64,
    /// t U/D reached.
    reached: f64,
    /// The first failed check, or the step's error, where unstable.
    why: String,
    steps: u64,
    wall_time_s: f64,
}

impl CylinderCfl {
    /// A run at `cfl`: its trial's row, its cost, and the gated checks of
    /// its health at the weakly compressible 1 %.
    fn trial(
        &self,
        integrator: IntegratorChoice,
        cfl: f64,
    ) -> Result<(Trial, Cost, Vec<Check>), Box<dyn Error>> {
        let mut scene = CYLINDER.scene(ACROSS, END)?;
        scene.parameters.integrator = integrator;
        scene.parameters.cfl = Some(cfl);
        let built = scene.build()?;
        let label = format!("{} {integrator:?} CFL {cfl:.3}", self.name());
        let span = (scene.run.end_time, label.as_str());
        let run = run_monitored(&scene, built, span, None, &mut (), |_, _| Ok(()))?;
        let mut checks = vec![run.reached()];
        checks.extend(
            run.health
                .checks_within(GROWTH_LIMIT, "five times the weakly compressible 1 %"),
        );
        let failed = checks.iter().find(|c| !c.passed);
        let trial = Trial {
            integrator: format!("{integrator:?}"),
            cfl,
            stable: failed.is_none(),
            density_variation: run.health.max_density_variation(),
            reached: run.sim.time() / scene.run.end_time * END,
            why: failed.map_or(String::new(), |c| format!("{} = {:.4}", c.metric, c.value)),
            steps: run.cost.steps,
            wall_time_s: run.cost.wall_time_s,
        };
        eprintln!(
            "{}: {integrator:?} CFL {cfl:.3}: {}",
            self.name(),
            if trial.stable { "stable" } else { &trial.why }
        );
        let mut health = vec![run.reached()];
        health.extend(run.health.checks());
        Ok((trial, run.cost, health))
    }
}

impl Case for CylinderCfl {
    fn name(&self) -> &'static str {
        "cylinder-cfl"
    }

    fn description(&self) -> &'static str {
        "The largest stable Courant number of each integrator on the cylinder at Re = 200 (D/Δx = 10, to t U/D = 5), \
         by bisection; the defaults must be stable"
    }

    /// One level: the search as described, whatever `level` says.
    fn run(&self, _level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let mut trials = Vec::new();
        let mut cost = Cost::default();
        let mut checks = Vec::new();
        let mut failure: Option<Box<dyn Error>> = None;
        for (integrator, low, high) in BRACKETS {
            let found = bisect(low, high, ITERATIONS, |cfl| match self.trial(integrator, cfl) {
                Ok((trial, c, _)) => {
                    let stable = trial.stable;
                    cost = Cost::new(
                        c.particles,
                        cost.steps + c.steps,
                        cost.wall_time_s + c.wall_time_s,
                    );
                    trials.push(trial);
                    stable
                }
                Err(e) => {
                    failure.get_or_insert(e);
                    false
                }
            });
            if let Some(e) = failure.take() {
                return Err(e);
            }
            let (stable, unstable) = found?;
            let default = integrator.default_cfl();
            checks.push(Check::new(
                &format!("{integrator:?}: default CFL {default} / largest stable CFL"),
                default / stable,
                0.0,
                1.0,
                "bisection",
            ));
            checks.push(Check::reported(
                &format!("{integrator:?}: largest stable CFL (reference: smallest unstable)"),
                stable,
                unstable,
                "bisection",
            ));
            let (trial, c, health) = self.trial(integrator, default)?;
            cost = Cost::new(
                c.particles,
                cost.steps + c.steps,
                cost.wall_time_s + c.wall_time_s,
            );
            trials.push(trial);
            checks.extend(health.into_iter().filter(|h| h.gated).map(|mut h| {
                h.metric = format!("{integrator:?} at its default CFL {default}: {}", h.metric);
                h
            }));
        }
        std::fs::create_dir_all(out)?;
        write_csv(&out.join("trials.csv"), &[], &trials)?;
        let figure = "cfl.png";
        let series: Vec<Series> = BRACKETS
            .iter()
            .flat_map(|(integrator, _, _)| {
                let name = format!("{integrator:?}");
                let of = |stable: bool| -> Vec<(f64, f64)> {
                    trials
                        .iter()
                        .filter(|t| t.integrator == name && t.stable == stable)
                        .map(|t| (t.cfl, 100.0 * t.density_variation.min(0.1)))
                        .collect()
                };
                [
                    Series::points(&format!("{name}, stable"), of(true)),
                    Series::points(&format!("{name}, unstable"), of(false)),
                ]
            })
            .collect();
        line_chart(
            &out.join(figure),
            Axes {
                title: "cylinder, Re = 200: max |ρ − ρ0|/ρ0 of each trial (%, capped at 10)",
                x: "CFL",
                y: "%",
                legend: SeriesLabelPosition::UpperLeft,
            },
            &series,
        )?;
        Ok(Outcome {
            checks,
            cost,
            figures: vec![figure.to_string()],
        })
    }

    fn smoke(&self, _level: Level) -> Result<(), Box<dyn Error>> {
        smoke_monitored(&CYLINDER.scene(ACROSS, END)?)
    }
}
