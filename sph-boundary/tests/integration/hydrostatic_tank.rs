//! A tank of water at rest under gravity (walls on three sides reaching 0.2 H
//! above the water, a free surface on top) settles to the hydrostatic state:
//! after t √(g/H) = 20 the row-averaged pressure is within 1 % of ρgH of
//! ρ g (H − y) at every depth, and the kinetic energy per unit mass is below
//! 1e-5 gH, and every wall particle keeps the volume of its lattice cell.
//!
//! The tank is 50 particles deep, c0 = 20 √(gH). Measured: +0.842 % of ρgH,
//! kinetic energy 1.9e-9 gH. The pressure of the surface row is the worst:
//! its truncated kernel leaves it about 0.4 ρ g Δx above ρ g (H − y) (+1.06 %
//! of ρgH at 40 deep, +0.83 % at 50: it falls with Δx).
//!
//! Decision: the tank runs without particle shifting. A fluid at rest needs
//! none, and this test checks the wall condition. With shifting on, the
//! top-row particles beside a wall are not detected as free surface (the
//! wall particles above the water fill their scan region), are shifted up
//! along the wall and set the surface in motion: at 40 deep the kinetic
//! energy reaches 1.8e-5 gH by t √(g/H) = 2 and the bulk pressure drifts
//! 2 % low by t √(g/H) = 20. Brim-full (no wall particles above the water)
//! the same tank stays within 1 % to t √(g/H) = 10.

use crate::common;

use common::row_means;
use common::tank::{settle, tank, Settings, DEPTH, G, RHO};
use sph_core::prelude::*;
use std::collections::BTreeMap;

#[test]
fn a_tank_at_rest_settles_to_the_hydrostatic_pressure() {
    let settings = Settings {
        across: 50,
        sound_speed: 20.0,
        end: 20.0,
        shifting: false,
        disc: None,
        wall_above_surface: 0.2 * DEPTH,
    };
    let (mut sim, _) = tank(&settings);
    let volume = |p: &Particles<2>| -> BTreeMap<u64, f64> {
        (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Wall)
            .map(|i| (p.id[i], p.mass[i] / p.density[i]))
            .collect()
    };
    let initial_volumes = volume(sim.particles());
    settle(&mut sim, settings.end);
    let p = sim.particles();
    let dx = DEPTH / settings.across as f64;
    let rows = row_means(p, dx, settings.across, |i| p.pressure[i]);
    assert_eq!(rows.len(), settings.across, "every row of the tank holds fluid");
    let (worst_y, worst) = rows
        .iter()
        .map(|&(y, pressure)| (y, (pressure - RHO * G * (DEPTH - y)) / (RHO * G * DEPTH)))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .expect("rows");
    let fluid: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .collect();
    let kinetic: f64 = fluid
        .iter()
        .map(|&i| 0.5 * p.mass[i] * p.velocity[i].norm_squared())
        .sum();
    let mass: f64 = fluid.iter().map(|&i| p.mass[i]).sum();
    let kinetic_per_mass = kinetic / mass / (G * DEPTH);
    println!(
        "hydrostatic tank: worst pressure error {:+.3} % of ρgH at y = {worst_y:.3}, kinetic energy {kinetic_per_mass:.2e} gH",
        100.0 * worst
    );
    assert!(
        worst.abs() < 0.01,
        "pressure off by {:.3} % of ρgH at y = {worst_y}",
        100.0 * worst
    );
    assert!(
        kinetic_per_mass < 1e-5,
        "kinetic energy per unit mass {kinetic_per_mass:.2e} gH"
    );
    // Under the hydrostatic pressure the wall particles keep the volume of
    // their lattice cell (the walls' module doc).
    for (id, v) in volume(p) {
        let v0 = initial_volumes[&id];
        assert!(
            (v / v0 - 1.0).abs() < 1e-9,
            "wall particle {id} has volume {v:e}, not its cell's {v0:e}"
        );
    }
}
