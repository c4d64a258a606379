//! The renormalization matrix L_i and the renormalized density gradient
//! (Randles & Libersky 1996; δ-SPH: Antuono et al. 2010), and the free-surface
//! indicator λ_i with its normal (Marrone et al. 2010).
//!
//! With M_i = Σ_j ∇_i W_ij ⊗ r_ji V_j (r_ji = r_j − r_i, V_j = m_j/ρ_j), the
//! renormalized gradient of a field φ,
//!   ⟨∇φ⟩ᴸ_i = L_i Σ_j (φ_j − φ_i) ∇_i W_ij V_j,  L_i = M_i⁻¹,
//! is exact for linear φ on any particle arrangement. (The brief writes
//! L_i = [Σ r_ji ⊗ ∇W V_j]⁻¹; that is the transpose of M_i under the
//! convention (a ⊗ b)_mn = a_m b_n, and only M_i⁻¹ as defined here makes the
//! gradient exact — see the test.)

use crate::math::{inverse, smallest_symmetric_eigenvalue, Matrix, Vector};
use crate::neighbours::{Pair, PairSource};
use crate::particles::Particles;

/// What the renormalization pass yields for one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Renormalised<const D: usize> {
    /// L_i, or the identity where M_i is near-singular.
    pub matrix: Matrix<D>,
    /// Whether M_i was too close to singular and L_i fell back to the identity.
    pub fell_back: bool,
    /// ⟨∇ρ⟩ᴸ_i.
    pub density_gradient: Vector<D>,
    /// λ_i: smallest eigenvalue of the symmetric part of M_i (≈ 1 in the bulk,
    /// ≈ 0.5 on a flat free surface, ≈ 0 for an isolated particle).
    pub surface_indicator: f64,
    /// Unit outward normal −L_i Σ_j ∇_i W_ij V_j, normalized (zero where that sum vanishes).
    pub normal: Vector<D>,
}

impl<const D: usize> Default for Renormalised<D> {
    fn default() -> Self {
        Self {
            matrix: Matrix::identity(),
            fell_back: false,
            density_gradient: Vector::zeros(),
            surface_indicator: 1.0,
            normal: Vector::zeros(),
        }
    }
}

/// Computes [`Renormalised`] for every integrated particle (walls keep the
/// default), its pairs from a stored list or formed on the fly
/// ([`PairSource`]: the same values bit for bit).
///
/// Returns the number of particles whose L_i fell back to the identity.
pub fn renormalise<const D: usize>(
    particles: &Particles<D>,
    volume: &[f64],
    mut pairs: impl PairSource<D>,
    min_determinant: f64,
    out: &mut Vec<Renormalised<D>>,
) -> usize {
    out.clear();
    out.resize(particles.len(), Renormalised::default());
    let kind = &particles.kind;
    pairs.for_each(
        &particles.position,
        out,
        |i| kind[i].is_integrated(),
        |i, pairs, o| *o = renormalised(particles, volume, i, pairs, min_determinant),
    );
    out.iter().filter(|o| o.fell_back).count()
}

/// [`Renormalised`] of particle i from its `pairs`.
#[inline(always)]
fn renormalised<const D: usize>(
    particles: &Particles<D>,
    volume: &[f64],
    i: usize,
    pairs: &[Pair<D>],
    min_determinant: f64,
) -> Renormalised<D> {
    let density = &particles.density;
    let mut m = Matrix::<D>::zeros();
    let mut raw_density_gradient = Vector::<D>::zeros();
    let mut kernel_gradient_sum = Vector::<D>::zeros();
    for p in pairs {
        let j = p.j as usize;
        let g = p.grad_w() * volume[j];
        // r_ji = −r_ij.
        m -= g * p.r_ij.transpose();
        raw_density_gradient += g * (density[j] - density[i]);
        kernel_gradient_sum += g;
    }
    let l = inverse(&m, min_determinant);
    let matrix = l.unwrap_or_else(Matrix::identity);
    let outward = -(matrix * kernel_gradient_sum);
    let norm = outward.norm();
    Renormalised {
        matrix,
        fell_back: l.is_none(),
        density_gradient: matrix * raw_density_gradient,
        surface_indicator: smallest_symmetric_eigenvalue(&m),
        normal: if norm > 0.0 {
            outward / norm
        } else {
            Vector::zeros()
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{ScaledKernel, WendlandC2};
    use crate::neighbours::{NeighbourList, Periodicity};
    use crate::particles::{Particle, ParticleKind};
    use crate::random::SplitMix64;

    /// A lattice perturbed by up to 30 % of Δx, with densities varying by 2 %.
    fn disordered(n: usize, seed: u64) -> Particles<2> {
        let mut rng = SplitMix64::new(seed);
        let dx = 1.0 / n as f64;
        let mut p = Particles::new();
        for a in 0..n {
            for b in 0..n {
                let jitter = Vector::<2>::new(rng.uniform() - 0.5, rng.uniform() - 0.5) * 0.6 * dx;
                p.push(Particle {
                    position: Vector::<2>::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx) + jitter,
                    velocity: Vector::zeros(),
                    density: 1000.0 * (1.0 + 0.02 * (rng.uniform() - 0.5)),
                    pressure: 0.0,
                    mass: 1000.0 * dx * dx,
                    kind: ParticleKind::Fluid,
                    group: 0,
                });
            }
        }
        p
    }

    #[test]
    fn renormalised_gradient_is_exact_for_linear_fields_on_disordered_particles() {
        let mut p = disordered(30, 11);
        // ρ = a + g·x: the gradient pass must return g everywhere, even where
        // the support is truncated at the edges of the block.
        let g = Vector::<2>::new(3.0, -7.5);
        for i in 0..p.len() {
            p.density[i] = 1000.0 + g.dot(&p.position[i]);
        }
        let kernel = ScaledKernel::<WendlandC2, 2>::new(2.0 / 30.0);
        let list = NeighbourList::for_positions(&p.position, &kernel, &Periodicity::none()).unwrap();
        let mut out = Vec::new();
        let fallbacks = renormalise(&p, &p.volumes(), &list, 1e-6, &mut out);
        assert_eq!(fallbacks, 0);
        for (i, o) in out.iter().enumerate() {
            let err = (o.density_gradient - g).norm() / g.norm();
            assert!(err < 1e-10, "particle {i}: relative gradient error {err:e}");
        }
    }

    #[test]
    fn surface_indicator_separates_bulk_from_edges() {
        let p = disordered(30, 12);
        let kernel = ScaledKernel::<WendlandC2, 2>::new(2.0 / 30.0);
        let list = NeighbourList::for_positions(&p.position, &kernel, &Periodicity::none()).unwrap();
        let mut out = Vec::new();
        renormalise(&p, &p.volumes(), &list, 0.1, &mut out);
        for (i, o) in out.iter().enumerate() {
            let x = p.position[i];
            let edge_distance = x.x.min(x.y).min(1.0 - x.x).min(1.0 - x.y);
            if edge_distance > kernel.radius() + 0.02 {
                assert!(
                    o.surface_indicator > 0.75,
                    "bulk particle {i}: λ = {}",
                    o.surface_indicator
                );
            }
            if edge_distance < 0.02 {
                assert!(
                    o.surface_indicator < 0.75,
                    "edge particle {i}: λ = {}",
                    o.surface_indicator
                );
                // The normal points out of the block.
                let centre = Vector::<2>::new(0.5, 0.5);
                assert!(
                    o.normal.dot(&(x - centre)) > 0.0,
                    "edge particle {i}: normal {}",
                    o.normal
                );
            }
        }
    }
}
