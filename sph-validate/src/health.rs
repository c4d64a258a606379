//! The health of a run: what must hold at every instant of a hard case,
//! whatever its metric (`sph-validate stability`).
//!
//! Sampled after each step ([`Health::observe`]), stored at a fixed
//! interval of simulated time:
//! - max |ρ − ρ0|/ρ0 over the fluid, which must stay within 1 %, the weakly
//!   compressible limit the sound speed is chosen for (Eq. 4: Ma ≤ 0.1
//!   gives density variations of Ma² = 1 %);
//! - the fluid particles that entered a solid deeper than
//!   [`PENETRATION_DEPTH`] × Δx (the walls' own criterion; there must be
//!   none), and the deepest excursion past a solid's surface;
//! - the particles created and deleted by each open boundary;
//! - the mass balance: the fluid's mass now, less its mass at the start,
//!   less the net mass every open boundary passed into it, which must
//!   vanish to round-off (particles keep their mass; only a threshold
//!   crossing moves mass in or out of the fluid).
//!
//! The maxima are taken over every step, not only the stored samples.

use crate::cases::write_csv;
use crate::figures::{line_chart, Axes, Series};
use crate::metrics::fluid_mass;
use crate::registry::Check;
use plotters::prelude::SeriesLabelPosition;
use serde::{Deserialize, Serialize};
use sph_boundary::{BufferLog, BufferTotals, PENETRATION_DEPTH};
use sph_core::prelude::*;
use sph_geometry::{Implicit, Union};
use sph_io::Scene;
use std::error::Error;
use std::path::Path;

/// The weakly compressible limit on max |ρ − ρ0|/ρ0.
pub const DENSITY_LIMIT: f64 = 0.01;

/// The largest accepted |mass balance residual| / M_fluid(0): round-off of
/// the sums of particle masses (each 10⁻¹⁶ relative, over up to 10⁶
/// crossings), with three orders to spare; a particle's mass lost is
/// 10⁻⁴–10⁻⁵ of the fluid's.
pub const MASS_BALANCE_LIMIT: f64 = 1e-9;

/// Samples stored over a run.
const SAMPLES: usize = 400;

/// One stored instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HealthSample {
    /// Simulated time (s).
    pub time: f64,
    /// Steps completed.
    pub step: u64,
    /// max |ρ − ρ0|/ρ0 over the fluid at this instant.
    pub density_variation: f64,
    /// Fluid particles deeper than [`PENETRATION_DEPTH`] × Δx in a solid.
    pub in_solids: usize,
    /// The deepest fluid particle past a solid's surface, in Δx (0 when none
    /// is past it).
    pub deepest: f64,
    /// Fluid particles.
    pub fluid: usize,
    /// Fluid mass.
    pub fluid_mass: f64,
    /// Totals of each open boundary, in the scene's order.
    pub boundaries: Vec<BufferTotals>,
    /// (M_fluid − M_fluid(0) − Σ net mass into the fluid) / M_fluid(0).
    pub mass_balance: f64,
}

/// Where the density went furthest from ρ0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct WorstDensity {
    variation: f64,
    step: u64,
    id: u64,
    position: [f64; 2],
}

/// What a [`Health`] monitor has seen, as a run's checkpoint keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HealthState {
    /// The fluid's mass at the start.
    start_mass: f64,
    /// Simulated time of the next stored sample.
    next: f64,
    samples: Vec<HealthSample>,
    /// max |ρ − ρ0|/ρ0 over every step, where and when it was reached.
    worst_density: WorstDensity,
    /// The most fluid particles in solids at any step.
    worst_in_solids: usize,
}

/// The monitor of one run.
pub struct Health {
    solids: Union<2>,
    spacing: f64,
    reference_density: f64,
    buffers: Vec<(String, BufferLog)>,
    interval: f64,
    /// What it has seen so far.
    seen: HealthState,
}

impl Health {
    /// A monitor of a run of `scene` to `end` (s), whose open boundaries
    /// record into `buffers` (`sph_io::BuiltScene::buffers`), starting
    /// from `sim` (the first sample).
    pub fn new(scene: &Scene, buffers: &[(String, BufferLog)], sim: &Simulation<2>, end: f64) -> Self {
        let prm = sim.parameters();
        let mut health = Self {
            solids: Union(scene.walls.iter().map(|w| w.solid.solid()).collect()),
            spacing: prm.particle_spacing,
            reference_density: prm.reference_density,
            buffers: buffers.to_vec(),
            interval: end / SAMPLES as f64,
            seen: HealthState {
                start_mass: fluid_mass(sim.particles()),
                next: 0.0,
                samples: Vec::new(),
                worst_density: WorstDensity::default(),
                worst_in_solids: 0,
            },
        };
        health.observe(sim);
        health
    }

