//! Progress of long runs: a line redrawn in place on a terminal, and a new
//! line every minute when stderr is a log (CI, a run in the background).

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// A progress line for one run, redrawn at most twice a second on a
/// terminal, written once a minute to a log.
pub struct Progress {
    label: String,
    start: Instant,
    /// Step and simulated time at `start`: a resumed run counts its rate
    /// and time left from where it resumed, not from step 0.
    origin: (u64, f64),
    last: Instant,
    terminal: bool,
}

impl Progress {
    /// A progress line headed `label`, for a run starting at step 0, t = 0.
    pub fn new(label: &str) -> Self {
        Self::resumed(label, 0, 0.0)
    }

    /// A progress line headed `label`, for a run resumed at `step`, `time`.
    pub fn resumed(label: &str, step: u64, time: f64) -> Self {
        let now = Instant::now();
        Self {
            label: label.to_string(),
            start: now,
            origin: (step, time),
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
        let (rate, left) = self.estimate(step, time, end, particles, elapsed);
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

    /// Particle-steps per second and seconds left, from the steps and
    /// simulated time advanced since the origin in `elapsed` seconds.
    fn estimate(&self, step: u64, time: f64, end: f64, particles: usize, elapsed: f64) -> (f64, f64) {
        let (step0, time0) = self.origin;
        let elapsed = elapsed.max(1e-9);
        let rate = particles as f64 * step.saturating_sub(step0) as f64 / elapsed;
        let advanced = (time - time0).max(1e-12);
        let left = elapsed * (end - time).max(0.0) / advanced;
        (rate, left)
    }

    /// Clears the line.
    pub fn finish(&self) {
        if self.terminal {
            eprint!("\r{:120}\r", "");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_resumed_run_counts_from_where_it_resumed() {
        let progress = Progress::resumed("run", 1000, 2.0);
        // 100 steps of 10 particles and 0.5 of 4.0 simulated in 10 s.
        let (rate, left) = progress.estimate(1100, 2.5, 4.0, 10, 10.0);
        assert!((rate - 100.0).abs() < 1e-9, "rate {rate}");
        assert!((left - 30.0).abs() < 1e-9, "left {left}");
    }

    #[test]
    fn a_fresh_run_counts_from_the_start() {
        let progress = Progress::new("run");
        let (rate, left) = progress.estimate(50, 1.0, 4.0, 20, 5.0);
        assert!((rate - 200.0).abs() < 1e-9, "rate {rate}");
        assert!((left - 15.0).abs() < 1e-9, "left {left}");
    }
}
