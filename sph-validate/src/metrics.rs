//! Measures shared by the cases: profiles sampled from the particles, their
//! distance from a reference, and sums over the fluid.

use crate::run::samples;
use sph_core::prelude::*;

/// The fluid mass Σ m over fluid particles (slot order).
pub fn fluid_mass(particles: &Particles<2>) -> f64 {
    (0..particles.len())
        .filter(|&i| particles.kind[i] == ParticleKind::Fluid)
        .map(|i| particles.mass[i])
        .sum()
}

/// u along x interpolated at `points` (Shepard; NaN outside the fluid).
pub fn streamwise_velocity(sim: &Simulation<2>, points: &[Vector<2>]) -> Result<Vec<f64>, String> {
    Ok(samples(sim, points)?.iter().map(|s| s.velocity.x).collect())
}

/// The points (x, y_k) for `n` equally spaced y_k = y0 + (k + ½)(y1 − y0)/n,
/// the centres of `n` equal bins between the walls at y0 and y1.
pub fn vertical_line(x: f64, y0: f64, y1: f64, n: usize) -> Vec<Vector<2>> {
    (0..n)
        .map(|k| Vector::<2>::new(x, y0 + (k as f64 + 0.5) * (y1 - y0) / n as f64))
        .collect()
}

/// The root-mean-square difference of `values` from `reference` at the same
/// points, divided by `scale` (the reference maximum velocity): the "relative
/// L2" of the profile checks. NaN if a value is missing.
pub fn relative_l2(values: &[f64], reference: &[f64], scale: f64) -> f64 {
    assert_eq!(values.len(), reference.len(), "one reference value per sample");
    let sum: f64 = values.iter().zip(reference).map(|(v, r)| (v - r).powi(2)).sum();
    (sum / values.len() as f64).sqrt() / scale
}

/// The relative change |N/N0 − 1|.
pub fn relative_change(now: f64, start: f64) -> f64 {
    (now / start - 1.0).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vertical_line_samples_bin_centres() {
        let line = vertical_line(2.0, 0.0, 1.0, 4);
        let ys: Vec<f64> = line.iter().map(|p| p.y).collect();
        assert_eq!(ys, [0.125, 0.375, 0.625, 0.875]);
        assert!(line.iter().all(|p| p.x == 2.0));
    }

    #[test]
    fn relative_l2_is_the_rms_difference_over_the_scale() {
        assert_eq!(relative_l2(&[1.0, 3.0], &[1.0, 1.0], 2.0), 2.0f64.sqrt() / 2.0);
        assert!(relative_l2(&[f64::NAN], &[1.0], 1.0).is_nan());
    }
}
