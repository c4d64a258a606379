//! A channel started from rest by its ramped inflow, with and without the
//! start acceleration of the fluid (`parameters.start_acceleration`).
//!
//! A fluid column L = 1.5 m long, periodic across, at rest between an inflow
//! whose velocity is ramped from 0 to U = 1 m/s over T = 0.1 s (a0 = U/T)
//! and a non-reflecting outflow (p∞ = 0, τ = 0.5 s): the cylinder channel
//! of §4.2 without its cylinder, at c0 = 20U. Pushed by its inflow alone,
//! the column must be accelerated by the pressure difference ρ a0 L (15 000
//! Pa) through an acoustic wave; given a0 as a body force while the ramp
//! lasts, it speeds up with its inflow as one and stays at p∞ (the
//! non-reflecting level takes the velocity the start adds as no wave).
//!
//! Measured over t = 1.5T–4T (slices Δx wide): pushed by the inflow, the
//! slice pressure reached 21 576 Pa (21.6ρU²) and the slice velocity was
//! 23 % off U; with the start acceleration, 236 Pa and 0.55 %.

use serde_json::json;
use sph_core::prelude::*;
use sph_io::Scene;

const LENGTH: f64 = 1.5;
const SPEED: f64 = 1.0;
const RAMP: f64 = 0.1;
const SPACING: f64 = 0.02;

/// What the column shows after the ramp.
#[derive(Debug)]
struct Start {
    /// Largest |p̄(x)| of the pressure averaged over slices Δx wide, over
    /// the samples at t = 1.5T, 2T, 3T, 4T (Pa).
    pressure: f64,
    /// Largest |ū(x)/U − 1| of the slice-averaged velocity over the same samples.
    velocity: f64,
}

fn start(accelerated: bool) -> Start {
    let mut parameters = json!({
        "particle_spacing": SPACING, "sound_speed": 20.0, "reference_velocity": SPEED,
        "dynamic_viscosity": 0.01, "reference_density": 1000.0
    });
    if accelerated {
        parameters["start_acceleration"] = json!({ "acceleration": [SPEED / RAMP, 0.0], "duration": RAMP });
    }
    let scene = json!({
        "name": "start",
        "parameters": parameters,
        "domain": { "lower": [-0.1, 0.0], "upper": [LENGTH + 0.1, 0.4], "periodic": [false, true] },
        "fluid": [{ "shape": { "box": { "lower": [-0.1, 0.0], "upper": [LENGTH + 0.1, 0.4] } } }],
        "open_boundaries": [
            { "name": "inflow", "role": "inflow", "point": [0.0, 0.0], "normal": [-1.0, 0.0],
              "velocity": { "prescribed": { "ramped": { "duration": RAMP, "field": { "uniform": [SPEED, 0.0] } } } } },
            { "name": "outflow", "role": "outflow", "point": [LENGTH, 0.0], "normal": [1.0, 0.0],
              "pressure": { "non_reflecting": { "pressure": 0.0, "relaxation_time": 0.5 } } }
        ],
        "run": { "end_time": 4.0 * RAMP }
    });
    let mut sim = Scene::from_json(&scene.to_string(), "start")
        .unwrap()
        .build()
        .unwrap()
        .simulation;
    let mut worst = Start {
        pressure: 0.0,
        velocity: 0.0,
    };
    for sample in [1.5, 2.0, 3.0, 4.0] {
        while sim.time() < sample * RAMP {
            sim.step().unwrap();
        }
        for (p, u) in slice_means(sim.particles()) {
            worst.pressure = worst.pressure.max(p.abs());
            worst.velocity = worst.velocity.max((u / SPEED - 1.0).abs());
        }
    }
    worst
}

/// (mean pressure, mean u) of the fluid in each slice Δx wide across the channel.
fn slice_means(p: &Particles<2>) -> Vec<(f64, f64)> {
    let slices = (LENGTH / SPACING).round() as usize;
    let mut sums = vec![(0.0, 0.0, 0usize); slices];
    for i in 0..p.len() {
        let x = p.position[i].x;
        if p.kind[i] == ParticleKind::Fluid && (0.0..LENGTH).contains(&x) {
            let s = &mut sums[((x / SPACING) as usize).min(slices - 1)];
            *s = (s.0 + p.pressure[i], s.1 + p.velocity[i].x, s.2 + 1);
        }
    }
    sums.iter()
        .filter(|s| s.2 > 0)
        .map(|s| (s.0 / s.2 as f64, s.1 / s.2 as f64))
        .collect()
}

#[test]
fn a_channel_started_by_its_frame_acceleration_rings_far_less() {
    let pushed = start(false);
    let accelerated = start(true);
    println!(
        "after the ramp, pushed by its inflow: {pushed:?}; with the start acceleration: {accelerated:?}"
    );
    // A tenth of the water hammer ρ0 c0 U = 20ρU² is the wave the check must see.
    assert!(
        pushed.pressure > 2000.0 && pushed.velocity > 0.05,
        "pushed: {pushed:?}"
    );
    // Half the dynamic pressure ρU² = 1000 Pa, and 1 % of U: a column that
    // moves with its inflow, as an incompressible one would.
    assert!(
        accelerated.pressure < 500.0 && accelerated.velocity < 0.01,
        "with the start acceleration: {accelerated:?}"
    );
}
