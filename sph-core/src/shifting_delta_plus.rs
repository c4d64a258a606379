//! Particle shifting of δ⁺-SPH (paper Eq. 6–8; Sun et al. 2017) with the
//! Taylor correction of Eq. 7.
//!
//!   δr_i = −CFL·Ma·(2h)² Σ_j [1 + R (W_ij/W(Δx))ⁿ] ∇_i W_ij m_j/(ρ_i + ρ_j),
//!   R = 0.2, n = 4,  |δr_i| ≤ 0.05 Δx (Eq. 8),
//!   φ_i ← φ_i + ⟨∇φ⟩ᴸ_i·δr_i for φ = u, p (Eq. 7), then ρ_i from the equation of state.
//!
//! Decisions:
//! - CFL·Ma·(2h)² is evaluated with the Courant number of the step actually
//!   taken, CFL = Δt c0/h, i.e. the coefficient is 4 U h Δt. With the paper's
//!   RK-sized CFL = 1.5 this is Eq. 6 as printed; with a smaller leapfrog step
//!   it shifts proportionally less per step and so the same per unit time,
//!   which keeps shifting a diffusion with a fixed coefficient ∝ U h.
//! - The sum is taken at the configuration it is applied to, at the end of the
//!   step: in the leapfrog it shares the continuity pass; RK4 adds a light
//!   pass for it after its last stage. (Taking it from the first RK4 stage, a
//!   step earlier, saves that pass but raised the Taylor–Green energy error
//!   at 50 × 50 from 20 % to 24 %.)
//! - Near a free surface only the tangential part is kept, δr ← (I − n⊗n) δr.

use crate::math::{Matrix, Vector};

/// R of Eq. 6 (Sun et al. 2017).
pub const ANTI_CLUSTERING_WEIGHT: f64 = 0.2;

/// What shifting needs from one particle's neighbour pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftSums<const D: usize> {
    /// Σ_j [1 + R (W_ij/W(Δx))⁴] ∇_i W_ij m_j/(ρ_i + ρ_j) (Eq. 6 without its prefactor).
    pub gradient_sum: Vector<D>,
    /// Σ_j (u_j − u_i) ⊗ ∇_i W_ij V_j: ⟨∇u⟩ᴸ_i = this · L_iᵀ.
    pub velocity_differences: Matrix<D>,
    /// Σ_j (p_j − p_i) ∇_i W_ij V_j: ⟨∇p⟩ᴸ_i = L_i · this.
    pub pressure_differences: Vector<D>,
}

impl<const D: usize> ShiftSums<D> {
    /// Empty sums.
    #[inline(always)]
    pub fn new() -> Self {
        Self {
            gradient_sum: Vector::zeros(),
            velocity_differences: Matrix::zeros(),
            pressure_differences: Vector::zeros(),
        }
    }

    /// Adds pair (i, j); `inv_w_dx` is 1/W(Δx), `grad_v` is ∇_i W_ij V_j.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn add_pair(
        &mut self,
        w: f64,
        inv_w_dx: f64,
        grad_w: &Vector<D>,
        mass_over_density_sum: f64,
        u_ji: &Vector<D>,
        p_ji: f64,
        grad_v: &Vector<D>,
    ) {
        let ratio = w * inv_w_dx;
        let ratio2 = ratio * ratio;
        self.gradient_sum +=
            grad_w * ((1.0 + ANTI_CLUSTERING_WEIGHT * ratio2 * ratio2) * mass_over_density_sum);
        self.velocity_differences += u_ji * grad_v.transpose();
        self.pressure_differences += grad_v * p_ji;
    }
}

impl<const D: usize> Default for ShiftSums<D> {
    fn default() -> Self {
        Self::new()
    }
}

/// δr_i of Eq. 6 with the clamp of Eq. 8 and, where `tangent_normal` is
/// given, the free-surface projection (I − n⊗n).
///
/// `coefficient` is CFL·Ma·(2h)², `max_displacement` is 0.05 Δx.
#[inline]
pub fn shift_displacement<const D: usize>(
    gradient_sum: &Vector<D>,
    coefficient: f64,
    max_displacement: f64,
    tangent_normal: Option<&Vector<D>>,
) -> Vector<D> {
    let mut dr = gradient_sum * (-coefficient);
    if let Some(n) = tangent_normal {
        dr -= n * n.dot(&dr);
    }
    let len = dr.norm();
    if len > max_displacement {
        dr *= max_displacement / len;
    }
    dr
}

/// The Taylor correction of Eq. 7 for velocity and pressure.
///
/// Returns (u + ⟨∇u⟩ δr, p + ⟨∇p⟩·δr).
#[inline]
pub fn taylor_correction<const D: usize>(
    velocity: &Vector<D>,
    pressure: f64,
    sums: &ShiftSums<D>,
    renormalisation: &Matrix<D>,
    dr: &Vector<D>,
) -> (Vector<D>, f64) {
    let grad_u = sums.velocity_differences * renormalisation.transpose();
    let grad_p = renormalisation * sums.pressure_differences;
    (velocity + grad_u * dr, pressure + grad_p.dot(dr))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displacement_is_clamped_and_projected() {
        let g = Vector::<2>::new(3.0, 4.0);
        let dr = shift_displacement(&g, 1.0, 0.5, None);
        assert!((dr.norm() - 0.5).abs() < 1e-15);
        assert!(dr.dot(&g) < 0.0, "shifting moves particles down the gradient");
        let n = Vector::<2>::new(0.0, 1.0);
        let dr = shift_displacement(&g, 0.01, 0.5, Some(&n));
        assert_eq!(dr, Vector::<2>::new(-0.03, 0.0));
    }
}
