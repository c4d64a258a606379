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
                            format!("± {:.4}", c.tolerance),
                            if passed { "yes" } else { "**no**" },
                        ),
                    };
                    let _ = writeln!(
                        s,
                        "| {} | {:.4} | {:.4} | {tolerance} | {} | {pass} |",
                        c.metric.replace('|', "\\|"),
                        c.value,
                        c.reference,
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
