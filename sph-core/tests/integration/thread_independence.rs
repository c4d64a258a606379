//! Results must not depend on the number of threads: every sum is gathered
//! per particle in a fixed order and nothing is reduced with floating-point
//! atomics, so 1 and 2 rayon threads give bit-identical states.

use crate::common;

use sph_core::prelude::*;
use sph_core::random::SplitMix64;

fn run(threads: usize, integrator: IntegratorChoice) -> Particles<2> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let dx = 1.0 / 40.0;
        let (mut particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.2, 3);
        let mut rng = SplitMix64::new(4);
        for u in particles.velocity.iter_mut() {
            *u = Vector::<2>::new(rng.normal(), rng.normal()) * 0.3;
        }
        let mut parameters = Parameters::<2>::new(dx, 10.0, 1.0, 1.0);
        parameters.integrator = integrator;
        let mut sim = Simulation::new(particles, parameters, periodic).unwrap();
        for _ in 0..30 {
            sim.step().unwrap();
        }
        sim.particles().clone()
    })
}

fn assert_bit_identical(a: &Particles<2>, b: &Particles<2>) {
    assert_eq!(a.id, b.id);
    for i in 0..a.len() {
        assert_eq!(a.position[i], b.position[i], "position of slot {i}");
        assert_eq!(a.velocity[i], b.velocity[i], "velocity of slot {i}");
        assert_eq!(
            a.density[i].to_bits(),
            b.density[i].to_bits(),
            "density of slot {i}"
        );
    }
}

#[test]
fn one_and_two_threads_give_bit_identical_leapfrog_runs() {
    assert_bit_identical(
        &run(1, IntegratorChoice::Leapfrog),
        &run(2, IntegratorChoice::Leapfrog),
    );
}

#[test]
fn one_and_two_threads_give_bit_identical_rk4_runs() {
    assert_bit_identical(
        &run(1, IntegratorChoice::RungeKutta4),
        &run(2, IntegratorChoice::RungeKutta4),
    );
}
