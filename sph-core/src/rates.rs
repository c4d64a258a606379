//! The fused neighbour pass of a rate evaluation: continuity
//! ([`crate::continuity_delta`]), momentum ([`crate::momentum`]) and, at the
//! first evaluation of a step, the shifting sums ([`crate::shifting_delta_plus`]).
//!
//! Each term is a small accumulator with a per-pair method; this pass walks
//! the pair list once and feeds every accumulator, so adding a term costs no
//! extra pass over memory. Only particle i is written: the result is the same
//! on any number of threads.

use crate::continuity_delta::ContinuitySums;
use crate::math::Vector;
use crate::momentum::{MomentumSums, PressureForm, ViscousTerm};
use crate::neighbours::{Pair, PairSource};
use crate::particles::Particles;
use crate::renormalisation::Renormalised;
use crate::shifting_delta_plus::ShiftSums;

/// The time derivatives of one particle.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rates<const D: usize> {
    /// dρ_i/dt.
    pub density_rate: f64,
    /// du_i/dt.
    pub acceleration: Vector<D>,
}

impl<const D: usize> Default for Rates<D> {
    fn default() -> Self {
        Self {
            density_rate: 0.0,
            acceleration: Vector::zeros(),
        }
    }
}

/// The constants of the rate equations for one evaluation.
#[derive(Debug, Clone, Copy)]
pub struct RateConstants<const D: usize> {
    /// δ h c0 of the density diffusion.
    pub diffusion_scale: f64,
    /// Dynamic viscosity μ.
    pub viscosity: f64,
    /// η² of the viscous term ([`crate::momentum`]).
    pub regularisation: f64,
    /// The viscous operator.
    pub viscous_term: ViscousTerm,
    /// Body force per unit mass F.
    pub body_force: Vector<D>,
    /// 1/W(Δx) of the shifting law.
    pub inv_w_dx: f64,
    /// The form of the buffers' pressure term ([`crate::momentum`]).
    pub buffer_pressure_form: PressureForm,
}

/// Which terms a rate evaluation computes.
///
/// The leapfrog evaluates momentum and continuity at different
/// configurations (see [`crate::simulation`]); RK4 evaluates all at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terms {
    /// du/dt (Eq. 3, momentum).
    pub momentum: bool,
    /// dρ/dt (Eq. 3, continuity with δ-diffusion).
    pub continuity: bool,
    /// The shifting sums of Eq. 6–7.
    pub shifting: bool,
}

impl Terms {
    /// Nothing (the hook points outside a rate evaluation).
    pub const NONE: Terms = Terms {
        momentum: false,
        continuity: false,
        shifting: false,
    };
    /// The shifting sums alone (RK4's pass after its last stage).
    pub const SHIFTING: Terms = Terms {
        shifting: true,
        ..Terms::NONE
    };
    /// Momentum and continuity (an RK4 stage).
    pub const RATES: Terms = Terms {
        momentum: true,
        continuity: true,
        shifting: false,
    };
    /// Momentum alone (the leapfrog's midpoint).
    pub const MOMENTUM: Terms = Terms {
        momentum: true,
        ..Terms::NONE
    };
    /// Continuity alone (the leapfrog's start of a step that follows an
    /// addition: the new particles' density rates).
    pub const CONTINUITY: Terms = Terms {
        continuity: true,
        ..Terms::NONE
    };
    /// Continuity and the shifting sums (the leapfrog's end of step).
    pub const CONTINUITY_AND_SHIFTING: Terms = Terms {
        continuity: true,
        shifting: true,
        ..Terms::NONE
    };

    /// Whether the terms need the renormalized density gradient and L_i.
    pub fn need_renormalisation(self) -> bool {
        self.continuity || self.shifting
    }
}

/// Evaluates the chosen [`Terms`] for every integrated particle; walls, and
/// terms not chosen, get zero. The shifting sums are computed only for
/// shifted particles, and only when the terms ask for them. The pairs come
/// from a stored list or are formed on the fly ([`PairSource`]): the same
/// sums in the same order, so the same rates bit for bit.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_rates<const D: usize>(
    particles: &Particles<D>,
    volume: &[f64],
    pairs: impl PairSource<D>,
    renormalised: &[Renormalised<D>],
    constants: &RateConstants<D>,
    terms: Terms,
    rates: &mut Vec<Rates<D>>,
    shift: &mut Vec<ShiftSums<D>>,
) {
    let n = particles.len();
    rates.clear();
    rates.resize(n, Rates::default());
    shift.clear();
    if terms.shifting {
        shift.resize(n, ShiftSums::new());
    }
    let run = Pass {
        particles,
        volume,
        renormalised,
        constants,
    };
    // A vector of () holds no memory: the sink of passes without shifting.
    let none = &mut vec![(); n];
    match (terms.momentum, terms.continuity, terms.shifting) {
        (true, true, true) => run.over::<true, true, true>(pairs, rates, shift),
        (true, false, true) => run.over::<true, false, true>(pairs, rates, shift),
        (false, true, true) => run.over::<false, true, true>(pairs, rates, shift),
        (false, false, true) => run.over::<false, false, true>(pairs, rates, shift),
        (true, true, false) => run.over::<true, true, false>(pairs, rates, none),
        (true, false, false) => run.over::<true, false, false>(pairs, rates, none),
        (false, true, false) => run.over::<false, true, false>(pairs, rates, none),
        (false, false, false) => {}
    }
}

