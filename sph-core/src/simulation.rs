//! A δ⁺-SPH run: the particle state, its derived fields, the boundaries, and
//! the time integrators (leapfrog and RK4) that advance it.
//!
//! One rate evaluation ([`Simulation::evaluate`]) is: equation of state →
//! (optionally) sort by cell → pair list → `before_rates` hooks →
//! renormalization → free-surface detection (only with a free surface) →
//! rates and shifting sums. Without a free surface the list stores only the
//! pairs of the particles the integrator does not advance (what the walls
//! read in `before_rates`), and each pass forms the others' pairs on the
//! fly ([`PairStream`]): the same sums bit for bit, without writing and
//! reading back a list of every pair (measured: forming the pairs twice
//! costs less than storing them once and reading them twice). The
//! renormalization's pass records each particle's neighbours (4 bytes a
//! pair), and the rates' pass forms its pairs from them without scanning the
//! cells again ([`StreamMode::Replay`]). A step adds the integrator's kicks and drifts,
//! then `after_drift` hooks → shifting with its Taylor correction →
//! `after_shifting` hooks.

use crate::eos::EquationOfState;
use crate::free_surface::{classify_free_surface, SurfaceClass};
use crate::hooks::{Boundary, BoundaryError, HookContext, HookResult};
use crate::kernel::{CubicSpline, Kernel, KernelChoice, QuinticSpline, ScaledKernel, WendlandC2};
use crate::math::Vector;
use crate::neighbours::{
    CellGrid, FormedPairs, GridError, NeighbourList, PairStream, Periodicity, StreamMode,
};
use crate::params::{IntegratorChoice, ParameterError, Parameters};
use crate::particles::{Particles, PermutationScratch, ShiftConstraint};
use crate::rates::{evaluate_rates, RateConstants, Rates, Terms};

use crate::checkpoint::{Checkpoint, RestoreError, CHECKPOINT_FORMAT};
use crate::renormalisation::{renormalise, Renormalised};
use crate::shifting_delta_plus::{shift_displacement, taylor_correction, ShiftSums};
use crate::timers::{Phase, PhaseTimers};
use rayon::prelude::*;
use std::fmt;
use std::time::Instant;

/// Why a run cannot start.
#[derive(Debug, Clone, PartialEq)]
pub enum SetupError {
    /// A parameter is out of range.
    Parameter(ParameterError),
    /// Only 2 and 3 dimensions are supported.
    Dimension(usize),
    /// The particle set is empty.
    NoParticles,
    /// A particle field is NaN or infinite, or a mass or density is not positive.
    BadParticle {
        /// Stable id of the particle.
        id: u64,
        /// The field.
        field: &'static str,
    },
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetupError::Parameter(e) => e.fmt(f),
            SetupError::Dimension(d) => write!(f, "{d} dimensions requested; 2 and 3 are supported"),
            SetupError::NoParticles => write!(f, "the scene has no particles"),
            SetupError::BadParticle { id, field } => {
                write!(
                    f,
                    "particle {id}: `{field}` is not finite (or not positive for mass and density)"
                )
            }
        }
    }
}

impl std::error::Error for SetupError {}

/// Why a step failed. The state is left as it was when the failure was found.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// The neighbour grid could not be built.
    Grid {
        /// The step that failed, counted from 1 like [`StepReport::step`].
        step: u64,
        /// Why.
        error: GridError,
        /// Stable id of the offending particle, where one is to blame.
        id: Option<u64>,
    },
    /// A boundary rejected the state.
    Boundary {
        /// The step that failed, counted from 1 like [`StepReport::step`].
        step: u64,
        /// What the boundary reported.
        error: BoundaryError,
    },
    /// A particle's density left ρ0 by more than
    /// [`Parameters::max_density_variation`].
    DensityVariation {
        /// The step that failed, counted from 1 like [`StepReport::step`].
        step: u64,
        /// Stable id of the first particle found beyond the limit.
        id: u64,
        /// Its |ρ − ρ0|/ρ0.
        variation: f64,
        /// The limit.
        limit: f64,
    },
    /// A quantity became NaN or infinite.
    NonFinite {
        /// The step that failed, counted from 1 like [`StepReport::step`].
        step: u64,
        /// Stable id of the first particle found with it.
        id: u64,
        /// The quantity.
        quantity: &'static str,
    },
}

impl StepError {
    /// Wraps a boundary's error in the step after `completed` steps.
    fn in_boundary(completed: u64) -> impl FnOnce(BoundaryError) -> StepError {
        move |error| StepError::Boundary {
            step: completed + 1,
            error,
        }
    }
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::Grid { step, error, id } => match id {
                Some(id) => write!(f, "step {step}: particle {id}: {error}"),
                None => write!(f, "step {step}: {error}"),
            },
            StepError::Boundary { step, error } => write!(f, "step {step}: {error}"),
            StepError::DensityVariation {
                step,
                id,
                variation,
                limit,
            } => write!(
                f,
                "step {step}: particle {id}: density {:.2} % from the reference, beyond the {:.2} % allowed \
                 (max_density_variation; the run went unstable)",
                100.0 * variation,
                100.0 * limit
            ),
            StepError::NonFinite { step, id, quantity } => {
                write!(
                    f,
                    "step {step}: particle {id}: {quantity} is not finite (the run went unstable)"
                )
            }
        }
    }
}

impl std::error::Error for StepError {}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Steps completed, including this one.
    pub step: u64,
    /// Simulated time after the step (s).
    pub time: f64,
    /// The time step taken (s).
    pub dt: f64,
    /// Particles after the step.
    pub particles: usize,
    /// Particles whose renormalization matrix fell back to the identity at the
    /// last rate evaluation.
    pub renormalisation_fallbacks: usize,
}

