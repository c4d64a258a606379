//! Open inflow and outflow boundaries (paper §3): a buffer of width R = κh
//! beside a threshold, whose particles are computed by SPH like the fluid
//! or take prescribed values.
//!
//! With s = n·(r − r_0) the signed distance of a particle from the threshold
//! (n the unit normal from the fluid into the buffer), the buffer is
//! 0 < s ≤ R. After every step, in slot order and serially:
//! - a buffer particle that crossed the threshold (s ≤ 0) becomes fluid, and
//!   a new buffer particle appears at r + R n with its state (paper §3:
//!   "we copy all the information of the particle to the new inflow
//!   particle"), and a second one in the widest gap of the first one's
//!   track where that track holds fewer than R/Δx; prescribed quantities
//!   then take their prescribed values;
//! - a buffer particle at the far end (s near R) is deleted when the image
//!   of another buffer particle (below) takes its place, once it is Δx/2
//!   past the far end, or as soon as it is past the far end and turns back
//!   (the paper's outflow, which deletes at s > R; at an inflow, the
//!   backflow leaving upstream);
//! - a fluid particle that entered the buffer (0 < s ≤ R, within the
//!   extent widened by Δx/2: `OpenBoundary::receives`) becomes a buffer
//!   particle (the paper's outflow; at an inflow, the backflow of a reversed
//!   flow, the limitation stated in the paper's conclusion), a guided
//!   buffer's on its nearest track;
//! - a buffer particle within Δx/4 of another one nearer the threshold is
//!   deleted (the spawns' clearance, kept across the buffer).
//!
//! Decision: inflow and outflow are the same mechanism. The paper spawns new
//! particles only at the inflow and deletes only at the outflow; with flow
//! reversal each end sees both directions, and an outflow whose particles
//! flow back into the fluid must refill its far end just as an inflow
//! refills its upstream end. An [`OpenBoundary`] is an inflow or an outflow
//! only by the kind of its particles and by what it prescribes.
//!
//! A guided buffer ([`OpenBoundary::guided`]) whose velocity evolves moves
//! its particles along n only: the developed duct flow that the images below
//! assume.
//!
//! Every creation, deletion and change of kind is counted with its mass
//! ([`BufferTotals`]), so that the fluid mass balance closes exactly.
//!
//! Decision: the buffer's far end sees a periodic continuation of the
//! buffer. Each buffer particle has an image ([`ParticleKind::Image`]) at
//! r + R n, placed and given the particle's state before every neighbour
//! search, so that a particle at the far end has a full kernel support. The
//! paper computes the buffer "in the same way as the particles at fluid
//! zone" on its truncated support; there a plain parabolic profile
//! u(y) x̂ has Σ_j (u_j − u_i)·∇W V_j ≈ u''h instead of zero (measured:
//! dρ/dt = ±79 kg/m³/s at the far end of a Poiseuille inflow 20 particles
//! across, 7900 Pa/s at c0 = 10), and the viscous term misses half of its
//! stencil (30 % of the body force); new particles copy the state of those
//! at the threshold, so each buffer transit adds its error to the next: the
//! inflow of a driven channel lost 20 % of its mean velocity within 0.6
//! flow-through times. The image continues the flow exactly where it is
//! uniform along n, which is what copying a particle R upstream assumes.
//! (Renormalized difference forms at the far end were tried: exact for
//! linear fields only, they left the u''h error and made it worse near the
//! walls.)

use serde::{Deserialize, Serialize};
use sph_core::prelude::*;
use sph_core::rates::Rates;
use sph_geometry::Point;
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex};

/// A function of position and time.
pub type Field<const D: usize, T> = Box<dyn Fn(&Point<D>, f64) -> T + Send>;

/// How a buffer sets one quantity of its particles (velocity, or pressure
/// with the density from the equation of state).
pub enum Prescription<const D: usize, T> {
    /// Computed by SPH like the fluid (the paper's outflow, and its
    /// non-prescribed inflow of §4.3.2).
    Evolved,
    /// f(r, t) on every buffer particle for the whole run (the open
    /// channel's inflow, Eq. 12; the cylinder's ramped inflow).
    Prescribed(Field<D, T>),
    /// f(r, 0) on the particles in the buffer at the start, evolved after
    /// (the backward-facing step of §4.3.1).
    AtStart(Field<D, T>),
    /// Each particle keeps the value it had when it entered the buffer (at
    /// the start, its initial value): the buffers of Federico et al. (2012),
    /// the baseline of the paper's Fig. 5.
    Frozen,
    /// The velocity only: a developed flow, ∂u/∂n = 0. Each particle moves
    /// along n with the fluid's normal velocity beside the threshold at its
    /// own place across it (see `OpenBoundary::impose_developed`).
    Developed,
}

impl<const D: usize, T> Prescription<D, T> {
    /// Whether the quantity is held fixed against the SPH rates.
    fn is_held(&self) -> bool {
        matches!(
            self,
            Prescription::Prescribed(_) | Prescription::Frozen | Prescription::Developed
        )
    }

    /// Whether the quantity follows the SPH rates (from the start, or after it).
    fn is_evolved(&self) -> bool {
        matches!(self, Prescription::Evolved | Prescription::AtStart(_))
    }
}

/// A non-reflecting (characteristic) pressure level for a buffer: the plane
/// acoustic waves that reach it leave the domain instead of bouncing back,
/// and the slow flow sees the far-field pressure p∞.
///
/// Before every rate evaluation the buffer's pressure at its threshold is set to
/// p_b = p∞ + ρ0 c0 (ū_n − ũ_n), with ū_n the mean of u·n over the fluid
/// within R upstream of the threshold (the plane part of the flow arriving
/// at it) and ũ_n that mean relaxed over `relaxation_time` τ,
/// dũ_n/dt = (ū_n − ũ_n)/τ + a0·n (ũ_n = ū_n at the start; a0 the start
/// acceleration while it lasts, `Parameters::start_acceleration`), each
/// relaxation step taken over the simulated time since the last, so that τ
/// is the same for every integrator. An outgoing plane wave
/// carries p' = ρ0 c0 u'; imposing that relation cancels the incoming
/// characteristic p' − ρ0 c0 u', the first-order non-reflecting condition
/// of Thompson (1987) and Giles (1990) in its linear acoustic form.
///
/// Decisions:
/// - The cross-section mean, not each particle's own velocity: the wake of
///   a body crosses the outflow with vortical fluctuations u' ~ 0.3U that
///   carry no pressure; ρ0 c0 u' per particle would make them pressure
///   spikes 2c0/(0.3U) times their dynamic pressure. What the mean keeps is
///   the channel's plane acoustic mode, which is what reflects between a
///   prescribed inflow and an outflow.
/// - The fluid upstream of the threshold, not the buffer: the buffer's
///   particles get their pressure level from here, so their own velocity
///   lags a wave that has reached the threshold.
/// - The level at the threshold, not the buffer's mean: the pressures are
///   shifted so that their least-squares line p(s) across the buffer meets
///   p_b at s = 0. A buffer in a duct carries the pressure gradient that
///   pushes it against its walls' friction; with the mean set to p_b the
///   fluid at each threshold sat about half that gradient times R off the
///   level, and a pressure-driven channel 20 particles across (levels 2400
///   and 0 Pa, Re 10) ran 13 % slow (profile error 13 %); at the threshold,
///   0.9–1.7 % after 3–5 flow-through times. The offset of the mean from
///   the intercept is relaxed over τ (from 0 at the start): the intercept of
///   a buffer a few columns deep is noisy, and unrelaxed it sent the step at
///   Re 389 (Δx = S/10) unstable at step 68.
/// - The level, not each particle's pressure: every buffer particle's
///   evolved pressure is shifted by the same amount (so that their line
///   meets p_b at the threshold, above). Held at one value, the buffer's
///   particles do not compress as they approach a wall, the wall does not
///   push them back, and they enter it:
///   the cylinder channel's outflow particles drifted at v = −0.26U into
///   the free-slip walls at the far end and stopped every run by tU/D ≈ 9,
///   with the level held by this condition or prescribed (p = p_b).
///
/// - The start acceleration moves ũ_n: a uniform acceleration of the
///   fluid's frame changes the velocity arriving at the threshold without
///   any wave, and read as one it raises the outflow level by up to
///   ρ0 c0 U during the start (the cylinder channel at D/Δx = 10: the
///   fluid's pressure reached 11 500–17 700 Pa against p∞ = 4000 Pa by
///   tU/D = 1.5; with ũ_n following the start, 4200–4400 Pa).
///
/// Measured on the cylinder channel (D/Δx = 10, c0 = 20U, inflow ramped
/// over D/U, no start acceleration): with an evolved outflow, or p = 0
/// prescribed, the plane mode excited by the ramp drains 3 % of the fluid
/// through an outflow running at 1.2U and the run stops on a density 10.8 %
/// off by tU/D = 3.5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NonReflecting {
    /// The far-field pressure p_∞ (Pa).
    pub pressure: f64,
    /// The relaxation time τ of the mean normal velocity (s).
    pub relaxation_time: f64,
}

