//! Free-surface detection (Marrone et al. 2010), used by δ⁺-SPH to restrict
//! shifting to the tangent of the surface (Sun et al. 2017).
//!
//! A particle with λ_i ≤ 0.2 is on the surface, one with λ_i > 0.75 inside;
//! in between, the scan-region test decides: the "umbrella" made of the cone
//! of half-angle π/4 around the outward normal n_i and the disc of radius h
//! centred at T = r_i + h n_i must be free of neighbours. A particle that is
//! not on the surface but has a surface particle among its neighbours is near
//! the surface: its shift is tangential too.

use crate::math::Vector;
use crate::neighbours::NeighbourList;
use crate::params::FreeSurfaceParameters;
use crate::particles::Particles;
use crate::renormalisation::Renormalised;
use rayon::prelude::*;

/// Where a particle stands with respect to a free surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SurfaceClass {
    /// In the bulk: shifted in every direction.
    #[default]
    Interior,
    /// Within the kernel support of a surface particle: shifted tangentially.
    NearSurface,
    /// On the free surface: shifted tangentially.
    Surface,
}

impl SurfaceClass {
    /// Whether shifting is restricted to the tangent plane.
    #[inline]
    pub fn shifts_tangentially(self) -> bool {
        !matches!(self, SurfaceClass::Interior)
    }
}

/// Classifies every particle; walls are always [`SurfaceClass::Interior`].
pub fn classify_free_surface<const D: usize>(
    particles: &Particles<D>,
    neighbours: &NeighbourList<D>,
    renormalised: &[Renormalised<D>],
    thresholds: FreeSurfaceParameters,
    smoothing_length: f64,
    out: &mut Vec<SurfaceClass>,
) {
    let kind = &particles.kind;
    out.clear();
    out.resize(particles.len(), SurfaceClass::Interior);
    out.par_iter_mut().enumerate().for_each(|(i, c)| {
        if !kind[i].is_integrated() {
            return;
        }
        let r = &renormalised[i];
        let on_surface = if r.surface_indicator <= thresholds.surface_threshold {
            true
        } else if r.surface_indicator <= thresholds.scan_threshold {
            scan_region_is_empty(neighbours, i, &r.normal, smoothing_length)
        } else {
            false
        };
        if on_surface {
            *c = SurfaceClass::Surface;
        }
    });
    let surface: Vec<bool> = out.iter().map(|c| *c == SurfaceClass::Surface).collect();
    out.par_iter_mut().enumerate().for_each(|(i, c)| {
        if *c == SurfaceClass::Interior
            && kind[i].is_integrated()
            && neighbours.of(i).iter().any(|p| surface[p.j as usize])
        {
            *c = SurfaceClass::NearSurface;
        }
    });
}

/// The scan-region test of Marrone et al. (2010), Fig. 4 there.
fn scan_region_is_empty<const D: usize>(
    neighbours: &NeighbourList<D>,
    i: usize,
    normal: &Vector<D>,
    h: f64,
) -> bool {
    if normal.norm_squared() == 0.0 {
        return true;
    }
    let sqrt2_h = std::f64::consts::SQRT_2 * h;
    neighbours.of(i).iter().all(|p| {
        let r_ji = -p.r_ij;
        // r_j − T with T = r_i + h n.
        let r_jt = r_ji - normal * h;
        let occupied = if p.distance() >= sqrt2_h {
            r_jt.norm() < h
        } else {
            let along = normal.dot(&r_jt);
            let across = (r_jt - normal * along).norm();
            along.abs() + across < h
        };
        !occupied
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{ScaledKernel, WendlandC2};
    use crate::neighbours::Periodicity;
    use crate::particles::{Particle, ParticleKind};
    use crate::renormalisation::renormalise;

    #[test]
    fn top_rows_of_a_periodic_layer_are_surface_and_near_surface() {
        // A layer periodic in x, free on top and bottom: 40 × 20 particles.
        let (nx, ny, dx) = (40usize, 20usize, 0.025);
        let mut p = Particles::<2>::new();
        for a in 0..nx {
            for b in 0..ny {
                p.push(Particle {
                    position: Vector::<2>::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx),
                    velocity: Vector::zeros(),
                    density: 1000.0,
                    pressure: 0.0,
                    mass: 1000.0 * dx * dx,
                    kind: ParticleKind::Fluid,
                    group: 0,
                });
            }
        }
        let h = 2.0 * dx;
        let kernel = ScaledKernel::<WendlandC2, 2>::new(h);
        let mut period = Periodicity::all(Vector::<2>::zeros(), Vector::<2>::new(nx as f64 * dx, 10.0));
        period.periodic = [true, false];
        let list = NeighbourList::for_positions(&p.position, &kernel, &period).unwrap();
        let mut ren = Vec::new();
        renormalise(&p, &p.volumes(), &list, 0.1, &mut ren);
        let mut class = Vec::new();
        classify_free_surface(&p, &list, &ren, FreeSurfaceParameters::default(), h, &mut class);
        for i in 0..p.len() {
            let row = (p.position[i].y / dx).floor() as usize;
            let expected = match row.min(ny - 1 - row) {
                0 => SurfaceClass::Surface,
                1..=3 => SurfaceClass::NearSurface,
                _ => SurfaceClass::Interior,
            };
            assert_eq!(class[i], expected, "row {row}");
            if row == ny - 1 {
                assert!((ren[i].normal - Vector::<2>::new(0.0, 1.0)).norm() < 1e-9);
            }
        }
    }
}