/// A δ⁺-SPH run.
pub struct Simulation<const D: usize> {
    particles: Particles<D>,
    parameters: Parameters<D>,
    periodicity: Periodicity<D>,
    eos: EquationOfState,
    boundaries: Vec<Box<dyn Boundary<D>>>,
    time: f64,
    step: u64,
    /// The time step of the step in progress (or the last one).
    dt: f64,
    grid: CellGrid<D>,
    neighbours: NeighbourList<D>,
    stream: PairStream<D>,
    permutation: PermutationScratch<D>,
    renormalised: Vec<Renormalised<D>>,
    /// V_i = m_i/ρ_i at the current evaluation ([`Particles::volumes_into`]).
    volume: Vec<f64>,
    surface: Vec<SurfaceClass>,
    rates: Vec<Rates<D>>,
    shift_sums: Vec<ShiftSums<D>>,
    renormalisation_fallbacks: usize,
    /// Whether the particles' density rates ([`Particles::density_rate`])
    /// are those of the last step's end, which the leapfrog's first
    /// half-kick reuses: false before the first step, after the particles
    /// were changed from outside a step, and after a step whose boundaries
    /// added integrated particles ([`Self::shift_and_finish`]).
    rates_current: bool,
    /// max |du/dt| of the last momentum evaluation, for the time step.
    max_acceleration: f64,
    rk4: Rk4Stages<D>,
    timers: PhaseTimers,
}

/// RK4 storage: the state y0 at the start of the step, the rates k of the
/// last stage, and the weighted sum k1 + 2k2 + 2k3 + k4.
#[derive(Default)]
struct Rk4Stages<const D: usize> {
    position: Vec<Vector<D>>,
    velocity: Vec<Vector<D>>,
    density: Vec<f64>,
    stage_velocity: Vec<Vector<D>>,
    stage_acceleration: Vec<Vector<D>>,
    stage_density_rate: Vec<f64>,
    sum_velocity: Vec<Vector<D>>,
    sum_acceleration: Vec<Vector<D>>,
    sum_density_rate: Vec<f64>,
}

impl<const D: usize> Simulation<D> {
    /// A run of `particles` with `parameters` on a domain with `periodicity`.
    ///
    /// Positions are wrapped into the periodic box, and every pressure is set
    /// from its density by the equation of state.
    pub fn new(
        mut particles: Particles<D>,
        parameters: Parameters<D>,
        periodicity: Periodicity<D>,
    ) -> Result<Self, SetupError> {
        if !(2..=3).contains(&D) {
            return Err(SetupError::Dimension(D));
        }
        parameters.validate().map_err(SetupError::Parameter)?;
        if particles.is_empty() {
            return Err(SetupError::NoParticles);
        }
        check_particles(&particles)?;
        let eos = EquationOfState {
            sound_speed: parameters.sound_speed,
            reference_density: parameters.reference_density,
            background_pressure: parameters.background_pressure,
        };
        for i in 0..particles.len() {
            periodicity.wrap(&mut particles.position[i]);
            particles.pressure[i] = eos.pressure(particles.density[i]);
        }
        Ok(Self {
            particles,
            parameters,
            periodicity,
            eos,
            boundaries: Vec::new(),
            time: 0.0,
            step: 0,
            dt: 0.0,
            grid: CellGrid::default(),
            neighbours: NeighbourList::default(),
            stream: PairStream::default(),
            permutation: PermutationScratch::default(),
            renormalised: Vec::new(),
            volume: Vec::new(),
            surface: Vec::new(),
            rates: Vec::new(),
            shift_sums: Vec::new(),
            renormalisation_fallbacks: 0,
            rates_current: false,
            max_acceleration: 0.0,
            rk4: Rk4Stages::default(),
            timers: PhaseTimers::default(),
        })
    }

    /// The run's state between two steps ([`crate::checkpoint`]).
    pub fn checkpoint(&self) -> Checkpoint<D> {
        Checkpoint {
            format: CHECKPOINT_FORMAT,
            time: self.time,
            step: self.step,
            dt: self.dt,
            max_acceleration: self.max_acceleration,
            particles: self.particles.clone(),
            rates_current: self.rates_current,
            boundaries: self
                .boundaries
                .iter()
                .map(|b| (b.name().to_string(), b.save_state()))
                .collect(),
        }
    }

    /// Continues from `checkpoint`, written by a run of the same scene (the
    /// same parameters and boundaries, added in the same order): the next
    /// steps are bit for bit those the checkpointed run would have taken.
    pub fn restore(&mut self, checkpoint: Checkpoint<D>) -> Result<(), RestoreError> {
        if checkpoint.format != CHECKPOINT_FORMAT {
            return Err(RestoreError::Format {
                found: checkpoint.format,
            });
        }
        let run: Vec<String> = self.boundaries.iter().map(|b| b.name().to_string()).collect();
        let saved: Vec<String> = checkpoint.boundaries.iter().map(|(n, _)| n.clone()).collect();
        if run != saved {
            return Err(RestoreError::Boundaries { saved, run });
        }
        let n = checkpoint.particles.len();
        if checkpoint.particles.density_rate.len() != n {
            return Err(RestoreError::Rates {
                rates: checkpoint.particles.density_rate.len(),
                particles: n,
            });
        }
        for (b, (_, state)) in self.boundaries.iter_mut().zip(&checkpoint.boundaries) {
            b.restore_state(state).map_err(RestoreError::Boundary)?;
        }
        self.time = checkpoint.time;
        self.step = checkpoint.step;
        self.dt = checkpoint.dt;
        self.max_acceleration = checkpoint.max_acceleration;
        self.particles = checkpoint.particles;
        self.rates_current = checkpoint.rates_current;
        Ok(())
    }

