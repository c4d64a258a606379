//! Plane channel flows between walls, periodic along the channel, against
//! their exact steady solutions: Poiseuille (body force, no-slip plates),
//! Couette (moving upper plate) and a uniform stream between free-slip walls
//! (started from a lattice disordered by ±0.1Δx, so that the walls meet an
//! irregular fluid).

use crate::common;

use common::{relative_l2, row_means, simulation, WallSpec};
use sph_boundary::{ForceHistory, WallCondition};
use sph_core::prelude::*;
use sph_core::random::SplitMix64;
use sph_geometry::{fluid_particles, Aabb, AxisBox, Lattice, Point};

/// Long enough for three kernel supports at 10 particles across.
const LENGTH: f64 = 1.5;
const HEIGHT: f64 = 1.0;

fn plate(y0: f64, y1: f64) -> Box<AxisBox<2>> {
    Box::new(AxisBox::new(
        Point::<2>::new(-1.0, y0),
        Point::<2>::new(LENGTH + 1.0, y1),
    ))
}

/// A channel of `across` particles between its plates, with `walls` (bottom,
/// top); the fluid lattice is disordered by up to `jitter`·Δx.
fn channel(
    across: usize,
    jitter: f64,
    parameters: impl FnOnce(f64) -> Parameters<2>,
    initial_velocity: Vector<2>,
    bottom: (WallCondition, Vector<2>),
    top: (WallCondition, Vector<2>),
) -> (Simulation<2>, Vec<ForceHistory<2>>) {
    let dx = HEIGHT / across as f64;
    let parameters = parameters(dx);
    let depth = parameters.support_radius();
    let region = AxisBox::new(Point::<2>::zeros(), Point::<2>::new(LENGTH, HEIGHT));
    let lattice = Lattice {
        origin: Point::<2>::zeros(),
        spacing: dx,
    };
    let mut rng = SplitMix64::new(17);
    let fluid: Vec<_> = fluid_particles(&region, None, &lattice)
        .into_iter()
        .map(|position| sph_geometry::FluidParticle {
            position: position
                + Vector::<2>::new(rng.uniform() - 0.5, rng.uniform() - 0.5) * (2.0 * jitter * dx),
            volume: dx * dx,
        })
        .collect();
    let walls = vec![
        WallSpec {
            solid: plate(-1.0, 0.0),
            condition: bottom.0,
            velocity: bottom.1,
        },
        WallSpec {
            solid: plate(HEIGHT, HEIGHT + 1.0),
            condition: top.0,
            velocity: top.1,
        },
    ];
    let window = Aabb::new(
        Point::<2>::new(0.0, -depth),
        Point::<2>::new(LENGTH, HEIGHT + depth),
    );
    let mut periodic = Periodicity::all(Vector::zeros(), Vector::<2>::new(LENGTH, 100.0));
    periodic.periodic = [true, false];
    let rho0 = parameters.reference_density;
    let (mut sim, built) = simulation(
        &fluid,
        |_| rho0,
        |_| initial_velocity,
        walls,
        &window,
        parameters,
        periodic,
    );
    let mut forces = Vec::new();
    for mut w in built {
        forces.push(w.record_forces());
        sim.add_boundary(Box::new(w));
    }
    (sim, forces)
}

fn run_until(sim: &mut Simulation<2>, end: f64) {
    while sim.time() < end {
        sim.step().expect("the channel run stays stable");
    }
}

