//! The numerical parameters of a run, with documented defaults.
//!
//! Every run writes the [`Parameters`] it used (they serialize to JSON), so a
//! result can always be traced to its numerics. The four physical inputs that
//! have no sensible default (Δx, c0, the reference velocity and μ) are
//! required; everything else defaults to the paper's or the δ⁺-SPH choice.

use crate::kernel::KernelChoice;
use crate::math::Vector;
use crate::momentum::{PressureForm, ViscousTerm};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The time integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum IntegratorChoice {
    /// Leapfrog in position-Verlet form: two light rate evaluations per step
    /// (momentum at the midpoint, continuity and shifting at the end).
    #[default]
    Leapfrog,
    /// Classical fourth-order Runge–Kutta: four rate evaluations per step and
    /// a shifting pass, the integrator of the δ⁺-SPH paper (Sun et al. 2017).
    RungeKutta4,
}

impl IntegratorChoice {
    /// The default Courant number of Eq. 5 (Δt_c = CFL·h/c0) for this
    /// integrator, from the stability search of `sph-validate cfl` on the
    /// Taylor–Green vortex (README, "Time step"): the leapfrog goes unstable
    /// between CFL 1.52 and 1.59, so 1.0 keeps a third in reserve; RK4 between
    /// 2.69 and 2.75, and takes the paper's (and δ⁺-SPH's) 1.5.
    pub fn default_cfl(self) -> f64 {
        match self {
            IntegratorChoice::Leapfrog => 1.0,
            IntegratorChoice::RungeKutta4 => 1.5,
        }
    }
}

/// The start of a body's frame from rest: a uniform acceleration a0 of the
/// fluid for 0 ≤ t < `duration`, added to the body force.
///
/// The paper starts its cylinder with "a constant acceleration a0 = U²/D
/// ... for t < D/U" (§4.2, after Marrone et al. 2013). Decision: in the
/// cylinder's frame, with an inflow ramped at the same a0, the whole fluid
/// column takes that acceleration as a body force, so that it speeds up with
/// its inflow as one. Driven by the inflow alone, a weakly compressible
/// column needs the pressure difference ρ a0 L between its ends (15ρU² for
/// the cylinder channel, 4 % of ρ0 at c0 = 20U) and gets it only from an
/// acoustic wave that rings between its ends: measured on that channel
/// without its cylinder (sph-io/tests/integration/start_acceleration.rs), the pressure
/// reached 21.6ρU² and the velocity was 23 % off U after the ramp; with
/// the start acceleration, 0.24ρU² and 0.6 %. The velocity field is that
/// of the fluid pushed by its inflow (a uniform body force and a uniform
/// pressure gradient move an incompressible fluid alike); only the
/// pressure differs, by ρ a0·x, while the start lasts, which changes the
/// force on a body by its displaced mass times a0 for t < `duration`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartAcceleration<const D: usize> {
    /// a0 (m/s²).
    pub acceleration: Vector<D>,
    /// How long it acts from t = 0 (s).
    pub duration: f64,
}

impl<const D: usize> StartAcceleration<D> {
    /// a0 while the start lasts (t < `duration`), zero after.
    pub fn at(&self, time: f64) -> Vector<D> {
        if time < self.duration {
            self.acceleration
        } else {
            Vector::zeros()
        }
    }

    /// The velocity it adds between `from` and `to`: a0 times the part of
    /// [from, to] before `duration`.
    pub fn velocity_change(&self, from: f64, to: f64) -> Vector<D> {
        let acting = to.min(self.duration) - from.clamp(0.0, self.duration);
        self.acceleration * acting.max(0.0)
    }
}

/// A body force oscillating in time, A cos(ωt), added to the steady one:
/// the drive of a pulsatile flow (Womersley's channel, the flow that
/// reverses through both open boundaries of the stability suite).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Oscillation<const D: usize> {
    /// A (m/s²).
    pub amplitude: Vector<D>,
    /// ω (rad/s).
    pub angular_frequency: f64,
}

impl<const D: usize> Oscillation<D> {
    /// A cos(ωt).
    pub fn at(&self, time: f64) -> Vector<D> {
        self.amplitude * (self.angular_frequency * time).cos()
    }
}

/// Particle shifting (paper Eq. 6–8, after Sun et al. 2017).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShiftingParameters {
    /// Whether particles are shifted at all. Default `true`: without shifting,
    /// negative pressures cause the tensile instability the paper removes.
    pub enabled: bool,
    /// Largest shift |δr|/Δx (Eq. 8). Default 0.05, the paper's limit.
    pub max_displacement: f64,
}

