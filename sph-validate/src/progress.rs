//! Progress of long runs: a line redrawn in place on a terminal, and a new
//! line every minute when stderr is a log (CI, a run in the background).

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// A progress line for one run, redrawn at most twice a second on a
/// terminal, written once a minute to a log.
pub struct Progress {
    label: String,
    start: Instant,
    last: Instant,
    terminal: bool,
}

impl Progress {
    /// A progress line headed `label`.
    pub fn new(label: &str) -> Self {
        let now = Instant::now();
        Self {
            label: label.to_string(),
            start: now,
            last: now,
            terminal: std::io::stderr().is_terminal(),
        }
    }

    /// Reports `step` at simulated time `time` of `end`, with `particles`.
    pub fn update(&mut self, step: u64, time: f64, end: f64, particles: usize) {
        let interval = if self.terminal {
            Duration::from_millis(500)
        } else {
            Duration::from_secs(60)
        };
        if self.last.elapsed() < interval {
            return;
        }
        self.last = Instant::now();
        let elapsed = self.start.elapsed().as_secs_f64();
        let fraction = (time / end).clamp(1e-9, 1.0);
        let rate = particles as f64 * step as f64 / elapsed.max(1e-9);
        let left = elapsed * (1.0 - fraction) / fraction;
        let line = format!(
            "{}: step {step}, t = {time:.4} / {end:.4} ({:.0} %), {particles} particles, {:.2e} particle-steps/s, {left:.0} s left",
            self.label,
            100.0 * fraction,
            rate
        );
        if self.terminal {
            eprint!("\r{line}   ");
            let _ = std::io::stderr().flush();
        } else {
            eprintln!("{line}");
        }
    }

    /// Clears the line.
    pub fn finish(&self) {
        if self.terminal {
            eprint!("\r{:120}\r", "");
        }
    }
}
