//! Particle shifting (Eq. 6) must regularize a disordered particle set.
//!
//! Disorder measure: the zeroth-order consistency error of the kernel
//! gradient, E = RMS_i ( h |Σ_j ∇_i W_ij V_j| ), which is zero on a perfect
//! lattice and grows with the random displacement of the particles. The fluid
//! is at rest with uniform density, so pressure and velocity stay zero and
//! only shifting moves the particles.

mod common;

use sph_core::kernel::{ScaledKernel, WendlandC2};
use sph_core::neighbours::NeighbourList;
use sph_core::prelude::*;

fn disorder(particles: &Particles<2>, periodic: &Periodicity<2>, h: f64) -> f64 {
    let kernel = ScaledKernel::<WendlandC2, 2>::new(h);
    let list = NeighbourList::for_positions(&particles.position, &kernel, periodic).unwrap();
    let sum_sq: f64 = (0..particles.len())
        .map(|i| {
            let g: Vector<2> = list
                .of(i)
                .iter()
                .map(|p| p.grad_w() * (particles.mass[p.j as usize] / particles.density[p.j as usize]))
                .sum();
            (h * g.norm()).powi(2)
        })
        .sum();
    (sum_sq / particles.len() as f64).sqrt()
}

/// The disorder of a ±25 % perturbed lattice before and after 100 steps.
fn disorder_before_and_after(shifting: bool) -> (f64, f64) {
    let dx = 1.0 / 40.0;
    let (particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.25, 7);
    let mut parameters = Parameters::<2>::new(dx, 10.0, 1.0, 0.0);
    parameters.shifting.enabled = shifting;
    let h = parameters.smoothing_length();
    let before = disorder(&particles, &periodic, h);
    let mut sim = Simulation::new(particles, parameters, periodic).unwrap();
    for _ in 0..100 {
        sim.step().unwrap();
    }
    (before, disorder(sim.particles(), &periodic, h))
}

#[test]
fn shifting_halves_the_disorder_of_a_perturbed_lattice() {
    let (before, after) = disorder_before_and_after(true);
    assert!(before > 0.05, "the initial set must be disordered (E = {before})");
    assert!(
        after < 0.5 * before,
        "disorder {before:.4} → {after:.4}: not halved"
    );
}

#[test]
fn without_shifting_the_disorder_stays() {
    let (before, after) = disorder_before_and_after(false);
    assert!(
        after > 0.9 * before,
        "disorder {before:.4} → {after:.4} without shifting"
    );
}
