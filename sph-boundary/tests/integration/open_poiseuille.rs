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
//! profile error of 2.8 % after 10 flow-through times (the `boundaries`
//! example's `open-poiseuille`, mode `zero-gradient`), while it holds both
//! within 0.4 % here. Measured: profile 0.316 %, count −0.50 %.
//!
//! The same channel started from rest with its inflow evolved (velocity and
//! pressure, as the body-driven backward-facing step of the paper's §4.3.2)
//! must develop the same flow: the inflow's buffer is then fed by what the
//! SPH rates give it; both buffers are guided (`OpenBoundary::guided`: a
//! developed duct flow). Measured: profile 0.25 %, count −0.33 % after 10
//! flow-through times (not guided, it went unstable at step 4001, a density
//! 10 % off).

use crate::common;

use common::open_channel::{open_channel, Settings, HEIGHT, LENGTH};
use common::{relative_l2, row_means_in};
use sph_boundary::WallCondition;
use sph_core::prelude::*;

fn parabola(y: f64, _t: f64) -> f64 {
    4.0 * y * (HEIGHT - y) / (HEIGHT * HEIGHT)
}

#[test]
fn poiseuille_flow_between_an_inflow_and_an_outflow_stays_within_1_percent() {
    check_after_ten_flow_through_times(Settings {
        initial_velocity: |y| parabola(y, 0.0),
        inflow_velocity: Some(parabola),
        inflow_pressure: Some(0.0),
        ..body_driven()
    });
}

#[test]
fn poiseuille_flow_fed_by_an_evolved_inflow_develops_from_rest_within_1_percent() {
    check_after_ten_flow_through_times(Settings {
        guided: true,
        ..body_driven()
    });
}

/// The channel of the module doc from rest, its inflow evolved, its outflow
/// holding p = 0, its buffers not guided.
fn body_driven() -> Settings {
    Settings {
        across: 20,
        viscosity: 0.1,
        velocity_scale: 1.0,
        body_force: |_| 0.8,
        initial_velocity: |_| 0.0,
        inflow_velocity: None,
        inflow_pressure: None,
        outflow_pressure: Some(0.0),
        walls: WallCondition::NoSlip,
        shifting: true,
        guided: false,
        non_reflecting: None,
    }
}

/// Runs `settings` for 10 flow-through times and checks the middle profile
/// and the fluid count.
fn check_after_ten_flow_through_times(settings: Settings) {
    let (error, count) = middle_profile_after(&settings, 10.0);
    assert!(error < 0.01, "profile off by {:.3} %", 100.0 * error);
    assert!(
        count.abs() < 0.01,
        "fluid count changed by {:+.2} %",
        100.0 * count
    );
}

/// Driven by pressure alone: the inflow's level 8μu_max L/H² = 2400 Pa above
/// the outflow's 0, both non-reflecting (τ = 1 s), the inflow velocity
/// evolved, both buffers guided, from the parabola. The levels are the
/// pressures at the thresholds (`NonReflecting`), so the gradient between
/// them is the parabola's. Tolerance 3 %: at c0 = 10 u_max the fluid is
/// 2.4 % denser at the inflow than at the outflow, and its velocity varies
/// by as much along the channel, on top of the 0.3 % of the held channel.
/// Measured: profile 1.32 %, fluid count −4.0 % after 5 flow-through times
/// (the count: the lattice the fluid starts on is at ρ0, the inflow's
/// level compresses it); 13 % with the level set as the buffers' mean.
#[test]
fn poiseuille_flow_between_two_non_reflecting_levels_is_within_3_percent() {
    let settings = Settings {
        body_force: |_| 0.0,
        initial_velocity: |y| parabola(y, 0.0),
        inflow_pressure: Some(8.0 * 0.1 * 1000.0 * LENGTH / (HEIGHT * HEIGHT)),
        guided: true,
        non_reflecting: Some(1.0),
        ..body_driven()
    };
    let (error, _) = middle_profile_after(&settings, 5.0);
    assert!(error < 0.03, "profile off by {:.3} %", 100.0 * error);
}

/// The relative L2 error of the middle profile against the parabola and
/// the relative change of the fluid count after `flow_throughs`
/// flow-through times of `settings`.
fn middle_profile_after(settings: &Settings, flow_throughs: f64) -> (f64, f64) {
    let across = settings.across;
    let (mut sim, _, _) = open_channel(settings);
    let count0 = sim.particles().count(ParticleKind::Fluid) as f64;
    let flow_through = LENGTH / (2.0 / 3.0);
    while sim.time() < flow_throughs * flow_through {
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
        "open Poiseuille after {flow_throughs} flow-through times: profile {:.3} %, fluid count {:+.2} %",
        100.0 * error,
        100.0 * count
    );
    (error, count)
}
