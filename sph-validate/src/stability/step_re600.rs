//! The backward-facing step in the same geometry at Re = 600
//! (`scenes/backward_facing_step_re600.json`: the Re = 389 scene with
//! ν = U_avg·2h1/600 and the inflow's developed parabola prescribed for the
//! whole run, as the 2-D solutions it is compared with have it; the scene's
//! description gives the measured reason), at the quick level's S/10 to
//! t = 600 (some 82 S/U_avg):
//! it must run to its end healthy, with the recirculation that opens on the
//! top wall at this Reynolds number resolved (a reversed run of the top
//! wall's shear that ends inside the wall line, at each of the seven
//! instants of the last half, as the Re = 389 case samples x_r/S). Reported: x_r/S and
//! the top bubble's start and end (means over those instants, and their
//! spread), beside the literature's x_r/S (no grid solution is stored at
//! this Reynolds number).

use crate::cases::step::{
    last_half, recirculation_on, wall_shear_line, Side, QUICK_SPACING, REATTACHMENT_SAMPLES, SNAPSHOT_TOP,
    STEP,
};
use crate::cases::{run_monitored, smoke_monitored, write_csv};
use crate::figures::{flow_snapshot, line_chart, Axes, Series};
use crate::registry::{Case, Check, Level, Outcome};
use plotters::prelude::SeriesLabelPosition;
use sph_io::Scene;
use std::error::Error;
use std::path::Path;

/// The scene file.
const SCENE: &str = include_str!("../../../scenes/backward_facing_step_re600.json");
/// The mean inlet velocity (the scene's ν is set from it).
const U_AVG: f64 = 0.67;
/// x_r/S at Re = 600 in the literature (reference-data/literature, the
/// Lethe table): Erturk (2008), two-dimensional, expansion ratio 2; and
/// Armaly et al. (1983), the experiment digitised, expansion ratio 1.94,
/// where the flow is three-dimensional beyond Re ≈ 400.
const LITERATURE: [(f64, &str); 2] = [
    (10.349, "Erturk (2008), 2-D, expansion ratio 2"),
    (
        11.3412,
        "Armaly et al. (1983), experiment digitised (Lethe table)",
    ),
];

/// The step at Re = 600.
pub struct StepRe600;

/// One quantity read off an instant.
type Reading = fn(&Instant) -> Option<f64>;

/// The instance in the registry.
pub static CASE: StepRe600 = StepRe600;

/// One instant of the last half: (t, bottom recirculation, top recirculation).
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Instant {
    t: f64,
    bottom_start_over_s: Option<f64>,
    xr_over_s: Option<f64>,
    top_start_over_s: Option<f64>,
    top_end_over_s: Option<f64>,
}

impl StepRe600 {
    fn scene(&self) -> Result<Scene, Box<dyn Error>> {
        Ok(Scene::from_json(SCENE, "backward_facing_step_re600.json")?.with_particle_spacing(QUICK_SPACING))
    }
}

/// Mean, least and largest of `values`; NaN for all three if any is none.
fn spread(values: impl Iterator<Item = Option<f64>>) -> (f64, f64, f64) {
    let values: Vec<f64> = values.map(|v| v.unwrap_or(f64::NAN)).collect();
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let least = values.iter().copied().fold(f64::INFINITY, f64::min);
    let largest = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if mean.is_nan() {
        (f64::NAN, f64::NAN, f64::NAN)
    } else {
        (mean, least, largest)
    }
}

