//! Implicit surfaces: a solid is the set where its signed distance is negative.

use nalgebra::SVector;

/// A point or direction in `D` dimensions.
pub type Point<const D: usize> = SVector<f64, D>;

/// An axis-aligned bounding box [lower, upper] (possibly unbounded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb<const D: usize> {
    /// Lower corner.
    pub lower: Point<D>,
    /// Upper corner.
    pub upper: Point<D>,
}

impl<const D: usize> Aabb<D> {
    /// The box [lower, upper].
    pub fn new(lower: Point<D>, upper: Point<D>) -> Self {
        Self { lower, upper }
    }

    /// All of space.
    pub fn everything() -> Self {
        Self {
            lower: Point::repeat(f64::NEG_INFINITY),
            upper: Point::repeat(f64::INFINITY),
        }
    }

    /// The intersection of two boxes.
    pub fn intersection(&self, other: &Self) -> Self {
        Self {
            lower: self.lower.sup(&other.lower),
            upper: self.upper.inf(&other.upper),
        }
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Self) -> Self {
        Self {
            lower: self.lower.inf(&other.lower),
            upper: self.upper.sup(&other.upper),
        }
    }

    /// The box grown by `margin` on every side.
    pub fn expanded(&self, margin: f64) -> Self {
        Self {
            lower: self.lower.add_scalar(-margin),
            upper: self.upper.add_scalar(margin),
        }
    }

    /// Whether `x` lies in the closed box.
    pub fn contains(&self, x: &Point<D>) -> bool {
        (0..D).all(|d| self.lower[d] <= x[d] && x[d] <= self.upper[d])
    }

    /// Whether every side is finite.
    pub fn is_bounded(&self) -> bool {
        self.lower.iter().chain(self.upper.iter()).all(|v| v.is_finite())
    }
}

/// An implicit surface: f(x) = signed distance to the surface, negative
/// inside the solid (Bui & Nakata 2020 use the zero level set of such an f,
/// paper Eq. 14). Only [`Implicit::distance`] and [`Implicit::bounds`] are
/// required; shapes override the gradient where a closed form exists.
pub trait Implicit<const D: usize>: Send + Sync {
    /// f(x): signed distance, negative inside.
    fn distance(&self, x: &Point<D>) -> f64;

    /// ∇f(x): the outward unit normal on the surface. The default is a
    /// central difference with step 1e-6 of the bounding size (or 1e-6).
    fn gradient(&self, x: &Point<D>) -> Point<D> {
        let b = self.bounds();
        let size = if b.is_bounded() {
            (b.upper - b.lower).norm().max(1e-300)
        } else {
            1.0
        };
        let eps = 1e-6 * size;
        let g = Point::<D>::from_fn(|d, _| {
            let mut plus = *x;
            let mut minus = *x;
            plus[d] += eps;
            minus[d] -= eps;
            (self.distance(&plus) - self.distance(&minus)) / (2.0 * eps)
        });
        let n = g.norm();
        if n > 0.0 {
            g / n
        } else {
            g
        }
    }

    /// A box holding the solid (f < 0); unbounded for a half-space.
    fn bounds(&self) -> Aabb<D>;
}

impl<const D: usize, T: Implicit<D> + ?Sized> Implicit<D> for Box<T> {
    fn distance(&self, x: &Point<D>) -> f64 {
        (**self).distance(x)
    }
    fn gradient(&self, x: &Point<D>) -> Point<D> {
        (**self).gradient(x)
    }
    fn bounds(&self) -> Aabb<D> {
        (**self).bounds()
    }
}