/// A non-reflecting free-surface level for a buffer under a free surface:
/// the long gravity waves that reach it leave the domain, and the slow flow
/// sees the far-field level η∞.
///
/// The long-wave counterpart of [`NonReflecting`]: a shallow-water wave
/// travelling out along n at c = √(g h∞) carries η' = (h∞/c) u'_n, its
/// pressure ρ0 g η' uniform over the depth. Before every rate evaluation
/// the buffer's level is set to
///
///   η_b = η∞ + (h∞/c)(ū_n − ũ_n),
///
/// with ū_n and its relaxed value ũ_n as in [`NonReflecting`] (the mean of
/// u·n over the fluid within R upstream of the threshold, relaxed over τ by
/// the simulated time), heights along the last axis (y in 2D) and
/// g = |F| along it, as the scenes' hydrostatic field takes them.
///
/// Decision: the level is imposed through the pressure, as one uniform
/// shift of the buffer's evolved pressures that brings their mean to the
/// mean of ρ0 g (η_b − y_k) over the buffer's particles; their positions,
/// and so the buffer's own surface, stay free. Held at the hydrostatic
/// pressure of a fixed level, the outflow of a subcritical channel reflects
/// the long waves that an imposed inflow sends down it: the open channel at
/// Re 100 with u and p imposed at its inflow (Eq. 12) grew a quarter-wave
/// seiche from t√(g/H) ≈ 20 until a particle entered the bed at 53; with
/// the outflow evolved and only u imposed, nothing set the level and the
/// fluid count changed by 78 % by t√(g/H) = 100.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NonReflectingSurface {
    /// η∞: the far-field height of the free surface (m).
    pub surface: f64,
    /// h∞: the far-field depth (m), which sets the wave speed √(g h∞).
    pub depth: f64,
    /// The relaxation time τ of the mean normal velocity (s).
    pub relaxation_time: f64,
}

/// What a buffer's non-reflecting condition holds: a pressure or a level.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Level {
    Pressure(NonReflecting),
    Surface(NonReflectingSurface),
}

impl Level {
    fn relaxation_time(self) -> f64 {
        match self {
            Level::Pressure(c) => c.relaxation_time,
            Level::Surface(c) => c.relaxation_time,
        }
    }
}

/// One step of a first-order relaxation towards `value` by the fraction
/// `rate` = Δt/τ (at most all the way), from `previous`, or from `start`
/// on the first step.
fn relax(previous: Option<f64>, start: f64, value: f64, rate: f64) -> f64 {
    match previous {
        None => start,
        Some(x) => x + (value - x) * rate.min(1.0),
    }
}

/// The threshold between the fluid and a buffer: a line (2D) or plane (3D).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold<const D: usize> {
    /// A point of the threshold.
    pub point: Point<D>,
    /// Unit normal pointing from the fluid into the buffer.
    pub normal: Vector<D>,
    /// Half the extent of the buffer along the threshold, measured from
    /// `point` (infinite: the whole line or plane).
    pub half_width: f64,
}

impl<const D: usize> Threshold<D> {
    /// The threshold through `point` with the fluid on the side opposite to
    /// `normal`, unbounded along itself. Panics on a zero normal.
    pub fn new(point: Point<D>, normal: Vector<D>) -> Self {
        let length = normal.norm();
        assert!(length > 0.0, "a threshold needs a non-zero normal");
        Self {
            point,
            normal: normal / length,
            half_width: f64::INFINITY,
        }
    }

    /// The threshold limited to `half_width` either side of its point.
    pub fn within(mut self, half_width: f64) -> Self {
        self.half_width = half_width;
        self
    }

    /// s = n·(r − r_0): positive on the buffer side.
    #[inline]
    pub fn signed_distance(&self, x: &Point<D>) -> f64 {
        self.normal.dot(&(x - self.point))
    }

    /// Whether `x` lies within the threshold's extent along itself.
    #[inline]
    pub fn spans(&self, x: &Point<D>) -> bool {
        self.across(&(x - self.point)) <= self.half_width
    }

    /// The length of the part of `d` across the normal.
    #[inline]
    fn across(&self, d: &Vector<D>) -> f64 {
        (d - self.normal * self.normal.dot(d)).norm()
    }
}

/// Whether a buffer feeds the fluid or drains it (`inflow` or `outflow` in a
/// scene file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BufferRole {
    /// Upstream of the fluid; its particles are [`ParticleKind::Inflow`].
    Inflow,
    /// Downstream of the fluid; its particles are [`ParticleKind::Outflow`].
    Outflow,
}

impl BufferRole {
    fn kind(self) -> ParticleKind {
        match self {
            BufferRole::Inflow => ParticleKind::Inflow,
            BufferRole::Outflow => ParticleKind::Outflow,
        }
    }
}

/// Running totals of one open boundary: counts and masses since the start.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BufferTotals {
    /// Particles created at the buffer's far end.
    pub created: u64,
    /// Particles deleted past the buffer's far end, or for crowding
    /// another buffer particle.
    pub deleted: u64,
    /// Of the deleted, those that stood within Δx/4 of another buffer
    /// particle ([`OpenBoundary`]'s `crowded`).
    #[serde(default)]
    pub crowded: u64,
    /// Of the created, those that filled a gap in a spawn's track
    /// ([`OpenBoundary`]'s `missing_on_track`).
    #[serde(default)]
    pub filled: u64,
    /// Spawns skipped because the buffer already had a particle there
    /// ([`OpenBoundary`]'s `respawn`).
    pub skipped: u64,
    /// Buffer particles that crossed the threshold into the fluid.
    pub to_fluid: u64,
    /// Fluid particles that crossed the threshold into the buffer.
    pub from_fluid: u64,
    /// Mass of the created particles (kg, per unit length in 2D).
    pub mass_created: f64,
    /// Mass of the deleted particles.
    pub mass_deleted: f64,
    /// Mass that crossed into the fluid.
    pub mass_to_fluid: f64,
    /// Mass that crossed out of the fluid.
    pub mass_from_fluid: f64,
}

impl BufferTotals {
    /// Net mass that entered the fluid through the threshold.
    pub fn net_mass_into_fluid(&self) -> f64 {
        self.mass_to_fluid - self.mass_from_fluid
    }
}

/// One step of an open boundary's bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BufferSample {
    /// Simulated time at the end of the step (s).
    pub time: f64,
    /// Particles in the buffer after the step.
    pub buffer_particles: usize,
    /// Mass flux into the fluid through the threshold during the step
    /// (kg/s, per unit length in 2D).
    pub mass_flux: f64,
    /// Totals since the start.
    pub totals: BufferTotals,
}

/// The bookkeeping series of an open boundary, shared with whoever reads it.
pub type BufferLog = Arc<Mutex<Vec<BufferSample>>>;

