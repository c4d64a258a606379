//! A plug flow under a background pressure between free-slip walls, fed by
//! a prescribed inflow and leaving through a non-reflecting outflow, stays
//! free of transverse acoustic modes: the cylinder channel of §4.2 without
//! its cylinder (0.8 m high, c0 = 20U, p_b = 4000 Pa = 4ρU²).
//!
//! Its first two transverse modes (p ∝ cos(πy/H), cos(2πy/H)) are what the
//! open boundaries do not absorb. Measured in a channel 0.75 m long at
//! Δx = 0.01 m (7 500 particles): with the buffers' pressure term in the
//! symmetric form (`sph_core::momentum`, `PressureForm`) the first grew to
//! 23.8 Pa and the second to 181.1 Pa by t = 1 s, both still growing; with
//! the difference form (`buffer_pressure_form`), at most 0.1 Pa and 28.5 Pa
//! (2.4 and 28.5 Pa up to t = 1.8 s). Measured again (2026-12-23): the
//! difference form 0.8 and 26.6 Pa up to t = 1 s; the symmetric form's
//! second mode passed its limit at the sample of t = 0.8 s (74.1 Pa), where
//! its run now stops.

use serde_json::json;
use sph_core::prelude::*;
use sph_io::Scene;

const HEIGHT: f64 = 0.8;
/// The bound (Pa) on the first transverse mode, which lifts a body on the
/// centreline: 1 % of ρU² = 1000 Pa (C_L below 0.01 on the cylinder).
const FIRST_MODE_LIMIT: f64 = 10.0;
/// The bound (Pa) on the second, which only modulates a body's drag: 6 %
/// of ρU².
const SECOND_MODE_LIMIT: f64 = 60.0;

/// What a run of the plug flow rang: the largest |amplitude| (Pa) of the
/// first two transverse pressure modes of the fluid and the largest |v|
/// over its samples, and the time of its last sample.
struct Ringing {
    first: f64,
    second: f64,
    transverse_speed: f64,
    until: f64,
}

impl Ringing {
    fn past_a_limit(&self) -> bool {
        self.first > FIRST_MODE_LIMIT || self.second > SECOND_MODE_LIMIT
    }
}

/// The plug flow's [`Ringing`], sampled every 0.1 s up to `end`, or up to
/// the first sample past a limit where `stop_past_a_limit` is set (a
/// baseline that must ring needs no sample after it has).
fn transverse_modes(buffers: &str, spacing: f64, length: f64, end: f64, stop_past_a_limit: bool) -> Ringing {
    let scene = json!({
        "name": "plug",
        "parameters": {
            "particle_spacing": spacing, "sound_speed": 20.0, "reference_velocity": 2.0,
            "dynamic_viscosity": 0.5, "reference_density": 1000.0, "kernel": "QuinticSpline",
            "smoothing_ratio": 1.5, "background_pressure": 4000.0,
            "start_acceleration": { "acceleration": [10.0, 0.0], "duration": 0.1 },
            "buffer_pressure_form": buffers
        },
        "domain": { "lower": [-0.2, -0.1], "upper": [length + 0.2, HEIGHT + 0.1] },
        "fluid": [{ "shape": { "box": { "lower": [-0.1, 0.0], "upper": [length + 0.1, HEIGHT] } } }],
        "walls": [
            { "solid": { "box": { "lower": [-1.0, -1.0], "upper": [length + 1.0, 0.0] } }, "condition": "free_slip" },
            { "solid": { "box": { "lower": [-1.0, HEIGHT], "upper": [length + 1.0, HEIGHT + 1.0] } }, "condition": "free_slip" }
        ],
        "open_boundaries": [
            { "name": "inflow", "role": "inflow", "point": [0.0, 0.0], "normal": [-1.0, 0.0],
              "velocity": { "prescribed": { "ramped": { "duration": 0.1, "field": { "uniform": [1.0, 0.0] } } } } },
            { "name": "outflow", "role": "outflow", "point": [length, 0.0], "normal": [1.0, 0.0],
              "pressure": { "non_reflecting": { "pressure": 4000.0, "relaxation_time": 0.5 } } }
        ],
        "run": { "end_time": end }
    });
    let mut sim = Scene::from_json(&scene.to_string(), "plug")
        .unwrap()
        .build()
        .unwrap()
        .simulation;
    let mut ringing = Ringing {
        first: 0.0,
        second: 0.0,
        transverse_speed: 0.0,
        until: 0.0,
    };
    let mut sample = 0.1;
    while sample <= end + 1e-9 && !(stop_past_a_limit && ringing.past_a_limit()) {
        while sim.time() < sample {
            sim.step().unwrap();
        }
        let p = sim.particles();
        let fluid: Vec<usize> = (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .collect();
        let mean = fluid.iter().map(|&i| p.pressure[i]).sum::<f64>() / fluid.len() as f64;
        let mode = |k: f64| {
            2.0 * fluid
                .iter()
                .map(|&i| {
                    (p.pressure[i] - mean) * (k * std::f64::consts::PI * p.position[i].y / HEIGHT).cos()
                })
                .sum::<f64>()
                / fluid.len() as f64
        };
        ringing.first = ringing.first.max(mode(1.0).abs());
        ringing.second = ringing.second.max(mode(2.0).abs());
        for &i in &fluid {
            ringing.transverse_speed = ringing.transverse_speed.max(p.velocity[i].y.abs());
        }
        ringing.until = sim.time();
        sample += 0.1;
    }
    ringing
}

#[test]
fn a_plug_flow_under_a_background_pressure_rings_no_transverse_mode_with_difference_buffers() {
    let difference = transverse_modes("Difference", 0.01, 0.75, 1.0, false);
    let symmetric = transverse_modes("Symmetric", 0.01, 0.75, 1.0, true);
    println!(
        "transverse modes up to t = {:.1} s: difference form {:.1} / {:.1} Pa (max |v| {:.4} m/s); \
         symmetric form up to t = {:.1} s, {:.1} / {:.1} Pa (max |v| {:.4} m/s)",
        difference.until,
        difference.first,
        difference.second,
        difference.transverse_speed,
        symmetric.until,
        symmetric.first,
        symmetric.second,
        symmetric.transverse_speed
    );
    assert!(
        difference.first < FIRST_MODE_LIMIT,
        "first transverse mode {:.1} Pa",
        difference.first
    );
    assert!(
        difference.second < SECOND_MODE_LIMIT,
        "second transverse mode {:.1} Pa",
        difference.second
    );
    // The symmetric form is what the check must tell apart, within the
    // same time.
    assert!(
        symmetric.past_a_limit(),
        "symmetric form up to t = 1 s: {:.1} / {:.1} Pa",
        symmetric.first,
        symmetric.second
    );
}