impl Default for ShiftingParameters {
    fn default() -> Self {
        Self {
            enabled: true,
            max_displacement: 0.05,
        }
    }
}

/// Free-surface detection (Marrone et al. 2010), needed where the fluid has a
/// free surface: shifting there is tangential only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FreeSurfaceParameters {
    /// λ at or below which a particle is on the surface. Default 0.2 (Marrone et al. 2010).
    pub surface_threshold: f64,
    /// λ at or below which the scan-region test decides. Default 0.75 (Marrone et al. 2010).
    pub scan_threshold: f64,
}

impl Default for FreeSurfaceParameters {
    fn default() -> Self {
        Self {
            surface_threshold: 0.2,
            scan_threshold: 0.75,
        }
    }
}

/// Everything the δ⁺-SPH scheme needs to know, in SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameters<const D: usize> {
    /// Initial particle spacing Δx (m). Required.
    pub particle_spacing: f64,
    /// Artificial sound speed c0 (m/s) of the equation of state (Eq. 3). Required;
    /// Eq. 4 asks for c0 ≥ 10 × `reference_velocity`.
    pub sound_speed: f64,
    /// The velocity scale of Eq. 4, max(U_max, √(p_max/ρ0)) (m/s). Required; it
    /// sets the Mach number Ma = U/c0 of the shifting law (Eq. 6).
    pub reference_velocity: f64,
    /// Dynamic viscosity μ (Pa·s). Required; 0 for an inviscid run.
    pub dynamic_viscosity: f64,
    /// Smoothing kernel. Default Wendland C2, the kernel of δ⁺-SPH.
    #[serde(default)]
    pub kernel: KernelChoice,
    /// h/Δx. Default 2.0: on the Taylor–Green vortex the Wendland C2 kernel at
    /// h/Δx = 2 is within 1 % of the analytic decay where 1.5 is not
    /// (see the test `taylor_green_vortex`); the cylinder case sets 1.5 as the paper does.
    #[serde(default = "default_smoothing_ratio")]
    pub smoothing_ratio: f64,
    /// Reference density ρ0 (kg/m^D). Default 1000, water.
    #[serde(default = "default_density")]
    pub reference_density: f64,
    /// Background pressure p_b added to the equation of state (Pa). Default 0,
    /// the paper's equation of state.
    #[serde(default)]
    pub background_pressure: f64,
    /// The viscous operator. Default Morris et al. (1997), which a lattice
    /// integrates to 0.1 % where the paper's Monaghan–Gingold form is 4 % off
    /// ([`crate::momentum`]).
    #[serde(default)]
    pub viscous_term: ViscousTerm,
    /// The pressure term of the open boundaries' buffer particles
    /// ([`crate::momentum`]): `Symmetric` (the default, the fluid's) or
    /// `Difference`, which a background pressure does not push (refused
    /// under a free surface).
    #[serde(default)]
    pub buffer_pressure_form: PressureForm,
    /// Body force per unit mass F (m/s²). Default zero.
    #[serde(default = "Vector::zeros")]
    pub body_force: Vector<D>,
    /// A uniform acceleration of the fluid at the start ([`StartAcceleration`]),
    /// added to `body_force` while it lasts. Default none.
    #[serde(default)]
    pub start_acceleration: Option<StartAcceleration<D>>,
    /// A body force A cos(ωt) added to `body_force` ([`Oscillation`]).
    /// Default none.
    #[serde(default)]
    pub body_force_oscillation: Option<Oscillation<D>>,
    /// δ of the density diffusion (Eq. 3). Default 0.1 (Antuono et al. 2010).
    #[serde(default = "default_delta")]
    pub density_diffusion: f64,
    /// Particle shifting (Eq. 6–8).
    #[serde(default)]
    pub shifting: ShiftingParameters,
    /// Free-surface detection; `None` (the default) for confined flows.
    #[serde(default)]
    pub free_surface: Option<FreeSurfaceParameters>,
    /// Time integrator. Default leapfrog, as in the paper.
    #[serde(default)]
    pub integrator: IntegratorChoice,
    /// Courant number of Eq. 5; `None` (the default) takes the integrator's
    /// stable default ([`IntegratorChoice::default_cfl`]).
    #[serde(default)]
    pub cfl: Option<f64>,
    /// |det| of the renormalization sum below which L_i falls back to the
    /// identity. Default 0.1: a particle with fewer than about a third of its
    /// neighbours (a corner, a splash) would otherwise get its gradients
    /// amplified tenfold by L_i.
    #[serde(default = "default_min_determinant")]
    pub min_renormalisation_determinant: f64,
    /// Largest |ρ − ρ0|/ρ0 of a fluid or buffer particle before the run is
    /// stopped as unstable. Default 0.1: ten times the weakly compressible
    /// limit of Ma = 0.1 (|Δρ|/ρ0 ~ Ma²), so a legitimate run (a hydrostatic
    /// column at c0 = 10√(gH) reaches 1 %) never meets it and a diverging
    /// one is stopped before it writes garbage.
    #[serde(default = "default_max_density_variation")]
    pub max_density_variation: f64,
}

