//! The Taylor–Green vortex in a periodic box: a verification case of the core
//! numerics against an exact solution of the Navier–Stokes equations.
//!
//! On [0, L)² with k = 2π/L and F(t) = exp(−2νk²t),
//!   u = −U cos(kx) sin(ky) F,  v = U sin(kx) cos(ky) F,
//!   p = −(ρ0 U²/4) (cos(2kx) + cos(2ky)) F²,
//! so the kinetic energy decays as E(t) = E(0) exp(−4νk²t) = E(0) exp(−16π²νt/L²).

use crate::progress::Progress;
use crate::registry::{Case, Check, Cost, Level, Outcome};
use crate::sweep::{Numerics, Sweep};
use sph_core::prelude::*;
use sph_geometry::lattice::cartesian_lattice;
use sph_io::write_atomic;
use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

/// Set-up of a Taylor–Green run.
#[derive(Debug, Clone, Copy)]
pub struct TaylorGreen {
    /// Particles per side.
    pub particles_per_side: usize,
    /// Reynolds number U L/ν.
    pub reynolds: f64,
    /// Box side L (m).
    pub side: f64,
    /// Velocity amplitude U (m/s).
    pub velocity: f64,
    /// Reference density ρ0.
    pub density: f64,
}

impl TaylorGreen {
    /// The vortex at Re = 100 in a unit box, U = 1, water density.
    pub fn new(particles_per_side: usize) -> Self {
        Self {
            particles_per_side,
            reynolds: 100.0,
            side: 1.0,
            velocity: 1.0,
            density: 1000.0,
        }
    }

    /// Parameters with c0 = 10 U (Ma = 0.1) and μ from Re.
    pub fn parameters(&self) -> Parameters<2> {
        let dx = self.side / self.particles_per_side as f64;
        let mu = self.density * self.velocity * self.side / self.reynolds;
        let mut p = Parameters::new(dx, 10.0 * self.velocity, self.velocity, mu);
        p.reference_density = self.density;
        p
    }

    fn wavenumber(&self) -> f64 {
        2.0 * PI / self.side
    }

    /// The exact velocity at `x` and time `t`.
    pub fn velocity_at(&self, x: &Vector<2>, t: f64) -> Vector<2> {
        let k = self.wavenumber();
        let f = self.decay(t);
        self.velocity
            * f
            * Vector::<2>::new(
                -(k * x.x).cos() * (k * x.y).sin(),
                (k * x.x).sin() * (k * x.y).cos(),
            )
    }

    /// The exact pressure at `x` and time `t`.
    pub fn pressure_at(&self, x: &Vector<2>, t: f64) -> f64 {
        let k = self.wavenumber();
        -0.25
            * self.density
            * self.velocity.powi(2)
            * ((2.0 * k * x.x).cos() + (2.0 * k * x.y).cos())
            * self.decay(t).powi(2)
    }

    /// F(t) = exp(−2νk²t).
    fn decay(&self, t: f64) -> f64 {
        let nu = self.velocity * self.side / self.reynolds;
        (-2.0 * nu * self.wavenumber().powi(2) * t).exp()
    }

    /// E(t)/E(0) = exp(−16π²νt/L²).
    pub fn energy_ratio(&self, t: f64) -> f64 {
        self.decay(t).powi(2)
    }

    /// The initial particles: a lattice with the exact velocity and pressure,
    /// density from the equation of state, and volumes Δx².
    pub fn particles(&self, parameters: &Parameters<2>) -> Particles<2> {
        let dx = parameters.particle_spacing;
        let eos = EquationOfState {
            sound_speed: parameters.sound_speed,
            reference_density: parameters.reference_density,
            background_pressure: parameters.background_pressure,
        };
        let mut particles = Particles::new();
        for x in cartesian_lattice(Vector::<2>::zeros(), Vector::<2>::repeat(self.side), dx) {
            let density = eos.density(self.pressure_at(&x, 0.0) + parameters.background_pressure);
            particles.push(Particle {
                position: x,
                velocity: self.velocity_at(&x, 0.0),
                density,
                pressure: 0.0,
                mass: density * dx * dx,
                kind: ParticleKind::Fluid,
                group: 0,
            });
        }
        particles
    }

    /// A ready-to-run simulation with `parameters`.
    pub fn simulation(&self, parameters: Parameters<2>) -> Simulation<2> {
        let particles = self.particles(&parameters);
        let box_ = Periodicity::all(Vector::zeros(), Vector::repeat(self.side));
        Simulation::new(particles, parameters, box_).expect("the Taylor–Green set-up is valid")
    }
}

/// Kinetic energy Σ ½ m |u|² (summed in slot order).
pub fn kinetic_energy<const D: usize>(particles: &Particles<D>) -> f64 {
    particles
        .mass
        .iter()
        .zip(&particles.velocity)
        .map(|(m, u)| 0.5 * m * u.norm_squared())
        .sum()
}

/// The kinetic energy of a run against the exact decay, sampled every step.
#[derive(Debug, Clone, Default)]
pub struct EnergyTrace {
    /// Simulated time t (s).
    pub time: Vec<f64>,
    /// E_SPH(t)/E_SPH(0).
    pub sph: Vec<f64>,
    /// E(t)/E(0), exact.
    pub exact: Vec<f64>,
    /// What the run cost.
    pub cost: Cost,
}

