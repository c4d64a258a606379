//! The integration tests of sph-validate, one module per file, in one test binary:
//! the solver's generic code is compiled and linked once for all of them,
//! not once per file.

mod cfl;
mod run_scene;
mod smoke;
mod sweep;
mod taylor_green;
