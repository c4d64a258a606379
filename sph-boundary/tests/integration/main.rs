//! The integration tests of sph-boundary, one module per file, in one test binary:
//! the solver's generic code is compiled and linked once for all of them,
//! not once per file.

mod common;

mod buoyancy;
mod channel_flows;
mod hydrostatic_tank;
mod open_bookkeeping;
mod open_buffers;
mod open_channel_flow;
mod open_poiseuille;
mod pulsatile_reversal;
mod wall_penetration;