    /// Adds a boundary; boundaries are called in the order they were added.
    pub fn add_boundary(&mut self, boundary: Box<dyn Boundary<D>>) {
        self.boundaries.push(boundary);
        self.rates_current = false;
    }

    /// The particles (in cell order, which changes every step).
    pub fn particles(&self) -> &Particles<D> {
        &self.particles
    }

    /// Mutable access to the particles; the next step re-evaluates the rates.
    pub fn particles_mut(&mut self) -> &mut Particles<D> {
        self.rates_current = false;
        &mut self.particles
    }

    /// The parameters of the run.
    pub fn parameters(&self) -> &Parameters<D> {
        &self.parameters
    }

    /// Sets the body force per unit mass F from the next rate evaluation on:
    /// a forcing that varies in time is set before every step, at the step's
    /// midpoint t + Δt/2 (where the leapfrog evaluates the momentum). Panics
    /// on a non-finite force.
    pub fn set_body_force(&mut self, force: Vector<D>) {
        assert!(
            force.iter().all(|f| f.is_finite()),
            "body force must be finite, got {:?}",
            force.as_slice()
        );
        self.parameters.body_force = force;
    }

    /// The equation of state in force.
    pub fn eos(&self) -> EquationOfState {
        self.eos
    }

    /// The periodic axes.
    pub fn periodicity(&self) -> &Periodicity<D> {
        &self.periodicity
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Completed steps.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Time spent per phase so far.
    pub fn timers(&self) -> &PhaseTimers {
        &self.timers
    }

    /// The rates of the last evaluation, by slot.
    pub fn rates(&self) -> &[Rates<D>] {
        &self.rates
    }

    /// The free-surface class of each particle at the last evaluation (empty
    /// without free-surface detection).
    pub fn surface_classes(&self) -> &[SurfaceClass] {
        &self.surface
    }

    /// Advances the run by one time step of the chosen integrator, for any
    /// dimension: the body of [`Simulation::step`], which a two- or
    /// three-dimensional run calls instead (it is compiled once, here).
    pub fn advance(&mut self) -> Result<StepReport, StepError> {
        let dt = match self.parameters.integrator {
            IntegratorChoice::Leapfrog => self.step_leapfrog()?,
            IntegratorChoice::RungeKutta4 => self.step_rk4()?,
        };
        self.step += 1;
        self.check_finite()?;
        Ok(StepReport {
            step: self.step,
            time: self.time,
            dt,
            particles: self.particles.len(),
            renormalisation_fallbacks: self.renormalisation_fallbacks,
        })
    }

    /// The leapfrog in its position-Verlet (drift–kick–drift) form, with the
    /// density drifted like a position:
    ///
    ///   r^{n+½} = r^n + ½Δt u^n,  ρ^{n+½} = ρ^n + ½Δt Dρ^n,
    ///   u^{n+1} = u^n + Δt a(r^{n+½}, ρ^{n+½}, u^n),
    ///   r^{n+1} = r^{n+½} + ½Δt u^{n+1},  ρ^{n+1} = ρ^{n+½} + ½Δt Dρ(r^{n+1}, u^{n+1}).
    ///
    /// Decision: the paper names "leapfrog" only. Kicking ρ and u together
    /// with rates of one lagged state (the naive kick–drift–kick) integrates
    /// the acoustic pair ρ̇ ∝ −∇·u, u̇ ∝ −∇ρ by forward Euler and is unstable at
    /// any Courant number (the pressure noise of the Taylor–Green test grows
    /// without bound). Staggering them as here is the Störmer–Verlet scheme
    /// for that pair: symplectic, and stable up to CFL ≈ 1.5 here
    /// (`sph-validate cfl`). It needs two
    /// neighbour passes per step, momentum at the midpoint and continuity
    /// (with the shifting sums) at the end, each lighter than a full RK4 stage;
    /// Dρ^n is the continuity of the previous step's end, which each
    /// particle carries ([`Particles::density_rate`]), or, where the last
    /// step's boundaries added integrated particles (which have none), that
    /// of a continuity evaluation at the start of this one
    /// ([`Self::shift_and_finish`]), without the shifting sums, which the
    /// evaluation at the end takes afresh.
    fn step_leapfrog(&mut self) -> Result<f64, StepError> {
        if !self.rates_current {
            self.evaluate(false, Terms::CONTINUITY)?;
            self.keep_density_rates();
        }
        let dt = {
            let start = Instant::now();
            let dt = self.time_step();
            self.timers.record(Phase::Integration, start);
            dt
        };
        self.dt = dt;
        self.drift(0.5 * dt);
        self.kick_density(0.5 * dt);
        self.time += 0.5 * dt;
        self.evaluate(true, Terms::MOMENTUM)?;
        self.kick_velocity(dt);
        self.drift(0.5 * dt);
        self.time += 0.5 * dt;
        self.call_after_drift()?;
        self.evaluate(false, Terms::CONTINUITY_AND_SHIFTING)?;
        self.keep_density_rates();
        self.kick_density(0.5 * dt);
        self.apply_equation_of_state();
        self.shift_and_finish(dt)?;
        Ok(dt)
    }

    /// Classical RK4 on (r, u, ρ), followed by shifting from a pass at the
    /// final configuration (so that, as in the leapfrog, the shift is computed
    /// where it is applied).
    fn step_rk4(&mut self) -> Result<f64, StepError> {
        self.evaluate(true, Terms::RATES)?;
        let dt = self.time_step();
        self.dt = dt;
        let mut rk = std::mem::take(&mut self.rk4);
        self.timers
            .time(Phase::Integration, || rk.start(&self.particles, &self.rates));
        let t0 = self.time;
        for (stage_dt, weight) in [(0.5 * dt, 2.0), (0.5 * dt, 2.0), (dt, 1.0)] {
            self.timers.time(Phase::Integration, || {
                rk.advance_from_start(&mut self.particles, &self.periodicity, stage_dt);
            });
            self.time = t0 + stage_dt;
            self.evaluate(false, Terms::RATES)?;
            self.timers.time(Phase::Integration, || {
                rk.accumulate(&self.particles, &self.rates, weight)
            });
        }
        self.timers.time(Phase::Integration, || {
            rk.finish(&mut self.particles, &self.periodicity, dt)
        });
        self.rk4 = rk;
        self.time = t0 + dt;
        self.apply_equation_of_state();
        self.call_after_drift()?;
        if self.parameters.shifting.enabled {
            self.evaluate(false, Terms::SHIFTING)?;
        }
        self.shift_and_finish(dt)?;
        self.rates_current = false;
        Ok(dt)
    }

    /// The `after_drift` hooks, which must keep the particle count.
    fn call_after_drift(&mut self) -> Result<(), StepError> {
        self.call_hooks_keeping_count("after_drift", |b, p, ctx| b.after_drift(p, ctx))
    }

    /// Hooks at a point of the step where slot-indexed arrays are live: they
    /// must not add or remove particles (that is what `after_shifting` is for).
    fn call_hooks_keeping_count(
        &mut self,
        point: &str,
        f: impl Fn(&mut dyn Boundary<D>, &mut Particles<D>, &HookContext<D>) -> HookResult,
    ) -> Result<(), StepError> {
        let count = self.particles.len();
        self.call_hooks(f)?;
        assert_eq!(
            self.particles.len(),
            count,
            "a boundary added or removed particles in {point}; do it in after_shifting"
        );
        Ok(())
    }

    /// Shifting, then the `after_shifting` hooks, which may add and remove
    /// particles; the density rates move with their particles.
    ///
    /// Decision: the next leapfrog step evaluates the continuity of every
    /// particle first only if these hooks added an integrated particle (a
    /// new inflow particle, paper §3), which has no rate yet; a removal
    /// leaves the others' rates as a step that keeps the count does.
    /// Giving a new particle Dρ = 0 instead, or its source's rate, and
    /// skipping that pass, let the Poiseuille channel fed by an evolved
    /// inflow (sph-boundary's `open_poiseuille` test) lose 1.0 % and 3.2 %
    /// of its fluid in 10 flow-through times (profile 0.95 % and 7.1 % off),
    /// against 0.33 % with the pass: the far end of an evolved buffer, where
    /// particles are added, is where the rates are least uniform. While the
    /// rates were kept by slot, any change of the count cost the pass (a
    /// removal scrambles the slots) and none else did, so a step whose
    /// additions and removals balanced handed a new particle the rate of
    /// whatever slot it took, and sometimes others too: 397 of the first
    /// 3581 steps of the Re = 389 step at S/10, 26 of them with particles
    /// already there moved to another slot; 10 of 1545 steps of the cylinder
    /// at D/Δx = 20. In the developed cylinder flow (after 1500 steps) the
    /// count changed in 25 of 45 steps, but particles were added in 4 only.
    fn shift_and_finish(&mut self, dt: f64) -> Result<(), StepError> {
        if self.parameters.shifting.enabled {
            let start = Instant::now();
            self.shift_particles(dt);
            self.timers.record(Phase::Shifting, start);
        }
        let first_new_id = self.particles.next_id();
        self.call_hooks(|b, p, ctx| b.after_shifting(p, ctx))?;
        self.rates_current = !self.particles.any_integrated_since(first_new_id);
        Ok(())
    }

    fn call_hooks(
        &mut self,
        f: impl Fn(&mut dyn Boundary<D>, &mut Particles<D>, &HookContext<D>) -> HookResult,
    ) -> Result<(), StepError> {
        let HookParts {
            ctx,
            boundaries,
            particles,
            timers,
            ..
        } = self.hook_parts(Terms::NONE);
        for_each_timed(boundaries, timers, |b| f(b, particles, &ctx))
            .map_err(StepError::in_boundary(ctx.step))
    }

    /// The context of a hook at the state now, with `terms`, and the parts of
    /// the run that the hooks may change or read.
    fn hook_parts(&mut self, terms: Terms) -> HookParts<'_, D> {
        HookParts {
            ctx: HookContext {
                time: self.time,
                step: self.step,
                parameters: &self.parameters,
                eos: self.eos,
                periodicity: &self.periodicity,
                dt: self.dt,
                terms,
            },
            boundaries: &mut self.boundaries,
            particles: &mut self.particles,
            neighbours: &self.neighbours,
            rates: &mut self.rates,
            timers: &mut self.timers,
        }
    }

