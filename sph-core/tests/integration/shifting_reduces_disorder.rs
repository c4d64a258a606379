//! Particle shifting (Eq. 6) must regularize a disordered particle set, in a
//! run and in the packing before one (`Simulation::pack_fluid`).
//!
//! Disorder measure: the zeroth-order consistency error of the kernel
//! gradient, E = RMS_i ( h |Σ_j ∇_i W_ij V_j| ), which is zero on a perfect
//! lattice and grows with the random displacement of the particles. The fluid
//! is at rest with uniform density, so pressure and velocity stay zero and
//! only shifting moves the particles.

use crate::common;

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

/// The disorder of a ±25 % perturbed lattice before and after packing it,
/// the largest displacement of the first and last iterations (units of Δx),
/// and the largest change of any other field.
fn packed(iterations: usize) -> (f64, f64, f64, f64, f64) {
    let dx = 1.0 / 40.0;
    let (particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.25, 7);
    let parameters = Parameters::<2>::new(dx, 10.0, 1.0, 0.0);
    let h = parameters.smoothing_length();
    let before = disorder(&particles, &periodic, h);
    let mut sim = Simulation::new(particles.clone(), parameters, periodic).unwrap();
    let largest = sim.pack_fluid(iterations).unwrap();
    let p = sim.particles();
    let changed = (0..p.len())
        .map(|i| {
            let j = particles.id.iter().position(|&id| id == p.id[i]).unwrap();
            (p.velocity[i] - particles.velocity[j])
                .norm()
                .max((p.density[i] - particles.density[j]).abs())
                .max((p.mass[i] - particles.mass[j]).abs())
        })
        .fold(0.0, f64::max);
    (
        before,
        disorder(p, &periodic, h),
        largest[0],
        largest[iterations - 1],
        changed,
    )
}

#[test]
fn packing_regularizes_a_perturbed_lattice_and_moves_nothing_but_positions() {
    let (before, after, first, last, changed) = packed(200);
    assert!(before > 0.05, "the initial set must be disordered (E = {before})");
    assert!(
        after < 0.05 * before,
        "disorder {before:.4} → {after:.4} after 200 packing shifts: not cut twentyfold"
    );
    assert!(
        (first - 0.05).abs() < 1e-12,
        "the first shift must reach the clamp of Eq. 8 (0.05Δx), got {first}"
    );
    assert!(
        last < 0.1 * first,
        "the shifts must settle: first {first:.4} Δx, last {last:.4} Δx"
    );
    assert_eq!(changed, 0.0, "packing moved a field other than the positions");
}
