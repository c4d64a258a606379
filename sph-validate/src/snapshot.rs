//! The regression snapshots of the quick level: each case's gated results,
//! rounded to what its tolerance resolves, compared by insta with the
//! snapshot stored in `sph-validate/snapshots/`, so that any change of a
//! result shows in the gate (and in review, as a diff of that file).
//!
//! Rounding: a value is kept to a tenth of its tolerance (to the decade
//! below), so that a change of a tenth of what the case may move is noticed
//! while the last bits of floating point are not. The runs are
//! independent of the thread count, so the snapshot holds on any machine
//! that builds the same code.
//!
//! After an intended change: `INSTA_UPDATE=always cargo run --release -p
//! sph-validate -- all`, then review the diff of the snapshots.

use crate::registry::Outcome;
use serde::Serialize;
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// What a case's snapshot holds.
#[derive(Debug, Serialize)]
pub struct RoundedSummary {
    /// Particles at the start of the run.
    pub particles: usize,
    /// Each gated metric: its value rounded to a tenth of its tolerance, and
    /// whether it passed.
    pub checks: BTreeMap<String, (String, bool)>,
}

/// `value` to the decade at or below a tenth of `tolerance`.
pub fn rounded(value: f64, tolerance: f64) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    let decimals = (-(tolerance / 10.0).log10().floor()).max(0.0) as usize;
    format!("{value:.decimals$}")
}

impl RoundedSummary {
    /// The snapshot of `outcome`.
    pub fn of(outcome: &Outcome) -> Self {
        let checks = outcome
            .checks
            .iter()
            .filter(|c| c.gated)
            .map(|c| (c.metric.clone(), (rounded(c.value, c.tolerance), c.passed)))
            .collect();
        Self {
            particles: outcome.cost.particles,
            checks,
        }
    }
}

/// Compares `case`'s rounded outcome with its stored snapshot; the error
/// says what changed.
pub fn compare(case: &str, outcome: &Outcome) -> Result<(), String> {
    let summary = RoundedSummary::of(outcome);
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path(Path::new(env!("CARGO_MANIFEST_DIR")).join("snapshots"));
    settings.set_prepend_module_to_snapshot(false);
    settings.set_omit_expression(true);
    catch_unwind(AssertUnwindSafe(|| {
        settings.bind(|| insta::assert_json_snapshot!(case, summary));
    }))
    .map_err(|_| {
        format!(
            "{case}: the quick-level result differs from sph-validate/snapshots/{case}.snap (diff above); \
             if the change is intended, rerun with INSTA_UPDATE=always and review the diff"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_kept_to_a_tenth_of_their_tolerance() {
        assert_eq!(rounded(0.002_714, 0.004), "0.0027");
        assert_eq!(rounded(0.002_714, 0.05), "0.003");
        assert_eq!(rounded(7.8412, 0.4), "7.84");
        assert_eq!(rounded(123.4, 50.0), "123");
        assert_eq!(rounded(f64::NAN, 0.1), "NaN");
    }
}
