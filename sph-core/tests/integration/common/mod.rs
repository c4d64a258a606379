//! Particle sets shared by the physics tests of sph-core.

#![allow(dead_code)]

use sph_core::prelude::*;
use sph_core::random::SplitMix64;
use sph_geometry::lattice::cartesian_lattice;

/// A periodic box [0, side)^D filled with fluid at rest on a lattice of
/// spacing `dx`, each position displaced by a uniform random offset of up to
/// `jitter`·Δx per axis.
pub fn box_at_rest<const D: usize>(
    side: f64,
    dx: f64,
    jitter: f64,
    seed: u64,
) -> (Particles<D>, Periodicity<D>) {
    let mut rng = SplitMix64::new(seed);
    let mut particles = Particles::new();
    for x in cartesian_lattice(Vector::<D>::zeros(), Vector::<D>::repeat(side), dx) {
        let offset = Vector::<D>::from_fn(|_, _| (2.0 * rng.uniform() - 1.0) * jitter * dx);
        particles.push(Particle {
            position: x + offset,
            velocity: Vector::zeros(),
            density: 1000.0,
            pressure: 0.0,
            mass: 1000.0 * dx.powi(D as i32),
            kind: ParticleKind::Fluid,
            group: 0,
        });
    }
    (particles, Periodicity::all(Vector::zeros(), Vector::repeat(side)))
}
