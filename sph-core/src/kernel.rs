//! Smoothing kernels W(r, h) behind one trait.
//!
//! A kernel is a dimensionless shape f(q), q = r/h, with compact support
//! q < κ, and W(r, h) = σ_D f(q) / h^D with σ_D chosen so that ∫W dV = 1.
//! The paper says only "Quintic"; both quintic readings are offered: the
//! Wendland C2 ("quintic Wendland", the kernel of δ⁺-SPH, Sun et al. 2017) and
//! the quintic B-spline (Morris et al. 1997), plus the cubic B-spline
//! (Monaghan & Lattanzio 1985) for comparison.
//!
//! The hot loops are generic over [`Kernel`], so that the kernel is chosen once
//! per rate evaluation ([`KernelChoice`]) and inlined in the pair arithmetic.

use crate::math::Vector;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A smoothing-kernel shape f(q) with support q < [`Kernel::SUPPORT`].
pub trait Kernel: Copy + Send + Sync + 'static {
    /// κ: the support radius in units of h (R = κh).
    const SUPPORT: f64;
    /// f(q) for q ≥ 0; zero for q ≥ κ.
    fn shape(q: f64) -> f64;
    /// df/dq for q ≥ 0; zero for q ≥ κ.
    fn shape_derivative(q: f64) -> f64;
    /// σ_D such that σ_D ∫ f(|x|) dx = 1 in `dim` dimensions (2 or 3).
    fn normalisation(dim: usize) -> f64;
    /// (df/dq)/q for q > 0, which gives ∇W without a division where a kernel
    /// has a closed form for it.
    #[inline(always)]
    fn shape_derivative_over_q(q: f64) -> f64 {
        Self::shape_derivative(q) / q
    }
    /// f(q) and (df/dq)/q together, for q > 0: the pair list needs both for
    /// every pair, and a kernel whose pieces share their powers computes
    /// them once. The same values as the two calls, bit for bit.
    #[inline(always)]
    fn shape_and_derivative_over_q(q: f64) -> (f64, f64) {
        (Self::shape(q), Self::shape_derivative_over_q(q))
    }
}

/// Wendland C2: f(q) = (1 − q/2)⁴ (2q + 1), κ = 2 (Wendland 1995).
#[derive(Debug, Clone, Copy, Default)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const SUPPORT: f64 = 2.0;
    // Branch-free: (1 − q/2)₊ vanishes beyond the support.
    #[inline(always)]
    fn shape(q: f64) -> f64 {
        let a = (1.0 - 0.5 * q).max(0.0);
        let a2 = a * a;
        a2 * a2 * (2.0 * q + 1.0)
    }
    #[inline(always)]
    fn shape_derivative(q: f64) -> f64 {
        q * Self::shape_derivative_over_q(q)
    }
    #[inline(always)]
    fn shape_derivative_over_q(q: f64) -> f64 {
        let a = (1.0 - 0.5 * q).max(0.0);
        -5.0 * a * a * a
    }
    fn normalisation(dim: usize) -> f64 {
        match dim {
            2 => 7.0 / (4.0 * PI),
            3 => 21.0 / (16.0 * PI),
            _ => panic!("Wendland C2 is defined here for 2 and 3 dimensions, not {dim}"),
        }
    }
}

/// Quintic B-spline: f(q) = (3 − q)⁵₊ − 6(2 − q)⁵₊ + 15(1 − q)⁵₊, κ = 3
/// (Morris, Fox & Zhu 1997).
#[derive(Debug, Clone, Copy, Default)]
pub struct QuinticSpline;

impl Kernel for QuinticSpline {
    const SUPPORT: f64 = 3.0;
    // Branch-free: each piece (k − q)₊ vanishes beyond its knot.
    #[inline(always)]
    fn shape(q: f64) -> f64 {
        Self::shape_and_derivative_over_q(q).0
    }
    #[inline(always)]
    fn shape_derivative(q: f64) -> f64 {
        let [a4, b4, c4] = quintic_pieces(q).map(fourth_power);
        -5.0 * a4 + 30.0 * b4 - 75.0 * c4
    }
    #[inline(always)]
    fn shape_and_derivative_over_q(q: f64) -> (f64, f64) {
        let [a, b, c] = quintic_pieces(q);
        let [a4, b4, c4] = [a, b, c].map(fourth_power);
        let f = a4 * a - 6.0 * (b4 * b) + 15.0 * (c4 * c);
        (f, (-5.0 * a4 + 30.0 * b4 - 75.0 * c4) / q)
    }
    fn normalisation(dim: usize) -> f64 {
        match dim {
            2 => 7.0 / (478.0 * PI),
            3 => 1.0 / (120.0 * PI),
            _ => panic!("the quintic spline is defined here for 2 and 3 dimensions, not {dim}"),
        }
    }
}

