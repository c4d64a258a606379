//! A tank of water at rest under gravity: walls on three sides, a free
//! surface on top. Prints, after settling, the row-averaged pressure against
//! ρ g (H − y), the kinetic energy per unit mass, and (with a submerged disc)
//! the pressure force on the disc against its buoyancy.
//!
//!     cargo run --release -p sph-boundary --example boundaries -- hydrostatic-tank [ACROSS] [C0/√(gH)] [END] [shift|noshift] [disc] [WALL]
//!
//! ACROSS: particles across the depth (40); C0/√(gH): sound speed (10);
//! END: t √(g/H) (10); WALL: height of the walls above the water (0.2).

use crate::common::row_means;
use crate::common::tank::{settled_tank, Settings, DEPTH, G, RHO};
use sph_core::prelude::*;

/// Runs the scene with the arguments after its name (the module doc).
pub fn run(args: &[String]) {
    let number = |k: usize, default: f64| args.get(k).map_or(default, |v| v.parse().expect("a number"));
    let radius = 0.1 * DEPTH;
    let settings = Settings {
        across: number(0, 40.0) as usize,
        sound_speed: number(1, 10.0),
        end: number(2, 10.0),
        shifting: args.get(3).is_none_or(|v| v != "noshift"),
        disc: args.get(4).is_some_and(|v| v == "disc").then_some(radius),
        wall_above_surface: number(5, 0.2),
    };
    let (sim, history) = settled_tank(&settings);
    let p = sim.particles();
    let dx = DEPTH / settings.across as f64;
    let mut worst: f64 = 0.0;
    for (y, pressure) in row_means(p, dx, settings.across, |i| p.pressure[i]) {
        let exact = RHO * G * (DEPTH - y);
        let error = (pressure - exact) / (RHO * G * DEPTH);
        worst = worst.max(error.abs());
        println!(
            "y = {y:.4}  p = {pressure:9.2}  ρg(H − y) = {exact:9.2}  error {:+.3} % of ρgH",
            100.0 * error
        );
    }
    let fluid: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .collect();
    let kinetic = fluid
        .iter()
        .map(|&i| 0.5 * p.mass[i] * p.velocity[i].norm_squared())
        .sum::<f64>();
    let mass = fluid.iter().map(|&i| p.mass[i]).sum::<f64>();
    println!("max |p − ρg(H − y)|/(ρgH) = {:.3} %", 100.0 * worst);
    println!(
        "kinetic energy per unit mass = {:.2e} gH",
        kinetic / mass / (G * DEPTH)
    );
    if let Some(history) = history {
        let samples = history.lock().unwrap();
        let late: Vec<_> = samples.iter().filter(|s| s.time > 0.5 * sim.time()).collect();
        let lift = late.iter().map(|s| s.pressure.y).sum::<f64>() / late.len() as f64;
        let buoyancy = RHO * G * std::f64::consts::PI * radius * radius;
        println!("disc: pressure force {lift:.3} N/m, buoyancy ρgA = {buoyancy:.3} N/m");
    }
}