/// An inflow or outflow buffer (module doc).
pub struct OpenBoundary<const D: usize> {
    name: String,
    role: BufferRole,
    group: u32,
    threshold: Threshold<D>,
    width: f64,
    velocity: Prescription<D, Vector<D>>,
    pressure: Prescription<D, f64>,
    /// The characteristic pressure or level, when the buffer has one
    /// (replaces `pressure`).
    non_reflecting: Option<Level>,
    /// ũ_n, the relaxed mean normal velocity of the non-reflecting pressure.
    relaxed_velocity: Option<f64>,
    /// The relaxed offset of the buffer's mean pressure from its pressure at
    /// the threshold ([`NonReflecting`]).
    relaxed_offset: Option<f64>,
    /// The time of the last relaxation step: both relaxations advance by the
    /// simulated time since, however many rate evaluations a step makes.
    relaxed_at: Option<f64>,
    /// (velocity, pressure) of each frozen particle, by id.
    frozen: BTreeMap<u64, (Vector<D>, f64)>,
    /// Slots of the buffer's particles at the current rate evaluation.
    slots: Vec<usize>,
    /// The source particle's id of each image, by the image's id.
    images: BTreeMap<u64, u64>,
    /// (id, slot) of the buffer's particles, sorted by id, reused by `place_images`.
    slot_of_id: Vec<(u64, usize)>,
    /// Positions of the buffer's particles past its far end, reused likewise.
    leaving: Vec<Point<D>>,
    /// Where the buffer's particles have images, reused by `replaced`
    /// (`None` once an image has replaced a particle).
    arrivals: Vec<Option<Point<D>>>,
    /// Whether its particles move along the normal only (`guided`).
    guided: bool,
    /// Whether the mean of u·n over its particles is held (`holding_flux`).
    holds_flux: bool,
    /// That mean, taken at the start.
    held_flux: Option<f64>,
    /// The fluid beside the threshold (position, u·n) at the current rate
    /// evaluation (`gather_beside`).
    beside: Vec<(Point<D>, f64)>,
    /// Whether the `AtStart` values have been applied.
    started: bool,
    totals: BufferTotals,
    log: Option<BufferLog>,
}

impl<const D: usize> OpenBoundary<D> {
    /// A buffer of `role` for particle `group`, beside `threshold`, of width
    /// `width` (R = κh, the kernel support), with both quantities evolved.
    pub fn new(name: &str, role: BufferRole, group: u32, threshold: Threshold<D>, width: f64) -> Self {
        assert!(width > 0.0, "buffer width must be positive, got {width}");
        Self {
            name: name.to_string(),
            role,
            group,
            threshold,
            width,
            velocity: Prescription::Evolved,
            pressure: Prescription::Evolved,
            non_reflecting: None,
            relaxed_velocity: None,
            relaxed_offset: None,
            relaxed_at: None,
            frozen: BTreeMap::new(),
            slots: Vec::new(),
            images: BTreeMap::new(),
            slot_of_id: Vec::new(),
            leaving: Vec::new(),
            arrivals: Vec::new(),
            guided: false,
            holds_flux: false,
            held_flux: None,
            beside: Vec::new(),
            started: false,
            totals: BufferTotals::default(),
            log: None,
        }
    }

    /// How the buffer sets its particles' velocity.
    pub fn velocity(mut self, prescription: Prescription<D, Vector<D>>) -> Self {
        self.velocity = prescription;
        self
    }

    /// How the buffer sets its particles' pressure (the density follows from
    /// the equation of state).
    pub fn pressure(mut self, prescription: Prescription<D, f64>) -> Self {
        assert!(
            !matches!(prescription, Prescription::Developed),
            "a developed flow sets the velocity only"
        );
        self.pressure = prescription;
        self
    }

    /// Makes the buffer's particles move along its normal only, as in a
    /// developed duct flow, while its velocity evolves (see `guides`).
    pub fn guided(mut self) -> Self {
        self.guided = true;
        self
    }

    /// Holds the flux through the buffer at its start: before every rate
    /// evaluation the buffer's velocities are shifted along n by one amount
    /// that brings their volume-weighted mean Σ V u·n / Σ V to its value once
    /// the start's values were set, and the mean of their accelerations
    /// along n is taken out after the rates. The profile (each particle's
    /// difference from the mean) and the pressure evolve. What is held is
    /// the flux per unit of the particles' volume: where they fall short of
    /// the buffer's area the flux falls with them (the step at Re = 389 with
    /// c0 = 20 carried 7.7 % less than its start at t = 600, its fluid mass
    /// 2.2 % below the start's; with the scene's c0 = 10, 0.3 % more).
    ///
    /// Decision: a flow defined by its Reynolds number whose inflow is
    /// prescribed at the start only (the backward-facing step at Re = 389,
    /// §4.3.1; the paper does not say what keeps it going) holds the start's
    /// flux, not a pressure difference between the buffers' levels. Across a
    /// sudden expansion the static pressure rises by βρU2(U1 − U2) (β = 6/5
    /// for the parabola), as the flux squared, while the channels' Poiseuille
    /// losses grow with the flux: the drop that drives Re = 389 is only 0.080
    /// of ρ0c0² = 100 by the momentum balance, and the flux a level settles
    /// at is set by whatever else dissipates, if it settles. Measured at
    /// Δx = S/10 (the inlet channel's Σ V u over its length, against the
    /// start's): levels 0.2673 apart (the Poiseuille losses plus
    /// Borda–Carnot's head loss taken for a static drop) carried 14, 21 and
    /// 38 % more at t = 200, 400 and 600, still rising; levels 0.080 apart
    /// 6, 16 and 24 % less, still falling. Held, snapshots every 100 from
    /// t = 200 to 600 carry 93.5–99.3 % of the start's flux in the inlet
    /// channel and 97.5–100.6 % downstream (x ∈ [40, 100]), and the pressure
    /// beside the inflow (1.0–1.3) sits 0.14 above the outflow's (0.92–1.1)
    /// on average.
    pub fn holding_flux(mut self) -> Self {
        self.holds_flux = true;
        self
    }

    /// Gives the buffer the non-reflecting pressure of [`NonReflecting`]
    /// (in place of [`OpenBoundary::pressure`]).
    pub fn non_reflecting(mut self, condition: NonReflecting) -> Self {
        assert!(
            condition.relaxation_time > 0.0,
            "the relaxation time must be positive, got {}",
            condition.relaxation_time
        );
        self.non_reflecting = Some(Level::Pressure(condition));
        self.pressure = Prescription::Evolved;
        self
    }

    /// Gives the buffer the non-reflecting free-surface level of
    /// [`NonReflectingSurface`] (in place of [`OpenBoundary::pressure`]).
    pub fn non_reflecting_surface(mut self, condition: NonReflectingSurface) -> Self {
        assert!(
            condition.relaxation_time > 0.0 && condition.depth > 0.0,
            "the relaxation time and the depth must be positive, got {} and {}",
            condition.relaxation_time,
            condition.depth
        );
        self.non_reflecting = Some(Level::Surface(condition));
        self.pressure = Prescription::Evolved;
        self
    }

    /// Records a [`BufferSample`] after every step; returns the series.
    pub fn record(&mut self) -> BufferLog {
        let log = Arc::new(Mutex::new(Vec::new()));
        self.log = Some(log.clone());
        log
    }

    /// Totals since the start.
    pub fn totals(&self) -> BufferTotals {
        self.totals
    }

    /// The threshold.
    pub fn threshold(&self) -> &Threshold<D> {
        &self.threshold
    }

    /// The buffer width R along the normal.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Whether `x` is in the buffer: 0 < s ≤ R, within the threshold's extent.
    pub fn contains(&self, x: &Point<D>) -> bool {
        self.holds(x, 0.0)
    }

