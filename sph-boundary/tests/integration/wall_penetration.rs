//! A fluid particle that crosses a wall stops the run with an error naming
//! the particle, the wall, its position and the step.

use crate::common;

use common::{simulation, WallSpec};
use sph_boundary::WallCondition;
use sph_core::prelude::*;
use sph_geometry::{Aabb, FluidParticle, HalfSpace, Point};

/// A column of 10 × 10 particles on a no-slip floor, one of its lowest row
/// (x = 0.55) given the velocity `kick`; returns the simulation and the id
/// of the kicked particle.
fn column_on_a_floor(kick: Vector<2>) -> (Simulation<2>, u64, Point<2>) {
    let dx = 0.1;
    let parameters = Parameters::<2>::new(dx, 10.0, 1.0, 1.0);
    let fluid: Vec<FluidParticle<2>> = (0..10)
        .flat_map(|i| (0..10).map(move |j| (i, j)))
        .map(|(i, j)| FluidParticle {
            position: Point::<2>::new((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx),
            volume: dx * dx,
        })
        .collect();
    let thrown = Point::<2>::new(0.55, 0.05);
    let floor = WallSpec {
        solid: Box::new(HalfSpace::new(Point::<2>::zeros(), Point::<2>::new(0.0, 1.0))),
        condition: WallCondition::NoSlip,
        velocity: Vector::zeros(),
    };
    let window = Aabb::new(Point::<2>::new(0.0, -1.0), Point::<2>::new(1.0, 1.0));
    let (mut sim, walls) = simulation(
        &fluid,
        |_| 1000.0,
        |x| {
            if (x - thrown).norm() < 1e-9 {
                kick
            } else {
                Vector::zeros()
            }
        },
        vec![floor],
        &window,
        parameters,
        Periodicity::none(),
    );
    for wall in walls {
        sim.add_boundary(Box::new(wall));
    }
    let thrown_id = (0..sim.particles().len())
        .find(|&i| (sim.particles().position[i] - thrown).norm() < 1e-9)
        .map(|i| sim.particles().id[i])
        .expect("the thrown particle");
    (sim, thrown_id, thrown)
}

/// Thrown down at 10 c0, the particle is deep inside the floor after one step.
#[test]
fn a_particle_thrown_into_a_wall_is_reported_with_its_id_and_step() {
    let (mut sim, thrown_id, _) = column_on_a_floor(Vector::<2>::new(0.0, -100.0));
    let error = sim.step().expect_err("the particle crossed the floor");
    let message = error.to_string();
    println!("{message}");
    match error {
        StepError::Boundary { step, error } => {
            assert_eq!(step, 1);
            assert_eq!(error.id, Some(thrown_id));
            assert_eq!(error.boundary, "wall 1");
        }
        other => panic!("expected a boundary error, got {other}"),
    }
    assert!(message.contains("entered the solid"), "{message}");
}

/// A particle that crosses the surface by less than a quarter of Δx (here
/// 0.07Δx: it starts Δx/2 above it and is placed 0.57Δx lower) has not
/// entered the wall's lattice and the run goes on; placed half a spacing
/// deeper it has, and the run stops.
#[test]
fn grazing_the_surface_is_not_entering_the_solid() {
    for (drop, entered) in [(0.057, false), (0.107, true)] {
        let (mut sim, id, thrown) = column_on_a_floor(Vector::zeros());
        let p = sim.particles_mut();
        let i = (0..p.len()).find(|&i| p.id[i] == id).unwrap();
        p.position[i] = thrown - Vector::<2>::new(0.0, drop);
        assert_eq!(sim.step().is_err(), entered, "placed {drop} below its start");
    }
}