fn default_smoothing_ratio() -> f64 {
    2.0
}
fn default_density() -> f64 {
    1000.0
}
fn default_delta() -> f64 {
    0.1
}
fn default_max_density_variation() -> f64 {
    0.1
}
fn default_min_determinant() -> f64 {
    0.1
}

/// A parameter outside its allowed range, named as in the parameter file.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterError {
    /// The field, as spelled in the parameter file.
    pub field: &'static str,
    /// The value given.
    pub value: String,
    /// What is allowed, and why.
    pub allowed: String,
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "parameter `{}` = {}: {}", self.field, self.value, self.allowed)
    }
}

impl std::error::Error for ParameterError {}

impl<const D: usize> Parameters<D> {
    /// Parameters with the four required inputs and every default.
    pub fn new(
        particle_spacing: f64,
        sound_speed: f64,
        reference_velocity: f64,
        dynamic_viscosity: f64,
    ) -> Self {
        Self {
            particle_spacing,
            sound_speed,
            reference_velocity,
            dynamic_viscosity,
            kernel: KernelChoice::default(),
            smoothing_ratio: default_smoothing_ratio(),
            reference_density: default_density(),
            background_pressure: 0.0,
            viscous_term: ViscousTerm::default(),
            buffer_pressure_form: PressureForm::default(),
            body_force: Vector::zeros(),
            start_acceleration: None,
            body_force_oscillation: None,
            density_diffusion: default_delta(),
            shifting: ShiftingParameters::default(),
            free_surface: None,
            integrator: IntegratorChoice::default(),
            cfl: None,
            min_renormalisation_determinant: default_min_determinant(),
            max_density_variation: default_max_density_variation(),
        }
    }

    /// Smoothing length h = (h/Δx)·Δx.
    pub fn smoothing_length(&self) -> f64 {
        self.smoothing_ratio * self.particle_spacing
    }

    /// Kernel support R = κh.
    pub fn support_radius(&self) -> f64 {
        self.kernel.support() * self.smoothing_length()
    }

    /// Mach number Ma = U/c0.
    pub fn mach_number(&self) -> f64 {
        self.reference_velocity / self.sound_speed
    }

    /// η² = 0.001 Δx², the regularisation of the viscous term ([`crate::momentum`]).
    pub fn viscous_regularisation(&self) -> f64 {
        1e-3 * self.particle_spacing * self.particle_spacing
    }

    /// The body force per unit mass at time t: `body_force`, plus the start
    /// acceleration while it lasts, plus the oscillation.
    pub fn body_force_at(&self, time: f64) -> Vector<D> {
        let start = self.start_acceleration.map_or(Vector::zeros(), |s| s.at(time));
        let oscillation = self
            .body_force_oscillation
            .map_or(Vector::zeros(), |o| o.at(time));
        self.body_force + start + oscillation
    }

    /// Kinematic viscosity ν = μ/ρ0.
    pub fn kinematic_viscosity(&self) -> f64 {
        self.dynamic_viscosity / self.reference_density
    }

