//! The bookkeeping of open boundaries over a run: the fluid mass changes by
//! exactly what crossed the thresholds, the mass of all particles by exactly
//! what was created and deleted, and spawning and deletion (serial, in slot
//! order) leave the run independent of the number of threads.
//!
//! The scene: a body-driven channel 20 particles across with a prescribed
//! parabolic inflow and an evolved outflow (the `boundaries` example's
//! `open-poiseuille`, mode `fed`), run 400 steps (0.9 flow-through times:
//! about 900 particles created and as many deleted).

use crate::common;

use common::open_channel::{open_channel, Settings, HEIGHT};
use sph_boundary::{BufferLog, WallCondition};
use sph_core::prelude::*;

fn parabola(y: f64, _t: f64) -> f64 {
    4.0 * y * (HEIGHT - y) / (HEIGHT * HEIGHT)
}

fn fed_channel() -> (Simulation<2>, BufferLog, BufferLog) {
    open_channel(&Settings {
        across: 20,
        viscosity: 0.1,
        velocity_scale: 1.0,
        body_force: |_| 0.8,
        initial_velocity: |y| parabola(y, 0.0),
        inflow_velocity: Some(parabola),
        inflow_pressure: Some(0.0),
        outflow_pressure: None,
        walls: WallCondition::NoSlip,
        shifting: true,
        guided: false,
        non_reflecting: None,
    })
}

fn mass_of(p: &Particles<2>, select: impl Fn(ParticleKind) -> bool) -> f64 {
    (0..p.len())
        .filter(|&i| select(p.kind[i]))
        .map(|i| p.mass[i])
        .sum()
}

#[test]
fn the_mass_balance_of_the_buffers_closes_exactly() {
    let (mut sim, inflow, outflow) = fed_channel();
    let fluid = |p: &Particles<2>| mass_of(p, |k| k == ParticleKind::Fluid);
    let integrated = |p: &Particles<2>| mass_of(p, |k| k.is_integrated());
    let (fluid0, all0) = (fluid(sim.particles()), integrated(sim.particles()));
    for _ in 0..400 {
        sim.step().expect("the channel runs");
    }
    let (a, b) = (
        inflow.lock().unwrap().last().unwrap().totals,
        outflow.lock().unwrap().last().unwrap().totals,
    );
    println!("inflow {a:?}\noutflow {b:?}");
    assert!(
        a.created > 500 && b.deleted > 500,
        "the run must exercise the buffers"
    );
    let crossed = a.net_mass_into_fluid() + b.net_mass_into_fluid();
    let exchanged = a.mass_created - a.mass_deleted + b.mass_created - b.mass_deleted;
    let p = sim.particles();
    // Sums of equal masses of 2.5 kg: exact up to rounding of the sums.
    let tolerance = 1e-12 * all0;
    assert!((fluid(p) - fluid0 - crossed).abs() < tolerance, "fluid mass");
    assert!((integrated(p) - all0 - exchanged).abs() < tolerance, "all mass");
    // Counts, too: created + skipped = crossed into the fluid at the inflow.
    assert_eq!(a.created + a.skipped, a.to_fluid);
    // The series: one sample per step, each with a mass flux.
    let samples = inflow.lock().unwrap();
    assert_eq!(samples.len(), 400);
    let carried: f64 = samples
        .windows(2)
        .map(|w| w[1].mass_flux * (w[1].time - w[0].time))
        .sum();
    let first = samples[0].totals.net_mass_into_fluid();
    assert!((carried + first - a.net_mass_into_fluid()).abs() < 1e-9 * a.mass_to_fluid);
}

fn run_on(threads: usize) -> Particles<2> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let (mut sim, _, _) = fed_channel();
        for _ in 0..150 {
            sim.step().expect("the channel runs");
        }
        sim.particles().clone()
    })
}

#[test]
fn open_boundaries_give_the_same_run_on_one_and_two_threads() {
    let (one, two) = (run_on(1), run_on(2));
    assert_eq!(one.id, two.id, "the same particles in the same slots");
    for i in 0..one.len() {
        assert_eq!(one.kind[i], two.kind[i]);
        assert_eq!(one.position[i], two.position[i], "position of slot {i}");
        assert_eq!(one.velocity[i], two.velocity[i], "velocity of slot {i}");
        assert_eq!(
            one.density[i].to_bits(),
            two.density[i].to_bits(),
            "density of slot {i}"
        );
    }
}