/// (3 − q)₊, (2 − q)₊, (1 − q)₊: the pieces of the quintic spline.
#[inline(always)]
fn quintic_pieces(q: f64) -> [f64; 3] {
    [(3.0 - q).max(0.0), (2.0 - q).max(0.0), (1.0 - q).max(0.0)]
}

/// x⁴, multiplied as x·x·x·x (so that x⁴·x is the x⁵ of x·x·x·x·x, bit for bit).
#[inline(always)]
fn fourth_power(x: f64) -> f64 {
    x * x * x * x
}

/// Cubic B-spline: f(q) = 1 − 3q²/2 + 3q³/4 (q < 1), (2 − q)³/4 (1 ≤ q < 2),
/// κ = 2 (Monaghan & Lattanzio 1985).
#[derive(Debug, Clone, Copy, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const SUPPORT: f64 = 2.0;
    #[inline(always)]
    fn shape(q: f64) -> f64 {
        if q < 1.0 {
            1.0 - 1.5 * q * q + 0.75 * q * q * q
        } else if q < 2.0 {
            let a = 2.0 - q;
            0.25 * a * a * a
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn shape_derivative(q: f64) -> f64 {
        if q < 1.0 {
            -3.0 * q + 2.25 * q * q
        } else if q < 2.0 {
            let a = 2.0 - q;
            -0.75 * a * a
        } else {
            0.0
        }
    }
    fn normalisation(dim: usize) -> f64 {
        match dim {
            2 => 10.0 / (7.0 * PI),
            3 => 1.0 / PI,
            _ => panic!("the cubic spline is defined here for 2 and 3 dimensions, not {dim}"),
        }
    }
}

/// The kernel of a run, as named in a parameter file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum KernelChoice {
    /// [`WendlandC2`], κ = 2: the δ⁺-SPH kernel (Sun et al. 2017); no pairing instability.
    #[default]
    WendlandC2,
    /// [`QuinticSpline`], κ = 3.
    QuinticSpline,
    /// [`CubicSpline`], κ = 2.
    CubicSpline,
}

impl KernelChoice {
    /// κ of the chosen kernel.
    pub fn support(self) -> f64 {
        match self {
            KernelChoice::WendlandC2 => WendlandC2::SUPPORT,
            KernelChoice::QuinticSpline => QuinticSpline::SUPPORT,
            KernelChoice::CubicSpline => CubicSpline::SUPPORT,
        }
    }

    /// The range of h/Δx in which the kernel has enough neighbours to be
    /// consistent and few enough to stay affordable: below it the particle
    /// sums no longer integrate to one on a lattice (see the kernel tests),
    /// above it a run costs more than a finer resolution would.
    pub fn sensible_smoothing_ratio(self) -> (f64, f64) {
        match self {
            KernelChoice::WendlandC2 | KernelChoice::CubicSpline => (1.0, 3.0),
            KernelChoice::QuinticSpline => (0.8, 2.0),
        }
    }
}

/// A kernel scaled to a smoothing length h in `D` dimensions.
#[derive(Debug, Clone, Copy)]
pub struct ScaledKernel<K: Kernel, const D: usize> {
    h: f64,
    inv_h: f64,
    /// σ_D / h^D.
    value_factor: f64,
    /// σ_D / h^(D+2): ∇W = r_ij · gradient_factor · (f'(q)/q).
    gradient_factor: f64,
    radius: f64,
    radius_squared: f64,
    _shape: std::marker::PhantomData<K>,
}

impl<K: Kernel, const D: usize> ScaledKernel<K, D> {
    /// The kernel with smoothing length `h` (m).
    pub fn new(h: f64) -> Self {
        let value_factor = K::normalisation(D) / h.powi(D as i32);
        let radius = K::SUPPORT * h;
        Self {
            h,
            inv_h: 1.0 / h,
            value_factor,
            gradient_factor: value_factor / (h * h),
            radius,
            radius_squared: radius * radius,
            _shape: std::marker::PhantomData,
        }
    }

    /// Smoothing length h.
    #[inline(always)]
    pub fn smoothing_length(&self) -> f64 {
        self.h
    }

    /// Support radius R = κh.
    #[inline(always)]
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// R².
    #[inline(always)]
    pub fn radius_squared(&self) -> f64 {
        self.radius_squared
    }

    /// W(r, h).
    #[inline(always)]
    pub fn value(&self, r: f64) -> f64 {
        self.value_factor * K::shape(r * self.inv_h)
    }

    /// (dW/dr)/r at distance `r > 0` (zero at r = 0), the factor that turns
    /// r_ij into ∇_i W_ij.
    #[inline(always)]
    pub fn gradient_factor(&self, r: f64) -> f64 {
        if r <= 0.0 {
            return 0.0;
        }
        // dW/dr / r = σ/h^(D+1) f'(q)/(q h).
        self.gradient_factor * K::shape_derivative_over_q(r * self.inv_h)
    }

