//! The integration tests of sph-core, one module per file, in one test binary:
//! the solver's generic code is compiled and linked once for all of them,
//! not once per file.

mod common;

mod free_surface_shifting;
mod hooks;
mod lattice_at_rest;
mod shifting_reduces_disorder;
mod smoke_3d;
mod streamed_passes;
mod thread_independence;
mod unstable_run_stops;
