//! # sph-io
//!
//! Scene files (JSON), VTK output for ParaView, CSV series and checkpoints.
