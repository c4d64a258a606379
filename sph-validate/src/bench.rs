//! Fixed-step throughput of the Taylor–Green box, split by phase.

use crate::cases::taylor_green::TaylorGreen;
use sph_core::params::IntegratorChoice;
use sph_core::timers::PhaseTimers;
use std::time::Instant;

/// One measured configuration.
#[derive(Debug, Clone)]
pub struct Measurement {
    /// Particles per side of the box.
    pub side: usize,
    /// Particles.
    pub particles: usize,
    /// Rayon threads.
    pub threads: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time of the timed steps (s).
    pub seconds: f64,
    /// Time per phase over the timed steps.
    pub phases: PhaseTimers,
}

impl Measurement {
    /// Microseconds per particle-step.
    pub fn us_per_particle_step(&self) -> f64 {
        1e6 * self.seconds / (self.particles as f64 * self.steps as f64)
    }
}

/// Runs `warmup` untimed and then `steps` timed steps of the box with
/// `side`² particles on `threads` threads.
pub fn measure(
    side: usize,
    threads: usize,
    integrator: IntegratorChoice,
    warmup: u64,
    steps: u64,
) -> Measurement {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let case = TaylorGreen::new(side);
        let mut parameters = case.parameters();
        parameters.integrator = integrator;
        let mut sim = case.simulation(parameters);
        for _ in 0..warmup {
            sim.step().expect("the benchmark run stays finite");
        }
        let before = *sim.timers();
        let start = Instant::now();
        for _ in 0..steps {
            sim.step().expect("the benchmark run stays finite");
        }
        let seconds = start.elapsed().as_secs_f64();
        Measurement {
            side,
            particles: sim.particles().len(),
            threads,
            steps,
            seconds,
            phases: sim.timers().since(&before),
        }
    })
}

/// Prints a table of measurements with the phase split.
pub fn print_table(integrator: IntegratorChoice, rows: &[Measurement]) {
    println!("Taylor–Green box, {integrator:?}, Wendland C2, h = 2Δx, f64");
    println!(
        "{:>9} {:>7} {:>6} {:>14} {:>10} {:>14}  phase split (% of step)",
        "particles", "threads", "steps", "particle-st/s", "µs/p-step", "µs/p-step/core"
    );
    for m in rows {
        let total = m.phases.total().as_secs_f64().max(1e-12);
        let split: Vec<String> = m
            .phases
            .entries()
            .iter()
            .map(|(name, d)| format!("{name} {:.0}", 100.0 * d.as_secs_f64() / total))
            .collect();
        println!(
            "{:>9} {:>7} {:>6} {:>14.3e} {:>10.3} {:>14.3}  {}",
            m.particles,
            m.threads,
            m.steps,
            1.0 / (m.us_per_particle_step() * 1e-6),
            m.us_per_particle_step(),
            m.us_per_particle_step() * m.threads as f64,
            split.join(", ")
        );
    }
}
