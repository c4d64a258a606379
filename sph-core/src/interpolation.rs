//! Values of the flow at arbitrary points (probes, velocity profiles), by
//! a weighted least-squares linear fit to the particles that carry the flow
//! (fluid, buffers and their images; not walls, nor weightless images),
//! weighted by the kernel, w_j = W(x − x_j) V_j:
//!
//!   φ(x) = φ̄ − (∇φ)ᵀ x̄,  φ̄ = Σ_j w_j φ_j / Σ_j w_j,  x̄ = Σ_j w_j (x_j − x) / Σ_j w_j,
//!
//! with ∇φ = C⁻¹ Σ_j w_j (x_j − x − x̄)(φ_j − φ̄) / Σ_j w_j and C the
//! neighbours' weighted covariance Σ_j w_j (x_j − x − x̄)(x_j − x − x̄)ᵀ / Σ_j w_j.
//!
//! Decision: the fit, not the Shepard average φ̄ alone. φ̄ is the field at
//! the neighbours' weighted centroid x + x̄, not at x: where the support is
//! cut by a wall or the free surface, or the particles are disordered, x̄ is
//! a fraction of Δx and φ̄ is off by ∇φ·x̄. That is large where the field is
//! steep and small: in the open channel (32 across, Wendland C2 at
//! h = 2Δx), at the MSEP's lowest point, y = H/16 above the no-slip bed,
//! the Shepard average of the exact Poiseuille velocities read 2.1 % high
//! on a lattice and up to 5.9 % off with the particles displaced by up to
//! 0.2Δx (200 random sets); the fit reads it 0.78 % low on the lattice (the
//! profile's curvature, which a linear fit does not see) and within 0.13 %
//! of that among the displaced particles (the tests below).
//!
//! The fit is exact for linear fields wherever the neighbours span every
//! direction; where they do not (fewer than D + 1, or in a line:
//! det(C/h²) ≤ [`MIN_SPREAD`]), the point gets φ̄. A point with no such
//! neighbour gets NaN, so that a probe outside the fluid is visible as such.

use crate::kernel::{CubicSpline, Kernel, KernelChoice, QuinticSpline, ScaledKernel, WendlandC2};
use crate::math::{inverse, Matrix, Vector};
use crate::neighbours::{GridError, NeighbourList, Periodicity};
use crate::particles::Particles;

/// The velocity and pressure interpolated at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<const D: usize> {
    /// Velocity (m/s).
    pub velocity: Vector<D>,
    /// Pressure (Pa).
    pub pressure: f64,
}

/// Interpolates the velocity and pressure at `points` with the kernel
/// `kernel` of smoothing length `h`.
pub fn interpolate<const D: usize>(
    particles: &Particles<D>,
    points: &[Vector<D>],
    kernel: KernelChoice,
    h: f64,
    periodicity: &Periodicity<D>,
) -> Result<Vec<Sample<D>>, GridError> {
    match kernel {
        KernelChoice::WendlandC2 => interpolate_with(
            particles,
            points,
            &ScaledKernel::<WendlandC2, D>::new(h),
            periodicity,
        ),
        KernelChoice::QuinticSpline => interpolate_with(
            particles,
            points,
            &ScaledKernel::<QuinticSpline, D>::new(h),
            periodicity,
        ),
        KernelChoice::CubicSpline => interpolate_with(
            particles,
            points,
            &ScaledKernel::<CubicSpline, D>::new(h),
            periodicity,
        ),
    }
}

/// The smallest det(C/h²) of a point's neighbours for which the linear fit
/// is used (module doc): on a full support C/h² → (5/18) I in 2D for Wendland
/// C2 (its second moment ∫ x² W dA = 5h²/18), det 0.077, so 10⁻⁶ only turns
/// away neighbours that all but lie on a line.
pub const MIN_SPREAD: f64 = 1e-6;

