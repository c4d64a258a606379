//! The open channel run ten times longer than the paper: to
//! t√(g/H) = 1000 at the paper's resolution (32 particles across the
//! depth), with the MSEP at x = H within 0.2 % and the fluid count within
//! 1 % of its start at every sample (t√(g/H) = 1, 2, … 1000).
//!
//! What it guards: the drift of a long run that the paper's t√(g/H) = 100
//! does not show (the open boundaries' bookkeeping, the level held by the
//! outflow, a slow packing of the particles).

use crate::cases::open_channel::{OpenChannel, RE10, RE100};
use crate::cases::{smoke_monitored, write_csv};
use crate::figures::{line_chart, Axes, Series};
use crate::registry::{Case, Check, Level, Outcome};
use plotters::prelude::SeriesLabelPosition;
use std::error::Error;
use std::path::Path;

/// The run's end, t√(g/H): ten times the paper's 100.
const END: f64 = 1000.0;
/// The largest MSEP at x = H at any sample (a fraction), the 0.2 %:
/// the paper-level case's 0.15 % with room for the longer run.
const MSEP_LIMIT: f64 = 0.002;
/// The largest |N_fluid(t)/N_fluid(0) − 1| at any sample.
const COUNT_LIMIT: f64 = 0.01;

/// The open channel at one Reynolds number, run long.
pub struct LongOpenChannel {
    name: &'static str,
    description: &'static str,
    channel: &'static OpenChannel,
}

/// Re = 10, to t√(g/H) = 1000.
pub static RE10_LONG: LongOpenChannel = LongOpenChannel {
    name: "long-open-channel-re10",
    description:
        "Open channel, Re = 10, to t√(g/H) = 1000: MSEP at x = H ≤ 0.2 % and the fluid count within 1 % \
                  throughout",
    channel: &RE10,
};

/// Re = 100, to t√(g/H) = 1000.
pub static RE100_LONG: LongOpenChannel = LongOpenChannel {
    name: "long-open-channel-re100",
    description:
        "Open channel, Re = 100, to t√(g/H) = 1000: MSEP at x = H ≤ 0.2 % and the fluid count within 1 % \
                  throughout",
    channel: &RE100,
};

impl Case for LongOpenChannel {
    fn name(&self) -> &'static str {
        self.name
    }

    fn description(&self) -> &'static str {
        self.description
    }

    /// One level: the run, whatever `level` says.
    fn run(&self, _level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let (run, history) = self.channel.monitored_run(END, self.name)?;
        std::fs::create_dir_all(out)?;
        write_csv(&out.join("history.csv"), &[], &history)?;
        let n0 = history[0].fluid as f64;
        let sampled = &history[1..];
        let worst = sampled
            .iter()
            .max_by(|a, b| a.msep.total_cmp(&b.msep))
            .ok_or("the run took no sample")?;
        let worst_count = sampled
            .iter()
            .map(|r| (r.fluid as f64 / n0 - 1.0).abs())
            .fold(0.0, f64::max);
        let end = history.last().map_or(0.0, |r| r.t);
        let mut checks = vec![
            run.reached(),
            Check::new(
                &format!(
                    "max MSEP at x = H, t√(g/H) ∈ [1, {end:.0}] (at t√(g/H) = {:.0}, its largest term \
                     at y/H = {:.4}: u off by {:+.1} %)",
                    worst.t,
                    worst.worst_y,
                    100.0 * worst.worst_error
                ),
                worst.msep,
                0.0,
                MSEP_LIMIT,
                "Eq. 9",
            ),
            Check::new(
                "max |N_fluid(t)/N_fluid(0) − 1|",
                worst_count,
                0.0,
                COUNT_LIMIT,
                "the start",
            ),
        ];
        checks.extend(run.health.checks());
        let figure = "msep.png";
        line_chart(
            &out.join(figure),
            Axes {
                title: &format!("{}: MSEP at x = H and the fluid count, in %", self.name),
                x: "t √(g/H)",
                y: "%",
                legend: SeriesLabelPosition::UpperRight,
            },
            &[
                Series::line("MSEP", sampled.iter().map(|r| (r.t, 100.0 * r.msep)).collect()),
                Series::line(
                    "N_fluid / N_fluid(0) − 1",
                    history
                        .iter()
                        .map(|r| (r.t, 100.0 * (r.fluid as f64 / n0 - 1.0)))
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
        smoke_monitored(&self.channel.scene(32, END)?)
    }
}