    /// The Courant number in force.
    pub fn courant_number(&self) -> f64 {
        self.cfl.unwrap_or_else(|| self.integrator.default_cfl())
    }

    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("particle_spacing", self.particle_spacing)?;
        positive("sound_speed", self.sound_speed)?;
        positive("reference_velocity", self.reference_velocity)?;
        positive("reference_density", self.reference_density)?;
        if !(self.dynamic_viscosity >= 0.0 && self.dynamic_viscosity.is_finite()) {
            return Err(err(
                "dynamic_viscosity",
                self.dynamic_viscosity,
                "must be finite and ≥ 0",
            ));
        }
        let (lo, hi) = self.kernel.sensible_smoothing_ratio();
        if !(lo..=hi).contains(&self.smoothing_ratio) {
            return Err(err(
                "smoothing_ratio",
                self.smoothing_ratio,
                &format!("must lie in [{lo}, {hi}] for the {:?} kernel", self.kernel),
            ));
        }
        // Eq. 4 with the usual rounding slack of a hand-typed c0 = 10 U.
        if self.mach_number() > 0.1 * (1.0 + 1e-9) {
            return Err(err(
                "sound_speed",
                self.sound_speed,
                &format!(
                    "must be at least 10 × reference_velocity = {} so that Ma ≤ 0.1 (Eq. 4)",
                    10.0 * self.reference_velocity
                ),
            ));
        }
        if !(0.0..=1.0).contains(&self.density_diffusion) {
            return Err(err(
                "density_diffusion",
                self.density_diffusion,
                "must lie in [0, 1]",
            ));
        }
        if !(self.background_pressure >= 0.0 && self.background_pressure.is_finite()) {
            return Err(err(
                "background_pressure",
                self.background_pressure,
                "must be finite and ≥ 0",
            ));
        }
        finite_vector("body_force", &self.body_force)?;
        if self.free_surface.is_some() && self.buffer_pressure_form == PressureForm::Difference {
            return Err(ParameterError {
                field: "buffer_pressure_form",
                value: "Difference".into(),
                allowed: "Symmetric under a free surface: the difference form counts the missing \
                          neighbours above a buffer particle as its own pressure, and the buffers sink"
                    .into(),
            });
        }
        if let Some(start) = &self.start_acceleration {
            finite_vector("start_acceleration.acceleration", &start.acceleration)?;
            positive("start_acceleration.duration", start.duration)?;
        }
        if let Some(o) = &self.body_force_oscillation {
            finite_vector("body_force_oscillation.amplitude", &o.amplitude)?;
            positive("body_force_oscillation.angular_frequency", o.angular_frequency)?;
        }
        let s = self.shifting.max_displacement;
        if !(s > 0.0 && s <= 0.5) {
            return Err(err(
                "shifting.max_displacement",
                s,
                "must lie in (0, 0.5] (fraction of Δx; Eq. 8 uses 0.05)",
            ));
        }
        if let Some(fs) = self.free_surface {
            if !(0.0 < fs.surface_threshold
                && fs.surface_threshold < fs.scan_threshold
                && fs.scan_threshold < 1.0)
            {
                return Err(ParameterError {
                    field: "free_surface",
                    value: format!(
                        "{{surface_threshold: {}, scan_threshold: {}}}",
                        fs.surface_threshold, fs.scan_threshold
                    ),
                    allowed: "needs 0 < surface_threshold < scan_threshold < 1".into(),
                });
            }
        }
        if let Some(cfl) = self.cfl {
            if !(cfl > 0.0 && cfl <= 3.0) {
                return Err(err("cfl", cfl, "must lie in (0, 3]"));
            }
        }
        let m = self.min_renormalisation_determinant;
        if !(0.0..1.0).contains(&m) {
            return Err(err("min_renormalisation_determinant", m, "must lie in [0, 1)"));
        }
        let v = self.max_density_variation;
        if !(v > 0.0 && v.is_finite()) {
            return Err(err("max_density_variation", v, "must be finite and > 0"));
        }
        Ok(())
    }
}

fn err(field: &'static str, value: f64, allowed: &str) -> ParameterError {
    ParameterError {
        field,
        value: format!("{value}"),
        allowed: allowed.to_string(),
    }
}

