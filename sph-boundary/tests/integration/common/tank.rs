//! A tank of water at rest under gravity: walls on three sides (one
//! U-shaped polygon), a free surface on top, optionally a submerged disc.

use super::{lattice_fluid, simulation, WallSpec};
use sph_boundary::{ForceHistory, WallCondition};
use sph_core::prelude::*;
use sph_geometry::{conforming_fluid_particles, Aabb, AxisBox, Ball, FluidParticle, Lattice, Point, Polygon};

/// Water depth H (m).
pub const DEPTH: f64 = 1.0;
/// Tank width (m).
pub const WIDTH: f64 = 0.5;
/// Gravity (m/s²).
pub const G: f64 = 9.81;
/// Water density (kg/m³).
pub const RHO: f64 = 1000.0;

/// How the tank is set up and how long it runs.
pub struct Settings {
    /// Particles across the depth.
    pub across: usize,
    /// c0/√(gH).
    pub sound_speed: f64,
    /// Run length in t√(g/H).
    pub end: f64,
    /// Particle shifting on or off.
    pub shifting: bool,
    /// Radius of a disc at mid-depth (none without).
    pub disc: Option<f64>,
    /// Height of the wall particles above the water surface (m).
    pub wall_above_surface: f64,
}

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

/// The tank run to t √(g/H) = `settings.end`; with a disc, the disc's
/// force history.
pub fn settled_tank(settings: &Settings) -> (Simulation<2>, Option<ForceHistory<2>>) {
    let (mut sim, history) = tank(settings);
    settle(&mut sim, settings.end);
    (sim, history)
}

/// Runs the tank to t √(g/H) = `end`.
pub fn settle(sim: &mut Simulation<2>, end: f64) {
    let t_end = end * (DEPTH / G).sqrt();
    while sim.time() < t_end {
        sim.step().expect("the tank stays stable");
    }
}

/// The tank at rest at t = 0, optionally with a disc of radius
/// `settings.disc` at mid-depth; with a disc, its force history.
pub fn tank(settings: &Settings) -> (Simulation<2>, Option<ForceHistory<2>>) {
    let body = settings.disc;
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

    let mut walls = vec![WallSpec {
        solid: Box::new(container()),
        condition: WallCondition::NoSlip,
        velocity: Vector::zeros(),
    }];
    let fluid: Vec<FluidParticle<2>> = match body {
        None => lattice_fluid(&region, Some(&container()), dx),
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
        Point::<2>::new(WIDTH + depth, DEPTH + settings.wall_above_surface),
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
    (sim, history)
}
