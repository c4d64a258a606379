//! Pulsatile flow with reversal: a plane channel between no-slip plates,
//! driven by F(t) = F0 cos ωt, between two open boundaries that each evolve
//! the velocity and impose p = 0. The flow reverses every half period, so
//! each buffer is in turn an inflow and an outflow: fluid flows back into
//! it, its particles leave through its far end, and it refills from the
//! fluid. Over periods 2 to 4 the row-averaged profile in the middle of
//! the channel stays within 5 % of Womersley's plane-channel solution (the
//! L2 distance at each of 16 times, relative to the L2 norm of the velocity
//! amplitude |U(y)|: relative to the profile itself it would blow up where
//! the flow reverses), no particle is lost, and every buffer particle lies
//! in its own buffer (which a particle leaving through the far end may
//! overstay by up to Δx/2, until an image takes its place).
//!
//! Womersley: u(y, t) = Re[F0/(iω) (1 − cosh(k(y − H/2))/cosh(kH/2)) e^{iωt}],
//! k = √(iω/ν); here ν = 0.1, ω = 2.5 (Womersley number (H/2)√(ω/ν) = 2.5),
//! F0 = 3 (peak centre velocity about 1.35), 20 particles across a channel
//! 3H long. Started from the solution at t = 0; the first period is left to
//! the start-up. Measured: worst 0.18 % over periods 2–4, fluid count
//! +0.00 %.

use crate::common;

use common::open_channel::{open_channel, Settings, HEIGHT, LENGTH};
use common::row_means_in;
use nalgebra::Complex;
use sph_boundary::WallCondition;
use sph_core::prelude::*;

const NU: f64 = 0.1;
const OMEGA: f64 = 2.5;
const F0: f64 = 3.0;

/// The complex amplitude U(y) of u = Re[U(y) e^{iωt}].
fn amplitude(y: f64) -> Complex<f64> {
    let i = Complex::new(0.0, 1.0);
    let k = (i * OMEGA / NU).sqrt();
    let shape = Complex::new(1.0, 0.0) - (k * (y - 0.5 * HEIGHT)).cosh() / (k * 0.5 * HEIGHT).cosh();
    shape * (F0 / (i * OMEGA))
}

fn womersley(y: f64, t: f64) -> f64 {
    (amplitude(y) * (Complex::new(0.0, OMEGA * t)).exp()).re
}

#[test]
fn pulsatile_flow_reversing_through_open_boundaries_follows_womersley() {
    let across = 20;
    let (mut sim, left, right) = open_channel(&Settings {
        across,
        viscosity: NU,
        velocity_scale: 1.0,
        body_force: |_| F0,
        initial_velocity: |y| womersley(y, 0.0),
        inflow_velocity: None,
        inflow_pressure: Some(0.0),
        outflow_pressure: Some(0.0),
        walls: WallCondition::NoSlip,
        shifting: true,
        guided: false,
        non_reflecting: None,
    });
    let period = 2.0 * std::f64::consts::PI / OMEGA;
    let dx = HEIGHT / across as f64;
    let count0 = sim.particles().count(ParticleKind::Fluid) as f64;
    let mut worst: f64 = 0.0;
    let mut next_sample = period;
    let r = sim.parameters().support_radius();
    let mut misplaced = 0;
    while sim.time() < 4.0 * period {
        let dt = sim.time_step();
        sim.set_body_force(Vector::<2>::new(
            F0 * (OMEGA * (sim.time() + 0.5 * dt)).cos(),
            0.0,
        ));
        sim.step().expect("the pulsatile channel runs");
        if sim.time() >= next_sample {
            next_sample += period / 16.0;
            let p = sim.particles();
            let t = sim.time();
            let middle = row_means_in(
                p,
                dx,
                across,
                |i| p.velocity[i].x,
                |x| (x.x - 0.5 * LENGTH).abs() < 0.5 * HEIGHT,
            );
            let (mut num, mut den) = (0.0, 0.0);
            for &(y, u) in &middle {
                num += (u - womersley(y, t)).powi(2);
                den += amplitude(y).norm_sqr();
            }
            let error = (num / den).sqrt();
            println!(
                "t/T = {:.3}  error {:.2} %  u_centre {:.3} (exact {:.3})",
                t / period,
                100.0 * error,
                middle[across / 2].1,
                womersley(middle[across / 2].0, t)
            );
            worst = worst.max(error);
            misplaced += (0..p.len())
                .filter(|&i| {
                    let x = p.position[i].x;
                    match p.kind[i] {
                        ParticleKind::Fluid => !(0.0..=LENGTH).contains(&x),
                        ParticleKind::Inflow => !(-r - 0.5 * dx..0.0).contains(&x),
                        ParticleKind::Outflow => !(x > LENGTH && x <= LENGTH + r + 0.5 * dx),
                        _ => false,
                    }
                })
                .count();
        }
    }
    let p = sim.particles();
    let count = p.count(ParticleKind::Fluid) as f64 / count0 - 1.0;
    let (a, b) = (
        left.lock().unwrap().last().unwrap().totals,
        right.lock().unwrap().last().unwrap().totals,
    );
    println!(
        "worst {:.2} %, fluid count {:+.2} %\nleft {a:?}\nright {b:?}",
        100.0 * worst,
        100.0 * count
    );
    assert!(
        a.from_fluid > 100 && b.from_fluid > 100,
        "the flow must reverse through both buffers"
    );
    assert!(
        worst < 0.05,
        "profile off by {:.2} % of its amplitude",
        100.0 * worst
    );
    assert_eq!(misplaced, 0, "particles outside the region of their kind");
    assert!(
        count.abs() < 0.01,
        "fluid count changed by {:+.2} %",
        100.0 * count
    );
}
