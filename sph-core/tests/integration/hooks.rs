//! Boundary hooks are called at their fixed points of a step, and may add
//! and remove particles where the contract allows it.

use crate::common;

use sph_core::prelude::*;
use std::sync::{Arc, Mutex};

/// Records the order of the calls it receives.
struct Recorder {
    log: Arc<Mutex<Vec<&'static str>>>,
}

impl Boundary<2> for Recorder {
    fn name(&self) -> &str {
        "recorder"
    }
    fn before_rates(&mut self, p: &mut Particles<2>, n: &NeighbourList<2>, _: &HookContext<2>) -> HookResult {
        assert_eq!(n.len(), p.len(), "the pair list matches the particles");
        self.log.lock().unwrap().push("before_rates");
        Ok(())
    }
    fn after_drift(&mut self, _: &mut Particles<2>, _: &HookContext<2>) -> HookResult {
        self.log.lock().unwrap().push("after_drift");
        Ok(())
    }
    fn after_shifting(&mut self, _: &mut Particles<2>, _: &HookContext<2>) -> HookResult {
        self.log.lock().unwrap().push("after_shifting");
        Ok(())
    }
}

fn recorded_step(integrator: IntegratorChoice) -> Vec<&'static str> {
    let dx = 0.05;
    let (particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.1, 1);
    let mut parameters = Parameters::<2>::new(dx, 10.0, 1.0, 1.0);
    parameters.integrator = integrator;
    let mut sim = Simulation::new(particles, parameters, periodic).unwrap();
    let log = Arc::new(Mutex::new(Vec::new()));
    sim.add_boundary(Box::new(Recorder { log: log.clone() }));
    sim.step().unwrap();
    log.lock().unwrap().clear();
    sim.step().unwrap();
    let calls = log.lock().unwrap().clone();
    calls
}

#[test]
fn leapfrog_calls_hooks_at_their_points() {
    assert_eq!(
        recorded_step(IntegratorChoice::Leapfrog),
        ["before_rates", "after_drift", "before_rates", "after_shifting"]
    );
}

#[test]
fn rk4_calls_hooks_at_their_points() {
    let expected = [
        "before_rates",
        "before_rates",
        "before_rates",
        "before_rates",
        "after_drift",
        "before_rates",
        "after_shifting",
    ];
    assert_eq!(recorded_step(IntegratorChoice::RungeKutta4), expected);
}

/// Removes the particle with the largest x and adds one at the origin in
/// every `after_shifting`, as an open boundary does.
struct Recycler;

impl Boundary<2> for Recycler {
    fn name(&self) -> &str {
        "recycler"
    }
    fn after_shifting(&mut self, p: &mut Particles<2>, _: &HookContext<2>) -> HookResult {
        let last = (0..p.len())
            .max_by(|&a, &b| p.position[a].x.total_cmp(&p.position[b].x))
            .unwrap();
        let mut clone = p.get(last);
        p.swap_remove(last);
        clone.position = Vector::<2>::new(0.01, 0.5);
        p.push(clone);
        Ok(())
    }
}

#[test]
fn particles_added_and_removed_after_shifting_are_taken_into_the_next_step() {
    let dx = 0.05;
    let (particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.0, 1);
    let n = particles.len();
    let mut sim = Simulation::new(particles, Parameters::<2>::new(dx, 10.0, 1.0, 1.0), periodic).unwrap();
    sim.add_boundary(Box::new(Recycler));
    for _ in 0..5 {
        let report = sim.step().unwrap();
        assert_eq!(report.particles, n);
    }
    let max_id = *sim.particles().id.iter().max().unwrap();
    assert_eq!(max_id as usize, n + 4, "five new ids, none reused");
}

/// Fails in `after_shifting` at its third call.
struct Failing {
    calls: u32,
}

impl Boundary<2> for Failing {
    fn name(&self) -> &str {
        "failing"
    }
    fn after_shifting(&mut self, p: &mut Particles<2>, _: &HookContext<2>) -> HookResult {
        self.calls += 1;
        if self.calls < 3 {
            return Ok(());
        }
        Err(BoundaryError {
            boundary: self.name().into(),
            id: Some(p.id[0]),
            message: "made to fail".into(),
        })
    }
}

#[test]
fn a_boundary_error_stops_the_step_and_names_the_step_and_particle() {
    let dx = 0.05;
    let (particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.0, 1);
    let mut sim = Simulation::new(particles, Parameters::<2>::new(dx, 10.0, 1.0, 1.0), periodic).unwrap();
    sim.add_boundary(Box::new(Failing { calls: 0 }));
    sim.step().unwrap();
    sim.step().unwrap();
    let err = sim.step().unwrap_err();
    let text = err.to_string();
    assert!(text.starts_with("step 3: failing: particle "), "{text}");
    assert!(text.ends_with("made to fail"), "{text}");
}
