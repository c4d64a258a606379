//! The validation and verification cases, and the time loop they share.

pub mod cylinder;
pub mod open_channel;
pub mod step;
pub mod taylor_green;

use crate::progress::Progress;
use crate::registry::{Cost, SMOKE_STEPS};
use sph_core::prelude::*;
use std::error::Error;
use std::time::Instant;

/// Steps `sim` until its time reaches `end` (s), calling `after_step` after
/// every step, with a progress line headed `label`; returns what the time
/// loop cost (particles at its start).
pub fn run_to_end(
    sim: &mut Simulation<2>,
    end: f64,
    label: &str,
    mut after_step: impl FnMut(&Simulation<2>) -> Result<(), String>,
) -> Result<Cost, Box<dyn Error>> {
    let mut progress = Progress::new(label);
    let particles = sim.particles().len();
    let start = Instant::now();
    while sim.time() < end {
        sim.step()?;
        after_step(sim)?;
        progress.update(sim.step_count(), sim.time(), end, sim.particles().len());
    }
    progress.finish();
    Ok(Cost::new(
        particles,
        sim.step_count(),
        start.elapsed().as_secs_f64(),
    ))
}

/// Writes `rows` as a CSV file (atomically), headed by `header`, or by the
/// rows' field names where `header` is empty (rows that are structs).
pub fn write_csv<T: serde::Serialize>(
    path: &std::path::Path,
    header: &[&str],
    rows: impl IntoIterator<Item = T>,
) -> Result<(), Box<dyn Error>> {
    let mut csv = csv::Writer::from_writer(Vec::new());
    if !header.is_empty() {
        csv.write_record(header)?;
    }
    for row in rows {
        csv.serialize(row)?;
    }
    sph_io::write_atomic(path, &csv.into_inner()?)?;
    Ok(())
}

/// The smoke run of `Case::smoke`: a few steps of `sim`.
pub fn smoke_steps<const D: usize>(mut sim: Simulation<D>) -> Result<(), Box<dyn Error>> {
    for _ in 0..SMOKE_STEPS {
        sim.step()?;
    }
    Ok(())
}
