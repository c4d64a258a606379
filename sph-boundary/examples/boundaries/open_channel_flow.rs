//! The viscous open-channel flow of the paper's §4.1 (free surface, bed of
//! slope 0.001, inflow u and p imposed, outflow evolved). Prints the MSEP of
//! Eq. 13 at x = H every t√(g/H) = 5, the particle count and the depth.
//!
//!     cargo run --release -p sph-boundary --example boundaries -- open-channel-flow [Re] [ACROSS] [END] [proposed|federico]
//!
//! Re (10), ACROSS: particles across the depth (32), END: t√(g/H) (100).
//!
//! At Re = 10, 32 across (the `open_channel_flow` test): MSEP at most
//! 0.27 % and 0.05 % on average up to t√(g/H) = 100, fluid count within
//! 0.4 %. `federico`: 1.56 % at worst until a frozen outflow particle
//! enters the bed at t√(g/H) = 38.

use crate::common::open_channel_flow::{msep, open_channel_flow, viscosity, Inflow, Settings, DEPTH, G};
use sph_core::prelude::*;

/// Runs the scene with the arguments after its name (the module doc).
pub fn run(args: &[String]) {
    let number = |k: usize, default: f64| args.get(k).map_or(default, |v| v.parse().expect("a number"));
    let settings = Settings {
        reynolds: number(0, 10.0),
        across: number(1, 32.0) as usize,
        inflow: if args.get(3).is_some_and(|v| v == "federico") {
            Inflow::Federico
        } else {
            Inflow::Proposed
        },
    };
    let end = number(2, 100.0);
    let nu = viscosity(settings.reynolds);
    let (mut sim, _, _) = open_channel_flow(&settings);
    let scale = (DEPTH / G).sqrt();
    let count0 = sim.particles().count(ParticleKind::Fluid);
    let mut next = 0.0;
    while sim.time() < end * scale {
        if let Err(error) = sim.step() {
            eprintln!("{error}");
            std::process::exit(1);
        }
        if sim.time() >= next * scale {
            next += 5.0;
            let p = sim.particles();
            let top = (0..p.len())
                .filter(|&i| p.kind[i] == ParticleKind::Fluid)
                .map(|i| p.position[i].y)
                .fold(f64::MIN, f64::max);
            println!(
                "t√(g/H) = {:6.1}  MSEP(x = H) {:.4} %  fluid {} ({:+.2} %)  top particle {:.4} H",
                sim.time() / scale,
                msep(p, settings.across, nu, DEPTH),
                p.count(ParticleKind::Fluid),
                100.0 * (p.count(ParticleKind::Fluid) as f64 / count0 as f64 - 1.0),
                top / DEPTH
            );
        }
    }
}