    /// Whether a fluid particle at `x` has entered the buffer during the run:
    /// 0 < s ≤ R, within the threshold's extent widened by Δx/2 either side.
    ///
    /// Decision: a threshold's extent ends at the surfaces of the walls that
    /// bound its duct, and these lie Δx/2 in front of the walls' first layer;
    /// a fluid particle carried along a wall may cross that surface by up to
    /// [`crate::walls::PENETRATION_DEPTH`] of Δx without a leak. One that
    /// crossed the threshold there, outside the bare extent, stayed fluid
    /// inside the buffer, beside particles that move along n only, and
    /// nothing held it: at the outflow of the backward-facing step at S/5
    /// (Re = 100) a fluid particle of the top row crossed at 0.0017 above
    /// the top wall's surface and drifted into the wall 0.8Δx downstream
    /// (the run stopped at t = 1720). Widened by the whole gap to the first
    /// wall layer, the claim takes every particle still in the duct.
    pub fn receives(&self, x: &Point<D>, spacing: f64) -> bool {
        self.holds(x, 0.5 * spacing)
    }

    /// 0 < s ≤ R, within the threshold's extent widened by `margin` either side.
    fn holds(&self, x: &Point<D>, margin: f64) -> bool {
        let s = self.threshold.signed_distance(x);
        let across = self.threshold.across(&(x - self.threshold.point));
        s > 0.0 && s <= self.width && across <= self.threshold.half_width + margin
    }

    /// Makes every fluid particle inside the buffer one of its particles
    /// (setting up a scene filled on one lattice); returns how many.
    pub fn claim(&mut self, particles: &mut Particles<D>) -> usize {
        let mut claimed = 0;
        for i in 0..particles.len() {
            if particles.kind[i] == ParticleKind::Fluid && self.contains(&particles.position[i]) {
                particles.kind[i] = self.role.kind();
                particles.group[i] = self.group;
                self.freeze(particles, i);
                claimed += 1;
            }
        }
        self.rebuild_images(particles);
        claimed
    }

    /// Deletes the buffer's images and gives every buffer particle a new one.
    fn rebuild_images(&mut self, particles: &mut Particles<D>) {
        let group = self.group;
        for i in (0..particles.len()).rev() {
            if particles.kind[i] == ParticleKind::Image && particles.group[i] == group {
                particles.swap_remove(i);
            }
        }
        self.images.clear();
        let shift = self.threshold.normal * self.width;
        for i in 0..particles.len() {
            if self.owns(particles, i) {
                let image = Particle {
                    position: particles.position[i] + shift,
                    kind: ParticleKind::Image,
                    ..particles.get(i)
                };
                let source = particles.id[i];
                self.images.insert(particles.push(image), source);
            }
        }
    }

    /// Places every image R beyond its source with the source's state.
    ///
    /// Between two rounds of transitions particles keep moving: a buffer
    /// particle that has crossed the threshold (s ≤ 0) is not yet fluid, and
    /// one past the far end (s > R) stays until an image takes its place
    /// (`replaced`). The first's image would sit on the far-end particle
    /// that the last spawn put where it will spawn again; the second stands
    /// where an image of a particle just inside the threshold would. Such
    /// images are made weightless (zero
    /// mass, so every sum over neighbours, which weighs by m_j/ρ_j, skips
    /// them) until the transitions rebuild them. (Left in, the coincident
    /// pairs of a lattice inflow threw the first fluid rows to 0.3 m/s
    /// vertical velocity within six steps.)
    fn place_images(&mut self, particles: &mut Particles<D>, spacing: f64) -> HookResult {
        self.slot_of_id.clear();
        self.slot_of_id
            .extend(self.slots.iter().map(|&k| (particles.id[k], k)));
        self.slot_of_id.sort_unstable();
        self.leaving.clear();
        self.leaving.extend(
            self.slots
                .iter()
                .map(|&k| particles.position[k])
                .filter(|x| self.threshold.signed_distance(x) > self.width),
        );
        self.copy_sources_to_images(particles, spacing)
    }

    /// The loop of [`Self::place_images`], over the sorted slots and the
    /// leaving positions it has just gathered.
    fn copy_sources_to_images(&self, particles: &mut Particles<D>, spacing: f64) -> HookResult {
        let (slot_of_id, leaving) = (&self.slot_of_id, &self.leaving);
        let clearance = 0.5 * spacing;
        let shift = self.threshold.normal * self.width;
        for i in 0..particles.len() {
            if particles.kind[i] != ParticleKind::Image || particles.group[i] != self.group {
                continue;
            }
            let source = self.images.get(&particles.id[i]).and_then(|id| {
                slot_of_id
                    .binary_search_by_key(id, |&(source, _)| source)
                    .ok()
                    .map(|at| slot_of_id[at].1)
            });
            let Some(k) = source else {
                return Err(BoundaryError {
                    boundary: self.name.clone(),
                    id: Some(particles.id[i]),
                    message: "an image lost its buffer particle".to_string(),
                });
            };
            let position = particles.position[k] + shift;
            let s = self.threshold.signed_distance(&particles.position[k]);
            let stood_in = leaving.iter().any(|x| (x - position).norm() < clearance);
            let weighs = s > 0.0 && s <= self.width && !stood_in;
            particles.position[i] = position;
            particles.velocity[i] = particles.velocity[k];
            particles.viscous_velocity[i] = particles.velocity[k];
            particles.density[i] = particles.density[k];
            particles.pressure[i] = particles.pressure[k];
            particles.mass[i] = if weighs { particles.mass[k] } else { 0.0 };
        }
        Ok(())
    }

    fn owns(&self, particles: &Particles<D>, i: usize) -> bool {
        particles.kind[i] == self.role.kind() && particles.group[i] == self.group
    }

    /// The slots of the buffer's particles, in slot order.
    fn collect_slots(&mut self, particles: &Particles<D>) {
        let (kind, group) = (self.role.kind(), self.group);
        self.slots.clear();
        self.slots.extend(
            (0..particles.len()).filter(|&i| particles.kind[i] == kind && particles.group[i] == group),
        );
    }

    /// Whether the buffer moves its particles along its normal only: it is
    /// [`OpenBoundary::guided`] and its velocity evolves. Such a buffer
    /// projects each particle's velocity (before every neighbour search) and
    /// acceleration (after the rates) on n.
    ///
    /// Decision: guidance is the scene's choice, per buffer. The images
    /// continue the buffer as a flow uniform along n (∂/∂n = 0, module doc);
    /// in a developed duct flow, continuity then makes the transverse velocity
    /// uniform across the buffer, hence zero, and a guided buffer keeps it so.
    /// Left free there, the particles at the far end beside a no-slip wall,
    /// facing images copied from the threshold, drift across the buffer: at
    /// the outflow of the backward-facing step at Re 389 (Δx = 0.49) one rose
    /// into the top wall at t = 112; guided, the far end held and the same
    /// run went on to t = 545 (stopped by a fluid particle entering the bed at
    /// x = 81). A body-driven channel 20 particles across fed by an evolved
    /// inflow from rest went unstable at step 4001 (a density 10 % off) free,
    /// and holds its profile within 0.25 % guided (`open_poiseuille`). Where
    /// the flow crossing a buffer is not a duct flow, guidance is wrong: the
    /// wake of the cylinder at Re 200 (D/Δx = 10) crossing a guided outflow
    /// went unstable at tU/D = 11.5 (free, it runs to 40); under a free
    /// surface the buffer's particles must rise and fall with the level
    /// (guided, the open channel's outflow at Re 10 backed up and the
    /// channel filled, 2752 → 5723 particles by t = 7.6 s).
    fn guides(&self) -> bool {
        self.guided && self.velocity.is_evolved()
    }

    fn freezes(&self) -> bool {
        matches!(self.velocity, Prescription::Frozen) || matches!(self.pressure, Prescription::Frozen)
    }

    /// Records particle i's current values if a quantity is frozen.
    fn freeze(&mut self, particles: &Particles<D>, i: usize) {
        if self.freezes() {
            self.frozen
                .insert(particles.id[i], (particles.velocity[i], particles.pressure[i]));
        }
    }

