//! The markdown report and JSON summary of a validation run.

use crate::registry::{Level, Outcome};
use serde::Serialize;
use sph_io::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// The result of one case in a run.
#[derive(Debug, Serialize)]
pub struct CaseResult {
    /// Case name.
    pub name: String,
    /// What it checks.
    pub description: String,
    /// What it measured, or why it could not finish.
    pub outcome: Result<Outcome, String>,
    /// At the quick level, what differs from the stored snapshot (None when
    /// it matches or was not compared).
    pub snapshot_change: Option<String>,
}

impl CaseResult {
    /// Whether the case ran, every check passed and its snapshot holds.
    pub fn passed(&self) -> bool {
        self.outcome.as_ref().is_ok_and(|o| o.passed()) && self.snapshot_change.is_none()
    }
}

/// Writes `report.md` and `summary.json` into `out`.
pub fn write_report(out: &Path, level: Level, results: &[CaseResult]) -> std::io::Result<()> {
    write_atomic(&out.join("report.md"), markdown(level, results).as_bytes())?;
    let summary = serde_json::json!({
        "level": level,
        "passed": results.iter().all(CaseResult::passed),
        "cases": results,
    });
    write_atomic(
        &out.join("summary.json"),
        &serde_json::to_vec_pretty(&summary).map_err(std::io::Error::other)?,
    )
}

/// A value as the report and the console show it: whole numbers without
/// decimals (counts), four decimals in [10⁻³, 10⁶), scientific outside (a
/// mass balance of 10⁻¹³ against its 10⁻⁹ is not "0.0000 ± 0.0000").
pub fn number(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || !value.is_finite() {
        format!("{value}")
    } else if value.fract() == 0.0 && magnitude < 1e9 {
        format!("{value:.0}")
    } else if (1e-3..1e6).contains(&magnitude) {
        format!("{value:.4}")
    } else {
        format!("{value:.3e}")
    }
}

fn markdown(level: Level, results: &[CaseResult]) -> String {
    let mut s = String::new();
    let passed = results.iter().filter(|r| r.passed()).count();
    let _ = writeln!(s, "# Validation report ({level:?} level)\n");
    let _ = writeln!(s, "{passed} of {} cases passed.\n", results.len());
    for r in results {
        let _ = writeln!(s, "## {}\n\n{}\n", r.name, r.description);
        if let Some(change) = &r.snapshot_change {
            let _ = writeln!(s, "**Snapshot changed:** {change}\n");
        }
        match &r.outcome {
            Err(e) => {
                let _ = writeln!(s, "**Failed to run:** {e}\n");
            }
            Ok(o) => {
                let _ = writeln!(s, "| metric | value | reference | tolerance | source | pass |");
                let _ = writeln!(s, "|---|---|---|---|---|---|");
                for c in &o.checks {
                    let (tolerance, pass) = match (c.gated, c.passed) {
                        (false, _) => ("(reported)".to_string(), "–"),
                        (true, passed) => (
                            format!("± {}", number(c.tolerance)),
                            if passed { "yes" } else { "**no**" },
                        ),
                    };
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {tolerance} | {} | {pass} |",
                        c.metric.replace('|', "\\|"),
                        number(c.value),
                        number(c.reference),
                        c.source.replace('|', "\\|"),
                    );
                }
                let c = &o.cost;
                let _ = writeln!(
                    s,
                    "\nCost: {} particles, {} steps, {:.1} s wall time, {:.3e} particle-steps/s on {} threads.\n",
                    c.particles, c.steps, c.wall_time_s, c.particle_steps_per_second, c.threads
                );
                for f in &o.figures {
                    let _ = writeln!(s, "![{f}]({}/{f})\n", r.name);
                }
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_counts_whole_and_small_values_visible() {
        assert_eq!(number(5872.0), "5872");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(0.0075), "0.0075");
        assert_eq!(number(-0.2594), "-0.2594");
        assert_eq!(number(1.2700001696478457e-13), "1.270e-13");
        assert_eq!(number(1e-9), "1.000e-9");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(2.5e7 + 0.5), "2.500e7");
    }
}
