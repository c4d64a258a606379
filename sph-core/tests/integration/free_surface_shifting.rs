//! Near a free surface, shifting is tangential only (Sun et al. 2017):
//! without that restriction the shifting law, which moves particles down
//! their concentration gradient, pushes surface particles out of the fluid
//! and the free surface spreads.
//!
//! A weightless layer, periodic in x and free on top and bottom, starts from
//! a perturbed lattice; only shifting moves its particles (at rest, uniform
//! density). Its thickness is measured as the mean y of the top row minus
//! the mean y of the bottom row.

use sph_core::prelude::*;
use sph_core::random::SplitMix64;
use sph_geometry::lattice::cartesian_lattice;

fn layer_thickness_after_shifting(detect_surface: bool) -> (f64, f64) {
    let dx = 0.025;
    let (width, depth) = (1.0, 0.5);
    let mut rng = SplitMix64::new(9);
    let mut particles = Particles::<2>::new();
    for x in cartesian_lattice(Vector::<2>::zeros(), Vector::<2>::new(width, depth), dx) {
        let jitter = Vector::<2>::new(rng.uniform() - 0.5, rng.uniform() - 0.5) * 0.2 * dx;
        particles.push(Particle {
            position: x + jitter,
            velocity: Vector::zeros(),
            density: 1000.0,
            pressure: 0.0,
            mass: 1000.0 * dx * dx,
            kind: ParticleKind::Fluid,
            group: 0,
        });
    }
    let thickness = |p: &Particles<2>| {
        let mut ys: Vec<f64> = p.position.iter().map(|x| x.y).collect();
        ys.sort_by(f64::total_cmp);
        let row = (width / dx) as usize;
        let bottom: f64 = ys[..row].iter().sum::<f64>() / row as f64;
        let top: f64 = ys[ys.len() - row..].iter().sum::<f64>() / row as f64;
        top - bottom
    };
    let before = thickness(&particles);
    let mut parameters = Parameters::<2>::new(dx, 10.0, 1.0, 0.0);
    parameters.free_surface = detect_surface.then(FreeSurfaceParameters::default);
    let mut periodic = Periodicity::all(Vector::zeros(), Vector::<2>::new(width, 10.0));
    periodic.periodic = [true, false];
    let mut sim = Simulation::new(particles, parameters, periodic).unwrap();
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let after = thickness(sim.particles());
    println!("detect {detect_surface}: thickness {before:.5} → {after:.5}");
    (before, after)
}

#[test]
fn tangential_shifting_keeps_the_free_surface_in_place() {
    let (before, after) = layer_thickness_after_shifting(true);
    assert!(
        (after - before).abs() < 0.1 * 0.025,
        "thickness {before:.5} → {after:.5} with free-surface detection"
    );
}

#[test]
fn unrestricted_shifting_spreads_the_free_surface() {
    let (before, after) = layer_thickness_after_shifting(false);
    assert!(
        after - before > 0.5 * 0.025,
        "thickness {before:.5} → {after:.5} without detection"
    );
}
