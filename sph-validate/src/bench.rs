//! Fixed-step throughput of the validation scenes, split by phase.
//!
//! Each configuration builds its scene, takes `warmup` untimed steps (the
//! first steps allocate the pair lists and settle the buffers) and then
//! `steps` timed ones on a pool of the given number of threads. Nothing is
//! written during the timed steps, so the output phase of a run is not part
//! of the split.

use crate::cases::cylinder::CASE as CYLINDER;
use crate::cases::open_channel::RE10 as OPEN_CHANNEL;
use crate::cases::taylor_green::TaylorGreen;
use crate::sweep::Numerics;
use sph_core::kernel::KernelChoice;
use sph_core::params::IntegratorChoice;
use sph_core::prelude::*;
use sph_core::timers::PhaseTimers;
use std::error::Error;
use std::time::Instant;

/// A scene of the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchScene {
    /// The cylinder of §4.2 at D/Δx = 20 (52 509 particles).
    Cylinder20,
    /// The cylinder of §4.2 at D/Δx = 40, the paper's (about 205 000 particles).
    Cylinder40,
    /// The cylinder of §4.2 at D/Δx = 17 (about 39 000 particles): the
    /// particle count of PySPH's `flow_past_cylinder_2d` example at its
    /// default resolution (38 858 at D/Δx = 12 in its larger channel), for
    /// the side-by-side timing of the README.
    Cylinder17,
    /// The open channel of §4.1 at Re = 10, 32 across (3 008 particles).
    OpenChannel,
    /// The Taylor–Green box, 400² particles, no boundary (Wendland C2,
    /// h = 2Δx): the pair loops alone, the history's reference.
    TaylorGreen,
}

/// The numerics a bench runs a scene with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BenchNumerics {
    /// The time integrator, at its default Courant number.
    pub integrator: IntegratorChoice,
    /// The kernel at its customary h/Δx ([`Numerics::smoothing_ratio`]), or
    /// `None` for the scene's own (the cylinder's quintic spline at
    /// h = 1.5Δx, the paper's; Wendland C2 at h = 2Δx elsewhere).
    pub kernel: Option<KernelChoice>,
}

impl BenchNumerics {
    /// Sets the integrator and, if one is chosen, the kernel.
    fn apply(self, parameters: &mut Parameters<2>) {
        parameters.integrator = self.integrator;
        if let Some(kernel) = self.kernel {
            let numerics = Numerics {
                kernel,
                integrator: self.integrator,
            };
            numerics.apply(parameters);
        }
    }
}

impl BenchScene {
    /// A ready-to-run simulation of the scene with `numerics`.
    fn simulation(self, numerics: BenchNumerics) -> Result<Simulation<2>, Box<dyn Error>> {
        let mut scene = match self {
            BenchScene::Cylinder20 => CYLINDER.scene(20, 1.0)?,
            BenchScene::Cylinder40 => CYLINDER.scene(40, 1.0)?,
            BenchScene::Cylinder17 => CYLINDER.scene(17, 1.0)?,
            BenchScene::OpenChannel => OPEN_CHANNEL.scene(32, 1.0)?,
            BenchScene::TaylorGreen => {
                let case = TaylorGreen::new(400);
                let mut parameters = case.parameters();
                numerics.apply(&mut parameters);
                return Ok(case.simulation(parameters));
            }
        };
        numerics.apply(&mut scene.parameters);
        // The bench times steps; the packing before them is set-up.
        scene.packing = None;
        Ok(scene.build()?.simulation)
    }

    /// What the table calls it.
    fn label(self) -> &'static str {
        match self {
            BenchScene::Cylinder20 => "cylinder D/Δx=20",
            BenchScene::Cylinder40 => "cylinder D/Δx=40",
            BenchScene::Cylinder17 => "cylinder D/Δx=17",
            BenchScene::OpenChannel => "open channel Re 10",
            BenchScene::TaylorGreen => "Taylor–Green 400²",
        }
    }
}

