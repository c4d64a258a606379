//! Plane Poiseuille flow through a channel with an inflow and an outflow
//! buffer, not periodic: after 10 flow-through times the profile in the
//! middle of the channel is within 1 % (relative L2 of the row means) of the
//! parabola, and the fluid particle count within 1 % of its initial value.
//!
//! The channel is 3H long between no-slip plates, 20 particles across,
//! Re = u_max H/ν = 10, driven by the body force 8νu_max/H² (so that the
//! pressure is uniform). The inflow imposes the parabola and p = 0 (as the
//! paper's open channel imposes u and p, Eq. 12); the outflow imposes p = 0
//! and evolves the velocity: a pressure outlet.
//!
//! Decision: a confined channel needs its pressure reference at the outlet.
//! With the paper's outflow, which evolves the pressure too, nothing holds
//! the mass between the plates (a free surface does in the paper's open
//! channel): this channel then drained slowly, 2.3 % of its particles and a
//! profile error of 2.8 % after 10 flow-through times (`open_poiseuille`
//! example, mode `zero-gradient`), while it holds both within 0.4 % here.
//! Measured: profile 0.315 %, count −0.33 %.
//!
//! The same channel started from rest with its inflow evolved (velocity and
//! pressure, as the body-driven backward-facing step of the paper's §4.3.2)
//! must develop the same flow: the inflow's buffer is then fed by what the
//! SPH rates give it; both buffers are guided (`OpenBoundary::guided`: a
//! developed duct flow). Measured: profile 0.25 %, count −0.33 % after 10
//! flow-through times (not guided, it went unstable at step 4001, a density
//! 10 % off).

mod common;

use common::open_channel::{open_channel, Settings, HEIGHT, LENGTH};
use common::{relative_l2, row_means_in};
use sph_boundary::WallCondition;
use sph_core::prelude::*;

fn parabola(y: f64, _t: f64) -> f64 {
    4.0 * y * (HEIGHT - y) / (HEIGHT * HEIGHT)
}

#[test]
fn poiseuille_flow_between_an_inflow_and_an_outflow_stays_within_1_percent() {
    check_after_ten_flow_through_times(|y| parabola(y, 0.0), Some(parabola), Some(0.0), false);
}

#[test]
fn poiseuille_flow_fed_by_an_evolved_inflow_develops_from_rest_within_1_percent() {
    check_after_ten_flow_through_times(|_| 0.0, None, None, true);
}

/// Runs the channel (20 across, Re 10) for 10 flow-through times from
/// `initial_velocity` with the inflow's velocity and pressure prescriptions
/// (evolved where `None`), its buffers `guided` or not, and checks the
/// middle profile and the fluid count.
fn check_after_ten_flow_through_times(
    initial_velocity: fn(f64) -> f64,
    inflow_velocity: Option<fn(f64, f64) -> f64>,
    inflow_pressure: Option<f64>,
    guided: bool,
) {
    let (across, nu) = (20, 0.1);
    let (mut sim, _, _) = open_channel(&Settings {
        across,
        viscosity: nu,
        velocity_scale: 1.0,
        body_force: |_| 0.8,
        initial_velocity,
        inflow_velocity,
        inflow_pressure,
        outflow_pressure: Some(0.0),
        walls: WallCondition::NoSlip,
        shifting: true,
        guided,
    });
    let count0 = sim.particles().count(ParticleKind::Fluid) as f64;
    let flow_through = LENGTH / (2.0 / 3.0);
    while sim.time() < 10.0 * flow_through {
        sim.step().expect("the open channel runs");
    }
    let p = sim.particles();
    let dx = HEIGHT / across as f64;
    let middle = row_means_in(
        p,
        dx,
        across,
        |i| p.velocity[i].x,
        |x| (x.x - 0.5 * LENGTH).abs() < 0.5 * HEIGHT,
    );
    assert_eq!(middle.len(), across, "every row of the middle holds fluid");
    let error = relative_l2(&middle, |y| parabola(y, 0.0));
    let count = p.count(ParticleKind::Fluid) as f64 / count0 - 1.0;
    println!(
        "open Poiseuille after 10 flow-through times: profile {:.3} %, fluid count {:+.2} %",
        100.0 * error,
        100.0 * count
    );
    assert!(error < 0.01, "profile off by {:.3} %", 100.0 * error);
    assert!(
        count.abs() < 0.01,
        "fluid count changed by {:+.2} %",
        100.0 * count
    );
}