    /// One rate evaluation of `terms` at the current state (module doc).
    /// `sort` re-sorts the particles by cell first.
    pub fn evaluate(&mut self, sort: bool, terms: Terms) -> Result<(), StepError> {
        match self.parameters.kernel {
            KernelChoice::WendlandC2 => self.evaluate_with::<WendlandC2>(sort, terms),
            KernelChoice::QuinticSpline => self.evaluate_with::<QuinticSpline>(sort, terms),
            KernelChoice::CubicSpline => self.evaluate_with::<CubicSpline>(sort, terms),
        }
    }

    /// [`Simulation::evaluate`] with the kernel `K`.
    ///
    /// Without a free surface the integrated particles' pairs are formed on
    /// the fly in each pass ([`PairStream`]) and only the walls' and images'
    /// are stored (for the boundaries' `before_rates`); the free-surface
    /// detection reads its neighbours' classes and needs every list stored.
    fn evaluate_with<K: Kernel>(&mut self, sort: bool, terms: Terms) -> Result<(), StepError> {
        let kernel = ScaledKernel::<K, D>::new(self.parameters.smoothing_length());
        let streamed = self.parameters.free_surface.is_none();
        self.apply_equation_of_state();
        self.call_hooks_keeping_count("before_neighbours", |b, p, ctx| b.before_neighbours(p, ctx))?;
        self.build_neighbours(&kernel, sort, streamed)?;
        self.reset_boundary_fields();
        let HookParts {
            ctx,
            boundaries,
            particles,
            neighbours,
            timers,
            ..
        } = self.hook_parts(terms);
        for_each_timed(boundaries, timers, |b| {
            b.before_rates(particles, neighbours, &ctx)
        })
        .map_err(StepError::in_boundary(ctx.step))?;
        // The hooks see the terms asked for; the passes skip the shifting
        // sums where shifting is off.
        let computed = Terms {
            shifting: terms.shifting && self.parameters.shifting.enabled,
            ..terms
        };
        self.particles.volumes_into(&mut self.volume);
        self.renormalisation_pass(&kernel, computed, streamed);
        self.rates_pass(&kernel, computed, streamed);
        let HookParts {
            ctx,
            boundaries,
            particles,
            rates,
            timers,
            ..
        } = self.hook_parts(terms);
        for_each_timed(boundaries, timers, |b| b.after_rates(particles, rates, &ctx))
            .map_err(StepError::in_boundary(ctx.step))?;
        if computed.momentum {
            self.max_acceleration = self
                .rates
                .par_iter()
                .map(|r| r.acceleration.norm())
                .reduce(|| 0.0, f64::max);
        }
        Ok(())
    }