    /// Sets the prescribed and frozen quantities of the buffer's particles.
    fn impose(&mut self, particles: &mut Particles<D>, ctx: &HookContext<D>) {
        let first = !self.started;
        self.started = true;
        for &i in &self.slots {
            let x = particles.position[i];
            let frozen = self.frozen.get(&particles.id[i]).copied();
            match &self.velocity {
                Prescription::Prescribed(f) => particles.velocity[i] = f(&x, ctx.time),
                Prescription::AtStart(f) if first => particles.velocity[i] = f(&x, ctx.time),
                Prescription::Frozen => particles.velocity[i] = frozen.expect("frozen particle").0,
                _ => {}
            }
            let pressure = match &self.pressure {
                Prescription::Prescribed(f) => Some(f(&x, ctx.time)),
                Prescription::AtStart(f) if first => Some(f(&x, ctx.time)),
                Prescription::Frozen => Some(frozen.expect("frozen particle").1),
                _ => None,
            };
            if let Some(p) = pressure {
                particles.pressure[i] = p;
                particles.density[i] = ctx.eos.density(p);
            }
        }
        let developed = matches!(self.velocity, Prescription::Developed);
        if developed || self.non_reflecting.is_some() {
            self.gather_beside(particles);
        }
        if developed {
            self.impose_developed(particles, ctx.parameters.particle_spacing);
        }
        if let Some(condition) = self.non_reflecting {
            self.impose_non_reflecting(particles, ctx, condition);
        }
        if self.guides() {
            let n = self.threshold.normal;
            for &i in &self.slots {
                let u = particles.velocity[i];
                particles.velocity[i] = n * u.dot(&n);
            }
        }
        if self.holds_flux {
            self.hold_flux(particles);
        }
    }

    /// The volume-weighted mean of v·n over the buffer's particles, for
    /// the vectors `v` of its slots; none for an empty buffer.
    fn normal_mean(&self, particles: &Particles<D>, v: impl Fn(usize) -> Vector<D>) -> Option<f64> {
        let n = self.threshold.normal;
        let (sum, volume) = self.slots.iter().fold((0.0, 0.0), |(sum, volume), &i| {
            let w = particles.mass[i] / particles.density[i];
            (sum + w * v(i).dot(&n), volume + w)
        });
        (volume > 0.0).then(|| sum / volume)
    }

    /// Shifts the buffer's velocities along n by one amount that brings
    /// their volume-weighted mean u·n to the one held (taken here the first
    /// time).
    fn hold_flux(&mut self, particles: &mut Particles<D>) {
        let Some(mean) = self.normal_mean(particles, |i| particles.velocity[i]) else {
            return;
        };
        let target = *self.held_flux.get_or_insert(mean);
        let shift = self.threshold.normal * (target - mean);
        for &i in &self.slots {
            particles.velocity[i] += shift;
        }
    }

    /// [`Prescription::Developed`]: each buffer particle i moves along n
    /// with u_i = n Σ_j w_ij (u_j·n) / Σ_j w_ij over the fluid j within R of
    /// the threshold on its side (−R < s_j ≤ 0), w_ij = max(0, 1 − d_ij/Δx)
    /// with d_ij the distance across n; where no fluid stands within Δx
    /// across, the mean of u·n over that fluid.
    ///
    /// Decision: a buffer whose velocity evolves keeps its particles'
    /// places across it (guided), and at an outflow these are wherever the
    /// fluid crossed: nothing spreads them evenly, and tracks that hold too
    /// many or too few particles compress or empty on their own. At the
    /// outflow of the backward-facing step at Re = 389 (Δx = S/10) the
    /// tracks drifted apart from t ≈ 30 while the fluid upstream held its
    /// parabola, and by t = 200 those beside the bed flowed back into the
    /// fluid (step.rs). The developed flow that the images and the guidance
    /// assume has the fluid's own profile in the buffer; taking it from the
    /// fluid leaves the buffer no dynamics of its own.
    fn impose_developed(&self, particles: &mut Particles<D>, spacing: f64) {
        let Some(mean) = self.upstream_normal_velocity() else {
            return;
        };
        let n = self.threshold.normal;
        for &i in &self.slots {
            let x = particles.position[i];
            let (sum, weights) = self.beside.iter().fold((0.0, 0.0), |(sum, weights), (y, u)| {
                let w = (1.0 - self.threshold.across(&(y - x)) / spacing).max(0.0);
                (sum + w * u, weights + w)
            });
            let u = if weights > 0.0 { sum / weights } else { mean };
            particles.velocity[i] = n * u;
        }
    }

    /// The pressure of [`NonReflecting`], or the level of
    /// [`NonReflectingSurface`], on every buffer particle, from the mean u·n
    /// of the fluid within R upstream of the threshold (where the waves
    /// arrive from; the buffer's own particles, whose pressure is held, feel
    /// no gradient to move with a wave).
    fn impose_non_reflecting(&mut self, particles: &mut Particles<D>, ctx: &HookContext<D>, level: Level) {
        let Some(mean) = self.upstream_normal_velocity() else {
            return;
        };
        let elapsed = self.relaxed_at.map_or(0.0, |t| (ctx.time - t).max(0.0));
        self.relaxed_at = Some(ctx.time);
        let rate = elapsed / level.relaxation_time();
        let mut relaxed = relax(self.relaxed_velocity, mean, mean, rate);
        if let Some(start) = &ctx.parameters.start_acceleration {
            relaxed += start
                .velocity_change(ctx.time - elapsed, ctx.time)
                .dot(&self.threshold.normal);
        }
        self.relaxed_velocity = Some(relaxed);
        if self.slots.is_empty() {
            return;
        }
        let prm = ctx.parameters;
        // p + target − level, in that order, as before the surface level
        // came in (the same results bit for bit); the surface's shift whole.
        let (raise, lower) = match level {
            Level::Pressure(c) => {
                let target = c.pressure + prm.reference_density * prm.sound_speed * (mean - relaxed);
                (target, self.threshold_pressure(particles, rate))
            }
            Level::Surface(c) => {
                let g = prm.body_force[D - 1].abs();
                let surface = c.surface + (c.depth / g).sqrt() * (mean - relaxed);
                let weight = prm.reference_density * g;
                let n = self.slots.len() as f64;
                let deficit: f64 = self
                    .slots
                    .iter()
                    .map(|&i| weight * (surface - particles.position[i][D - 1]) - particles.pressure[i])
                    .sum();
                (deficit / n, 0.0)
            }
        };
        for &i in &self.slots {
            let p = particles.pressure[i] + raise - lower;
            particles.pressure[i] = p;
            particles.density[i] = ctx.eos.density(p);
        }
    }

    /// Gathers the fluid beside the threshold ([`Self::is_beside`]) with its
    /// u·n, in particle order, for the developed profile and the non-reflecting
    /// mean of one rate evaluation (the buffer's own velocities, which those
    /// set, are not among them).
    fn gather_beside(&mut self, particles: &Particles<D>) {
        let n = self.threshold.normal;
        let mut beside = std::mem::take(&mut self.beside);
        beside.clear();
        beside.extend(
            (0..particles.len())
                .filter(|&j| self.is_beside(particles, j))
                .map(|j| (particles.position[j], particles.velocity[j].dot(&n))),
        );
        self.beside = beside;
    }

    /// ū_n: the mean of u·n over the fluid gathered beside the threshold;
    /// none where no fluid is there.
    fn upstream_normal_velocity(&self) -> Option<f64> {
        let sum: f64 = self.beside.iter().map(|b| b.1).sum();
        (!self.beside.is_empty()).then(|| sum / self.beside.len() as f64)
    }

    /// Whether particle i is fluid within R of the threshold on the fluid's
    /// side (−R < s ≤ 0), within its extent.
    fn is_beside(&self, particles: &Particles<D>, i: usize) -> bool {
        let x = particles.position[i];
        let s = self.threshold.signed_distance(&x);
        particles.kind[i] == ParticleKind::Fluid && s > -self.width && s <= 0.0 && self.threshold.spans(&x)
    }

