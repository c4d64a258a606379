//! Values of the flow at arbitrary points (probes, velocity profiles), by
//! Shepard-normalized SPH interpolation over the particles that carry the
//! flow (fluid, buffers and their images; not walls, nor weightless images):
//!
//!   φ(x) = Σ_j φ_j W(x − x_j) V_j / Σ_j W(x − x_j) V_j.
//!
//! The normalization makes a uniform field exact (a linear one to second
//! order in Δx) and keeps a point near a wall or the free surface from
//! reading low. A point with no such
//! neighbour gets NaN, so that a probe outside the fluid is visible as such.

use crate::kernel::{CubicSpline, Kernel, KernelChoice, QuinticSpline, ScaledKernel, WendlandC2};
use crate::math::Vector;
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
    let samples = (0..points.len())
        .map(|k| {
            let (mut weight, mut velocity, mut pressure) = (0.0, Vector::<D>::zeros(), 0.0);
            for pair in neighbours.of(n + k) {
                let j = pair.j as usize;
                if j >= n || !particles.kind[j].carries_flow() || particles.mass[j] == 0.0 {
                    continue;
                }
                let w = pair.w * particles.mass[j] / particles.density[j];
                weight += w;
                velocity += particles.velocity[j] * w;
                pressure += particles.pressure[j] * w;
            }
            if weight > 0.0 {
                Sample {
                    velocity: velocity / weight,
                    pressure: pressure / weight,
                }
            } else {
                Sample {
                    velocity: Vector::repeat(f64::NAN),
                    pressure: f64::NAN,
                }
            }
        })
        .collect();
    Ok(samples)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Particle, ParticleKind};

    /// A lattice whose velocity is linear in x and pressure linear in y,
    /// and a wall row below it.
    fn lattice() -> Particles<2> {
        let dx = 0.1;
        let mut p = Particles::new();
        for a in 0..20 {
            for b in -2..20 {
                let x = Vector::<2>::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx);
                p.push(Particle {
                    position: x,
                    velocity: Vector::<2>::new(1.0 + 2.0 * x.x, -0.5),
                    density: 1000.0,
                    pressure: 100.0 * x.y,
                    mass: 1000.0 * dx * dx,
                    kind: if b < 0 {
                        ParticleKind::Wall
                    } else {
                        ParticleKind::Fluid
                    },
                    group: 0,
                });
            }
        }
        p
    }

    fn sample(p: &Particles<2>, points: &[Vector<2>]) -> Vec<Sample<2>> {
        interpolate(p, points, KernelChoice::WendlandC2, 0.2, &Periodicity::none()).unwrap()
    }

    #[test]
    fn interpolation_reads_uniform_fields_exactly_linear_ones_to_second_order_and_skips_walls() {
        let p = lattice();
        let points = [Vector::<2>::new(1.0, 1.0), Vector::<2>::new(0.73, 0.41)];
        let s = sample(&p, &points);
        // Uniform fields are exact anywhere; linear ones at a point of
        // lattice symmetry, and to second order elsewhere.
        let tolerance = [1e-12, 1e-4];
        for ((x, v), tol) in points.iter().zip(&s).zip(tolerance) {
            assert!((v.velocity.y + 0.5).abs() < 1e-12, "{v:?} at {x:?}");
            assert!(
                (v.velocity.x - (1.0 + 2.0 * x.x)).abs() < tol * 3.0,
                "{v:?} at {x:?}"
            );
            assert!((v.pressure - 100.0 * x.y).abs() < tol * 100.0, "{v:?} at {x:?}");
        }
        // Next to the wall rows the wall particles (pressure ≤ 0 here) are not read.
        let near_wall = sample(&p, &[Vector::<2>::new(1.0, 0.01)])[0];
        assert!(near_wall.pressure > 0.0, "{near_wall:?}");
    }

    #[test]
    fn a_point_outside_the_fluid_reads_nan() {
        let p = lattice();
        let s = sample(&p, &[Vector::<2>::new(10.0, 10.0)]);
        assert!(s[0].pressure.is_nan() && s[0].velocity.x.is_nan());
    }
}
