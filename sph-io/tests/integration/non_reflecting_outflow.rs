//! The non-reflecting outflow pressure lets a plane acoustic pulse leave a
//! channel; a buffer that holds its pressure at p∞ (a pressure node) sends it
//! back inverted, and a buffer that evolves its pressure sends part of it
//! back.
//!
//! A fluid column at rest, L = 2 m long and periodic across, between two
//! outflow buffers, starts with a Gaussian pressure pulse of 100 Pa, 0.25 m wide,
//! (0.1 % of ρ0c0²) in its middle. The two halves reach the buffers at
//! t ≈ 0.5L/c0 and would be back in the middle at L/c0; at t = 1.5L/c0 the
//! largest |p − p̄| left in the fluid measures what was reflected (p̄, the
//! mean, is the slow part the relaxation returns to p∞ over τ).
//!
//! Measured: non-reflecting 0.076 A (p̄ = −0.033 A, relaxing to 0 over
//! τ = 1 s), p = 0 held 0.280 A, evolved 0.125 A (p̄ = +0.114 A, which
//! nothing brings back).

use serde_json::json;
use sph_core::prelude::*;
use sph_io::Scene;

const AMPLITUDE: f64 = 100.0;
const SOUND_SPEED: f64 = 10.0;
const LENGTH: f64 = 2.0;
const WIDTH: f64 = 0.25;

/// (max |p − p̄|, p̄) over the fluid at t = 1.5 L/c0, in units of the
/// pulse amplitude.
fn residual(pressure_mode: serde_json::Value) -> (f64, f64) {
    let buffer = |name: &str, x: f64, nx: f64| json!({ "name": name, "role": "outflow", "point": [x, 0.0], "normal": [nx, 0.0], "pressure": pressure_mode });
    let scene = json!({
        "name": "pulse",
        "parameters": {
            "particle_spacing": 0.02, "sound_speed": SOUND_SPEED, "reference_velocity": 1.0,
            "dynamic_viscosity": 0.001, "reference_density": 1000.0
        },
        "domain": { "lower": [-0.5, 0.0], "upper": [LENGTH + 0.5, 0.4], "periodic": [false, true] },
        "fluid": [{ "shape": { "box": { "lower": [-0.5, 0.0], "upper": [LENGTH + 0.5, 0.4] } } }],
        "open_boundaries": [buffer("left", 0.0, -1.0), buffer("right", LENGTH, 1.0)],
        "run": { "end_time": 1.0 }
    });
    let mut sim = Scene::from_json(&scene.to_string(), "pulse")
        .unwrap()
        .build()
        .unwrap()
        .simulation;
    let eos = EquationOfState {
        sound_speed: SOUND_SPEED,
        reference_density: 1000.0,
        background_pressure: 0.0,
    };
    let p = sim.particles_mut();
    for i in 0..p.len() {
        if p.kind[i] == ParticleKind::Fluid {
            let x = p.position[i].x;
            p.pressure[i] = AMPLITUDE * (-((x - 0.5 * LENGTH) / WIDTH).powi(2)).exp();
            p.density[i] = eos.density(p.pressure[i]);
            p.mass[i] = p.density[i] * 0.02 * 0.02;
        }
    }
    while sim.time() < 1.5 * LENGTH / SOUND_SPEED {
        sim.step().unwrap();
    }
    let p = sim.particles();
    let fluid: Vec<f64> = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .map(|i| p.pressure[i])
        .collect();
    let mean = fluid.iter().sum::<f64>() / fluid.len() as f64;
    let reflected = fluid.iter().map(|p| (p - mean).abs()).fold(0.0, f64::max);
    (reflected / AMPLITUDE, mean / AMPLITUDE)
}

#[test]
fn a_plane_pulse_leaves_through_non_reflecting_buffers() {
    let (non_reflecting, offset) =
        residual(json!({ "non_reflecting": { "pressure": 0.0, "relaxation_time": 1.0 } }));
    let (node, _) = residual(json!({ "prescribed": { "uniform": 0.0 } }));
    let (evolved, evolved_offset) = residual(json!("evolved"));
    println!(
        "largest |p − p̄|/A left at t = 1.5 L/c0 (the two halves leave at 0.5 A): non-reflecting {non_reflecting:.3} \
         (p̄ = {offset:.3} A), p = 0 held {node:.3}, evolved {evolved:.3} (p̄ = {evolved_offset:.3} A)"
    );
    assert!(
        node > 0.2 && evolved > 0.08,
        "the reflecting buffers send the pulse back"
    );
    assert!(
        non_reflecting < 0.5 * node,
        "the non-reflecting buffers reflect far less than a held p∞"
    );
    assert!(non_reflecting < evolved, "and less than an evolved pressure");
    assert!(
        offset.abs() < 0.5 * evolved_offset.abs(),
        "the level returns towards p∞, which an evolved pressure does not hold"
    );
}