    /// The buffer's pressure at its threshold: the mean pressure of its
    /// particles less the offset of that mean from the intercept at s = 0 of
    /// their least-squares line p(s), relaxed over `relaxation_time`
    /// (starting from 0; [`NonReflecting`]).
    fn threshold_pressure(&mut self, particles: &Particles<D>, rate: f64) -> f64 {
        let n = self.slots.len() as f64;
        let s_of = |i: usize| self.threshold.signed_distance(&particles.position[i]);
        let (s_sum, p_sum) = self
            .slots
            .iter()
            .fold((0.0, 0.0), |(a, b), &i| (a + s_of(i), b + particles.pressure[i]));
        let (s_mean, p_mean) = (s_sum / n, p_sum / n);
        let (sp, ss) = self.slots.iter().fold((0.0, 0.0), |(a, b), &i| {
            let ds = s_of(i) - s_mean;
            (a + ds * (particles.pressure[i] - p_mean), b + ds * ds)
        });
        let offset = if ss > 0.0 { sp / ss * s_mean } else { 0.0 };
        let relaxed = relax(self.relaxed_offset, 0.0, offset, rate);
        self.relaxed_offset = Some(relaxed);
        p_mean - relaxed
    }

    /// A buffer narrower than the kernel support R = κh leaves the first fluid
    /// particles past its threshold with a truncated support (paper §3: the
    /// buffer covers "a region as wide as the radius of the kernel support").
    fn check_width(&self, support_radius: f64) -> HookResult {
        if self.width < support_radius * (1.0 - 1e-12) {
            return Err(BoundaryError {
                boundary: self.name.clone(),
                id: None,
                message: format!(
                    "buffer width {:.6e} m is narrower than the kernel support R = κh = {:.6e} m; \
                     make it at least R",
                    self.width, support_radius
                ),
            });
        }
        Ok(())
    }

    /// Where the buffer's particles stand during the transitions: those it
    /// held when they began, and the ones spawned since.
    fn standing<'a>(
        &'a self,
        particles: &'a Particles<D>,
        spawned: &'a [Particle<D>],
    ) -> impl Iterator<Item = Point<D>> + 'a {
        self.slots
            .iter()
            .map(|&k| particles.position[k])
            .chain(spawned.iter().map(|p| p.position))
    }

    /// The particles among `far` (those within Δx/2 of the far end or past
    /// it, in slot order) that leave the buffer now: each one moving out
    /// through the far end that the image of a buffer particle has reached
    /// within Δx/2 (each image replaces at most one), each one past the far
    /// end (s > R) that is not moving out, and each one more than Δx/2
    /// past the far end. (A particle moving in inside the buffer, such as one
    /// just spawned at an inflow, stays: replacing it too took 2 % of the
    /// particles of a channel with an evolved inflow within two flow-through
    /// times.)
    ///
    /// Decision: past the far end the images stand for the flow, and a
    /// particle there that turns back has no place: kept, one at the
    /// outflow of the backward-facing step at Re 389 (Δx = S/10) lingered
    /// 100 steps beside the top wall, moving back at 0.05–0.1 U_max, and rose
    /// into the wall at t = 11; deleted, the run went on to t = 28.
    ///
    /// Decision: a particle leaves through the far end when an image takes
    /// its place, not when it crosses s = R. The images continue the buffer
    /// periodically, so in a row of particles along n the image of the
    /// particle entering at the threshold arrives at the far end as the
    /// particle there leaves it, but only as nearly as the row's spacing is
    /// Δx. Deleting at s = R left the far end a particle short for a few
    /// steps wherever the row was slightly compressed, and two particles
    /// almost on top of each other wherever it was slightly stretched; under
    /// the open channel's hydrostatic pressure (ρgH ≈ 10⁴ Pa) each such
    /// event kicked the slow rows next to the bed by up to g, until they
    /// reversed near the outflow and the channel filled (t√(g/H) ≈ 10 at
    /// Re 10, 32 across). Swapping the leaving particle for the image that
    /// reaches it moves the far end by less than Δx/2 at a time: the channel
    /// then runs to t√(g/H) = 100, and the pulsatile channel's worst
    /// profile error falls from 0.41 % to 0.18 %. Where no image comes (a
    /// row with one particle too many), the particle goes on past the far
    /// end, outside every fluid particle's support, until Δx/2 beyond it.
    /// (At Δx beyond, the cylinder channel's outflow particles next to the
    /// free-slip walls, in the corner the images leave, rose 0.29Δx into the
    /// wall at tU/D = 23 (D/Δx = 10); at Δx/2 the run reached tU/D = 40.
    /// The open channel's results did not change.)
    fn replaced(&mut self, particles: &Particles<D>, far: &[usize], spacing: f64) -> Vec<usize> {
        let shift = self.threshold.normal * self.width;
        self.arrivals.clear();
        for k in 0..particles.len() {
            let s = self.threshold.signed_distance(&particles.position[k]);
            if self.owns(particles, k) && s > 0.0 && s <= self.width {
                self.arrivals.push(Some(particles.position[k] + shift));
            }
        }
        let mut doomed = Vec::new();
        for &i in far {
            let x = particles.position[i];
            let leaving = particles.velocity[i].dot(&self.threshold.normal) > 0.0;
            let arrived = self
                .arrivals
                .iter_mut()
                .find(|a| a.is_some_and(|a| (a - x).norm() < 0.5 * spacing));
            let beyond = self.threshold.signed_distance(&x) - self.width;
            if let Some(a) = arrived.filter(|_| leaving) {
                *a = None;
                doomed.push(i);
            } else if beyond > 0.5 * spacing || (beyond > 0.0 && !leaving) {
                doomed.push(i);
            }
        }
        doomed
    }

    /// The buffer's particles that stand within `clearance` of another one
    /// nearer the threshold: taken in order of s (slot order between
    /// equals), each is kept unless it is that close to one already kept.
    ///
    /// Decision: a buffer keeps the spawns' clearance of Δx/4 between its
    /// particles, and the one farther from the fluid goes. A guided buffer's
    /// particles move along n only, on rows fixed across it, and neither
    /// shifting nor the pressure keeps them apart along a row: the density
    /// evolves by continuity and the quintic spline's gradient vanishes at
    /// r = 0, so particles that come close stay so. At the outflow of the
    /// backward-facing step at Re 100 (Δx = S/10, τ = 10 at both ends),
    /// whose flow stood nearly still and reversed for hundreds of seconds
    /// while it spun up, three particles of one row gathered at the far end
    /// by t = 160 (0.01 m apart by t = 320, below every image's reach), the
    /// buffer held 130 particles against the 100 of its lattice, and two of
    /// them reached one position at t = 677 (density not finite). With the
    /// rule the same run reaches its end, t = 2000 (5715 steps, 89 particles
    /// removed at the outflow, 14 at the inflow). The removed particle's mass
    /// is counted as deleted, so the balance closes.
    ///
    /// The kept particles are binned in cells of side `clearance`, so each
    /// particle is compared with those of its own and the adjacent cells
    /// only (any closer than `clearance` stands there): linear in the
    /// buffer's size, where comparing each with every kept particle took
    /// 1.2 % of a step of the cylinder at D/Δx = 17 (about 600 particles a
    /// buffer).
    fn crowded(&self, particles: &Particles<D>, clearance: f64) -> Vec<usize> {
        let mut members: Vec<(f64, usize)> = (0..particles.len())
            .filter(|&i| self.owns(particles, i))
            .map(|i| (self.threshold.signed_distance(&particles.position[i]), i))
            .collect();
        members.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let cell_of =
            |x: &Point<D>| -> [i64; D] { std::array::from_fn(|d| (x[d] / clearance).floor() as i64) };
        let mut kept: HashMap<[i64; D], Vec<Point<D>>> = HashMap::new();
        let mut doomed = Vec::new();
        for (_, i) in members {
            let x = particles.position[i];
            let cell = cell_of(&x);
            let close = adjacent_cells(cell)
                .filter_map(|c| kept.get(&c))
                .flatten()
                .any(|k| (k - x).norm() < clearance);
            if close {
                doomed.push(i);
            } else {
                kept.entry(cell).or_default().push(x);
            }
        }
        doomed
    }

    /// Moves the fluid particle at slot `i`, entering a guided buffer, across
    /// n onto the nearest track of the buffer's particles (the line along n
    /// through the one nearest across n), keeping its place along n, and
    /// keeps only its velocity along n (the buffer's guide, applied now so
    /// that the next drift does not carry it off the track).
    ///
    /// Decision: a guided buffer keeps the tracks it started with. Its
    /// particles move along n only and each spawn copies the place across n
    /// of the one that crossed, so a fluid particle taken in where it stood
    /// would start a track of its own that never goes away. At the step's
    /// inflow at Re 389 (Δx = S/10) the 37 taken in by t = 650, near the top
    /// wall where the flow is slow, had left tracks 0.015 apart and one 0.31Δx
    /// below the wall (the start's top track is Δx/2 below it); the fluid
    /// that track fed entered the wall 3Δx downstream of the threshold at
    /// t = 652.9, and at Δx = S/20 the same happened at t = 315.9. The move is
    /// at most half the tracks' spacing; the clearance rule then removes a
    /// particle that lands within Δx/4 of another (its mass counted).
    fn onto_nearest_track(&self, particles: &mut Particles<D>, i: usize) {
        let n = self.threshold.normal;
        let x = particles.position[i];
        let transverse = |k: usize| {
            let d = x - particles.position[k];
            d - n * n.dot(&d)
        };
        let nearest = (0..particles.len())
            .filter(|&k| self.owns(particles, k))
            .map(transverse)
            .min_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()));
        if let Some(offset) = nearest {
            particles.position[i] -= offset;
        }
        let u = particles.velocity[i];
        particles.velocity[i] = n * n.dot(&u);
    }

    /// The particle that the track of `fresh` (a spawn) still lacks: where
    /// the buffer's particles within Δx/2 of the line along n through it,
    /// `fresh` included, number fewer than R/Δx, a second new particle with
    /// its state in the middle of the widest gap between them along n (the
    /// track continued across the far end, as its images continue it).
    ///
    /// Decision: a spawn's track keeps R/Δx particles. A spawn replaces the
    /// particle that crossed, so a buffer holds its count, and a particle it
    /// loses (a skipped spawn, one removed for crowding, one leaving through
    /// the far end) is never made up: the short track then feeds the fluid
    /// fewer particles than its volume, which the fluid does not make up at
    /// ρ ≈ ρ0. At the guided inflow of the backward-facing step at Re 100
    /// (Δx = S/10, τ = 10) the buffer fell from 50 particles to 42 by
    /// t = 2000, the fluid it fed held 16–22 % fewer particles than its area
    /// (Σ m/ρ over the inlet channel 0.78 of it), and the flow died: the
    /// mean u of the inlet channel's fluid fell from 0.128 at t = 1000 to
    /// 0.026. A first form filled only a gap of Δx right behind the spawn
    /// (where no particle stood within 3Δx/4; within Δx/2, fills beside the
    /// top wall sent a particle into it at t = 434): the inflow held 46–52
    /// and the flow lived (mean u 0.155 at t = 2000), but a track stretched
    /// evenly, four particles 1.25Δx apart, has no such gap, and with the
    /// top wall moved to fit the lattice (H = 9.8, a diagnostic) the inflow
    /// held 46–47 of its 50 and the fluid lost 3.6 % of its particles by
    /// t = 3000. Counting the track, the same run keeps 50 throughout and
    /// its fluid within 0.3 % (4480 particles at t = 0, 4493 at t = 3000).
    fn missing_on_track(
        &self,
        particles: &Particles<D>,
        fresh: &Particle<D>,
        spawned: &[Particle<D>],
        spacing: f64,
    ) -> Option<Particle<D>> {
        let n = self.threshold.normal;
        let s_fresh = self.threshold.signed_distance(&fresh.position);
        let mut track: Vec<f64> = self
            .standing(particles, spawned)
            .filter(|x| self.threshold.across(&(x - fresh.position)) < 0.5 * spacing)
            .map(|x| self.threshold.signed_distance(&x))
            .filter(|&s| s > 0.0 && s <= self.width)
            .collect();
        if track.len() as f64 >= (self.width / spacing).round() {
            return None;
        }
        track.sort_by(f64::total_cmp);
        let seam = (track[track.len() - 1], track[0] + self.width);
        let (a, b) = track
            .windows(2)
            .map(|w| (w[0], w[1]))
            .chain(std::iter::once(seam))
            .fold(
                (0.0, 0.0),
                |best, g| if g.1 - g.0 > best.1 - best.0 { g } else { best },
            );
        let middle = 0.5 * (a + b);
        let s = if middle > self.width {
            middle - self.width
        } else {
            middle
        };
        let position = fresh.position + n * (s - s_fresh);
        self.contains(&position)
            .then_some(Particle { position, ..*fresh })
    }

    /// The new buffer particle R beyond the one at slot i that crossed into
    /// the fluid; `None` where the buffer already has a particle within
    /// `clearance` of that place (or one was just spawned there).
    ///
    /// Decision: such a spawn is skipped and counted
    /// ([`BufferTotals::skipped`]). The far end of a buffer meets the images
    /// of the particles at its threshold, whose sources do not see it; a far
    /// particle can drift onto the spot an image holds, and the spawn that
    /// replaces the image would then sit on top of it. The same happens when
    /// shifting carries a fluid particle into the buffer and the flow carries
    /// it back out. (Forbidding fluid to be shifted across a threshold
    /// instead, as walls do, made the fluid next to it drift away from it:
    /// the fluid of a body-driven channel lost 3 % of its particles and ran
    /// 4 % fast within one flow-through time.) A particle closer than
    /// a quarter of Δx to another would carry a density spike into the fluid;
    /// skipping leaves the buffer as full as it was, and the mass balance
    /// still closes because only what is created is counted. A new particle
    /// outside the buffer (a widening or oblique inlet, DESIGN.md §6) is an
    /// error.
    fn respawn(
        &self,
        particles: &Particles<D>,
        i: usize,
        spawned: &[Particle<D>],
        clearance: f64,
    ) -> Result<Option<Particle<D>>, BoundaryError> {
        let position = particles.position[i] + self.threshold.normal * self.width;
        if !self.contains(&position) {
            return Err(BoundaryError {
                boundary: self.name.clone(),
                id: Some(particles.id[i]),
                message: format!(
                    "the particle spawned for it at {:?} would land outside the buffer: \
                     a buffer must be straight and of uniform width",
                    position.as_slice()
                ),
            });
        }
        let crowded = self
            .standing(particles, spawned)
            .any(|x| (x - position).norm() < clearance);
        Ok((!crowded).then(|| Particle {
            position,
            kind: self.role.kind(),
            group: self.group,
            ..particles.get(i)
        }))
    }
}