/// One measured configuration.
#[derive(Debug, Clone)]
pub struct Measurement {
    /// The scene.
    pub scene: BenchScene,
    /// The kernel the scene ran with.
    pub kernel: KernelChoice,
    /// Its h/Δx.
    pub smoothing_ratio: f64,
    /// Particles at the end of the timed steps (all kinds).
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

/// Runs `warmup` untimed and then `steps` timed steps of `scene` with
/// `numerics` on `threads` threads.
pub fn measure(
    scene: BenchScene,
    threads: usize,
    numerics: BenchNumerics,
    warmup: u64,
    steps: u64,
) -> Result<Measurement, Box<dyn Error>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let mut sim = scene.simulation(numerics)?;
    let (kernel, smoothing_ratio) = (sim.parameters().kernel, sim.parameters().smoothing_ratio);
    pool.install(|| -> Result<Measurement, StepError> {
        for _ in 0..warmup {
            sim.step()?;
        }
        let before = *sim.timers();
        let start = Instant::now();
        for _ in 0..steps {
            sim.step()?;
        }
        let seconds = start.elapsed().as_secs_f64();
        Ok(Measurement {
            scene,
            kernel,
            smoothing_ratio,
            particles: sim.particles().len(),
            threads,
            steps,
            seconds,
            phases: sim.timers().since(&before),
        })
    })
    .map_err(Into::into)
}

/// Prints a table of measurements with the phase split.
pub fn print_table(integrator: IntegratorChoice, rows: &[Measurement]) {
    println!("{integrator:?}, f64; particles of every kind (fluid, buffers, images, walls)");
    println!(
        "{:<20} {:<22} {:>9} {:>7} {:>6} {:>13} {:>10} {:>14}  phase split (% of step)",
        "scene", "kernel", "particles", "threads", "steps", "particle-st/s", "µs/p-step", "µs/p-step/core"
    );
    for m in rows {
        let total = m.phases.total().as_secs_f64().max(1e-12);
        let split: Vec<String> = m
            .phases
            .entries()
            .iter()
            .filter(|(_, d)| !d.is_zero())
            .map(|(name, d)| format!("{name} {:.1}", 100.0 * d.as_secs_f64() / total))
            .collect();
        println!(
            "{:<20} {:<22} {:>9} {:>7} {:>6} {:>13.3e} {:>10.3} {:>14.3}  {}",
            m.scene.label(),
            format!("{:?} h={}Δx", m.kernel, m.smoothing_ratio),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_open_channel_times_its_walls_and_open_boundaries_apart() {
        let numerics = BenchNumerics {
            integrator: IntegratorChoice::Leapfrog,
            kernel: None,
        };
        let m = measure(BenchScene::OpenChannel, 1, numerics, 1, 2).unwrap();
        assert_eq!((m.kernel, m.smoothing_ratio), (KernelChoice::WendlandC2, 2.0));
        assert_eq!(m.steps, 2);
        assert!(m.particles > 3000, "{} particles", m.particles);
        let p = m.phases;
        for (name, d) in [
            ("neighbours", p.neighbours),
            ("rates", p.rates),
            ("walls", p.walls),
            ("open boundaries", p.open_boundaries),
        ] {
            assert!(!d.is_zero(), "no time counted in {name}");
        }
        assert!(p.other_boundaries.is_zero());
    }

    #[test]
    fn a_chosen_kernel_replaces_the_scene_s_at_its_customary_ratio() {
        let mut parameters = Parameters::<2>::new(0.01, 10.0, 1.0, 0.01);
        parameters.kernel = KernelChoice::QuinticSpline;
        parameters.smoothing_ratio = 1.5;
        let own = BenchNumerics {
            integrator: IntegratorChoice::RungeKutta4,
            kernel: None,
        };
        own.apply(&mut parameters);
        assert_eq!(parameters.integrator, IntegratorChoice::RungeKutta4);
        assert_eq!(
            (parameters.kernel, parameters.smoothing_ratio),
            (KernelChoice::QuinticSpline, 1.5)
        );
        let wendland = BenchNumerics {
            kernel: Some(KernelChoice::WendlandC2),
            ..own
        };
        wendland.apply(&mut parameters);
        assert_eq!(
            (parameters.kernel, parameters.smoothing_ratio),
            (KernelChoice::WendlandC2, 2.0)
        );
    }
}
