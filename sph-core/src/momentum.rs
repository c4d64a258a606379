//! The momentum equation of δ⁺-SPH (paper Eq. 3):
//!
//!   du_i/dt = −(1/ρ_i) Σ_j (p_j + p_i) ∇_i W_ij V_j + K (μ/ρ_i) Σ_j π_ij ∇_i W_ij V_j + F,
//!   π_ij = (u_j − u_i)·r_ji / (|r_ji|² + 0.01 h²),  K = 2(D + 2),
//!
//! the symmetric pressure gradient (which conserves momentum) and the viscous
//! term of Monaghan & Gingold (1983) in the form of Marrone et al. (2013),
//! which the paper cites for its viscous term.

use crate::math::Vector;

/// The two particle sums of the momentum equation for one particle i.
#[derive(Debug, Clone, Copy)]
pub struct MomentumSums<const D: usize> {
    /// Σ_j (p_j + p_i) ∇_i W_ij V_j.
    pressure: Vector<D>,
    /// Σ_j π_ij ∇_i W_ij V_j.
    viscous: Vector<D>,
}

impl<const D: usize> MomentumSums<D> {
    /// K = 2(D + 2): makes the viscous sum a consistent Laplacian.
    pub const VISCOUS_FACTOR: f64 = 2.0 * (D as f64 + 2.0);

    /// Empty sums.
    #[inline(always)]
    pub fn new() -> Self {
        Self {
            pressure: Vector::zeros(),
            viscous: Vector::zeros(),
        }
    }

    /// Adds the pressure part of pair (i, j): `grad_v` is ∇_i W_ij V_j.
    #[inline(always)]
    pub fn add_pressure(&mut self, p_i: f64, p_j: f64, grad_v: &Vector<D>) {
        self.pressure += grad_v * (p_i + p_j);
    }

    /// Adds the viscous part of pair (i, j), with r_ij = r_i − r_j and
    /// `regularisation` = 0.01 h².
    #[inline(always)]
    pub fn add_viscous(
        &mut self,
        u_ji: &Vector<D>,
        r_ij: &Vector<D>,
        distance_squared: f64,
        regularisation: f64,
        grad_v: &Vector<D>,
    ) {
        let pi_ij = -u_ji.dot(r_ij) / (distance_squared + regularisation);
        self.viscous += grad_v * pi_ij;
    }

    /// du_i/dt from the sums.
    #[inline(always)]
    pub fn acceleration(&self, rho_i: f64, viscosity: f64, body_force: &Vector<D>) -> Vector<D> {
        (self.viscous * (Self::VISCOUS_FACTOR * viscosity) - self.pressure) / rho_i + body_force
    }
}

impl<const D: usize> Default for MomentumSums<D> {
    fn default() -> Self {
        Self::new()
    }
}