/// What an open boundary carries from one step to the next (its
/// checkpoint): the frozen values, which image stands for which particle,
/// the totals, and whether the `AtStart` values were applied.
#[derive(Serialize, Deserialize)]
struct OpenState<const D: usize> {
    frozen: BTreeMap<u64, (Vector<D>, f64)>,
    images: BTreeMap<u64, u64>,
    totals: BufferTotals,
    started: bool,
    #[serde(default)]
    relaxed_velocity: Option<f64>,
    #[serde(default)]
    relaxed_offset: Option<f64>,
    #[serde(default)]
    relaxed_at: Option<f64>,
    #[serde(default)]
    held_flux: Option<f64>,
}

impl<const D: usize> Boundary<D> for OpenBoundary<D> {
    fn name(&self) -> &str {
        &self.name
    }

    fn phase(&self) -> Phase {
        Phase::OpenBoundaries
    }

    fn save_state(&self) -> serde_json::Value {
        let state = OpenState {
            frozen: self.frozen.clone(),
            images: self.images.clone(),
            totals: self.totals,
            started: self.started,
            relaxed_velocity: self.relaxed_velocity,
            relaxed_offset: self.relaxed_offset,
            relaxed_at: self.relaxed_at,
            held_flux: self.held_flux,
        };
        serde_json::to_value(state).expect("an open boundary's state serializes")
    }

