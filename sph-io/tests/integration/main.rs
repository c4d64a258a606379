//! The integration tests of sph-io, one module per file, in one test binary:
//! the solver's generic code is compiled and linked once for all of them,
//! not once per file.

mod checkpoint;
mod non_reflecting_outflow;
mod scenes;
mod start_acceleration;
mod transverse_modes;
mod vtk_output;
