//! The cylinder at Re = 200 started impulsively
//! (`scenes/cylinder_impulsive_re200.json`: no ramp, the inflow at U from
//! t = 0, the fluid starting with the potential flow past the cylinder)
//! against the ramped start of the validation case
//! (`scenes/cylinder_re200.json`), both at D/Δx = 20 to t U/D = 60: no
//! blow-up (both runs healthy throughout), and the same shedding, St and
//! the C_L amplitude over t U/D ≥ 30 within 5 % of the ramped run's.
//!
//! D/Δx = 20 is the coarsest resolution that sheds as the grid does (the
//! cylinder case's doc: St 0.210 and C_L amplitude 0.864 over
//! t U/D ∈ [35.9, 54.9], +0.5 % and +8.9 % against the grid), 20–25 min a
//! run on 2 cores. The mean C_D of the two runs is reported beside them.
//!
//! Measured before the case was run whole: the impulsive start at
//! D/Δx = 10 (300 steps, to t U/D = 2.25) keeps max |ρ − ρ0|/ρ0 at 0.58 %.

use crate::cases::cylinder::{scaled, simulate, Forces, CASE as CYLINDER, SHEDDING_FROM, SMOOTHING};
use crate::cases::{smoke_monitored, write_csv};
use crate::figures::{line_chart, Axes, Series};
use crate::metrics::{shedding, Shedding};
use crate::registry::{Case, Check, Cost, Level, Outcome};
use plotters::prelude::SeriesLabelPosition;
use sph_io::Scene;
use std::error::Error;
use std::path::Path;

/// The impulsive scene file.
const SCENE: &str = include_str!("../../../scenes/cylinder_impulsive_re200.json");
/// D/Δx of both runs.
const ACROSS: usize = 20;
/// End of both runs, t U/D.
const END: f64 = 60.0;
/// The largest relative difference of St and of the C_L amplitude from the
/// ramped run's (the criterion).
const SAME_SHEDDING: f64 = 0.05;

/// The impulsive start against the ramped one.
pub struct CylinderImpulsive;

/// The instance in the registry.
pub static CASE: CylinderImpulsive = CylinderImpulsive;

impl CylinderImpulsive {
    /// The impulsive scene at D/Δx = `across`, run to t U/D = `end`.
    fn scene(&self, across: usize, end: f64) -> Result<Scene, Box<dyn Error>> {
        scaled(
            Scene::from_json(SCENE, "cylinder_impulsive_re200.json")?,
            across,
            end,
        )
    }
}

/// The checks of the impulsive run's shedding against the ramped run's.
fn same_shedding(impulsive: &Shedding, ramped: &Shedding) -> Vec<Check> {
    let source = "the ramped start (cylinder_re200.json), same resolution";
    vec![
        Check::new(
            "St / ramped St − 1",
            impulsive.frequency / ramped.frequency - 1.0,
            0.0,
            SAME_SHEDDING,
            source,
        ),
        Check::new(
            "C_L amplitude / ramped − 1",
            impulsive.lift_amplitude / ramped.lift_amplitude - 1.0,
            0.0,
            SAME_SHEDDING,
            source,
        ),
        Check::reported("St", impulsive.frequency, ramped.frequency, source),
        Check::reported(
            "C_L amplitude",
            impulsive.lift_amplitude,
            ramped.lift_amplitude,
            source,
        ),
        Check::reported("mean C_D", impulsive.drag_mean, ramped.drag_mean, source),
    ]
}

/// The lift histories of both starts.
fn lift_figure(out: &Path, runs: [(&str, &Forces); 2]) -> Result<String, Box<dyn Error>> {
    let file = "lift.png";
    let series: Vec<Series> = runs
        .iter()
        .map(|(label, f)| Series::line(label, f.t.iter().copied().zip(f.cl.iter().copied()).collect()))
        .collect();
    line_chart(
        &out.join(file),
        Axes {
            title: "cylinder, Re = 200: C_L(t), impulsive and ramped starts",
            x: "t U / D",
            y: "C_L",
            legend: SeriesLabelPosition::UpperLeft,
        },
        &series,
    )?;
    Ok(file.to_string())
}

impl Case for CylinderImpulsive {
    fn name(&self) -> &'static str {
        "cylinder-impulsive"
    }

    fn description(&self) -> &'static str {
        "Cylinder at Re = 200 started impulsively (no ramp; the potential flow at t = 0⁺) against the ramped \
         start, D/Δx = 20 to t U/D = 60: both healthy, St and the C_L amplitude within 5 %"
    }

    /// One level: both runs as described, whatever `level` says.
    fn run(&self, _level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let impulsive_scene = self.scene(ACROSS, END)?;
        let ramped_scene = CYLINDER.scene(ACROSS, END)?;
        let impulsive = simulate(&impulsive_scene, &format!("{} impulsive", self.name()), None)?;
        let ramped = simulate(&ramped_scene, &format!("{} ramped", self.name()), None)?;
        std::fs::create_dir_all(out)?;
        let mut checks = Vec::new();
        let runs = [("impulsive", &impulsive), ("ramped", &ramped)];
        let mut figures = vec![lift_figure(out, runs)?];
        for (label, forces) in runs {
            let rows = (0..forces.t.len()).map(|k| (forces.t[k], forces.cd[k], forces.cl[k]));
            write_csv(
                &out.join(format!("forces_{label}.csv")),
                &["t_star", "C_D", "C_L"],
                rows,
            )?;
            checks.push(forces.run.reached().labelled(label));
            checks.extend(forces.run.health.checks().into_iter().map(|c| c.labelled(label)));
            let folder = out.join(label);
            std::fs::create_dir_all(&folder)?;
            figures.push(format!("{label}/{}", forces.run.health.write(&folder)?));
        }
        let statistics = |f: &Forces| shedding(&f.t, &f.cd, &f.cl, SHEDDING_FROM, SMOOTHING);
        match (statistics(&impulsive), statistics(&ramped)) {
            (Ok(a), Ok(b)) => checks.extend(same_shedding(&a, &b)),
            (a, b) => {
                let why = [("impulsive", a.err()), ("ramped", b.err())]
                    .into_iter()
                    .filter_map(|(label, e)| e.map(|e| format!("{label}: {e}")))
                    .collect::<Vec<_>>()
                    .join("; ");
                checks.push(Check::new(
                    &format!("periodic shedding ({why})"),
                    1.0,
                    0.0,
                    0.0,
                    "both runs",
                ));
            }
        }
        let cost = [&impulsive, &ramped].iter().fold(Cost::default(), |c, f| {
            Cost::new(
                f.run.cost.particles,
                c.steps + f.run.cost.steps,
                c.wall_time_s + f.run.cost.wall_time_s,
            )
        });
        Ok(Outcome {
            checks,
            cost,
            figures,
        })
    }

    /// A few steps of each start.
    fn smoke(&self, _level: Level) -> Result<(), Box<dyn Error>> {
        smoke_monitored(&self.scene(10, END)?)?;
        smoke_monitored(&CYLINDER.scene(10, END)?)
    }
}
