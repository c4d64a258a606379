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
use crate::momentum::MomentumSums;
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::renormalisation::Renormalised;
use crate::shifting_delta_plus::ShiftSums;
use rayon::prelude::*;

/// The time derivatives of one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// 0.01 h², the regularisation of π_ij.
    pub regularisation: f64,
    /// Body force per unit mass F.
    pub body_force: Vector<D>,
    /// 1/W(Δx) of the shifting law.
    pub inv_w_dx: f64,
}

/// Evaluates [`Rates`] for every integrated particle (walls get zero), and the
/// shifting sums for every shifted particle when `shift` is given.
pub fn evaluate_rates<const D: usize>(
    particles: &Particles<D>,
    neighbours: &NeighbourList<D>,
    renormalised: &[Renormalised<D>],
    constants: &RateConstants<D>,
    rates: &mut Vec<Rates<D>>,
    shift: Option<&mut Vec<ShiftSums<D>>>,
) {
    rates.clear();
    rates.resize(particles.len(), Rates::default());
    match shift {
        Some(shift) => {
            shift.clear();
            shift.resize(particles.len(), ShiftSums::new());
            rates
                .par_iter_mut()
                .zip(shift.par_iter_mut())
                .enumerate()
                .for_each(|(i, (r, s))| {
                    if particles.kind[i].is_integrated() {
                        let with_shift = particles.kind[i].is_shifted();
                        (*r, *s) = if with_shift {
                            particle_rates::<D, true>(i, particles, neighbours, renormalised, constants)
                        } else {
                            particle_rates::<D, false>(i, particles, neighbours, renormalised, constants)
                        };
                    }
                });
        }
        None => rates.par_iter_mut().enumerate().for_each(|(i, r)| {
            if particles.kind[i].is_integrated() {
                *r = particle_rates::<D, false>(i, particles, neighbours, renormalised, constants).0;
            }
        }),
    }
}

/// One particle's sums over its neighbours.
#[inline(always)]
fn particle_rates<const D: usize, const SHIFT: bool>(
    i: usize,
    particles: &Particles<D>,
    neighbours: &NeighbourList<D>,
    renormalised: &[Renormalised<D>],
    c: &RateConstants<D>,
) -> (Rates<D>, ShiftSums<D>) {
    let (x_u, x_rho, x_p, x_m, x_kind) = (
        &particles.velocity,
        &particles.density,
        &particles.pressure,
        &particles.mass,
        &particles.kind,
    );
    let (u_i, rho_i, p_i) = (x_u[i], x_rho[i], x_p[i]);
    let grad_rho_i = renormalised[i].density_gradient;
    let mut continuity = ContinuitySums::new();
    let mut momentum = MomentumSums::<D>::new();
    let mut shift = ShiftSums::<D>::new();
    for pair in neighbours.of(i) {
        let j = pair.j as usize;
        let rho_j = x_rho[j];
        let v_j = x_m[j] / rho_j;
        let grad_v = pair.grad_w * v_j;
        let u_ji = x_u[j] - u_i;
        let r2 = pair.distance * pair.distance;
        continuity.add_divergence(&u_ji, &grad_v);
        if x_kind[j].is_integrated() {
            let grad_rho_j = renormalised[j].density_gradient;
            continuity.add_diffusion(rho_i, rho_j, &pair.r_ij, r2, &grad_rho_i, &grad_rho_j, &grad_v);
        }
        momentum.add_pressure(p_i, x_p[j], &grad_v);
        momentum.add_viscous(&u_ji, &pair.r_ij, r2, c.regularisation, &grad_v);
        if SHIFT {
            let m_over_rho = x_m[j] / (rho_i + rho_j);
            shift.add_pair(
                pair.w,
                c.inv_w_dx,
                &pair.grad_w,
                m_over_rho,
                &u_ji,
                x_p[j] - p_i,
                &grad_v,
            );
        }
    }
    let rates = Rates {
        density_rate: continuity.density_rate(rho_i, c.diffusion_scale),
        acceleration: momentum.acceleration(rho_i, c.viscosity, &c.body_force),
    };
    (rates, shift)
}
