//! # sph-io
//!
//! Scene files (JSON), VTK output for ParaView, CSV series and checkpoints.
//! Every file is written atomically ([`write_atomic`]), so that a crash
//! never leaves a truncated output behind.

pub mod atomic;
mod base64;
pub mod checkpoint;
pub mod scene;
pub mod vtk;

pub use atomic::write_atomic;
pub use checkpoint::{read_checkpoint, write_checkpoint};
pub use scene::{Scene, SceneError};
pub use vtk::{write_vtp, SnapshotSeries};