    /// Looks at `sim` after a step: updates the maxima, and stores a sample
    /// when the interval has passed.
    pub fn observe(&mut self, sim: &Simulation<2>) {
        let (variation, at) = self.density_variation(sim.particles());
        if variation > self.seen.worst_density.variation {
            let p = sim.particles();
            self.seen.worst_density = WorstDensity {
                variation,
                step: sim.step_count(),
                id: at.map_or(0, |i| p.id[i]),
                position: at.map_or([f64::NAN; 2], |i| [p.position[i].x, p.position[i].y]),
            };
        }
        if sim.time() >= self.seen.next {
            self.seen.next += self.interval;
            let sample = self.sample(sim, variation);
            self.seen.worst_in_solids = self.seen.worst_in_solids.max(sample.in_solids);
            self.seen.samples.push(sample);
        }
    }

    /// What the monitor has seen so far, for a checkpoint of its run.
    pub fn state(&self) -> HealthState {
        self.seen.clone()
    }

    /// The monitor as it was when `state` was taken, for a run resumed
    /// from its checkpoint (the scene's solids and boundaries are its own).
    pub fn restore(&mut self, state: HealthState) {
        self.seen = state;
    }

    /// max |ρ − ρ0|/ρ0 over the fluid at any step so far.
    pub fn max_density_variation(&self) -> f64 {
        self.seen.worst_density.variation
    }

    /// The stored samples.
    pub fn samples(&self) -> &[HealthSample] {
        &self.seen.samples
    }