fn finite_vector<const D: usize>(field: &'static str, value: &Vector<D>) -> Result<(), ParameterError> {
    if value.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ParameterError {
            field,
            value: format!("{:?}", value.as_slice()),
            allowed: "every component must be finite".into(),
        })
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), ParameterError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(err(field, value, "must be finite and > 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn valid() -> Parameters<2> {
        Parameters::new(0.01, 10.0, 1.0, 0.01)
    }

    #[test]
    fn defaults_are_valid_and_round_trip_through_json() {
        let p = valid();
        p.validate().unwrap();
        let json = serde_json::to_string_pretty(&p).unwrap();
        let back: Parameters<2> = serde_json::from_str(&json).unwrap();
        assert_eq!(p, back);
    }

    #[test]
    fn missing_optional_fields_take_their_defaults() {
        let p: Parameters<2> = serde_json::from_str(
            r#"{"particle_spacing": 0.01, "sound_speed": 10, "reference_velocity": 1, "dynamic_viscosity": 0.01}"#,
        )
        .unwrap();
        assert_eq!(p, valid());
    }

    #[test]
    fn unknown_fields_are_rejected() {
        let e = serde_json::from_str::<Parameters<2>>(
            r#"{"particle_spacing": 0.01, "sound_speed": 10, "reference_velocity": 1, "dynamic_viscosity": 0.01, "cfl_number": 1}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("cfl_number"), "{e}");
    }

    fn start(a0: f64, duration: f64) -> StartAcceleration<2> {
        StartAcceleration {
            acceleration: Vector::<2>::new(a0, 0.0),
            duration,
        }
    }

    #[test]
    fn the_oscillation_adds_its_cosine_to_the_body_force() {
        let mut p = valid();
        p.body_force = Vector::<2>::new(1.0, -9.81);
        p.body_force_oscillation = Some(Oscillation {
            amplitude: Vector::<2>::new(3.0, 0.0),
            angular_frequency: 2.5,
        });
        assert_eq!(p.body_force_at(0.0), Vector::<2>::new(4.0, -9.81));
        let half_period = std::f64::consts::PI / 2.5;
        assert!((p.body_force_at(half_period).x + 2.0).abs() < 1e-12);
        assert!((p.body_force_at(0.5 * half_period).x - 1.0).abs() < 1e-12);
        p.body_force_oscillation = Some(Oscillation {
            amplitude: Vector::<2>::new(3.0, 0.0),
            angular_frequency: 0.0,
        });
        assert_eq!(
            p.validate().unwrap_err().field,
            "body_force_oscillation.angular_frequency"
        );
    }

    #[test]
    fn the_start_acceleration_acts_until_its_duration_only() {
        let mut p = valid();
        p.body_force = Vector::<2>::new(0.0, -9.81);
        p.start_acceleration = Some(start(10.0, 0.1));
        assert_eq!(p.body_force_at(0.05), Vector::<2>::new(10.0, -9.81));
        assert_eq!(p.body_force_at(0.1), Vector::<2>::new(0.0, -9.81));
        let a = start(10.0, 0.1);
        // The whole start adds a0 T = 1; an interval straddling its end only
        // the part before it; one after it nothing.
        assert!((a.velocity_change(-1.0, 1.0).x - 1.0).abs() < 1e-15);
        assert!((a.velocity_change(0.09, 0.12).x - 0.1).abs() < 1e-12);
        assert_eq!(a.velocity_change(0.2, 0.3).x, 0.0);
        let pieces: f64 = (0..20)
            .map(|k| a.velocity_change(0.01 * k as f64, 0.01 * (k + 1) as f64).x)
            .sum();
        assert!((pieces - 1.0).abs() < 1e-12, "{pieces}");
    }

    #[test]
    fn each_bad_value_names_its_field() {
        type Spoil = fn(&mut Parameters<2>);
        let cases: [(Spoil, &str); 11] = [
            (|p| p.particle_spacing = -1.0, "particle_spacing"),
            (|p| p.sound_speed = 5.0, "sound_speed"),
            (|p| p.smoothing_ratio = 0.5, "smoothing_ratio"),
            (|p| p.density_diffusion = 2.0, "density_diffusion"),
            (|p| p.cfl = Some(0.0), "cfl"),
            (|p| p.body_force[1] = f64::NAN, "body_force"),
            (
                |p| p.start_acceleration = Some(start(f64::INFINITY, 0.1)),
                "start_acceleration.acceleration",
            ),
            (
                |p| p.start_acceleration = Some(start(10.0, 0.0)),
                "start_acceleration.duration",
            ),
            (|p| p.shifting.max_displacement = 0.0, "shifting.max_displacement"),
            (
                |p| {
                    p.free_surface = Some(FreeSurfaceParameters::default());
                    p.buffer_pressure_form = PressureForm::Difference;
                },
                "buffer_pressure_form",
            ),
            (|p| p.dynamic_viscosity = -1.0, "dynamic_viscosity"),
        ];
        for (spoil, field) in cases {
            let mut p = valid();
            spoil(&mut p);
            let e = p.validate().unwrap_err();
            assert_eq!(e.field, field);
            assert!(e.to_string().contains(field));
        }
    }
}