/// Where a pass puts a particle's shifting sums: the sums, or nowhere.
trait ShiftSink<const D: usize>: Send {
    fn put(&mut self, sums: ShiftSums<D>);
}

impl<const D: usize> ShiftSink<D> for ShiftSums<D> {
    #[inline(always)]
    fn put(&mut self, sums: ShiftSums<D>) {
        *self = sums;
    }
}

impl<const D: usize> ShiftSink<D> for () {
    #[inline(always)]
    fn put(&mut self, _: ShiftSums<D>) {}
}

/// The inputs of one pass, shared by its monomorphized variants.
struct Pass<'a, const D: usize> {
    particles: &'a Particles<D>,
    volume: &'a [f64],
    renormalised: &'a [Renormalised<D>],
    constants: &'a RateConstants<D>,
}

impl<const D: usize> Pass<'_, D> {
    /// The pass over every integrated particle's `pairs`; the shifting sums
    /// of shifted particles go to `shift` when `S`.
    fn over<const M: bool, const C: bool, const S: bool>(
        &self,
        mut pairs: impl PairSource<D>,
        rates: &mut [Rates<D>],
        shift: &mut [impl ShiftSink<D>],
    ) {
        let kind = &self.particles.kind;
        pairs.for_each_into_two(
            &self.particles.position,
            rates,
            shift,
            |i| kind[i].is_integrated(),
            |i, pairs, r, s| {
                if S && kind[i].is_shifted() {
                    let (rates, sums) = self.particle::<M, C, true>(i, pairs);
                    *r = rates;
                    s.put(sums);
                } else {
                    *r = self.particle::<M, C, false>(i, pairs).0;
                }
            },
        );
    }

    /// One particle's sums over its `pairs`: momentum if `M`, continuity
    /// if `C`, shifting if `S`.
    #[inline(always)]
    fn particle<const M: bool, const C: bool, const S: bool>(
        &self,
        i: usize,
        pairs: &[Pair<D>],
    ) -> (Rates<D>, ShiftSums<D>) {
        let particles = self.particles;
        let c = self.constants;
        let (x_u, x_rho, x_p, x_m, x_kind) = (
            &particles.velocity,
            &particles.density,
            &particles.pressure,
            &particles.mass,
            &particles.kind,
        );
        let (u_i, rho_i, p_i) = (x_u[i], x_rho[i], x_p[i]);
        let own_sign = PressureForm::of(x_kind[i], c.buffer_pressure_form).own_sign();
        let grad_rho_i = if C {
            self.renormalised[i].density_gradient
        } else {
            Vector::zeros()
        };
        let mut continuity = ContinuitySums::new();
        let mut momentum = MomentumSums::<D>::new();
        let mut shift = ShiftSums::<D>::new();
        for pair in pairs {
            let j = pair.j as usize;
            let rho_j = x_rho[j];
            let v_j = self.volume[j];
            let grad_w = pair.grad_w();
            let grad_v = grad_w * v_j;
            let u_ji = x_u[j] - u_i;
            let r2 = pair.distance_squared();
            if C {
                continuity.add_divergence(&u_ji, &grad_v);
                if x_kind[j].is_integrated() {
                    let grad_rho_j = self.renormalised[j].density_gradient;
                    continuity.add_diffusion(rho_i, rho_j, &pair.r_ij, r2, &grad_rho_i, &grad_rho_j, &grad_v);
                }
            }
            if M {
                momentum.add_pressure(own_sign, p_i, x_p[j], &grad_v);
                let shear_u_ji = particles.viscous_velocity[j] - u_i;
                momentum.add_viscous(
                    c.viscous_term,
                    &shear_u_ji,
                    &pair.r_ij,
                    r2,
                    c.regularisation,
                    &grad_v,
                );
            }
            if S {
                let m_over_rho = x_m[j] / (rho_i + rho_j);
                shift.add_pair(
                    pair.w,
                    c.inv_w_dx,
                    &grad_w,
                    m_over_rho,
                    &u_ji,
                    x_p[j] - p_i,
                    &grad_v,
                );
            }
        }
        let rates = Rates {
            density_rate: if C {
                continuity.density_rate(rho_i, c.diffusion_scale)
            } else {
                0.0
            },
            acceleration: if M {
                momentum.acceleration(rho_i, c.viscosity, &c.body_force)
            } else {
                Vector::zeros()
            },
        };
        (rates, shift)
    }
}
