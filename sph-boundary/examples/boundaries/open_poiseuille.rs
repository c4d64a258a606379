//! A plane channel between an inflow and an outflow buffer, not periodic: a
//! diagnostic of the open boundaries. Every flow-through time it prints the
//! relative L2 error of the profile in the middle, the fluid particle count,
//! the mean velocity of each kind of particle and the pressure at both
//! thresholds; at the end, the buffers' bookkeeping. A step error is printed
//! and ends the run with status 1.
//!
//!     cargo run --release -p sph-boundary --example boundaries -- open-poiseuille [ACROSS] [FLOW-THROUGHS] [fed|zero-gradient|pressure|driven|plug] [shift|noshift] [free|guided]
//!
//! Re = u_max H/ν = 10, body force 8νu_max/H² along the channel, no-slip plates:
//! - fed (default): the inflow imposes the parabola and p = 0, the outflow
//!   imposes p = 0 and evolves the velocity (the open-Poiseuille test);
//! - zero-gradient: as fed, but the outflow evolves its pressure too (the
//!   paper's outflow; between plates nothing then holds the fluid's mass);
//! - pressure: both buffers impose p = 0 and evolve the velocity;
//! - driven: both buffers evolve;
//! - plug: a uniform stream between free-slip plates, no body force, both
//!   buffers evolve.
//!
//! `guided` makes both buffers move their particles along their normal only
//! (`OpenBoundary::guided`).

use crate::common::open_channel::{open_channel, Settings, HEIGHT, LENGTH};
use crate::common::{relative_l2, row_means_in};
use sph_boundary::WallCondition;
use sph_core::prelude::*;

/// ν = 0.1, u_max = 1.
const NU: f64 = 0.1;
/// The mean of the parabola 4y(H − y)/H².
const MEAN: f64 = 2.0 / 3.0;

fn parabola(y: f64, _t: f64) -> f64 {
    4.0 * y * (HEIGHT - y) / (HEIGHT * HEIGHT)
}

/// Runs the scene with the arguments after its name (the module doc).
pub fn run(args: &[String]) {
    let number = |k: usize, default: f64| args.get(k).map_or(default, |v| v.parse().expect("a number"));
    let across = number(0, 20.0) as usize;
    let passes = number(1, 10.0);
    let mode = args.get(2).map_or("fed", |v| v.as_str());
    let plug = mode == "plug";
    let fed = mode == "fed" || mode == "zero-gradient";
    let exact = move |y: f64| if plug { MEAN } else { parabola(y, 0.0) };
    let settings = Settings {
        across,
        viscosity: NU,
        velocity_scale: 1.0,
        body_force: if plug { |_| 0.0 } else { |_| 8.0 * NU },
        initial_velocity: if plug { |_| MEAN } else { |y| parabola(y, 0.0) },
        inflow_velocity: fed.then_some(parabola),
        inflow_pressure: (fed || mode == "pressure").then_some(0.0),
        outflow_pressure: (mode == "fed" || mode == "pressure").then_some(0.0),
        walls: if plug {
            WallCondition::FreeSlip
        } else {
            WallCondition::NoSlip
        },
        shifting: args.get(3).is_none_or(|v| v != "noshift"),
        guided: args.get(4).is_some_and(|v| v == "guided"),
        non_reflecting: None,
    };
    let (mut sim, inflow, outflow) = open_channel(&settings);
    let count0 = sim.particles().count(ParticleKind::Fluid);
    let flow_through = LENGTH / MEAN;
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
        next += flow_through;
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
        let mean_u = |kind: ParticleKind| {
            let of_kind: Vec<f64> = (0..p.len())
                .filter(|&i| p.kind[i] == kind)
                .map(|i| p.velocity[i].x)
                .collect();
            of_kind.iter().sum::<f64>() / of_kind.len() as f64
        };
        let fluid = p.count(ParticleKind::Fluid);
        println!(
            "t/T = {:5.2}  L2 {:6.3} %  fluid {fluid} ({:+.2} %)  mean u: inflow {:.4} fluid {:.4} outflow {:.4} (exact {MEAN:.4})  p(0) {:7.1} Pa  p(L) {:7.1} Pa",
            sim.time() / flow_through,
            100.0 * relative_l2(&middle, exact),
            100.0 * (fluid as f64 / count0 as f64 - 1.0),
            mean_u(ParticleKind::Inflow),
            mean_u(ParticleKind::Fluid),
            mean_u(ParticleKind::Outflow),
            at(0.0),
            at(LENGTH),
        );
    }
    for (name, log) in [("inflow", inflow), ("outflow", outflow)] {
        if let Some(last) = log.lock().unwrap().last() {
            println!("{name}: {:?}", last.totals);
        }
    }
}
