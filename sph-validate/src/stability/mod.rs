//! Hard cases (`sph-validate stability`, also part of `all --level
//! paper`): the paper's method pushed past its four well-behaved runs.
//!
//! Every case is watched by a [`crate::health::Health`] monitor (max
//! |ρ − ρ0|/ρ0 ≤ 1 %, no particle in a solid, the mass balance closed,
//! particles created and deleted per boundary, written as `health.csv` and
//! `health.png`) besides its own criterion. A run that fails stops with the
//! step and the mechanism ([`crate::cases::Monitored::reached`]); the case
//! reports it instead of erring, with the history up to that step.

pub mod coarse;
pub mod cylinder_cfl;
pub mod cylinder_impulsive;
pub mod long_open_channel;
pub mod pulsatile;
pub mod step_re600;
