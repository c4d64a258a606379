//! Checkpoint files: a run's state between two steps
//! ([`sph_core::checkpoint::Checkpoint`], or a record that holds one with
//! more of a run's state beside it) as JSON, written atomically so that a
//! crash while writing leaves the previous checkpoint whole. Numbers are
//! written in their shortest exact form and read back exactly.

use crate::atomic::write_atomic;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::io;
use std::path::Path;

/// Writes `checkpoint` to `path`, atomically.
pub fn write_checkpoint<T: Serialize>(path: &Path, checkpoint: &T) -> io::Result<()> {
    let bytes = serde_json::to_vec(checkpoint).map_err(io::Error::other)?;
    write_atomic(path, &bytes)
}

/// Reads a checkpoint written by [`write_checkpoint`].
pub fn read_checkpoint<T: DeserializeOwned>(path: &Path) -> Result<T, String> {
    let text = std::fs::read(path)
        .map_err(|e| format!("no checkpoint to resume from at {}: {e}", path.display()))?;
    serde_json::from_slice(&text).map_err(|e| format!("{} is not a checkpoint: {e}", path.display()))
}
