//! A plane Poiseuille channel between an inflow and an outflow buffer, not
//! periodic (a diagnostic of the open boundaries). Every half flow-through
//! time it prints the relative L2 error of the profile in the middle against
//! the parabola, the fluid particle count and the pressure at both
//! thresholds; at the end, the buffers' bookkeeping. A step error is printed
//! and ends the run with status 1.
//!
//!     cargo run --release -p sph-boundary --example open_poiseuille -- [ACROSS] [FLOW-THROUGHS] [prescribed|driven]
//!
//! prescribed (default): the inflow imposes the parabola, the outflow p = 0;
//! driven: a body force drives the flow, both buffers evolve.

#[path = "../tests/common/mod.rs"]
mod common;

use common::open_channel::{open_channel, Settings, HEIGHT, LENGTH};
use common::{relative_l2, row_means_in};
use sph_core::prelude::*;

/// ν = 0.1, u_max = 1: Re = u_max H/ν = 10.
const NU: f64 = 0.1;

fn parabola(y: f64, _t: f64) -> f64 {
    4.0 * y * (HEIGHT - y) / (HEIGHT * HEIGHT)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |k: usize, default: f64| args.get(k).map_or(default, |v| v.parse().expect("a number"));
    let across = number(0, 20.0) as usize;
    let passes = number(1, 10.0);
    let driven = args.get(2).is_some_and(|v| v == "driven");
    let settings = Settings {
        across,
        viscosity: NU,
        velocity_scale: 1.0,
        body_force: if driven { |_| 8.0 * NU } else { |_| 0.0 },
        initial_velocity: |y| parabola(y, 0.0),
        inflow_velocity: (!driven).then_some(parabola),
        inflow_pressure: None,
        outflow_pressure: (!driven).then_some(0.0),
    };
    let (mut sim, inflow, outflow) = open_channel(&settings);
    let count0 = sim.particles().count(ParticleKind::Fluid);
    let flow_through = LENGTH / (2.0 / 3.0);
    let dx = HEIGHT / across as f64;
    let mut next = 0.0;
    while sim.time() < passes * flow_through {
        if let Err(error) = sim.step() {
            eprintln!("{error}");
            std::process::exit(1);
        }
        if sim.time() < next {
            continue;
        }
        next += 0.5 * flow_through;
        let p = sim.particles();
        let middle = row_means_in(
            p,
            dx,
            across,
            |i| p.velocity[i].x,
            |x| (x.x - 0.5 * LENGTH).abs() < 0.5 * HEIGHT,
        );
        let at =
            |x0: f64| row_means_in(p, HEIGHT, 1, |i| p.pressure[i], |x| (x.x - x0).abs() < 2.0 * dx)[0].1;
        let fluid = p.count(ParticleKind::Fluid);
        println!(
            "t/T = {:6.2}  profile L2 {:.3} %  fluid {fluid} ({:+.2} %)  p(0) {:.1} Pa  p(L) {:.1} Pa  (analytic drop {:.1} Pa)",
            sim.time() / flow_through,
            100.0 * relative_l2(&middle, |y| parabola(y, 0.0)),
            100.0 * (fluid as f64 / count0 as f64 - 1.0),
            at(0.0),
            at(LENGTH),
            1000.0 * NU * 8.0 * LENGTH / (HEIGHT * HEIGHT),
        );
    }
    for (name, log) in [("inflow", inflow), ("outflow", outflow)] {
        if let Some(last) = log.lock().unwrap().last() {
            println!("{name}: {:?}", last.totals);
        }
    }
}