/// ν = 0.1, u_max = 1 (Re = 10), c0 = 10: the steady profile is reached to
/// 4e-4 after t = 0.8 L²/ν (the slowest mode decays as exp(−π²νt/L²)).
/// Returns the profile's relative L2 error and the ratio of the force the
/// fluid exerts on both plates to the body force on the fluid.
fn poiseuille(across: usize) -> (f64, f64) {
    let (nu, u_max) = (0.1, 1.0);
    let force = 8.0 * nu * u_max / (HEIGHT * HEIGHT);
    let (mut sim, forces) = channel(
        across,
        0.0,
        |dx| {
            let mut p = Parameters::<2>::new(dx, 10.0, u_max, 1000.0 * nu);
            p.body_force = Vector::<2>::new(force, 0.0);
            p
        },
        Vector::zeros(),
        (WallCondition::NoSlip, Vector::zeros()),
        (WallCondition::NoSlip, Vector::zeros()),
    );
    run_until(&mut sim, 0.8 * HEIGHT * HEIGHT / nu);
    let dx = HEIGHT / across as f64;
    let rows = row_means(sim.particles(), dx, across, |i| sim.particles().velocity[i].x);
    let p = sim.particles();
    let driving: f64 = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .map(|i| p.mass[i] * force)
        .sum();
    let on_plates: f64 = forces
        .iter()
        .map(|h| h.lock().unwrap().last().unwrap().total().x)
        .sum();
    (
        relative_l2(&rows, |y| force / (2.0 * nu) * y * (HEIGHT - y)),
        on_plates / driving,
    )
}

/// Measured: 0.34 %, 0.22 %, 0.15 % at 10, 20, 40 particles across, an
/// order of 0.6 (0.16, 0.095, 0.077 % without the walls' ban on shifting
/// into them, which keeps a tank's corner particle out of the wall): at a
/// fixed h/Δx the lattice sums of the Morris operator and of the near-wall
/// shifting keep an error that the refinement does not remove.
#[test]
fn poiseuille_profile_is_within_1_percent_at_20_particles_and_converges() {
    let (e10, _) = poiseuille(10);
    let (e20, balance) = poiseuille(20);
    let (e40, _) = poiseuille(40);
    let order = (e20 / e40).log2();
    println!(
        "Poiseuille relative L2: 10 across {:.3} %, 20 across {:.3} %, 40 across {:.3} %, order {order:.2}",
        100.0 * e10,
        100.0 * e20,
        100.0 * e40
    );
    assert!(e20 < 0.01, "20 across: {:.3} %", 100.0 * e20);
    // In steady state the plates carry the whole body force (Marrone et al.
    // 2013's force on a body, summed over both plates).
    println!("force on the plates / body force on the fluid = {balance:.5}");
    assert!((balance - 1.0).abs() < 0.01, "force balance {balance}");
    assert!(e40 < e20 && e20 < e10, "the error must fall as Δx halves");
}

#[test]
fn couette_profile_is_linear_within_1_percent() {
    let (nu, u_wall) = (0.1, 1.0);
    let across = 20;
    let (mut sim, _) = channel(
        across,
        0.0,
        |dx| Parameters::<2>::new(dx, 10.0, u_wall, 1000.0 * nu),
        Vector::zeros(),
        (WallCondition::NoSlip, Vector::zeros()),
        (WallCondition::NoSlip, Vector::<2>::new(u_wall, 0.0)),
    );
    run_until(&mut sim, 0.8 * HEIGHT * HEIGHT / nu);
    let rows = row_means(sim.particles(), HEIGHT / across as f64, across, |i| {
        sim.particles().velocity[i].x
    });
    let error = relative_l2(&rows, |y| u_wall * y / HEIGHT);
    println!("Couette relative L2 {:.3} %", 100.0 * error);
    assert!(error < 0.01, "{:.3} %", 100.0 * error);
}

#[test]
fn a_uniform_stream_between_free_slip_walls_stays_uniform() {
    let u = 1.0;
    let across = 20;
    // A disordered start, so that the walls see an irregular fluid.
    let (mut sim, _) = channel(
        across,
        0.1,
        |dx| Parameters::<2>::new(dx, 10.0, u, 1000.0 * 0.01),
        Vector::<2>::new(u, 0.0),
        (WallCondition::FreeSlip, Vector::zeros()),
        (WallCondition::FreeSlip, Vector::zeros()),
    );
    run_until(&mut sim, 10.0 * HEIGHT / u);
    let p = sim.particles();
    let worst = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .map(|i| (p.velocity[i] - Vector::<2>::new(u, 0.0)).norm() / u)
        .fold(0.0, f64::max);
    println!(
        "free-slip stream: max |u − U|/U = {:.3} % after 10 heights",
        100.0 * worst
    );
    assert!(worst < 0.01, "max |u − U|/U = {:.3} %", 100.0 * worst);
}
