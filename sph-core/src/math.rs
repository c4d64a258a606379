//! Dimension-generic small linear algebra.
//!
//! Every quantity in the solver is written once for a const dimension `D`
//! (2 for the paper's cases, 3 for the smoke tests) with nalgebra's fixed-size
//! vectors and matrices. nalgebra's generic inverse and eigen-decomposition need
//! type-level dimension bounds that do not hold for an arbitrary `const D`, so
//! the few closed forms the method needs (determinant, inverse, the smallest
//! eigenvalue of a symmetric matrix) are written here for `D ≤ 3`.

use nalgebra::{SMatrix, SVector};

/// A position, velocity or gradient in `D` dimensions.
pub type Vector<const D: usize> = SVector<f64, D>;

/// A `D × D` tensor: the renormalization matrix, a velocity gradient.
pub type Matrix<const D: usize> = SMatrix<f64, D, D>;

/// The determinant of a `D × D` matrix, `D ∈ {1, 2, 3}`.
///
/// # Panics
/// For `D > 3`, which the solver never builds.
#[inline]
pub fn determinant<const D: usize>(m: &Matrix<D>) -> f64 {
    match D {
        1 => m[(0, 0)],
        2 => m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)],
        3 => {
            m[(0, 0)] * (m[(1, 1)] * m[(2, 2)] - m[(1, 2)] * m[(2, 1)])
                - m[(0, 1)] * (m[(1, 0)] * m[(2, 2)] - m[(1, 2)] * m[(2, 0)])
                + m[(0, 2)] * (m[(1, 0)] * m[(2, 1)] - m[(1, 1)] * m[(2, 0)])
        }
        _ => panic!("dimension {D} is not supported (1, 2 or 3)"),
    }
}

/// The inverse of a `D × D` matrix by the adjugate, or `None` when
/// `|det| ≤ min_determinant`.
#[inline]
pub fn inverse<const D: usize>(m: &Matrix<D>, min_determinant: f64) -> Option<Matrix<D>> {
    let det = determinant(m);
    if det.abs() <= min_determinant || !det.is_finite() {
        return None;
    }
    let mut inv = Matrix::<D>::zeros();
    match D {
        1 => inv[(0, 0)] = 1.0 / det,
        2 => {
            inv[(0, 0)] = m[(1, 1)] / det;
            inv[(0, 1)] = -m[(0, 1)] / det;
            inv[(1, 0)] = -m[(1, 0)] / det;
            inv[(1, 1)] = m[(0, 0)] / det;
        }
        3 => {
            for r in 0..3 {
                for c in 0..3 {
                    // Cofactor of (c, r): the adjugate is the transposed cofactor matrix.
                    let (r1, r2) = ((c + 1) % 3, (c + 2) % 3);
                    let (c1, c2) = ((r + 1) % 3, (r + 2) % 3);
                    inv[(r, c)] = (m[(r1, c1)] * m[(r2, c2)] - m[(r1, c2)] * m[(r2, c1)]) / det;
                }
            }
        }
        _ => panic!("dimension {D} is not supported (1, 2 or 3)"),
    }
    Some(inv)
}

/// The smallest eigenvalue of the symmetric part `(M + Mᵀ)/2` of `m`.
///
/// Used for the free-surface indicator λ of Marrone et al. (2010): the
/// renormalization sum is symmetric in the continuum limit, and its symmetric
/// part has real eigenvalues even where particle disorder breaks the symmetry.
#[inline]
pub fn smallest_symmetric_eigenvalue<const D: usize>(m: &Matrix<D>) -> f64 {
    let s = (m + m.transpose()) * 0.5;
    match D {
        1 => s[(0, 0)],
        2 => {
            let mean = 0.5 * (s[(0, 0)] + s[(1, 1)]);
            let half_diff = 0.5 * (s[(0, 0)] - s[(1, 1)]);
            mean - (half_diff * half_diff + s[(0, 1)] * s[(0, 1)]).sqrt()
        }
        3 => smallest_eigenvalue_sym3(&s),
        _ => panic!("dimension {D} is not supported (1, 2 or 3)"),
    }
}

/// Smith's (1961) trigonometric closed form for a symmetric 3 × 3 matrix.
fn smallest_eigenvalue_sym3<const D: usize>(s: &Matrix<D>) -> f64 {
    let p1 = s[(0, 1)].powi(2) + s[(0, 2)].powi(2) + s[(1, 2)].powi(2);
    let q = (s[(0, 0)] + s[(1, 1)] + s[(2, 2)]) / 3.0;
    if p1 == 0.0 {
        return s[(0, 0)].min(s[(1, 1)]).min(s[(2, 2)]);
    }
    let p2 = (s[(0, 0)] - q).powi(2) + (s[(1, 1)] - q).powi(2) + (s[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let mut b = *s;
    for k in 0..3 {
        b[(k, k)] -= q;
    }
    let r = (determinant(&(b / p)) / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn inverse_times_matrix_is_identity_in_2d_and_3d() {
        let m2 = Matrix::<2>::new(2.0, 0.3, -0.4, 1.5);
        let i2 = inverse(&m2, 0.0).unwrap() * m2;
        assert_relative_eq!(i2, Matrix::<2>::identity(), epsilon = 1e-14);
        let m3 = Matrix::<3>::new(2.0, 0.3, -0.4, 0.1, 1.5, 0.2, -0.3, 0.7, 1.1);
        let i3 = inverse(&m3, 0.0).unwrap() * m3;
        assert_relative_eq!(i3, Matrix::<3>::identity(), epsilon = 1e-14);
    }

    #[test]
    fn near_singular_matrix_has_no_inverse() {
        let m = Matrix::<2>::new(1.0, 2.0, 0.5, 1.0 + 1e-9);
        assert!(inverse(&m, 1e-6).is_none());
    }

    #[test]
    fn smallest_eigenvalue_matches_diagonal_and_rotated_forms() {
        let d = Matrix::<3>::from_diagonal(&Vector::<3>::new(0.9, 0.2, 1.3));
        assert_relative_eq!(smallest_symmetric_eigenvalue(&d), 0.2, epsilon = 1e-14);
        // R diag(0.3, 1.1) Rᵀ for a rotation of 0.7 rad.
        let (c, s) = (0.7f64.cos(), 0.7f64.sin());
        let r = Matrix::<2>::new(c, -s, s, c);
        let m = r * Matrix::<2>::from_diagonal(&Vector::<2>::new(0.3, 1.1)) * r.transpose();
        assert_relative_eq!(smallest_symmetric_eigenvalue(&m), 0.3, epsilon = 1e-14);
        let m3 = Matrix::<3>::new(2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0);
        assert_relative_eq!(
            smallest_symmetric_eigenvalue(&m3),
            2.0 - 2f64.sqrt(),
            epsilon = 1e-12
        );
    }
}