fn interpolate_with<K: Kernel, const D: usize>(
    particles: &Particles<D>,
    points: &[Vector<D>],
    kernel: &ScaledKernel<K, D>,
    periodicity: &Periodicity<D>,
) -> Result<Vec<Sample<D>>, GridError> {
    let n = particles.len();
    let mut positions = particles.position.clone();
    positions.extend_from_slice(points);
    let neighbours = NeighbourList::for_positions(&positions, kernel, periodicity)?;
    let h = kernel.smoothing_length();
    // One buffer of carriers for every point.
    let mut carriers: Vec<(f64, Vector<D>, usize)> = Vec::new();
    let samples = (0..points.len())
        .map(|k| {
            // x_j − x = −r_ij of the pair seen from the point.
            carriers.clear();
            carriers.extend(neighbours.of(n + k).iter().filter_map(|pair| {
                let j = pair.j as usize;
                let carries = j < n && particles.kind[j].carries_flow() && particles.mass[j] > 0.0;
                carries.then(|| (pair.w * particles.mass[j] / particles.density[j], -pair.r_ij, j))
            }));
            linear_fit(particles, &carriers, h)
        })
        .collect();
    Ok(samples)
}

/// The fit of the module doc to the `carriers` (w_j, x_j − x, j) of one
/// point; NaN without any.
fn linear_fit<const D: usize>(
    particles: &Particles<D>,
    carriers: &[(f64, Vector<D>, usize)],
    h: f64,
) -> Sample<D> {
    let (mut weight, mut centroid, mut velocity, mut pressure) =
        (0.0, Vector::<D>::zeros(), Vector::<D>::zeros(), 0.0);
    for (w, d, j) in carriers {
        weight += w;
        centroid += d * *w;
        velocity += particles.velocity[*j] * *w;
        pressure += w * particles.pressure[*j];
    }
    if weight <= 0.0 {
        return Sample {
            velocity: Vector::repeat(f64::NAN),
            pressure: f64::NAN,
        };
    }
    let (centroid, velocity, pressure) = (centroid / weight, velocity / weight, pressure / weight);
    // Second moments about the centroid, in units of h.
    let (mut spread, mut u_moment, mut p_moment) =
        (Matrix::<D>::zeros(), Matrix::<D>::zeros(), Vector::<D>::zeros());
    for (w, d, j) in carriers {
        let offset = (d - centroid) / h;
        spread += offset * offset.transpose() * *w;
        u_moment += offset * (particles.velocity[*j] - velocity).transpose() * *w;
        p_moment += offset * ((particles.pressure[*j] - pressure) * *w);
    }
    let spread = spread / weight;
    let Some(inv) = inverse(&spread, MIN_SPREAD) else {
        return Sample { velocity, pressure };
    };
    // ∇φ·x̄ with both in units of h.
    let at_centroid = centroid / h;
    let u_gradient = inv * (u_moment / weight);
    let p_gradient = inv * (p_moment / weight);
    Sample {
        velocity: velocity - u_gradient.transpose() * at_centroid,
        pressure: pressure - p_gradient.dot(&at_centroid),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Particle, ParticleKind};
    use crate::random::SplitMix64;

    /// A lattice of spacing `dx` over [0, 2] × [0, 1] (walls below y = 0,
    /// three rows), its fluid particles displaced by up to `disorder` Δx
    /// along each axis, carrying the fields `u(x)` and `p(x)`.
    fn lattice(
        dx: f64,
        disorder: f64,
        seed: u64,
        u: impl Fn(&Vector<2>) -> Vector<2>,
        p: impl Fn(&Vector<2>) -> f64,
    ) -> Particles<2> {
        let mut random = SplitMix64::new(seed);
        let mut particles = Particles::new();
        let (nx, ny) = ((2.0 / dx) as i32, (1.0 / dx) as i32);
        for a in 0..nx {
            for b in -3..ny {
                let mut x = Vector::<2>::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx);
                let kind = if b < 0 {
                    ParticleKind::Wall
                } else {
                    x += Vector::<2>::new(random.uniform() - 0.5, random.uniform() - 0.5)
                        * (2.0 * disorder * dx);
                    ParticleKind::Fluid
                };
                particles.push(Particle {
                    position: x,
                    velocity: u(&x),
                    density: 1000.0,
                    pressure: p(&x),
                    mass: 1000.0 * dx * dx,
                    kind,
                    group: 0,
                });
            }
        }
        particles
    }

    fn linear_u(x: &Vector<2>) -> Vector<2> {
        Vector::<2>::new(1.0 + 2.0 * x.x - 0.5 * x.y, -0.5 + x.y)
    }

    fn linear_p(x: &Vector<2>) -> f64 {
        100.0 * x.y - 20.0 * x.x
    }

    fn sample(p: &Particles<2>, points: &[Vector<2>], h: f64) -> Vec<Sample<2>> {
        interpolate(p, points, KernelChoice::WendlandC2, h, &Periodicity::none()).unwrap()
    }

    #[test]
    fn linear_fields_are_read_exactly_anywhere_next_to_walls_and_among_disordered_particles() {
        // The walls carry the same linear fields continued below y = 0:
        // were they read, the fit would still be exact, so they are given
        // other values to show that they are skipped.
        let dx = 0.05;
        for (disorder, seed) in [(0.0, 0), (0.25, 1), (0.25, 2)] {
            let mut p = lattice(dx, disorder, seed, linear_u, linear_p);
            for i in 0..p.len() {
                if p.kind[i] == ParticleKind::Wall {
                    p.velocity[i] = Vector::<2>::zeros();
                    p.pressure[i] = -1.0e3;
                }
            }
            let points = [
                Vector::<2>::new(1.0, 0.5),
                Vector::<2>::new(0.73, 0.41),
                Vector::<2>::new(1.31, 0.01),
                Vector::<2>::new(0.52, 0.99),
            ];
            for (x, s) in points.iter().zip(sample(&p, &points, 2.0 * dx)) {
                let (u, pressure) = (linear_u(x), linear_p(x));
                assert!((s.velocity - u).norm() < 1e-12, "{s:?} against {u} at {x:?}");
                assert!(
                    (s.pressure - pressure).abs() < 1e-9,
                    "{s:?} against {pressure} at {x:?}"
                );
            }
        }
    }

    /// Relative error of u_x at y = 2Δx above the wall for the Poiseuille
    /// profile u_x = 2y − y² (the open channel's lowest MSEP point, Wendland
    /// C2 at h = 2Δx, 32 across).
    fn poiseuille_error_near_the_wall(disorder: f64, seed: u64) -> f64 {
        let dx = 1.0 / 32.0;
        let u = |x: &Vector<2>| Vector::<2>::new(2.0 * x.y - x.y * x.y, 0.0);
        let p = lattice(dx, disorder, seed, u, |_| 0.0);
        let point = Vector::<2>::new(1.0, 2.0 * dx);
        let s = sample(&p, &[point], 2.0 * dx)[0];
        (s.velocity.x - u(&point).x) / u(&point).x
    }

    #[test]
    fn a_steep_small_velocity_next_to_a_wall_is_read_to_its_curvature_only() {
        // The Shepard average read this point 2.1 % high on the lattice and
        // up to 5.9 % off among particles displaced by up to 0.2Δx (module
        // doc); the fit is off only by the profile's curvature, −0.78 %.
        let on_lattice = poiseuille_error_near_the_wall(0.0, 0);
        assert!((on_lattice + 0.0078).abs() < 0.0002, "{on_lattice}");
        for seed in 0..20 {
            let disordered = poiseuille_error_near_the_wall(0.2, seed);
            assert!(
                (disordered - on_lattice).abs() < 0.002,
                "{disordered} (seed {seed})"
            );
        }
    }

    #[test]
    fn neighbours_in_a_line_give_their_weighted_mean() {
        let mut p = Particles::new();
        for (x, u) in [(-0.05, 1.0), (0.05, 3.0)] {
            p.push(Particle {
                position: Vector::<2>::new(x, 0.0),
                velocity: Vector::<2>::new(u, 0.0),
                density: 1000.0,
                pressure: 10.0 * u,
                mass: 1.0,
                kind: ParticleKind::Fluid,
                group: 0,
            });
        }
        let s = sample(&p, &[Vector::<2>::new(0.0, 0.0)], 0.1)[0];
        assert!(
            (s.velocity.x - 2.0).abs() < 1e-12 && (s.pressure - 20.0).abs() < 1e-12,
            "{s:?}"
        );
    }

    #[test]
    fn a_point_outside_the_fluid_reads_nan() {
        let p = lattice(0.1, 0.0, 0, linear_u, linear_p);
        let s = sample(&p, &[Vector::<2>::new(10.0, 10.0)], 0.2);
        assert!(s[0].pressure.is_nan() && s[0].velocity.x.is_nan());
    }
}
