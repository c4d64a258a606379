//! A run that goes unstable stops with the step, the particle and the
//! quantity instead of carrying on: here a periodic box whose fluid is
//! thrown at its centre at up to 10 % of the sound speed (ten times what its
//! Mach number allows) leaves the density limit at once.

use crate::common;

use sph_core::prelude::*;

#[test]
fn a_density_beyond_the_limit_stops_the_run_naming_the_particle() {
    let dx = 1.0 / 20.0;
    let (mut particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.0, 0);
    let c0 = 10.0;
    for i in 0..particles.len() {
        // Converging on the centre of the box.
        let towards = Vector::<2>::new(0.5, 0.5) - particles.position[i];
        particles.velocity[i] = towards * (0.1 * c0 / 0.5);
    }
    let parameters = Parameters::<2>::new(dx, c0, 1.0, 1.0);
    let limit = parameters.max_density_variation;
    let mut sim = Simulation::new(particles, parameters, periodic).unwrap();
    let error = (0..1000).find_map(|_| sim.step().err()).expect("the run stops");
    match &error {
        StepError::DensityVariation {
            step,
            id,
            variation,
            limit: l,
        } => {
            assert_eq!(*step, sim.step_count(), "the step that went beyond it");
            assert!(*variation > limit && *l == limit);
            let slot = sim.particles().id.iter().position(|k| k == id).unwrap();
            let rho = sim.particles().density[slot];
            assert!(((rho - 1000.0).abs() / 1000.0 - variation).abs() < 1e-12);
        }
        other => panic!("stopped for another reason: {other}"),
    }
    let message = error.to_string();
    assert!(message.starts_with("step "), "{message}");
    assert!(
        message.contains("particle ") && message.contains("density"),
        "{message}"
    );
    assert!(message.contains("max_density_variation"), "{message}");
}