    /// L_i and ⟨∇ρ⟩ᴸ_i of every integrated particle, where `terms` need
    /// them, and the free-surface classes; when the passes are `streamed`
    /// the pairs are formed from the cell grid and their neighbours recorded
    /// for [`Self::rates_pass`].
    fn renormalisation_pass<K: Kernel>(&mut self, kernel: &ScaledKernel<K, D>, terms: Terms, streamed: bool) {
        let (particles, volume, grid, min_determinant) = (
            &self.particles,
            &self.volume,
            &self.grid,
            self.parameters.min_renormalisation_determinant,
        );
        self.timers.time(Phase::Renormalisation, || {
            if !terms.need_renormalisation() {
                return;
            }
            self.renormalisation_fallbacks = if streamed {
                let pairs = FormedPairs {
                    grid,
                    kernel,
                    stream: &mut self.stream,
                    mode: StreamMode::ScanAndRecord,
                };
                renormalise(particles, volume, pairs, min_determinant, &mut self.renormalised)
            } else {
                renormalise(
                    particles,
                    volume,
                    &self.neighbours,
                    min_determinant,
                    &mut self.renormalised,
                )
            };
            match self.parameters.free_surface {
                Some(thresholds) => classify_free_surface(
                    particles,
                    &self.neighbours,
                    &self.renormalised,
                    thresholds,
                    self.parameters.smoothing_length(),
                    &mut self.surface,
                ),
                None => self.surface.clear(),
            }
        });
    }

    /// The rates of `terms` (and the shifting sums) of every integrated
    /// particle; when the passes are `streamed`, the pairs are replayed from
    /// the renormalization's record on the same positions, or formed from
    /// the cell grid where there was none.
    fn rates_pass<K: Kernel>(&mut self, kernel: &ScaledKernel<K, D>, terms: Terms, streamed: bool) {
        let constants = self.rate_constants();
        let (particles, volume, grid) = (&self.particles, &self.volume, &self.grid);
        self.timers.time(Phase::Rates, || {
            let (renormalised, rates, shift) = (&self.renormalised, &mut self.rates, &mut self.shift_sums);
            if streamed {
                let mode = if terms.need_renormalisation() {
                    StreamMode::Replay
                } else {
                    StreamMode::Scan
                };
                let pairs = FormedPairs {
                    grid,
                    kernel,
                    stream: &mut self.stream,
                    mode,
                };
                evaluate_rates(
                    particles,
                    volume,
                    pairs,
                    renormalised,
                    &constants,
                    terms,
                    rates,
                    shift,
                );
            } else {
                let list = &self.neighbours;
                evaluate_rates(
                    particles,
                    volume,
                    list,
                    renormalised,
                    &constants,
                    terms,
                    rates,
                    shift,
                );
            }
        });
    }

    /// The cell grid (particles sorted by cell if `sort`) and the pair list:
    /// of every particle, or, when the passes are `streamed`, only of those
    /// the integrator does not advance.
    fn build_neighbours<K: Kernel>(
        &mut self,
        kernel: &ScaledKernel<K, D>,
        sort: bool,
        streamed: bool,
    ) -> Result<(), StepError> {
        let step = self.step + 1;
        let (grid, particles, periodicity) = (&mut self.grid, &mut self.particles, &self.periodicity);
        let (neighbours, permutation) = (&mut self.neighbours, &mut self.permutation);
        self.timers.time(Phase::Neighbours, || {
            grid.build(&particles.position, kernel.radius(), periodicity)
                .map_err(|error| {
                    let id = match error {
                        GridError::NonFinitePosition { index } => Some(particles.id[index]),
                        _ => None,
                    };
                    StepError::Grid { step, error, id }
                })?;
            if sort {
                particles.permute(grid.order(), permutation);
                grid.mark_sorted();
            }
            if streamed {
                let kind = &particles.kind;
                neighbours.build_where(grid, &particles.position, kernel, |i| !kind[i].is_integrated());
            } else {
                neighbours.build(grid, &particles.position, kernel);
            }
            Ok(())
        })
    }