impl EnergyTrace {
    /// max_t |E_SPH(t)/E_SPH(0) / (E(t)/E(0)) − 1|.
    pub fn max_error(&self) -> f64 {
        self.sph
            .iter()
            .zip(&self.exact)
            .map(|(s, e)| (s / e - 1.0).abs())
            .fold(0.0, f64::max)
    }
}

/// Runs the vortex with `parameters` to t U/L = `end`, recording the energy.
pub fn energy_trace(
    case: &TaylorGreen,
    parameters: Parameters<2>,
    end: f64,
    mut progress: Option<&mut Progress>,
) -> Result<EnergyTrace, StepError> {
    let mut sim = case.simulation(parameters);
    let e0 = kinetic_energy(sim.particles());
    let t_end = end * case.side / case.velocity;
    let mut trace = EnergyTrace::default();
    let start = Instant::now();
    while sim.time() < t_end {
        sim.step()?;
        trace.time.push(sim.time());
        trace.sph.push(kinetic_energy(sim.particles()) / e0);
        trace.exact.push(case.energy_ratio(sim.time()));
        if let Some(p) = progress.as_deref_mut() {
            p.update(sim.step_count(), sim.time(), t_end, sim.particles().len());
        }
    }
    trace.cost = Cost::new(
        sim.particles().len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
    );
    Ok(trace)
}

/// The largest relative deviation of E(t)/E(0) from the exact decay over a
/// run to t U/L = `end`.
///
/// # Panics
/// If the run goes unstable.
pub fn energy_decay_error(case: &TaylorGreen, parameters: Parameters<2>, end: f64) -> f64 {
    energy_trace(case, parameters, end, None)
        .expect("the Taylor–Green run stays finite")
        .max_error()
}

/// The registered case: the vortex at Re = 100 to t U/L = 1.
pub struct TaylorGreenCase;

/// The instance in the registry.
pub static CASE: TaylorGreenCase = TaylorGreenCase;

/// The tolerance on max |E/E_exact − 1|: 3 % at 100² particles. The measured
/// errors with the default numerics are 20 % at 50², 1.9 % at 100²; the
/// paper level (200²) keeps the same bound, which the convergence clears.
const ENERGY_TOLERANCE: f64 = 0.03;

/// Particles per side at `level`: 100² quick, 200² paper, 50² coarse.
fn side(level: Level) -> usize {
    match level {
        Level::Quick => 100,
        Level::Paper => 200,
        Level::Coarse => 50,
    }
}

impl Case for TaylorGreenCase {
    fn name(&self) -> &'static str {
        "taylor-green"
    }

    fn description(&self) -> &'static str {
        "Taylor–Green vortex, Re = 100, periodic box: kinetic energy against the exact decay"
    }

    fn run(&self, level: Level, out: &Path) -> Result<Outcome, Box<dyn std::error::Error>> {
        let n = side(level);
        let case = TaylorGreen::new(n);
        let parameters = case.parameters();
        write_atomic(
            &out.join("parameters.json"),
            &serde_json::to_vec_pretty(&parameters)?,
        )?;
        let mut progress = Progress::new(&format!("{} {n}²", self.name()));
        let trace = energy_trace(&case, parameters, 1.0, Some(&mut progress))?;
        progress.finish();
        let rows = (0..trace.time.len()).map(|k| (trace.time[k], trace.sph[k], trace.exact[k]));
        super::write_csv(
            &out.join("energy.csv"),
            &["t", "E_sph_over_E0", "E_exact_over_E0"],
            rows,
        )?;
        let check = Check::new(
            &format!("max |E/E_exact − 1| for t U/L ≤ 1, {n}² particles"),
            trace.max_error(),
            0.0,
            ENERGY_TOLERANCE,
            "analytic (Taylor & Green 1937)",
        );
        // The coarse level reports the error; a run that fails errs.
        let check = match level {
            Level::Coarse => check.into_reported(),
            Level::Quick | Level::Paper => check,
        };
        Ok(Outcome {
            checks: vec![check],
            cost: trace.cost,
            figures: Vec::new(),
        })
    }

    fn smoke(&self, level: Level) -> Result<(), Box<dyn std::error::Error>> {
        let case = TaylorGreen::new(side(level));
        super::smoke_steps(case.simulation(case.parameters()))
    }
}

impl Sweep for TaylorGreenCase {
    fn resolution_unit(&self) -> &'static str {
        "particles per side"
    }

    /// Half, one and two times the quick level's 100 per side.
    fn default_resolutions(&self) -> Vec<usize> {
        vec![50, 100, 200]
    }

    fn error_metric(&self) -> &'static str {
        "max |E/E_exact − 1| (t U/L ≤ 1)"
    }

    fn measure(
        &self,
        resolution: usize,
        numerics: Numerics,
    ) -> Result<(f64, Cost), Box<dyn std::error::Error>> {
        let case = TaylorGreen::new(resolution);
        let mut parameters = case.parameters();
        numerics.apply(&mut parameters);
        let trace = energy_trace(&case, parameters, 1.0, None)?;
        Ok((trace.max_error(), trace.cost))
    }
}
