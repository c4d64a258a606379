//! The momentum equation of δ⁺-SPH (paper Eq. 3):
//!
//!   du_i/dt = −(1/ρ_i) Σ_j (p_j + p_i) ∇_i W_ij V_j + (μ/ρ_i) ⟨∇²u⟩_i + F,
//!
//! with the symmetric pressure gradient (which conserves momentum) for fluid
//! particles and one of two viscous operators ([`ViscousTerm`]).
//!
//! A run may give the particles of its open boundaries' buffers the
//! pressure term in its difference form, −(1/ρ_i) Σ_j (p_j − p_i) ∇_i W_ij V_j
//! (`Parameters::buffer_pressure_form`, [`PressureForm`]), which vanishes
//! for a uniform pressure whatever the arrangement. The symmetric form
//! pushes a particle with 2p Σ_j ∇_i W_ij V_j wherever its neighbours are
//! not evenly spread; in the fluid, shifting keeps them so and a background
//! pressure p_b is what holds the pressure positive against the tensile
//! instability, but a buffer's particles are not shifted, meet the images
//! at its far end and are deleted there one by one, and under p_b those
//! pushes fed the transverse acoustic modes of the cylinder channel.
//! Measured in that channel without its cylinder (D/Δx = 10, p_b = 4000 Pa
//! = 4ρU², plug flow at U): with the symmetric form in the buffers the first
//! two transverse modes grew from 5 Pa at t = 1.2 s to 417 and 662 Pa at
//! t = 2 s (and C_L to ±5 with the cylinder); with the difference form they
//! stay below 20 Pa; without a background pressure, with the symmetric
//! form, below 0.1 Pa up to t = 1.6 s.
//!
//! Decision: the symmetric form is the default (the paper computes its
//! buffers "in the same way as the particles at fluid zone"), and the
//! difference form a run's choice, because it fails elsewhere: under a free
//! surface, where the symmetric form counts the missing neighbours above as
//! p = 0 and the difference form as p_i, the open channel's buffers sank
//! and the run stopped at step 20 (the scene refuses the combination); with
//! an evolved, guided inflow (the pressure-driven Poiseuille channel of
//! sph-boundary/tests/integration/open_poiseuille.rs, both steps) the runs went
//! unstable within 250–1125 steps. (The symmetric form of the gauge
//! pressure p − p_b, tried for the cylinder channel, let an outflow
//! particle into the free-slip wall beside the far end at step 57 of its
//! start: it leaves a wall only the gauge pressure to push back with.)
//! Momentum is exchanged between fluid and buffer without exact balance,
//! as it is with any prescribed buffer.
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
use crate::particles::ParticleKind;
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

/// How particle i's own pressure enters its pressure term (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum PressureForm {
    /// Σ_j (p_j + p_i) ∇_i W_ij V_j: conserves momentum (the fluid, and by
    /// default the buffers).
    #[default]
    Symmetric,
    /// Σ_j (p_j − p_i) ∇_i W_ij V_j: zero for a uniform pressure (buffers
    /// under a background pressure, where a run chooses it).
    Difference,
}

impl PressureForm {
    /// The form of a particle's pressure term: symmetric for fluid, the
    /// buffers' form `buffers` for the others.
    #[inline(always)]
    pub fn of(kind: ParticleKind, buffers: PressureForm) -> PressureForm {
        match kind {
            ParticleKind::Fluid => PressureForm::Symmetric,
            _ => buffers,
        }
    }

    /// The sign of p_i in the pair term.
    #[inline(always)]
    pub fn own_sign(self) -> f64 {
        match self {
            PressureForm::Symmetric => 1.0,
            PressureForm::Difference => -1.0,
        }
    }
}

/// The two particle sums of the momentum equation for one particle i.
#[derive(Debug, Clone, Copy)]
pub struct MomentumSums<const D: usize> {
    /// Σ_j (p_j ± p_i) ∇_i W_ij V_j ([`PressureForm`]).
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

    /// Adds the pressure part of pair (i, j): `grad_v` is ∇_i W_ij V_j and
    /// `own_sign` that of p_i in the chosen form ([`PressureForm::own_sign`]).
    #[inline(always)]
    pub fn add_pressure(&mut self, own_sign: f64, p_i: f64, p_j: f64, grad_v: &Vector<D>) {
        self.pressure += grad_v * (p_j + own_sign * p_i);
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

    /// Σ_j (p_j ± p_i) ∇_i W_ij V_j at the origin of a unit lattice cut off
    /// at x > 0.5 (a particle with its right half of neighbours missing) for
    /// the pressure field `field`.
    fn truncated_pressure_sum(form: PressureForm, field: impl Fn(&Vector<2>) -> f64) -> Vector<2> {
        let kernel = ScaledKernel::<WendlandC2, 2>::new(2.0);
        let mut sums = MomentumSums::<2>::new();
        for a in -5..=0 {
            for b in -5..=5 {
                let x_j = Vector::<2>::new(a as f64, b as f64);
                let r = x_j.norm();
                if r == 0.0 || r >= kernel.radius() {
                    continue;
                }
                let grad_v = kernel.gradient(&-x_j, r);
                sums.add_pressure(form.own_sign(), field(&Vector::zeros()), field(&x_j), &grad_v);
            }
        }
        sums.pressure
    }

    #[test]
    fn the_difference_form_feels_no_uniform_pressure_on_a_truncated_support() {
        let uniform = |_: &Vector<2>| 4000.0;
        let symmetric = truncated_pressure_sum(PressureForm::Symmetric, uniform);
        let difference = truncated_pressure_sum(PressureForm::Difference, uniform);
        // The symmetric form pushes the particle towards its missing side
        // (−Σ points to +x) in proportion to the pressure itself.
        assert!(symmetric.x < -100.0, "{symmetric}");
        assert!(difference.norm() < 1e-9, "{difference}");
        // Both see a gradient: the difference form of p = x feels it (on
        // half the support, about half the exact ∇p = 1).
        let slope = truncated_pressure_sum(PressureForm::Difference, |x| x.x);
        assert!(slope.x > 0.3 && slope.x < 0.7 && slope.y.abs() < 1e-12, "{slope}");
    }

    #[test]
    fn fluid_takes_the_symmetric_form_and_buffers_the_run_s_choice() {
        let confined = PressureForm::Difference;
        assert_eq!(
            PressureForm::of(ParticleKind::Fluid, confined),
            PressureForm::Symmetric
        );
        assert_eq!(PressureForm::of(ParticleKind::Outflow, confined), confined);
        assert_eq!(PressureForm::of(ParticleKind::Inflow, confined), confined);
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
