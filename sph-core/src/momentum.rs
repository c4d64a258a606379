//! The momentum equation of δ⁺-SPH (paper Eq. 3):
//!
//!   du_i/dt = −(1/ρ_i) Σ_j (p_j + p_i) ∇_i W_ij V_j + (μ/ρ_i) ⟨∇²u⟩_i + F,
//!
//! with the symmetric pressure gradient (which conserves momentum) and one
//! of two viscous operators ([`ViscousTerm`]).

//!
//! Decision: the paper takes its viscous term from the δ-SPH papers, the
//! Monaghan–Gingold form ⟨∇²u⟩ = K Σ_j π_ij ∇_i W_ij V_j. On a particle
//! lattice this operator is anisotropic: for a shear u_x(y) its discrete
//! fourth moment is 4 % (h = 2Δx) to 11 % (h = 1.5Δx, the cylinder case) too
//! small, independently of Δx, so a Poiseuille profile on a lattice neither
//! reaches 1 % nor converges as Δx is halved (measured: 4.2, 3.5, 3.9 % at
//! 10, 20, 40 particles across). The Morris et al. (1997) operator involves
//! only a second moment, which the lattice integrates to 0.1 % at
//! h = 2Δx and 0.3 % at h = 1.5Δx in every direction. Morris is the default;
//! Monaghan–Gingold stays available as the paper's choice (it conserves
//! angular momentum, Morris does not exactly).
//!
//! Decision: the regularisation η² of both is 0.001 Δx². The δ-SPH papers
//! write 0.01 h² with h close to Δx; at h = 2Δx that is 4 % of the nearest
//! neighbours' r² and lowers the viscosity by 1.5 %, and 0.01 Δx² still left
//! a Poiseuille profile 0.4 % fast at every resolution. Shifting keeps
//! particles at least about Δx/2 apart, so η only has to guard against
//! coincident particles.

use crate::math::Vector;
use serde::{Deserialize, Serialize};

/// The discrete viscous operator ⟨∇²u⟩_i.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ViscousTerm {
    /// Morris, Fox & Zhu (1997):
    /// ⟨∇²u⟩_i = 2 Σ_j (u_i − u_j) (r_ij·∇_i W_ij)/(r_ij² + η²) V_j.
    #[default]
    Morris,
    /// Monaghan & Gingold (1983), as in δ-SPH (Marrone et al. 2013):
    /// ⟨∇²u⟩_i = 2(D + 2) Σ_j π_ij ∇_i W_ij V_j,
    /// π_ij = (u_j − u_i)·r_ji/(r_ij² + η²).
    MonaghanGingold,
}

impl ViscousTerm {
    /// The contribution of pair (i, j) to ⟨∇²u⟩_i, with u_ji = u_j − u_i,
    /// r_ij = r_i − r_j and `grad_v` = ∇_i W_ij V_j.
    #[inline(always)]
    pub fn pair<const D: usize>(
        self,
        u_ji: &Vector<D>,
        r_ij: &Vector<D>,
        distance_squared: f64,
        regularisation: f64,
        grad_v: &Vector<D>,
    ) -> Vector<D> {
        let inv = 1.0 / (distance_squared + regularisation);
        match self {
            ViscousTerm::Morris => u_ji * (-2.0 * r_ij.dot(grad_v) * inv),
            ViscousTerm::MonaghanGingold => grad_v * (-2.0 * (D as f64 + 2.0) * u_ji.dot(r_ij) * inv),
        }
    }
}

/// The two particle sums of the momentum equation for one particle i.
#[derive(Debug, Clone, Copy)]
pub struct MomentumSums<const D: usize> {
    /// Σ_j (p_j + p_i) ∇_i W_ij V_j.
    pressure: Vector<D>,
    /// ⟨∇²u⟩_i.
    laplacian: Vector<D>,
}

impl<const D: usize> MomentumSums<D> {
    /// Empty sums.
    #[inline(always)]
    pub fn new() -> Self {
        Self {
            pressure: Vector::zeros(),
            laplacian: Vector::zeros(),
        }
    }

    /// Adds the pressure part of pair (i, j): `grad_v` is ∇_i W_ij V_j.
    #[inline(always)]
    pub fn add_pressure(&mut self, p_i: f64, p_j: f64, grad_v: &Vector<D>) {
        self.pressure += grad_v * (p_i + p_j);
    }

    /// Adds the viscous part of pair (i, j) ([`ViscousTerm::pair`]).
    #[inline(always)]
    pub fn add_viscous(
        &mut self,
        term: ViscousTerm,
        u_ji: &Vector<D>,
        r_ij: &Vector<D>,
        distance_squared: f64,
        regularisation: f64,
        grad_v: &Vector<D>,
    ) {
        self.laplacian += term.pair(u_ji, r_ij, distance_squared, regularisation, grad_v);
    }

    /// du_i/dt from the sums.
    #[inline(always)]
    pub fn acceleration(&self, rho_i: f64, viscosity: f64, body_force: &Vector<D>) -> Vector<D> {
        (self.laplacian * viscosity - self.pressure) / rho_i + body_force
    }
}

impl<const D: usize> Default for MomentumSums<D> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{ScaledKernel, WendlandC2};

    /// ⟨∇²u⟩ at the origin of a unit lattice for u = (y², 0) and (x², 0),
    /// whose exact Laplacian (and, since ∇(∇·u) matters for the second, the
    /// Monaghan–Gingold target ∇²u + 2∇(∇·u)) is known.
    fn lattice_laplacian(term: ViscousTerm, h: f64, field: impl Fn(&Vector<2>) -> Vector<2>) -> Vector<2> {
        let kernel = ScaledKernel::<WendlandC2, 2>::new(h);
        let mut sum = Vector::<2>::zeros();
        let n = (2.0 * h).ceil() as i32 + 1;
        for a in -n..=n {
            for b in -n..=n {
                let x_j = Vector::<2>::new(a as f64, b as f64);
                let r_ij = -x_j;
                let r = r_ij.norm();
                if r == 0.0 || r >= kernel.radius() {
                    continue;
                }
                let grad_v = kernel.gradient(&r_ij, r);
                sum += term.pair(&field(&x_j), &r_ij, r * r, 0.0, &grad_v);
            }
        }
        sum
    }

    #[test]
    fn morris_laplacian_is_isotropic_and_within_half_a_percent_on_a_lattice() {
        for h in [1.5, 2.0] {
            let shear = lattice_laplacian(ViscousTerm::Morris, h, |x| Vector::<2>::new(x.y * x.y, 0.0));
            let stretch = lattice_laplacian(ViscousTerm::Morris, h, |x| Vector::<2>::new(x.x * x.x, 0.0));
            assert!((shear.x / 2.0 - 1.0).abs() < 0.005, "h = {h}: {shear}");
            assert!((stretch.x / 2.0 - 1.0).abs() < 0.005, "h = {h}: {stretch}");
        }
    }

    #[test]
    fn monaghan_gingold_laplacian_is_anisotropic_on_a_lattice() {
        // The reason Morris is the default: 4 % low for a shear at h = 2Δx.
        let shear = lattice_laplacian(ViscousTerm::MonaghanGingold, 2.0, |x| {
            Vector::<2>::new(x.y * x.y, 0.0)
        });
        assert!((shear.x / 2.0 - 1.0).abs() > 0.03, "{shear}");
    }
}
