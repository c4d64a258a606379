//! A tank of water at rest under gravity: walls on three sides, a free
//! surface on top. Prints, after settling, the row-averaged pressure against
//! ρ g (H − y), the kinetic energy per unit mass, and (with a submerged disc)
//! the pressure force on the disc against its buoyancy.
//!
//!     cargo run --release -p sph-boundary --example hydrostatic_tank -- [ACROSS] [C0/√(gH)] [END] [shift|noshift] [disc]
//!
//! ACROSS: particles across the depth (40); C0/√(gH): sound speed (10);
//! END: t √(g/H) (10).

#[path = "../tests/common/mod.rs"]
mod common;

use common::{row_means, simulation, WallSpec};
use sph_boundary::WallCondition;
use sph_core::prelude::*;
use sph_geometry::{
    conforming_fluid_particles, fluid_particles, Aabb, AxisBox, Ball, FluidParticle, Lattice, Point, Polygon,
};

const DEPTH: f64 = 1.0;
const WIDTH: f64 = 0.5;
const G: f64 = 9.81;
const RHO: f64 = 1000.0;

/// The U-shaped container as one polygon (exact signed distance at its
/// corners), thick enough that only its inner faces have offset layers in
/// the window.
fn container() -> Polygon {
    let thickness = 1.0;
    let (t, top) = (thickness, DEPTH + 0.2);
    Polygon::new(vec![
        Vector::<2>::new(-t, -t),
        Vector::<2>::new(WIDTH + t, -t),
        Vector::<2>::new(WIDTH + t, top),
        Vector::<2>::new(WIDTH, top),
        Vector::<2>::new(WIDTH, 0.0),
        Vector::<2>::new(0.0, 0.0),
        Vector::<2>::new(0.0, top),
        Vector::<2>::new(-t, top),
    ])
}

/// The tank, optionally with a disc of radius `body` at mid-depth, run to
/// t √(g/H) = `end`; returns the simulation and the body's force history.
fn settled_tank(
    settings: &Settings,
    body: Option<f64>,
) -> (Simulation<2>, Option<sph_boundary::ForceHistory<2>>) {
    let end = settings.end;
    let dx = DEPTH / settings.across as f64;
    let u_ref = (G * DEPTH).sqrt();
    let mut parameters = Parameters::<2>::new(dx, 10.0 * u_ref, u_ref, 1.0);
    parameters.reference_density = RHO;
    parameters.body_force = Vector::<2>::new(0.0, -G);
    parameters.free_surface = Some(FreeSurfaceParameters::default());
    parameters.shifting.enabled = settings.shifting;
    parameters.sound_speed = settings.sound_speed * u_ref;
    let depth = parameters.support_radius();
    let region = AxisBox::new(Point::<2>::zeros(), Point::<2>::new(WIDTH, DEPTH));
    let lattice = Lattice {
        origin: Point::<2>::zeros(),
        spacing: dx,
    };
    let centre = Point::<2>::new(0.5 * WIDTH, 0.5 * DEPTH);
    let bed = || -> Box<dyn sph_geometry::Implicit<2>> { Box::new(container()) };
    let mut walls = vec![WallSpec {
        solid: bed(),
        condition: WallCondition::NoSlip,
        velocity: Vector::zeros(),
    }];
    let fluid: Vec<FluidParticle<2>> = match body {
        None => fluid_particles(&region, Some(bed().as_ref()), &lattice)
            .into_iter()
            .map(|position| FluidParticle {
                position,
                volume: dx * dx,
            })
            .collect(),
        Some(r) => {
            let disc = Ball::new(centre, r);
            let solids = sph_geometry::Union(vec![Box::new(container()), Box::new(disc)]);
            walls.push(WallSpec {
                solid: Box::new(disc),
                condition: WallCondition::NoSlip,
                velocity: Vector::zeros(),
            });
            conforming_fluid_particles(&region, &solids, &disc, &lattice, 3.0 * depth)
        }
    };
    let window = Aabb::new(
        Point::<2>::new(-depth, -depth),
        Point::<2>::new(WIDTH + depth, DEPTH + 0.2),
    );
    let eos_density = |x: &Point<2>| RHO + RHO * G * (DEPTH - x.y) / parameters.sound_speed.powi(2);
    let (mut sim, mut built) = simulation(
        &fluid,
        eos_density,
        |_| Vector::zeros(),
        walls,
        &window,
        parameters.clone(),
        Periodicity::none(),
    );
    let history = body.map(|_| built[1].record_forces());
    for w in built {
        sim.add_boundary(Box::new(w));
    }
    let t_end = end * (DEPTH / G).sqrt();
    while sim.time() < t_end {
        sim.step().expect("the tank stays stable");
    }
    (sim, history)
}

/// What the command line asks for.
struct Settings {
    across: usize,
    sound_speed: f64,
    end: f64,
    shifting: bool,
    disc: bool,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |k: usize, default: f64| args.get(k).map_or(default, |v| v.parse().expect("a number"));
    let settings = Settings {
        across: number(0, 40.0) as usize,
        sound_speed: number(1, 10.0),
        end: number(2, 10.0),
        shifting: args.get(3).is_none_or(|v| v != "noshift"),
        disc: args.get(4).is_some_and(|v| v == "disc"),
    };
    let radius = 0.1 * DEPTH;
    let (sim, history) = settled_tank(&settings, settings.disc.then_some(radius));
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