    /// W(r, h) and (dW/dr)/r together ([`Kernel::shape_and_derivative_over_q`]);
    /// the second is zero at r = 0.
    #[inline(always)]
    pub fn value_and_gradient_factor(&self, r: f64) -> (f64, f64) {
        let (f, df_over_q) = K::shape_and_derivative_over_q(r * self.inv_h);
        let gradient = if r > 0.0 {
            self.gradient_factor * df_over_q
        } else {
            0.0
        };
        (self.value_factor * f, gradient)
    }

    /// ∇_i W_ij = (dW/dr) r_ij / r for r_ij = r_i − r_j at distance `r > 0`.
    #[inline(always)]
    pub fn gradient(&self, r_ij: &Vector<D>, r: f64) -> Vector<D> {
        r_ij * self.gradient_factor(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Midpoint quadrature of ∫W and ∫∇W over a lattice of spacing h/20 offset
    /// from the origin, so that no point sits at r = 0 and the sum is a true
    /// cubature of the continuous kernel.
    fn moments<K: Kernel, const D: usize>() -> (f64, Vector<D>) {
        let kernel = ScaledKernel::<K, D>::new(1.0);
        let n = (K::SUPPORT * 20.0).ceil() as i64 + 1;
        let dx = 1.0 / 20.0;
        let mut integral = 0.0;
        let mut gradient = Vector::<D>::zeros();
        let cells = (2 * n) as usize;
        let total = cells.pow(D as u32);
        for flat in 0..total {
            let mut x = Vector::<D>::zeros();
            let mut rest = flat;
            for d in 0..D {
                x[d] = ((rest % cells) as f64 - n as f64 + 0.5) * dx;
                rest /= cells;
            }
            let r = x.norm();
            let volume = dx.powi(D as i32);
            integral += kernel.value(r) * volume;
            gradient += kernel.gradient(&x, r) * volume;
        }
        (integral, gradient)
    }

    fn check_moments<K: Kernel>() {
        let (i2, g2) = moments::<K, 2>();
        assert_relative_eq!(i2, 1.0, epsilon = 1e-4);
        assert!(g2.norm() < 1e-12, "∫∇W = {g2} in 2D");
        let (i3, g3) = moments::<K, 3>();
        assert_relative_eq!(i3, 1.0, epsilon = 1e-4);
        assert!(g3.norm() < 1e-12, "∫∇W = {g3} in 3D");
    }

    fn check_compact_support<K: Kernel>() {
        let kernel = ScaledKernel::<K, 2>::new(0.7);
        for &r in &[
            kernel.radius() * (1.0 + 1e-12),
            kernel.radius() * 1.0001,
            kernel.radius() * 3.0,
        ] {
            let x = Vector::<2>::new(r, 0.0);
            assert_eq!(kernel.value(r), 0.0);
            assert_eq!(kernel.gradient(&x, r), Vector::<2>::zeros());
        }
        assert!(kernel.value(0.999 * kernel.radius()) > 0.0);
    }

    /// dW/dr by central differences: the analytic derivative is the one coded.
    fn check_derivative<K: Kernel>() {
        let eps = 1e-6;
        let mut q = 0.01;
        while q < K::SUPPORT {
            let numeric = (K::shape(q + eps) - K::shape(q - eps)) / (2.0 * eps);
            assert_relative_eq!(
                K::shape_derivative(q),
                numeric,
                epsilon = 1e-6,
                max_relative = 1e-6
            );
            q += 0.0731;
        }
    }

    #[test]
    fn wendland_c2_is_normalised_with_compact_support() {
        check_moments::<WendlandC2>();
        check_compact_support::<WendlandC2>();
        check_derivative::<WendlandC2>();
    }

    #[test]
    fn quintic_spline_is_normalised_with_compact_support() {
        check_moments::<QuinticSpline>();
        check_compact_support::<QuinticSpline>();
        check_derivative::<QuinticSpline>();
    }

    #[test]
    fn cubic_spline_is_normalised_with_compact_support() {
        check_moments::<CubicSpline>();
        check_compact_support::<CubicSpline>();
        check_derivative::<CubicSpline>();
    }

    #[test]
    fn gradient_points_from_j_to_i_times_negative_slope() {
        let k = ScaledKernel::<WendlandC2, 2>::new(1.0);
        let r_ij = Vector::<2>::new(0.5, 0.0);
        // W decreases with r, so ∇_i W_ij points from i towards j (−r_ij).
        assert!(k.gradient(&r_ij, 0.5)[0] < 0.0);
    }
}