    /// max |ρ − ρ0|/ρ0 over the fluid, and the particle (index) with it.
    fn density_variation(&self, p: &Particles<2>) -> (f64, Option<usize>) {
        let rho0 = self.reference_density;
        (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .map(|i| (((p.density[i] - rho0) / rho0).abs(), Some(i)))
            .fold((0.0, None), |a, b| if b.0 > a.0 { b } else { a })
    }

    fn sample(&self, sim: &Simulation<2>, density_variation: f64) -> HealthSample {
        let p = sim.particles();
        let depths: Vec<f64> = if self.solids.0.is_empty() {
            Vec::new()
        } else {
            (0..p.len())
                .filter(|&i| p.kind[i] == ParticleKind::Fluid)
                .map(|i| -self.solids.distance(&p.position[i]) / self.spacing)
                .collect()
        };
        let boundaries: Vec<BufferTotals> = self
            .buffers
            .iter()
            .map(|(_, log)| {
                let log = log.lock().expect("open boundary log");
                log.last().map(|s| s.totals).unwrap_or_default()
            })
            .collect();
        let fluid_mass = fluid_mass(p);
        let passed_in: f64 = boundaries.iter().map(BufferTotals::net_mass_into_fluid).sum();
        HealthSample {
            time: sim.time(),
            step: sim.step_count(),
            density_variation,
            in_solids: depths.iter().filter(|&&d| d > PENETRATION_DEPTH).count(),
            deepest: depths.iter().copied().fold(0.0, f64::max),
            fluid: p.count(ParticleKind::Fluid),
            fluid_mass,
            boundaries,
            mass_balance: (fluid_mass - self.seen.start_mass - passed_in) / self.seen.start_mass,
        }
    }

    /// The gated checks (density within the weakly compressible limit, no
    /// particle in a solid, the mass balance closed) and, reported, the
    /// particles each boundary created and deleted and the fluid's change.
    pub fn checks(&self) -> Vec<Check> {
        self.checks_within(DENSITY_LIMIT, "the weakly compressible limit (Ma² = 1 %)")
    }

    /// [`Health::checks`] with the density's limit `density_limit`, from
    /// `source` (a stability search tells growth from a start's transient).
    pub fn checks_within(&self, density_limit: f64, source: &str) -> Vec<Check> {
        let WorstDensity {
            variation: density,
            step,
            id,
            position: [x, y],
        } = self.seen.worst_density;
        let balance = self
            .seen
            .samples
            .iter()
            .map(|s| s.mass_balance.abs())
            .fold(0.0, f64::max);
        let deepest = self.seen.samples.iter().map(|s| s.deepest).fold(0.0, f64::max);
        let mut checks = vec![
            Check::new(
                &format!(
                    "max |ρ − ρ0|/ρ0 over the fluid, every step (largest at step {step}, particle {id} at ({x:.4}, {y:.4}))"
                ),
                density,
                0.0,
                density_limit,
                source,
            ),
            Check::new(
                "most fluid particles in solids at once",
                self.seen.worst_in_solids as f64,
                0.0,
                0.0,
                &format!("deeper than {PENETRATION_DEPTH} Δx, the walls' criterion"),
            ),
            Check::reported(
                "deepest fluid particle past a solid's surface (Δx)",
                deepest,
                0.0,
                "sampled",
            ),
            Check::new(
                "max |mass balance residual| / M_fluid(0)",
                balance,
                0.0,
                MASS_BALANCE_LIMIT,
                "round-off: M(t) − M(0) = Σ net mass through the thresholds",
            ),
        ];
        if let (Some(first), Some(last)) = (self.seen.samples.first(), self.seen.samples.last()) {
            for ((name, _), totals) in self.buffers.iter().zip(&last.boundaries) {
                checks.push(Check::reported(
                    &format!("{name}: particles created"),
                    totals.created as f64,
                    0.0,
                    "count",
                ));
                checks.push(Check::reported(
                    &format!("{name}: particles deleted"),
                    totals.deleted as f64,
                    0.0,
                    "count",
                ));
            }
            checks.push(Check::reported(
                "fluid particles at the end (reference: at the start)",
                last.fluid as f64,
                first.fluid as f64,
                "count",
            ));
        }
        checks
    }

    /// Writes `health.csv` and `health.png` (the density variation and the
    /// fluid count over time) into `out`; returns the figure's name.
    pub fn write(&self, out: &Path) -> Result<String, Box<dyn Error>> {
        let mut header = vec![
            "time".to_string(),
            "step".to_string(),
            "density_variation".to_string(),
            "in_solids".to_string(),
            "deepest_over_dx".to_string(),
            "fluid".to_string(),
            "fluid_mass".to_string(),
            "mass_balance".to_string(),
        ];
        for (name, _) in &self.buffers {
            header.push(format!("{name}_created"));
            header.push(format!("{name}_deleted"));
        }
        let rows = self.seen.samples.iter().map(|s| {
            let mut row = vec![
                s.time,
                s.step as f64,
                s.density_variation,
                s.in_solids as f64,
                s.deepest,
                s.fluid as f64,
                s.fluid_mass,
                s.mass_balance,
            ];
            for t in &s.boundaries {
                row.extend([t.created as f64, t.deleted as f64]);
            }
            row
        });
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        write_csv(&out.join("health.csv"), &header, rows)?;
        let n0 = self.seen.samples.first().map_or(1.0, |s| s.fluid as f64);
        let over_time = |f: &dyn Fn(&HealthSample) -> f64| -> Vec<(f64, f64)> {
            self.seen.samples.iter().map(|s| (s.time, f(s))).collect()
        };
        line_chart(
            &out.join("health.png"),
            Axes {
                title: "health: max |ρ − ρ0|/ρ0 and fluid count, in %",
                x: "t (s)",
                y: "%",
                legend: SeriesLabelPosition::UpperRight,
            },
            &[
                Series::line("max |ρ − ρ0|/ρ0", over_time(&|s| 100.0 * s.density_variation)),
                Series::line(
                    "fluid count / start − 1",
                    over_time(&|s| 100.0 * (s.fluid as f64 / n0 - 1.0)),
                ),
            ],
        )?;
        Ok("health.png".to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::open_channel::RE100;

    /// The open channel at 16 across and its monitor, sampling at every
    /// observation (an end of 0).
    fn channel() -> (Simulation<2>, Health) {
        let scene = RE100.scene(16, 100.0).unwrap();
        let built = scene.build().unwrap();
        let health = Health::new(&scene, &built.buffers, &built.simulation, 0.0);
        (built.simulation, health)
    }

    fn failed(health: &Health) -> Vec<String> {
        health
            .checks()
            .into_iter()
            .filter(|c| !c.passed)
            .map(|c| c.metric)
            .collect()
    }

    fn first_fluid(sim: &Simulation<2>) -> usize {
        let p = sim.particles();
        (0..p.len()).find(|&i| p.kind[i] == ParticleKind::Fluid).unwrap()
    }

    #[test]
    fn a_running_channel_is_healthy_and_its_mass_balance_closes() {
        let (mut sim, mut health) = channel();
        for _ in 0..300 {
            sim.step().unwrap();
            health.observe(&sim);
        }
        assert!(failed(&health).is_empty(), "{:?}", failed(&health));
        let last = health.samples().last().unwrap();
        assert!(
            last.boundaries.iter().any(|b| b.created > 0),
            "the inflow created particles"
        );
        assert!(last.mass_balance.abs() < 1e-12, "{}", last.mass_balance);
    }

    #[test]
    fn a_particle_in_the_bed_is_counted_and_fails_the_check() {
        let (mut sim, mut health) = channel();
        let i = first_fluid(&sim);
        let dx = sim.parameters().particle_spacing;
        sim.particles_mut().position[i].y = -0.5 * dx;
        health.observe(&sim);
        let last = health.samples().last().unwrap();
        assert_eq!(last.in_solids, 1);
        assert!((last.deepest - 0.5).abs() < 1e-9, "{}", last.deepest);
        assert_eq!(failed(&health), ["most fluid particles in solids at once"]);
    }

    #[test]
    fn mass_that_no_boundary_booked_breaks_the_balance() {
        let (mut sim, mut health) = channel();
        let i = first_fluid(&sim);
        sim.particles_mut().mass[i] *= 2.0;
        health.observe(&sim);
        assert_eq!(failed(&health), ["max |mass balance residual| / M_fluid(0)"]);
    }

    #[test]
    fn a_density_two_percent_off_fails_the_weakly_compressible_limit() {
        let (mut sim, mut health) = channel();
        let i = first_fluid(&sim);
        let rho0 = sim.parameters().reference_density;
        sim.particles_mut().density[i] = 1.02 * rho0;
        health.observe(&sim);
        assert!((health.max_density_variation() - 0.02).abs() < 1e-12);
        let failed = failed(&health);
        assert_eq!(failed.len(), 1);
        assert!(failed[0].starts_with("max |ρ − ρ0|/ρ0"), "{failed:?}");
    }
}
