//! Boundary hooks are called at their fixed points of a step, and may add
//! and remove particles where the contract allows it.

use crate::common;

use sph_core::particles::PermutationScratch;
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

/// Rotates the particles by a third of their slots in every
/// `after_shifting`, keeping their count: a boundary may move particles
/// between slots.
struct Rotator;

impl Boundary<2> for Rotator {
    fn name(&self) -> &str {
        "rotator"
    }
    fn after_shifting(&mut self, p: &mut Particles<2>, _: &HookContext<2>) -> HookResult {
        let n = p.len() as u32;
        let order: Vec<u32> = (0..n).map(|k| (k + n / 3) % n).collect();
        p.permute(&order, &mut PermutationScratch::default());
        Ok(())
    }
}

/// The densities by id after three leapfrog steps of a periodic box with
/// u_x = 0.1 cos(2πx) m/s (so that Dρ = −ρ ∂u_x/∂x varies from particle to
/// particle), with `boundary` added if given.
fn densities_by_id(boundary: Option<Box<dyn Boundary<2>>>) -> Vec<(u64, f64)> {
    let dx = 0.05;
    let (mut particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.0, 1);
    for i in 0..particles.len() {
        let x = particles.position[i].x;
        particles.velocity[i].x = 0.1 * (2.0 * std::f64::consts::PI * x).cos();
    }
    let mut sim = Simulation::new(particles, Parameters::<2>::new(dx, 10.0, 1.0, 1.0), periodic).unwrap();
    if let Some(b) = boundary {
        sim.add_boundary(b);
    }
    for _ in 0..3 {
        sim.step().unwrap();
    }
    let p = sim.particles();
    let mut by_id: Vec<(u64, f64)> = p.id.iter().copied().zip(p.density.iter().copied()).collect();
    by_id.sort_by_key(|&(id, _)| id);
    by_id
}

#[test]
fn density_rates_stay_with_their_particles_when_a_boundary_reorders_them() {
    let plain = densities_by_id(None);
    let reordered = densities_by_id(Some(Box::new(Rotator)));
    let spread = plain
        .iter()
        .map(|&(_, rho)| (rho - 1000.0).abs())
        .fold(0.0, f64::max);
    assert!(
        spread > 1e-3,
        "the flow must compress the box unevenly, spread {spread:e}"
    );
    for (&(id, a), &(_, b)) in plain.iter().zip(&reordered) {
        // The new order changes only the order of each particle's sums.
        assert!(
            (a - b).abs() <= 1e-9 * a,
            "particle {id}: ρ = {a} in place, {b} reordered"
        );
    }
}

/// Adds a fluid particle in its odd `after_shifting` calls and removes the
/// one in slot 0 in its even ones, and counts the rate evaluations (one
/// `before_rates` each).
struct AddThenRemove {
    calls: u32,
    evaluations: Arc<Mutex<u32>>,
}

impl Boundary<2> for AddThenRemove {
    fn name(&self) -> &str {
        "add-then-remove"
    }
    fn before_rates(&mut self, _: &mut Particles<2>, _: &NeighbourList<2>, _: &HookContext<2>) -> HookResult {
        *self.evaluations.lock().unwrap() += 1;
        Ok(())
    }
    fn after_shifting(&mut self, p: &mut Particles<2>, _: &HookContext<2>) -> HookResult {
        self.calls += 1;
        if self.calls % 2 == 1 {
            let mut fresh = p.get(0);
            fresh.position = Vector::<2>::new(0.05 * self.calls as f64, 0.5);
            p.push(fresh);
        } else {
            p.swap_remove(0);
        }
        Ok(())
    }
}

/// The decision of `Simulation::shift_and_finish`: a step that follows the
/// addition of a particle starts with a continuity evaluation (three
/// evaluations in all), one that follows a removal does not (two).
#[test]
fn only_a_particle_added_after_shifting_costs_the_next_step_an_extra_evaluation() {
    let dx = 0.05;
    let (particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.0, 1);
    let mut sim = Simulation::new(particles, Parameters::<2>::new(dx, 10.0, 1.0, 1.0), periodic).unwrap();
    let evaluations = Arc::new(Mutex::new(0));
    sim.add_boundary(Box::new(AddThenRemove {
        calls: 0,
        evaluations: evaluations.clone(),
    }));
    let mut per_step = Vec::new();
    for _ in 0..5 {
        let before = *evaluations.lock().unwrap();
        sim.step().unwrap();
        per_step.push(*evaluations.lock().unwrap() - before);
    }
    // The first step has nothing to reuse; the second follows an addition,
    // the third a removal, and so on.
    assert_eq!(per_step, [3, 3, 2, 3, 2]);
}
