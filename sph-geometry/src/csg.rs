//! Constructive solid geometry: union, intersection and difference of solids.
//!
//! The combinations take the min/max of the operands' signed distances. That
//! is the exact signed distance wherever the nearest surface point of the
//! result is the nearest surface point of the operand that decides (which
//! holds everywhere for the channel walls of the paper's cases); elsewhere it
//! is a bound with the correct sign, so inside/outside is always exact. The
//! gradient is that of the deciding operand.

use crate::implicit::{Aabb, Implicit, Point};

/// A boxed solid, so that shapes of different types combine.
pub type Solid<const D: usize> = Box<dyn Implicit<D>>;

/// The union of solids: f = min_k f_k.
pub struct Union<const D: usize>(pub Vec<Solid<D>>);

/// The intersection of solids: f = max_k f_k.
pub struct Intersection<const D: usize>(pub Vec<Solid<D>>);

/// `keep` with `cut` removed: f = max(f_keep, −f_cut).
pub struct Difference<const D: usize> {
    /// The solid cut from.
    pub keep: Solid<D>,
    /// The solid removed.
    pub cut: Solid<D>,
}

fn deciding<const D: usize>(
    solids: &[Solid<D>],
    x: &Point<D>,
    better: impl Fn(f64, f64) -> bool,
) -> (usize, f64) {
    assert!(!solids.is_empty(), "a CSG combination needs at least one solid");
    let mut best = (0, solids[0].distance(x));
    for (k, s) in solids.iter().enumerate().skip(1) {
        let f = s.distance(x);
        if better(f, best.1) {
            best = (k, f);
        }
    }
    best
}

impl<const D: usize> Implicit<D> for Union<D> {
    fn distance(&self, x: &Point<D>) -> f64 {
        deciding(&self.0, x, |a, b| a < b).1
    }
    fn gradient(&self, x: &Point<D>) -> Point<D> {
        self.0[deciding(&self.0, x, |a, b| a < b).0].gradient(x)
    }
    fn bounds(&self) -> Aabb<D> {
        self.0
            .iter()
            .map(|s| s.bounds())
            .reduce(|a, b| a.union(&b))
            .expect("non-empty union")
    }
}

impl<const D: usize> Implicit<D> for Intersection<D> {
    fn distance(&self, x: &Point<D>) -> f64 {
        deciding(&self.0, x, |a, b| a > b).1
    }
    fn gradient(&self, x: &Point<D>) -> Point<D> {
        self.0[deciding(&self.0, x, |a, b| a > b).0].gradient(x)
    }
    fn bounds(&self) -> Aabb<D> {
        self.0
            .iter()
            .map(|s| s.bounds())
            .reduce(|a, b| a.intersection(&b))
            .expect("non-empty intersection")
    }
}

impl<const D: usize> Implicit<D> for Difference<D> {
    fn distance(&self, x: &Point<D>) -> f64 {
        self.keep.distance(x).max(-self.cut.distance(x))
    }
    fn gradient(&self, x: &Point<D>) -> Point<D> {
        if self.keep.distance(x) >= -self.cut.distance(x) {
            self.keep.gradient(x)
        } else {
            -self.cut.gradient(x)
        }
    }
    fn bounds(&self) -> Aabb<D> {
        self.keep.bounds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{AxisBox, Ball, HalfSpace};
    use approx::assert_relative_eq;

    fn p(x: f64, y: f64) -> Point<2> {
        Point::<2>::new(x, y)
    }

    #[test]
    fn union_of_two_walls_is_exact_in_the_channel() {
        // Bottom wall y < 0 and top wall y > 1: the fluid channel between them.
        let walls = Union(vec![
            Box::new(HalfSpace::new(p(0.0, 0.0), p(0.0, 1.0))) as Solid<2>,
            Box::new(HalfSpace::new(p(0.0, 1.0), p(0.0, -1.0))),
        ]);
        assert_relative_eq!(walls.distance(&p(3.0, 0.3)), 0.3);
        assert_relative_eq!(walls.distance(&p(3.0, 0.8)), 0.2, epsilon = 1e-15);
        assert_relative_eq!(walls.distance(&p(3.0, -0.1)), -0.1);
        assert_eq!(walls.gradient(&p(3.0, 0.8)), p(0.0, -1.0));
    }

    #[test]
    fn difference_and_intersection_have_the_right_sign_and_distance() {
        let ring = Difference {
            keep: Box::new(Ball::new(p(0.0, 0.0), 2.0)),
            cut: Box::new(Ball::new(p(0.0, 0.0), 1.0)),
        };
        assert_relative_eq!(ring.distance(&p(1.5, 0.0)), -0.5);
        assert_relative_eq!(ring.distance(&p(0.25, 0.0)), 0.75);
        assert!((ring.gradient(&p(0.25, 0.0)) - p(-1.0, 0.0)).norm() < 1e-15);
        let lens = Intersection(vec![
            Box::new(AxisBox::new(p(0.0, 0.0), p(2.0, 2.0))) as Solid<2>,
            Box::new(Ball::new(p(0.0, 0.0), 1.0)),
        ]);
        assert_relative_eq!(lens.distance(&p(0.5, 0.5)), 0.5f64.sqrt() - 1.0);
        assert_relative_eq!(lens.distance(&p(0.1, 0.5)), -0.1);
        assert!(lens.distance(&p(-0.5, 0.1)) > 0.0);
        assert_eq!(lens.bounds(), Aabb::new(p(0.0, 0.0), p(1.0, 1.0)));
    }
}
