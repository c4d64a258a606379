//! The pulsatile channel with reversal through both open boundaries
//! (`scenes/pulsatile_channel.json`) for 20 periods: the fluid's particle
//! count and mass, averaged over each period, must not drift from their
//! start by more than 0.5 % (periods 2 to 20; the first is the start from
//! rest), with the run healthy throughout.
//!
//! What it guards: each buffer is in turn an inflow and an outflow, taking
//! fluid back every half period and refilling from it; a bias of a
//! fraction of a particle per reversal in either direction adds up over the
//! run.

use crate::cases::{run_monitored, smoke_monitored, write_csv};
use crate::figures::{line_chart, Axes, Series};
use crate::metrics::fluid_mass;
use crate::registry::{Case, Check, Level, Outcome};
use plotters::prelude::SeriesLabelPosition;
use sph_core::prelude::*;
use sph_io::Scene;
use std::error::Error;
use std::path::Path;

/// The scene file.
const SCENE: &str = include_str!("../../../scenes/pulsatile_channel.json");
/// Periods run.
const PERIODS: usize = 20;
/// Samples per period.
const PER_PERIOD: usize = 32;
/// The largest drift of a period's mean count or mass from the start's.
const DRIFT_LIMIT: f64 = 0.005;

/// The pulsatile channel.
pub struct Pulsatile;

/// The instance in the registry.
pub static CASE: Pulsatile = Pulsatile;

/// One sample: (t/T, fluid count, fluid mass).
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Sample {
    t_over_period: f64,
    fluid: usize,
    fluid_mass: f64,
}

impl Pulsatile {
    fn scene(&self) -> Result<Scene, Box<dyn Error>> {
        Ok(Scene::from_json(SCENE, "pulsatile_channel.json")?)
    }
}

/// The mean of each whole period's samples, relative to `start`, less one
/// (the sample at t = 0 excluded).
fn period_drifts(samples: &[Sample], value: fn(&Sample) -> f64, start: f64) -> Vec<f64> {
    samples[1..]
        .chunks_exact(PER_PERIOD)
        .map(|period| period.iter().map(value).sum::<f64>() / PER_PERIOD as f64 / start - 1.0)
        .collect()
}

impl Case for Pulsatile {
    fn name(&self) -> &'static str {
        "pulsatile-channel"
    }

    fn description(&self) -> &'static str {
        "Pulsatile channel reversing through both open boundaries, 20 periods: the period-mean fluid count and \
         mass within 0.5 % of the start's"
    }

    /// One level: the 20 periods, whatever `level` says.
    fn run(&self, _level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let scene = self.scene()?;
        let omega = scene
            .parameters
            .body_force_oscillation
            .ok_or("the pulsatile scene oscillates its body force")?
            .angular_frequency;
        let period = std::f64::consts::TAU / omega;
        let end = PERIODS as f64 * period;
        let built = scene.build()?;
        let sample = |sim: &Simulation<2>| Sample {
            t_over_period: sim.time() / period,
            fluid: sim.particles().count(ParticleKind::Fluid),
            fluid_mass: fluid_mass(sim.particles()),
        };
        let mut samples = vec![sample(&built.simulation)];
        let interval = period / PER_PERIOD as f64;
        let span = (end * (1.0 - 1e-12), self.name());
        let run = run_monitored(&scene, built, span, None, &mut (), |sim, _| {
            if sim.time() >= samples.len() as f64 * interval * (1.0 - 1e-9) {
                samples.push(sample(sim));
            }
            Ok(())
        })?;
        std::fs::create_dir_all(out)?;
        write_csv(&out.join("history.csv"), &[], &samples)?;
        let mut checks = vec![run.reached()];
        let (n0, m0) = (samples[0].fluid as f64, samples[0].fluid_mass);
        let counts = period_drifts(&samples, |s| s.fluid as f64, n0);
        let masses = period_drifts(&samples, |s| s.fluid_mass, m0);
        let worst = |d: &[f64]| d.iter().skip(1).map(|x| x.abs()).fold(0.0, f64::max);
        checks.push(Check::new(
            &format!(
                "max |period-mean N_fluid / N_fluid(0) − 1|, periods 2–{}",
                counts.len()
            ),
            worst(&counts),
            0.0,
            DRIFT_LIMIT,
            "the start",
        ));
        checks.push(Check::new(
            &format!(
                "max |period-mean M_fluid / M_fluid(0) − 1|, periods 2–{}",
                masses.len()
            ),
            worst(&masses),
            0.0,
            DRIFT_LIMIT,
            "the start",
        ));
        if let (Some(second), Some(last)) = (counts.get(1), counts.last()) {
            checks.push(Check::reported(
                "period-mean N_fluid drift, last period − second (fraction of N_fluid(0))",
                last - second,
                0.0,
                "drift",
            ));
        }
        checks.extend(run.health.checks());
        let figure = "count.png";
        line_chart(
            &out.join(figure),
            Axes {
                title: "pulsatile channel: fluid count, in % of the start's",
                x: "t / T",
                y: "%",
                legend: SeriesLabelPosition::UpperRight,
            },
            &[
                Series::line(
                    "N_fluid / N_fluid(0) − 1",
                    samples
                        .iter()
                        .map(|s| (s.t_over_period, 100.0 * (s.fluid as f64 / n0 - 1.0)))
                        .collect(),
                ),
                Series::points(
                    "period means",
                    counts
                        .iter()
                        .enumerate()
                        .map(|(k, d)| (k as f64 + 0.5, 100.0 * d))
                        .collect(),
                ),
            ],
        )?;
        Ok(Outcome {
            checks,
            cost: run.cost,
            figures: vec![figure.to_string(), run.health.write(out)?],
        })
    }

    fn smoke(&self, _level: Level) -> Result<(), Box<dyn Error>> {
        smoke_monitored(&self.scene()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_drifts_average_whole_periods_after_the_start() {
        let samples: Vec<Sample> = (0..=2 * PER_PERIOD)
            .map(|k| Sample {
                t_over_period: k as f64 / PER_PERIOD as f64,
                fluid: if k <= PER_PERIOD { 100 } else { 102 },
                fluid_mass: 1.0,
            })
            .collect();
        let drifts = period_drifts(&samples, |s| s.fluid as f64, 100.0);
        assert_eq!(drifts.len(), 2);
        assert!(
            drifts[0].abs() < 1e-12 && (drifts[1] - 0.02).abs() < 1e-12,
            "{drifts:?}"
        );
    }
}
