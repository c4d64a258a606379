//! Progress of long runs on a terminal; silent when stderr is not one (CI).

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// A progress line for one run, redrawn at most twice a second.
pub struct Progress {
    label: String,
    start: Instant,
    last: Instant,
    enabled: bool,
}

impl Progress {
    /// A progress line headed `label`.
    pub fn new(label: &str) -> Self {
        let now = Instant::now();
        Self {
            label: label.to_string(),
            start: now,
            last: now,
            enabled: std::io::stderr().is_terminal(),
        }
    }

    /// Reports `step` at simulated time `time` of `end`, with `particles`.
    pub fn update(&mut self, step: u64, time: f64, end: f64, particles: usize) {
        if !self.enabled || self.last.elapsed() < Duration::from_millis(500) {
            return;
        }
        self.last = Instant::now();
        let elapsed = self.start.elapsed().as_secs_f64();
        let fraction = (time / end).clamp(1e-9, 1.0);
        let rate = particles as f64 * step as f64 / elapsed.max(1e-9);
        let left = elapsed * (1.0 - fraction) / fraction;
        eprint!(
            "\r{}: step {step}, t = {time:.4} / {end:.4} ({:.0} %), {particles} particles, {:.2e} particle-steps/s, {left:.0} s left   ",
            self.label,
            100.0 * fraction,
            rate
        );
        let _ = std::io::stderr().flush();
    }

    /// Clears the line.
    pub fn finish(&self) {
        if self.enabled {
            eprint!("\r{:120}\r", "");
        }
    }
}