impl Case for StepRe600 {
    fn name(&self) -> &'static str {
        "backward-facing-step-re600"
    }

    fn description(&self) -> &'static str {
        "Backward-facing step at Re = 600 (S/10, to t = 600): runs to its end healthy, the top wall's recirculation \
         resolved; x_r/S and the top bubble reported"
    }

    /// One level: S/10 to t = 600, whatever `level` says.
    fn run(&self, _level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let scene = self.scene()?;
        let end = scene.run.end_time;
        let built = scene.build()?;
        let times = last_half(end);
        let mut instants: Vec<Instant> = Vec::new();
        let label = format!("{} Δx = {QUICK_SPACING:.3}", self.name());
        let run = run_monitored(&scene, built, (end, &label), None, &mut (), |sim, _| {
            if times
                .get(instants.len())
                .is_some_and(|&t| sim.time() >= t * (1.0 - 1e-12))
            {
                let bottom = recirculation_on(sim, U_AVG, Side::Bottom);
                let top = recirculation_on(sim, U_AVG, Side::Top);
                instants.push(Instant {
                    t: sim.time(),
                    bottom_start_over_s: bottom.map(|b| b.0),
                    xr_over_s: bottom.map(|b| b.1),
                    top_start_over_s: top.map(|b| b.0),
                    top_end_over_s: top.map(|b| b.1),
                });
            }
            Ok(())
        })?;
        std::fs::create_dir_all(out)?;
        let mut checks = vec![run.reached()];
        checks.extend(run.health.checks());
        let mut figures = vec![run.health.write(out)?];
        if run.stopped.is_some() {
            return Ok(Outcome {
                checks,
                cost: run.cost,
                figures,
            });
        }
        write_csv(&out.join("recirculation.csv"), &[], &instants)?;
        let resolved = instants.iter().filter(|i| i.top_end_over_s.is_some()).count();
        checks.push(Check::new(
            &format!(
                "instants of the last half with the top wall's bubble resolved, of {REATTACHMENT_SAMPLES}"
            ),
            resolved as f64 / REATTACHMENT_SAMPLES as f64,
            1.0,
            0.0,
            "Armaly et al. (1983): a top-wall bubble from Re ≈ 400",
        ));
        let quantities: [(&str, Reading); 3] = [
            ("x_r/S", |i| i.xr_over_s),
            ("top bubble's start x/S", |i| i.top_start_over_s),
            ("top bubble's end x/S", |i| i.top_end_over_s),
        ];
        for (name, of) in quantities {
            let (mean, least, largest) = spread(instants.iter().map(of));
            checks.push(Check::reported(
                &format!("{name}: mean over the last half (reference: the least instant)"),
                mean,
                least,
                "instants",
            ));
            checks.push(Check::reported(
                &format!("{name}: the largest instant (reference: the least)"),
                largest,
                least,
                "instants",
            ));
        }
        let (xr, _, _) = spread(instants.iter().map(|i| i.xr_over_s));
        for (value, source) in LITERATURE {
            checks.push(Check::reported(
                "x_r/S (mean over the last half)",
                xr,
                value,
                source,
            ));
        }
        let bottom = wall_shear_line(&run.sim, U_AVG, Side::Bottom);
        let top = wall_shear_line(&run.sim, U_AVG, Side::Top);
        line_chart(
            &out.join("walls.png"),
            Axes {
                title: &format!(
                    "{}: shear rate on both walls at t = {:.0}",
                    self.name(),
                    run.sim.time()
                ),
                x: "x / S",
                y: "∂u/∂n · S / U_avg",
                legend: SeriesLabelPosition::LowerRight,
            },
            &[Series::line("bottom wall", bottom), Series::line("top wall", top)],
        )?;
        flow_snapshot(
            &out.join("snapshot.png"),
            &format!("{}: t = {:.0} (x/S, y/S)", self.name(), run.sim.time()),
            run.sim.particles(),
            (STEP, U_AVG),
            SNAPSHOT_TOP,
        )?;
        figures.extend(["walls.png", "snapshot.png"].map(String::from));
        Ok(Outcome {
            checks,
            cost: run.cost,
            figures,
        })
    }

    fn smoke(&self, _level: Level) -> Result<(), Box<dyn Error>> {
        smoke_monitored(&self.scene()?)
    }
}