    fn rate_constants(&self) -> RateConstants<D> {
        let p = &self.parameters;
        let h = p.smoothing_length();
        let w_dx = match p.kernel {
            KernelChoice::WendlandC2 => ScaledKernel::<WendlandC2, D>::new(h).value(p.particle_spacing),
            KernelChoice::QuinticSpline => ScaledKernel::<QuinticSpline, D>::new(h).value(p.particle_spacing),
            KernelChoice::CubicSpline => ScaledKernel::<CubicSpline, D>::new(h).value(p.particle_spacing),
        };
        RateConstants {
            diffusion_scale: p.density_diffusion * h * p.sound_speed,
            viscosity: p.dynamic_viscosity,
            regularisation: p.viscous_regularisation(),
            viscous_term: p.viscous_term,
            body_force: p.body_force_at(self.time),
            inv_w_dx: 1.0 / w_dx,
            buffer_pressure_form: p.buffer_pressure_form,
        }
    }

    /// Eq. 5: Δt = min(0.125 h²/ν, 0.25 √(h/|a|_max), CFL h/c0).
    pub fn time_step(&self) -> f64 {
        let p = &self.parameters;
        let h = p.smoothing_length();
        let mut dt = p.courant_number() * h / p.sound_speed;
        let nu = p.kinematic_viscosity();
        if nu > 0.0 {
            dt = dt.min(0.125 * h * h / nu);
        }
        let a_max = self.max_acceleration;
        if a_max > 0.0 {
            dt = dt.min(0.25 * (h / a_max).sqrt());
        }
        dt
    }

    fn kick_velocity(&mut self, dt: f64) {
        let (particles, rates) = (&mut self.particles, &self.rates);
        self.timers.time(Phase::Integration, || {
            for_integrated(&mut particles.velocity, &particles.kind, |i, u| {
                *u += rates[i].acceleration * dt
            })
        });
    }

    /// ρ += Δt Dρ with the particles' own density rates.
    fn kick_density(&mut self, dt: f64) {
        let particles = &mut self.particles;
        self.timers.time(Phase::Integration, || {
            let rate = &particles.density_rate;
            for_integrated(&mut particles.density, &particles.kind, |i, rho| {
                *rho += rate[i] * dt
            })
        });
    }

    /// Hands each particle the Dρ of the evaluation just made.
    fn keep_density_rates(&mut self) {
        let (particles, rates) = (&mut self.particles, &self.rates);
        self.timers.time(Phase::Integration, || {
            particles
                .density_rate
                .par_iter_mut()
                .zip(rates.par_iter())
                .for_each(|(kept, r)| *kept = r.density_rate)
        });
    }

    fn drift(&mut self, dt: f64) {
        let (particles, periodicity) = (&mut self.particles, &self.periodicity);
        self.timers.time(Phase::Integration, || {
            let velocity = &particles.velocity;
            for_integrated(&mut particles.position, &particles.kind, |i, x| {
                *x += velocity[i] * dt;
                periodicity.wrap(x);
            })
        });
    }

    /// Eq. 6–8 with the Taylor correction of Eq. 7 (see [`crate::shifting_delta_plus`]).
    fn shift_particles(&mut self, dt: f64) {
        if self.shift_sums.len() != self.particles.len() {
            return;
        }
        let (coefficient, max_displacement) = self.shift_scale(dt);
        let (sums, renormalised, surface, eos, periodicity) = (
            &self.shift_sums,
            &self.renormalised,
            &self.surface,
            self.eos,
            &self.periodicity,
        );
        let Particles {
            position,
            velocity,
            density,
            pressure,
            kind,
            shift_constraint: constraint,
            ..
        } = &mut self.particles;
        position
            .par_iter_mut()
            .zip(velocity.par_iter_mut())
            .zip(density.par_iter_mut().zip(pressure.par_iter_mut()))
            .enumerate()
            .for_each(|(i, ((x, u), (rho, pr)))| {
                if !kind[i].is_shifted() {
                    return;
                }
                let r = &renormalised[i];
                let tangent = surface
                    .get(i)
                    .filter(|c| c.shifts_tangentially())
                    .map(|_| &r.normal);
                let dr = constraint[i].apply(shift_displacement(
                    &sums[i].gradient_sum,
                    coefficient,
                    max_displacement,
                    tangent,
                ));
                let (u_new, p_new) = taylor_correction(u, *pr, &sums[i], &r.matrix, &dr);
                *x += dr;
                periodicity.wrap(x);
                *u = u_new;
                *pr = p_new;
                *rho = eos.density(p_new);
            });
    }

    /// The generic body of `pack_fluid` (its doc gives the decisions).
    fn pack(&mut self, iterations: usize) -> Result<Vec<f64>, StepError> {
        assert!(
            self.parameters.shifting.enabled,
            "packing shifts the fluid: enable shifting to pack"
        );
        let mut largest = Vec::with_capacity(iterations);
        for _ in 0..iterations {
            self.evaluate(true, Terms::SHIFTING)?;
            largest.push(self.shift_positions(self.time_step()) / self.parameters.particle_spacing);
        }
        self.rates_current = false;
        Ok(largest)
    }

    /// The displacement of Eq. 6–8 applied to the positions of the shifted
    /// particles alone; returns the largest.
    fn shift_positions(&mut self, dt: f64) -> f64 {
        let (coefficient, max_displacement) = self.shift_scale(dt);
        let (sums, periodicity) = (&self.shift_sums, &self.periodicity);
        let Particles { position, kind, .. } = &mut self.particles;
        position
            .par_iter_mut()
            .enumerate()
            .filter(|(i, _)| kind[*i].is_shifted())
            .map(|(i, x)| {
                let dr = shift_displacement(&sums[i].gradient_sum, coefficient, max_displacement, None);
                *x += dr;
                periodicity.wrap(x);
                dr.norm()
            })
            .reduce(|| 0.0, f64::max)
    }

