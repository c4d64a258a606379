//! What a case is, what it reports, and the static list of all cases.

use crate::{cases, stability};
use serde::Serialize;
use std::path::Path;

/// How hard a run works.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// Coarse enough for the CI gate: the whole set in minutes on 2 cores.
    Quick,
    /// The paper's resolutions and run lengths.
    Paper,
    /// Half the quick level's resolution (about 5 particles across the
    /// narrowest gap), the quick level's run lengths: a hard case of the
    /// stability suite. A case's own checks are reported, not gated (its
    /// error at a resolution nobody gates); the run's health is gated
    /// ([`crate::health::Health`]), and a run that stops reports where and
    /// why instead of failing to run.
    Coarse,
}

/// One metric of a case against its reference.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// What is measured, e.g. "max |E/E_exact − 1| over t U/L ≤ 1".
    pub metric: String,
    /// The measured value.
    pub value: f64,
    /// The reference value (0 for an error measure).
    pub reference: f64,
    /// The largest accepted |value − reference|.
    pub tolerance: f64,
    /// Where the reference comes from.
    pub source: String,
    /// Whether the check decides the case (false: reported beside it, e.g.
    /// the difference from the paper's own number).
    pub gated: bool,
    /// Whether |value − reference| ≤ tolerance (always true when not gated).
    pub passed: bool,
}

impl Check {
    /// A check of `value` against `reference` within `tolerance`.
    pub fn new(metric: &str, value: f64, reference: f64, tolerance: f64, source: &str) -> Self {
        Self {
            metric: metric.to_string(),
            value,
            reference,
            tolerance,
            source: source.to_string(),
            gated: true,
            passed: (value - reference).abs() <= tolerance,
        }
    }

    /// This check with its metric prefixed by `label` ("label: metric"),
    /// for a case that runs a check's subject more than once.
    pub fn labelled(self, label: &str) -> Self {
        Self {
            metric: format!("{label}: {}", self.metric),
            ..self
        }
    }

    /// This check reported instead of gated.
    pub fn into_reported(self) -> Self {
        Self {
            tolerance: f64::NAN,
            gated: false,
            passed: true,
            ..self
        }
    }

    /// A value reported beside `reference` without deciding the case.
    pub fn reported(metric: &str, value: f64, reference: f64, source: &str) -> Self {
        Self {
            metric: metric.to_string(),
            value,
            reference,
            tolerance: f64::NAN,
            source: source.to_string(),
            gated: false,
            passed: true,
        }
    }
}

/// What a run cost.
#[derive(Debug, Clone, Copy, Default, Serialize, serde::Deserialize)]
pub struct Cost {
    /// Particles (at the start of the run).
    pub particles: usize,
    /// Time steps taken.
    pub steps: u64,
    /// Wall-clock time of the time loop (s).
    pub wall_time_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_second: f64,
    /// Rayon threads used.
    pub threads: usize,
}

impl Cost {
    /// The cost of `steps` steps of `particles` particles in `wall_time_s`.
    pub fn new(particles: usize, steps: u64, wall_time_s: f64) -> Self {
        Self {
            particles,
            steps,
            wall_time_s,
            particle_steps_per_second: particles as f64 * steps as f64 / wall_time_s.max(1e-12),
            threads: rayon::current_num_threads(),
        }
    }
}

/// What a case reports.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// Every check, in the order the report shows them.
    pub checks: Vec<Check>,
    /// The cost of the run.
    pub cost: Cost,
    /// Figures written, relative to the case's output folder.
    pub figures: Vec<String>,
}

impl Outcome {
    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }
}

/// A validation or verification case.
pub trait Case: Sync {
    /// Short name, used on the command line and for the output folder.
    fn name(&self) -> &'static str;
    /// One line on what the case checks.
    fn description(&self) -> &'static str;
    /// Runs the case at `level`, writing its files into `out`.
    fn run(&self, level: Level, out: &Path) -> Result<Outcome, Box<dyn std::error::Error>>;
    /// Builds the case's set-up at `level` and takes a few steps, so that a
    /// broken case shows in `cargo test` without the gate (the tests smoke
    /// the quick and the coarse level; a hard case has one set-up whatever
    /// the level).
    fn smoke(&self, level: Level) -> Result<(), Box<dyn std::error::Error>>;
}

/// Steps of a smoke run.
pub const SMOKE_STEPS: usize = 5;

/// Every registered case, in report order.
pub fn all_cases() -> Vec<&'static dyn Case> {
    vec![
        &cases::taylor_green::CASE,
        &cases::open_channel::RE10,
        &cases::open_channel::RE100,
        &cases::cylinder::CASE,
        &cases::step::RE100,
        &cases::step::RE389,
    ]
}

/// Cases written but not yet in the gate, run by `all --candidates`: what
/// stops each is in its module doc.
pub fn candidate_cases() -> Vec<&'static dyn Case> {
    vec![]
}

/// The hard cases of `sph-validate stability` (also run by `all --level
/// paper`), in report order.
pub fn stability_cases() -> Vec<&'static dyn Case> {
    vec![
        &stability::cylinder_cfl::CASE,
        &stability::cylinder_impulsive::CASE,
        &stability::long_open_channel::RE10_LONG,
        &stability::long_open_channel::RE100_LONG,
        &stability::step_re600::CASE,
        &stability::pulsatile::CASE,
        &stability::coarse::OPEN_CHANNEL_RE10,
        &stability::coarse::OPEN_CHANNEL_RE100,
        &stability::coarse::CYLINDER,
        &stability::coarse::STEP_RE100,
        &stability::coarse::STEP_RE389,
    ]
}

/// The cases (the candidates instead with `candidates`) whose name contains
/// `filter` (all of them without a filter).
pub fn select(filter: Option<&str>, candidates: bool) -> Vec<&'static dyn Case> {
    let cases = if candidates {
        candidate_cases()
    } else {
        all_cases()
    };
    cases
        .into_iter()
        .filter(|c| filter.is_none_or(|f| c.name().contains(f)))
        .collect()
}
