//! Checkpoint files: a run's state between two steps
//! ([`sph_core::checkpoint`]) as JSON, written atomically so that a crash
//! while writing leaves the previous checkpoint whole. Numbers are written
//! in their shortest exact form and read back exactly.

use crate::atomic::write_atomic;
use sph_core::checkpoint::Checkpoint;
use std::io;
use std::path::Path;

/// Writes `checkpoint` to `path`, atomically.
pub fn write_checkpoint<const D: usize>(path: &Path, checkpoint: &Checkpoint<D>) -> io::Result<()> {
    let bytes = serde_json::to_vec(checkpoint).map_err(io::Error::other)?;
    write_atomic(path, &bytes)
}

/// Reads a checkpoint written by [`write_checkpoint`].
pub fn read_checkpoint<const D: usize>(path: &Path) -> Result<Checkpoint<D>, String> {
    let text = std::fs::read(path).map_err(|e| format!("cannot read checkpoint {}: {e}", path.display()))?;
    serde_json::from_slice(&text).map_err(|e| format!("{} is not a checkpoint: {e}", path.display()))
}
