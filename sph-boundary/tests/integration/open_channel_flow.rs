//! The viscous open-channel flow of the paper's §4.1 (DESIGN.md §5, case 1)
//! at Re = 10 with 32 particles across the depth (2048 fluid particles
//! between the thresholds): a free surface, a no-slip bed of slope 0.001,
//! the inflow's u and p imposed (Eq. 12), the outflow evolved. The MSEP of
//! Eq. 13 at x = H, sampled every t√(g/H) = 1, stays within 0.3 % up to
//! t√(g/H) = 100 (the paper reports about 0.1 %), the fluid particle count
//! within 1 %, and the baseline of Federico et al. (2012), whose buffers
//! keep the values their particles entered with, does clearly worse, as in
//! the paper's Fig. 5.
//!
//! Measured (2026-12-23): worst 0.271 %, mean 0.052 % over the 100
//! samples, fluid count within 0.34 %. Federico et al.: worst 0.220 %, mean
//! 0.057 % up to t√(g/H) = 24 (the proposed inflow over the same time:
//! 0.207 %, 0.063 %), when a particle next to the bed enters it (step 3948,
//! x = 2.13, at the outflow's threshold): what tells the two apart is now
//! that run's end, not its MSEP before it. (Earlier builds: 0.266 % and
//! 0.39 %; Federico et al. 1.555 % up to t√(g/H) = 38.)

use crate::common;

use common::open_channel_flow::{msep, open_channel_flow, viscosity, Inflow, Settings, DEPTH, G};
use sph_core::prelude::*;

/// Runs the channel to t√(g/H) = `end`; returns the MSEP at x = H at every
/// t√(g/H) = 1, the largest relative change of the fluid count, and the
/// step error that stopped the run early, if one did.
fn run(inflow: Inflow, end: f64) -> (Vec<f64>, f64, Option<String>) {
    let settings = Settings {
        reynolds: 10.0,
        across: 32,
        inflow,
    };
    let nu = viscosity(settings.reynolds);
    let (mut sim, _, _) = open_channel_flow(&settings);
    let scale = (DEPTH / G).sqrt();
    let count0 = sim.particles().count(ParticleKind::Fluid) as f64;
    let (mut series, mut worst_count) = (Vec::new(), 0.0f64);
    let mut next = 1.0;
    while sim.time() < end * scale {
        if let Err(error) = sim.step() {
            return (series, worst_count, Some(error.to_string()));
        }
        if sim.time() >= next * scale {
            next += 1.0;
            let p = sim.particles();
            series.push(msep(p, settings.across, nu, DEPTH));
            worst_count = worst_count.max((p.count(ParticleKind::Fluid) as f64 / count0 - 1.0).abs());
        }
    }
    (series, worst_count, None)
}

fn summary(series: &[f64]) -> (f64, f64) {
    let worst = series.iter().copied().fold(0.0, f64::max);
    (worst, series.iter().sum::<f64>() / series.len() as f64)
}

#[test]
fn open_channel_at_re_10_keeps_the_msep_within_0_3_percent_to_t_100() {
    let (proposed, count, failure) = run(Inflow::Proposed, 100.0);
    let (worst, mean) = summary(&proposed);
    println!(
        "proposed: MSEP at x = H up to t√(g/H) = {}: worst {worst:.3} %, mean {mean:.3} %, fluid count within {:.2} %",
        proposed.len(),
        100.0 * count
    );
    assert_eq!(failure, None, "the channel runs to t√(g/H) = 100");
    assert!(worst <= 0.3, "MSEP reached {worst:.3} %");
    assert!(count < 0.01, "fluid count changed by {:.2} %", 100.0 * count);

    // Clearly worse: twice the proposed inflow's worst MSEP over the same
    // time, or a run that cannot reach the end.
    let (federico, _, stopped) = run(Inflow::Federico, 100.0);
    let (baseline, baseline_mean) = summary(&federico);
    let (same_window, same_window_mean) = summary(&proposed[..federico.len()]);
    println!(
        "Federico et al.: worst {baseline:.3} %, mean {baseline_mean:.3} % up to t√(g/H) = {} \
         (proposed over the same time: {same_window:.3} %, {same_window_mean:.3} %){}",
        federico.len(),
        stopped.as_ref().map_or(String::new(), |e| format!("; then {e}"))
    );
    assert!(
        baseline > 2.0 * same_window || stopped.is_some(),
        "the baseline ({baseline:.3} %) is not clearly worse than the proposed inflow ({same_window:.3} %)"
    );
}
