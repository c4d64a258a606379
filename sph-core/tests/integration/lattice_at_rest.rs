//! A fluid lattice at rest in a periodic box must stay at rest: every sum of
//! Eq. 3 and of the shifting law vanishes by symmetry, so any velocity that
//! appears is a defect of the discretization or of the integrator.

use crate::common;

use sph_core::prelude::*;

fn stays_at_rest(integrator: IntegratorChoice) {
    let dx = 1.0 / 30.0;
    let (particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.0, 0);
    let mut parameters = Parameters::<2>::new(dx, 10.0, 1.0, 1.0);
    parameters.integrator = integrator;
    let c0 = parameters.sound_speed;
    let mut sim = Simulation::new(particles, parameters, periodic).unwrap();
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    let u_max = sim
        .particles()
        .velocity
        .iter()
        .map(|u| u.norm())
        .fold(0.0, f64::max);
    assert!(
        u_max < 1e-10 * c0,
        "{integrator:?}: |u|max = {u_max:e} after 1000 steps"
    );
}

#[test]
fn lattice_at_rest_stays_at_rest_with_leapfrog() {
    stays_at_rest(IntegratorChoice::Leapfrog);
}

#[test]
fn lattice_at_rest_stays_at_rest_with_rk4() {
    stays_at_rest(IntegratorChoice::RungeKutta4);
}
