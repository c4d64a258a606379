//! The 3D build: the 3D Taylor–Green vortex in a periodic cube runs with both
//! integrators, stays finite, and loses kinetic energy at the viscous rate.
//!
//! u = (sin kx cos ky cos kz, −cos kx sin ky cos kz, 0) decays at early times
//! as E(t) ≈ E(0) exp(−6νk²t) (the nonlinear transfer to smaller scales is
//! second order in t); at 12³ particles the smoke test asks for that rate
//! within 20 %.

use crate::common;

use sph_core::prelude::*;
use std::f64::consts::PI;

fn kinetic_energy(p: &Particles<3>) -> f64 {
    p.mass
        .iter()
        .zip(&p.velocity)
        .map(|(m, u)| 0.5 * m * u.norm_squared())
        .sum()
}

fn run(integrator: IntegratorChoice) {
    let n = 12;
    let dx = 1.0 / n as f64;
    let (mut particles, periodic) = common::box_at_rest::<3>(1.0, dx, 0.0, 0);
    let k = 2.0 * PI;
    for i in 0..particles.len() {
        let x = particles.position[i];
        particles.velocity[i] = Vector::<3>::new(
            (k * x.x).sin() * (k * x.y).cos() * (k * x.z).cos(),
            -(k * x.x).cos() * (k * x.y).sin() * (k * x.z).cos(),
            0.0,
        );
    }
    let mut parameters = Parameters::<3>::new(dx, 10.0, 1.0, 10.0);
    parameters.integrator = integrator;
    let nu = parameters.kinematic_viscosity();
    let mut sim = Simulation::new(particles, parameters, periodic).unwrap();
    let e0 = kinetic_energy(sim.particles());
    for _ in 0..20 {
        sim.step().unwrap();
    }
    let ratio = kinetic_energy(sim.particles()) / e0;
    let expected = (-6.0 * nu * k * k * sim.time()).exp();
    assert!(
        (ratio / expected - 1.0).abs() < 0.2,
        "{integrator:?}: E/E0 = {ratio:.4} at t = {:.3}, viscous decay {expected:.4}",
        sim.time()
    );
}

#[test]
fn three_dimensional_vortex_runs_with_leapfrog() {
    run(IntegratorChoice::Leapfrog);
}

#[test]
fn three_dimensional_vortex_runs_with_rk4() {
    run(IntegratorChoice::RungeKutta4);
}
