//! Cartesian lattices of particle positions.

use nalgebra::SVector;

/// The cell-centred lattice of spacing `spacing` filling the box
/// [lower, upper): points lower + (k + ½)Δx, with as many points per axis as
/// whole spacings fit (the box edge is rounded to the nearest multiple of Δx,
/// so that a periodic box of side n Δx gets exactly n points per axis).
///
/// Axis 0 varies fastest.
pub fn cartesian_lattice<const D: usize>(
    lower: SVector<f64, D>,
    upper: SVector<f64, D>,
    spacing: f64,
) -> Vec<SVector<f64, D>> {
    assert!(spacing > 0.0, "lattice spacing must be positive, got {spacing}");
    let counts: [usize; D] =
        std::array::from_fn(|d| ((upper[d] - lower[d]) / spacing).round().max(0.0) as usize);
    let total: usize = counts.iter().product();
    (0..total)
        .map(|flat| {
            let mut rest = flat;
            SVector::<f64, D>::from_fn(|d, _| {
                let k = rest % counts[d];
                rest /= counts[d];
                lower[d] + (k as f64 + 0.5) * spacing
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_fills_the_box_with_one_point_per_cell() {
        let pts = cartesian_lattice(SVector::<f64, 2>::zeros(), SVector::<f64, 2>::new(1.0, 0.5), 0.1);
        assert_eq!(pts.len(), 50);
        assert!((pts[0] - SVector::<f64, 2>::new(0.05, 0.05)).norm() < 1e-15);
        assert!((pts[49] - SVector::<f64, 2>::new(0.95, 0.45)).norm() < 1e-12);
        let pts3 = cartesian_lattice(SVector::<f64, 3>::zeros(), SVector::<f64, 3>::repeat(1.0), 0.25);
        assert_eq!(pts3.len(), 64);
    }
}
