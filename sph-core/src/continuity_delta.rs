//! The continuity equation with δ-SPH density diffusion (paper Eq. 3;
//! Antuono et al. 2010, Marrone et al. 2011):
//!
//!   dρ_i/dt = −ρ_i Σ_j (u_j − u_i)·∇_i W_ij V_j + δ h c0 Σ_j ψ_ij·∇_i W_ij V_j,
//!   ψ_ij = 2 (ρ_j − ρ_i) r_ji/|r_ji|² − (⟨∇ρ⟩ᴸ_i + ⟨∇ρ⟩ᴸ_j).
//!
//! The paper's Eq. 3 prints the diffusive term as δ h Σ ψ·∇W V without c0;
//! that is dimensionally a density rate only with c0, as in Antuono et al.
//! (2010), which is what is implemented.
//!
//! Decision: the diffusive term is summed over pairs of integrated particles
//! only. Wall particles carry a density extrapolated by their boundary
//! (generalized wall condition) and no renormalized gradient; diffusing
//! against them would pull the fluid next to a wall off its hydrostatic
//! state. With ghost-free walls this is the usual choice, and the
//! hydrostatic-tank test of the wall boundary checks it.

use crate::math::Vector;

/// The two particle sums of the continuity equation for one particle i.
#[derive(Debug, Clone, Copy)]
pub struct ContinuitySums {
    /// Σ_j (u_j − u_i)·∇_i W_ij V_j.
    velocity_divergence: f64,
    /// Σ_j ψ_ij·∇_i W_ij V_j.
    diffusion: f64,
}

impl ContinuitySums {
    /// Empty sums.
    #[inline(always)]
    pub fn new() -> Self {
        Self {
            velocity_divergence: 0.0,
            diffusion: 0.0,
        }
    }

    /// Adds the velocity-divergence part of pair (i, j): `grad_v` is ∇_i W_ij V_j.
    #[inline(always)]
    pub fn add_divergence<const D: usize>(&mut self, u_ji: &Vector<D>, grad_v: &Vector<D>) {
        self.velocity_divergence += u_ji.dot(grad_v);
    }

    /// Adds the diffusive part of pair (i, j), with r_ij = r_i − r_j.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn add_diffusion<const D: usize>(
        &mut self,
        rho_i: f64,
        rho_j: f64,
        r_ij: &Vector<D>,
        distance_squared: f64,
        grad_rho_i: &Vector<D>,
        grad_rho_j: &Vector<D>,
        grad_v: &Vector<D>,
    ) {
        // r_ji = −r_ij.
        let psi = r_ij * (-2.0 * (rho_j - rho_i) / distance_squared) - (grad_rho_i + grad_rho_j);
        self.diffusion += psi.dot(grad_v);
    }

    /// dρ_i/dt from the sums; `diffusion_scale` is δ h c0.
    #[inline(always)]
    pub fn density_rate(&self, rho_i: f64, diffusion_scale: f64) -> f64 {
        -rho_i * self.velocity_divergence + diffusion_scale * self.diffusion
    }
}

impl Default for ContinuitySums {
    fn default() -> Self {
        Self::new()
    }
}