    fn restore_state(&mut self, state: &serde_json::Value) -> HookResult {
        let state: OpenState<D> = serde_json::from_value(state.clone()).map_err(|e| BoundaryError {
            boundary: self.name.clone(),
            id: None,
            message: format!("cannot restore from the checkpoint: {e}"),
        })?;
        self.frozen = state.frozen;
        self.images = state.images;
        self.totals = state.totals;
        self.started = state.started;
        self.relaxed_velocity = state.relaxed_velocity;
        self.relaxed_offset = state.relaxed_offset;
        self.relaxed_at = state.relaxed_at;
        self.held_flux = state.held_flux;
        Ok(())
    }

    fn before_neighbours(&mut self, particles: &mut Particles<D>, ctx: &HookContext<D>) -> HookResult {
        self.check_width(ctx.parameters.support_radius())?;
        self.collect_slots(particles);
        self.impose(particles, ctx);
        self.place_images(particles, ctx.parameters.particle_spacing)
    }

    fn before_rates(
        &mut self,
        particles: &mut Particles<D>,
        _neighbours: &NeighbourList<D>,
        _ctx: &HookContext<D>,
    ) -> HookResult {
        self.collect_slots(particles);
        Ok(())
    }

    fn after_rates(
        &mut self,
        particles: &Particles<D>,
        rates: &mut [Rates<D>],
        _ctx: &HookContext<D>,
    ) -> HookResult {
        let (hold_velocity, hold_pressure) = (self.velocity.is_held(), self.pressure.is_held());
        let (n, guide) = (self.threshold.normal, self.guides());
        for &i in &self.slots {
            if hold_velocity {
                rates[i].acceleration = Vector::zeros();
            } else if guide {
                let a = rates[i].acceleration;
                rates[i].acceleration = n * a.dot(&n);
            }
            if hold_pressure {
                rates[i].density_rate = 0.0;
            }
        }
        if self.holds_flux {
            if let Some(mean) = self.normal_mean(particles, |i| rates[i].acceleration) {
                for &i in &self.slots {
                    rates[i].acceleration -= n * mean;
                }
            }
        }
        Ok(())
    }

    /// The transitions of the module doc, serially in slot order.
    ///
    /// A new particle keeps at least a quarter of Δx from every other
    /// particle of the buffer (see `respawn`).
    fn after_shifting(&mut self, particles: &mut Particles<D>, ctx: &HookContext<D>) -> HookResult {
        let before = self.totals;
        let spacing = ctx.parameters.particle_spacing;
        let clearance = 0.25 * spacing;
        self.collect_slots(particles);
        let mut spawned = Vec::new();
        let mut far = Vec::new();
        for i in 0..particles.len() {
            let x = particles.position[i];
            let s = self.threshold.signed_distance(&x);
            if self.owns(particles, i) {
                if s <= 0.0 {
                    match self.respawn(particles, i, &spawned, clearance)? {
                        Some(fresh) => {
                            spawned.push(fresh);
                            if let Some(fill) = self.missing_on_track(particles, &fresh, &spawned, spacing) {
                                spawned.push(fill);
                                self.totals.filled += 1;
                            }
                        }
                        None => self.totals.skipped += 1,
                    }
                    particles.kind[i] = ParticleKind::Fluid;
                    particles.group[i] = 0;
                    self.frozen.remove(&particles.id[i]);
                    self.totals.to_fluid += 1;
                    self.totals.mass_to_fluid += particles.mass[i];
                } else if s > self.width - 0.5 * spacing {
                    far.push(i);
                }
            } else if particles.kind[i] == ParticleKind::Fluid && self.receives(&x, spacing) {
                if self.guides() {
                    self.onto_nearest_track(particles, i);
                }
                particles.kind[i] = self.role.kind();
                particles.group[i] = self.group;
                self.freeze(particles, i);
                self.totals.from_fluid += 1;
                self.totals.mass_from_fluid += particles.mass[i];
            }
        }
        let mut doomed = self.replaced(particles, &far, spacing);
        let crowded: Vec<usize> = self
            .crowded(particles, clearance)
            .into_iter()
            .filter(|i| !doomed.contains(i))
            .collect();
        self.totals.crowded += crowded.len() as u64;
        doomed.extend(crowded);
        doomed.sort_unstable();
        for p in spawned {
            particles.push(p);
            self.totals.created += 1;
            self.totals.mass_created += p.mass;
            self.freeze(particles, particles.len() - 1);
        }
        for &i in doomed.iter().rev() {
            self.totals.deleted += 1;
            self.totals.mass_deleted += particles.mass[i];
            self.frozen.remove(&particles.id[i]);
            particles.swap_remove(i);
        }
        self.rebuild_images(particles);
        if let Some(log) = &self.log {
            let crossed = self.totals.net_mass_into_fluid() - before.net_mass_into_fluid();
            let sample = BufferSample {
                time: ctx.time,
                buffer_particles: (0..particles.len()).filter(|&i| self.owns(particles, i)).count(),
                mass_flux: crossed / ctx.dt,
                totals: self.totals,
            };
            log.lock().expect("buffer log lock").push(sample);
        }
        Ok(())
    }
}

/// The 3^D cells around `cell`, itself included.
fn adjacent_cells<const D: usize>(cell: [i64; D]) -> impl Iterator<Item = [i64; D]> {
    (0..3_usize.pow(D as u32)).map(move |code| {
        let mut rest = code;
        std::array::from_fn(|d| {
            let offset = (rest % 3) as i64 - 1;
            rest /= 3;
            cell[d] + offset
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::random::SplitMix64;

    /// The crowding rule as first written: each member, in order of s,
    /// against every member kept before it.
    fn crowded_by_all_pairs(
        buffer: &OpenBoundary<2>,
        particles: &Particles<2>,
        clearance: f64,
    ) -> Vec<usize> {
        let mut members: Vec<(f64, usize)> = (0..particles.len())
            .filter(|&i| buffer.owns(particles, i))
            .map(|i| (buffer.threshold.signed_distance(&particles.position[i]), i))
            .collect();
        members.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (mut kept, mut doomed) = (Vec::<usize>::new(), Vec::new());
        for (_, i) in members {
            let x = particles.position[i];
            if kept
                .iter()
                .any(|&k| (particles.position[k] - x).norm() < clearance)
            {
                doomed.push(i);
            } else {
                kept.push(i);
            }
        }
        doomed
    }

    #[test]
    fn crowded_particles_are_those_of_the_all_pairs_rule() {
        let threshold = Threshold::new(Point::<2>::new(1.0, 0.0), Vector::<2>::new(1.0, 0.0));
        let buffer = OpenBoundary::new("outflow", BufferRole::Outflow, 3, threshold, 0.3);
        let mut rng = SplitMix64::new(7);
        let mut particles = Particles::<2>::new();
        for k in 0..2000 {
            // Buffer particles (and fluid and other buffers' ones, which
            // do not count) scattered over the buffer and either side of it,
            // at negative coordinates too, so that cells of every sign occur.
            let (kind, group) = match k % 4 {
                0 => (ParticleKind::Fluid, 0),
                1 => (ParticleKind::Outflow, 4),
                _ => (ParticleKind::Outflow, 3),
            };
            particles.push(Particle {
                position: Point::<2>::new(0.9 + 0.5 * rng.uniform(), -0.5 + rng.uniform()),
                velocity: Vector::<2>::zeros(),
                density: 1.0,
                pressure: 0.0,
                mass: 1.0,
                kind,
                group,
            });
        }
        for clearance in [0.004, 0.01, 0.03] {
            let expected = crowded_by_all_pairs(&buffer, &particles, clearance);
            assert!(
                !expected.is_empty(),
                "the set has crowded particles at {clearance}"
            );
            assert_eq!(
                buffer.crowded(&particles, clearance),
                expected,
                "clearance {clearance}"
            );
        }
    }

    #[test]
    fn adjacent_cells_are_the_three_by_three_block() {
        let cells: Vec<[i64; 2]> = adjacent_cells([5, -2]).collect();
        assert_eq!(cells.len(), 9);
        for dx in -1..=1 {
            for dy in -1..=1 {
                assert!(cells.contains(&[5 + dx, -2 + dy]));
            }
        }
    }
}