    /// (CFL·Ma·(2h)², 0.05Δx) of Eq. 6 and 8 for a step of `dt`, with
    /// CFL = Δt c0/h: the coefficient is 4 U h Δt.
    fn shift_scale(&self, dt: f64) -> (f64, f64) {
        let p = &self.parameters;
        (
            4.0 * p.reference_velocity * p.smoothing_length() * dt,
            p.shifting.max_displacement * p.particle_spacing,
        )
    }

    /// Integrated particles show their own velocity to the viscous term and
    /// shift freely, unless a boundary says otherwise in `before_rates`.
    fn reset_boundary_fields(&mut self) {
        let Particles {
            velocity,
            viscous_velocity,
            shift_constraint,
            kind,
            ..
        } = &mut self.particles;
        viscous_velocity
            .par_iter_mut()
            .zip(velocity.par_iter())
            .zip(shift_constraint.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((v, u), c))| {
                if kind[i].is_integrated() {
                    *v = *u;
                    *c = ShiftConstraint::FREE;
                }
            });
    }

    fn apply_equation_of_state(&mut self) {
        let eos = self.eos;
        let Particles {
            density,
            pressure,
            kind,
            ..
        } = &mut self.particles;
        pressure.par_iter_mut().enumerate().for_each(|(i, p)| {
            if kind[i].is_integrated() {
                *p = eos.pressure(density[i]);
            }
        });
    }

    fn check_finite(&self) -> Result<(), StepError> {
        let p = &self.particles;
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            !(p.position[i].iter().all(|v| v.is_finite())
                && p.velocity[i].iter().all(|v| v.is_finite())
                && p.density[i].is_finite())
        });
        match bad {
            None => self.check_density_variation(),
            Some(i) => {
                let quantity = if !p.position[i].iter().all(|v| v.is_finite()) {
                    "position"
                } else if !p.velocity[i].iter().all(|v| v.is_finite()) {
                    "velocity"
                } else {
                    "density"
                };
                Err(StepError::NonFinite {
                    step: self.step,
                    id: p.id[i],
                    quantity,
                })
            }
        }
    }

    /// Stops the run where an integrated particle's density left ρ0 by more
    /// than `max_density_variation`.
    fn check_density_variation(&self) -> Result<(), StepError> {
        let (p, rho0) = (&self.particles, self.parameters.reference_density);
        let limit = self.parameters.max_density_variation;
        let variation = |i: usize| (p.density[i] - rho0).abs() / rho0;
        let bad = (0..p.len())
            .into_par_iter()
            .find_first(|&i| p.kind[i].is_integrated() && variation(i) > limit);
        match bad {
            None => Ok(()),
            Some(i) => Err(StepError::DensityVariation {
                step: self.step,
                id: p.id[i],
                variation: variation(i),
                limit,
            }),
        }
    }
}

/// `step` and `pack_fluid` for two and three dimensions, each compiled
/// once in this crate.
///
/// Decision: not generic. At `opt-level = 3` rustc does not share the
/// instances of a generic function between crates, so a generic step or
/// packing was generated again, with the whole pipeline behind it, in every
/// crate and test binary that steps or packs a simulation
/// (docs/PERFORMANCE.md, "Compile time"); these non-generic ones are linked
/// instead. Code generic over the dimension calls [`Simulation::advance`].
macro_rules! compiled_once_in_dimension {
    ($($d:literal),*) => {$(
        impl Simulation<$d> {
            /// Advances the run by one time step of the chosen integrator
            /// ([`Simulation::advance`]).
            pub fn step(&mut self) -> Result<StepReport, StepError> {
                self.advance()
            }

            /// Initial particle packing: `iterations` shifts of Eq. 6–8 applied to
            /// the fluid at rest, before the first step, with walls, buffers and
            /// every field but the positions held (no Taylor correction: the state
            /// is re-imposed at the packed positions by whoever built it). Returns
            /// the largest displacement of each iteration, in units of Δx.
            ///
            /// Decision: a lattice cut by a curved wall leaves its first layer
            /// unevenly spread against the wall's offset rings, and under a
            /// background pressure the symmetric pressure term, 2p Σ_j ∇_i W_ij V_j,
            /// pushes those particles into the gaps at the first steps: a density
            /// transient of 1.2–1.3 % beside the cylinder within 30 steps
            /// (D/Δx = 8, 10 and 15), past the weakly compressible 1 %. The shifting
            /// gradient is the same sum, weighted towards close pairs (Eq. 6), so
            /// iterating the run's own shift on the still fluid spreads it evenly
            /// against the walls before the pressure can push it; each iteration is
            /// the shift of one step at the run's first time step, clamped to
            /// 0.05Δx (Eq. 8).
            ///
            /// Decision: the boundaries' shift constraints (the walls' "never
            /// towards the wall", `sph_boundary::Wall`) are not applied while
            /// packing: they are what keeps those gaps open (with them, packing at
            /// D/Δx = 15 moved no particle more than 0.009Δx and the start still
            /// reached 1.32 %). The wall particles are in the sum and hold the fluid
            /// off: after packing, the fluid particle nearest the cylinder stands
            /// 0.41–0.45Δx from its surface (D/Δx = 8, 10, 15), and the start stays
            /// within 0.26–0.73 %.
            ///
            /// Panics if the parameters disable shifting.
            pub fn pack_fluid(&mut self, iterations: usize) -> Result<Vec<f64>, StepError> {
                self.pack(iterations)
            }
        }
    )*};
}

