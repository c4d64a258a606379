//! A fluid particle that crosses a wall stops the run with an error naming
//! the particle, the wall, its position and the step.

mod common;

use common::{simulation, WallSpec};
use sph_boundary::WallCondition;
use sph_core::prelude::*;
use sph_geometry::{Aabb, FluidParticle, HalfSpace, Point};

#[test]
fn a_particle_thrown_into_a_wall_is_reported_with_its_id_and_step() {
    let dx = 0.1;
    let parameters = Parameters::<2>::new(dx, 10.0, 1.0, 1.0);
    let fluid: Vec<FluidParticle<2>> = (0..10)
        .flat_map(|i| (0..10).map(move |j| (i, j)))
        .map(|(i, j)| FluidParticle {
            position: Point::<2>::new((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx),
            volume: dx * dx,
        })
        .collect();
    // The particle of the lowest row at x = 0.55 (pushed 6th) moves down at
    // 10 c0: it is deep inside the floor after one step.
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
                Vector::<2>::new(0.0, -100.0)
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