compiled_once_in_dimension!(2, 3);

/// Applies `update(i, value)` to the values of integrated particles, in parallel.
/// Calls `hook` on every boundary in order, each call timed into the
/// boundary's own phase; stops at the first error.
/// A hook's context and the parts of a [`Simulation`] a hook reaches, borrowed
/// apart so that a hook can change some while reading others.
struct HookParts<'a, const D: usize> {
    ctx: HookContext<'a, D>,
    boundaries: &'a mut [Box<dyn Boundary<D>>],
    particles: &'a mut Particles<D>,
    neighbours: &'a NeighbourList<D>,
    rates: &'a mut Vec<Rates<D>>,
    timers: &'a mut PhaseTimers,
}

fn for_each_timed<const D: usize>(
    boundaries: &mut [Box<dyn Boundary<D>>],
    timers: &mut PhaseTimers,
    mut hook: impl FnMut(&mut dyn Boundary<D>) -> HookResult,
) -> HookResult {
    boundaries.iter_mut().try_for_each(|b| {
        let phase = b.phase();
        timers.time(phase, || hook(b.as_mut()))
    })
}

fn for_integrated<T: Send>(
    values: &mut [T],
    kind: &[crate::particles::ParticleKind],
    update: impl Fn(usize, &mut T) + Sync,
) {
    values.par_iter_mut().enumerate().for_each(|(i, v)| {
        if kind[i].is_integrated() {
            update(i, v);
        }
    });
}

fn check_particles<const D: usize>(p: &Particles<D>) -> Result<(), SetupError> {
    for i in 0..p.len() {
        let bad = |field| Err(SetupError::BadParticle { id: p.id[i], field });
        if !p.position[i].iter().all(|v| v.is_finite()) {
            return bad("position");
        }
        if !p.velocity[i].iter().all(|v| v.is_finite()) {
            return bad("velocity");
        }
        if !(p.density[i] > 0.0 && p.density[i].is_finite()) {
            return bad("density");
        }
        if !(p.mass[i] > 0.0 && p.mass[i].is_finite()) {
            return bad("mass");
        }
    }
    Ok(())
}

impl<const D: usize> Rk4Stages<D> {
    /// Stores y0 and k1, and starts the weighted sum with k1 (weight 1).
    fn start(&mut self, p: &Particles<D>, k1: &[Rates<D>]) {
        self.position.clone_from(&p.position);
        self.velocity.clone_from(&p.velocity);
        self.density.clone_from(&p.density);
        self.stage_velocity.clone_from(&p.velocity);
        self.stage_acceleration.clear();
        self.stage_acceleration.extend(k1.iter().map(|r| r.acceleration));
        self.stage_density_rate.clear();
        self.stage_density_rate.extend(k1.iter().map(|r| r.density_rate));
        self.sum_velocity.clone_from(&self.stage_velocity);
        self.sum_acceleration.clone_from(&self.stage_acceleration);
        self.sum_density_rate.clone_from(&self.stage_density_rate);
    }

    /// Sets the state of the next stage, y0 + dt·k, with k the last stage's rates.
    fn advance_from_start(&self, p: &mut Particles<D>, periodicity: &Periodicity<D>, dt: f64) {
        self.set_state(
            p,
            periodicity,
            dt,
            &self.stage_velocity,
            &self.stage_acceleration,
            &self.stage_density_rate,
        );
    }

    /// Records stage rates k (the stage velocity is the particles' current
    /// velocity) and adds weight·k to the sum.
    fn accumulate(&mut self, p: &Particles<D>, k: &[Rates<D>], weight: f64) {
        self.stage_velocity.clone_from(&p.velocity);
        self.stage_acceleration.clear();
        self.stage_acceleration.extend(k.iter().map(|r| r.acceleration));
        self.stage_density_rate.clear();
        self.stage_density_rate.extend(k.iter().map(|r| r.density_rate));
        let (su, sa, sd) = (
            &mut self.sum_velocity,
            &mut self.sum_acceleration,
            &mut self.sum_density_rate,
        );
        su.par_iter_mut()
            .zip(&self.stage_velocity)
            .for_each(|(s, v)| *s += v * weight);
        sa.par_iter_mut()
            .zip(&self.stage_acceleration)
            .for_each(|(s, v)| *s += v * weight);
        sd.par_iter_mut()
            .zip(&self.stage_density_rate)
            .for_each(|(s, v)| *s += v * weight);
    }

    /// The end of the step: y0 + dt/6 (k1 + 2k2 + 2k3 + k4).
    fn finish(&self, p: &mut Particles<D>, periodicity: &Periodicity<D>, dt: f64) {
        self.set_state(
            p,
            periodicity,
            dt / 6.0,
            &self.sum_velocity,
            &self.sum_acceleration,
            &self.sum_density_rate,
        );
    }

    /// y = y0 + dt·(u, a, Dρ) for every integrated particle.
    fn set_state(
        &self,
        p: &mut Particles<D>,
        periodicity: &Periodicity<D>,
        dt: f64,
        u: &[Vector<D>],
        a: &[Vector<D>],
        drho: &[f64],
    ) {
        let kind = &p.kind;
        p.position
            .par_iter_mut()
            .zip(p.velocity.par_iter_mut())
            .zip(p.density.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((x, v), rho))| {
                if kind[i].is_integrated() {
                    *x = self.position[i] + u[i] * dt;
                    periodicity.wrap(x);
                    *v = self.velocity[i] + a[i] * dt;
                    *rho = self.density[i] + drho[i] * dt;
                }
            });
    }
}
