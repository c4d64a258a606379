//! Primitive solids with exact signed distances and closed-form normals.

use crate::implicit::{Aabb, Implicit, Point};
use nalgebra::{Matrix2, Vector2};

/// A disc (2D) or ball (3D): f = |x − c| − r (paper Eq. 14 in distance form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball<const D: usize> {
    /// Centre c.
    pub centre: Point<D>,
    /// Radius r > 0.
    pub radius: f64,
}

impl<const D: usize> Ball<D> {
    /// The ball of `radius` about `centre`.
    pub fn new(centre: Point<D>, radius: f64) -> Self {
        assert!(radius > 0.0, "ball radius must be positive, got {radius}");
        Self { centre, radius }
    }
}

impl<const D: usize> Implicit<D> for Ball<D> {
    fn distance(&self, x: &Point<D>) -> f64 {
        (x - self.centre).norm() - self.radius
    }
    fn gradient(&self, x: &Point<D>) -> Point<D> {
        let d = x - self.centre;
        let n = d.norm();
        if n > 0.0 {
            d / n
        } else {
            let mut e = Point::zeros();
            e[0] = 1.0;
            e
        }
    }
    fn bounds(&self) -> Aabb<D> {
        Aabb::new(
            self.centre.add_scalar(-self.radius),
            self.centre.add_scalar(self.radius),
        )
    }
}

/// An axis-aligned box [lower, upper] with its exact signed distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisBox<const D: usize> {
    /// Lower corner.
    pub lower: Point<D>,
    /// Upper corner.
    pub upper: Point<D>,
}

impl<const D: usize> AxisBox<D> {
    /// The box [lower, upper].
    pub fn new(lower: Point<D>, upper: Point<D>) -> Self {
        assert!(
            (0..D).all(|d| lower[d] < upper[d]),
            "box corners must satisfy lower < upper"
        );
        Self { lower, upper }
    }

    /// q = |x − c| − half: positive components lie outside a slab.
    fn excess(&self, x: &Point<D>) -> Point<D> {
        let centre = (self.lower + self.upper) * 0.5;
        let half = (self.upper - self.lower) * 0.5;
        (x - centre).abs() - half
    }
}

impl<const D: usize> Implicit<D> for AxisBox<D> {
    fn distance(&self, x: &Point<D>) -> f64 {
        let q = self.excess(x);
        let outside = q.map(|v| v.max(0.0)).norm();
        outside + q.max().min(0.0)
    }
    fn gradient(&self, x: &Point<D>) -> Point<D> {
        let q = self.excess(x);
        let centre = (self.lower + self.upper) * 0.5;
        let side = (x - centre).map(|v| if v >= 0.0 { 1.0 } else { -1.0 });
        let outside = q.map(|v| v.max(0.0));
        let n = outside.norm();
        if n > 0.0 {
            outside.component_mul(&side) / n
        } else {
            let k = q.imax();
            let mut e = Point::zeros();
            e[k] = side[k];
            e
        }
    }
    fn bounds(&self) -> Aabb<D> {
        Aabb::new(self.lower, self.upper)
    }
}

/// A half-space: the solid lies behind the plane through `point` with
/// outward unit `normal`, f = (x − p)·n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace<const D: usize> {
    /// A point of the plane.
    pub point: Point<D>,
    /// Outward unit normal (pointing into the fluid).
    pub normal: Point<D>,
}

impl<const D: usize> HalfSpace<D> {
    /// The half-space behind the plane through `point` with outward `normal` (normalized here).
    pub fn new(point: Point<D>, normal: Point<D>) -> Self {
        let n = normal.norm();
        assert!(n > 0.0, "half-space normal must be non-zero");
        Self {
            point,
            normal: normal / n,
        }
    }
}

impl<const D: usize> Implicit<D> for HalfSpace<D> {
    fn distance(&self, x: &Point<D>) -> f64 {
        (x - self.point).dot(&self.normal)
    }
    fn gradient(&self, _x: &Point<D>) -> Point<D> {
        self.normal
    }
    fn bounds(&self) -> Aabb<D> {
        Aabb::everything()
    }
}

/// A 2D box of half-extents `half` about `centre`, rotated by `angle` (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotatedBox {
    /// Centre.
    pub centre: Vector2<f64>,
    /// Half-extents along the box's own axes.
    pub half: Vector2<f64>,
    /// Rotation of the box's first axis from x (rad, counter-clockwise).
    pub angle: f64,
}

impl RotatedBox {
    fn rotation(&self) -> Matrix2<f64> {
        let (s, c) = self.angle.sin_cos();
        Matrix2::new(c, -s, s, c)
    }
    fn local(&self) -> AxisBox<2> {
        AxisBox::new(-self.half, self.half)
    }
}

impl Implicit<2> for RotatedBox {
    fn distance(&self, x: &Point<2>) -> f64 {
        self.local()
            .distance(&(self.rotation().transpose() * (x - self.centre)))
    }
    fn gradient(&self, x: &Point<2>) -> Point<2> {
        let r = self.rotation();
        r * self.local().gradient(&(r.transpose() * (x - self.centre)))
    }
    fn bounds(&self) -> Aabb<2> {
        let r = self.rotation().abs();
        let extent = r * self.half;
        Aabb::new(self.centre - extent, self.centre + extent)
    }
}

/// A simple polygon (2D), vertices in either orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<Vector2<f64>>,
}

impl Polygon {
    /// The polygon through `vertices` (at least 3, closed implicitly).
    pub fn new(vertices: Vec<Vector2<f64>>) -> Self {
        assert!(vertices.len() >= 3, "a polygon needs at least 3 vertices");
        Self { vertices }
    }

    /// The closest boundary point to `x` and whether `x` is inside.
    fn closest(&self, x: &Vector2<f64>) -> (Vector2<f64>, bool) {
        let n = self.vertices.len();
        let mut best = (f64::INFINITY, self.vertices[0]);
        let mut inside = false;
        for k in 0..n {
            let (a, b) = (self.vertices[k], self.vertices[(k + 1) % n]);
            let e = b - a;
            let t = ((x - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
            let p = a + e * t;
            let d2 = (x - p).norm_squared();
            if d2 < best.0 {
                best = (d2, p);
            }
            // Crossing number along +x.
            if (a.y > x.y) != (b.y > x.y) && x.x < a.x + (x.y - a.y) * e.x / e.y {
                inside = !inside;
            }
        }
        (best.1, inside)
    }
}

impl Implicit<2> for Polygon {
    fn distance(&self, x: &Point<2>) -> f64 {
        let (p, inside) = self.closest(x);
        let d = (x - p).norm();
        if inside {
            -d
        } else {
            d
        }
    }
    fn gradient(&self, x: &Point<2>) -> Point<2> {
        let (p, inside) = self.closest(x);
        let v = x - p;
        let d = v.norm();
        if d > 0.0 {
            if inside {
                -v / d
            } else {
                v / d
            }
        } else {
            // On the boundary: fall back to the numerical gradient.
            let eps = 1e-7 * (self.bounds().upper - self.bounds().lower).norm();
            let g = Vector2::new(
                self.distance(&(x + Vector2::new(eps, 0.0))) - self.distance(&(x - Vector2::new(eps, 0.0))),
                self.distance(&(x + Vector2::new(0.0, eps))) - self.distance(&(x - Vector2::new(0.0, eps))),
            );
            g / g.norm()
        }
    }
    fn bounds(&self) -> Aabb<2> {
        let mut b = Aabb::new(self.vertices[0], self.vertices[0]);
        for v in &self.vertices {
            b = b.union(&Aabb::new(*v, *v));
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ball_distance_and_normals_are_exact() {
        let c = Ball::new(Point::<2>::new(0.5, 0.4), 0.05);
        for k in 0..360 {
            let t = (k as f64).to_radians();
            let dir = Point::<2>::new(t.cos(), t.sin());
            for r in [0.01, 0.05, 0.07, 0.3] {
                let x = c.centre + dir * r;
                assert_relative_eq!(c.distance(&x), r - 0.05, epsilon = 1e-15);
                assert!(
                    (c.gradient(&x) - dir).norm() < 1e-12,
                    "normal at angle {k}°, r = {r}"
                );
            }
        }
        let s = Ball::new(Point::<3>::zeros(), 2.0);
        assert_relative_eq!(s.distance(&Point::<3>::new(1.0, 2.0, 2.0)), 1.0, epsilon = 1e-15);
    }

    #[test]
    fn box_distance_matches_closed_forms_inside_outside_and_at_corners() {
        let b = AxisBox::new(Point::<2>::new(0.0, 0.0), Point::<2>::new(2.0, 1.0));
        assert_relative_eq!(b.distance(&Point::<2>::new(1.0, 0.25)), -0.25);
        assert_relative_eq!(b.distance(&Point::<2>::new(3.0, 0.5)), 1.0);
        assert_relative_eq!(b.distance(&Point::<2>::new(3.0, 2.0)), 2f64.sqrt());
        assert_eq!(
            b.gradient(&Point::<2>::new(1.0, 0.25)),
            Point::<2>::new(0.0, -1.0)
        );
        assert!(
            (b.gradient(&Point::<2>::new(3.0, 2.0)) - Point::<2>::new(1.0, 1.0) / 2f64.sqrt()).norm() < 1e-15
        );
        let b3 = AxisBox::new(Point::<3>::zeros(), Point::<3>::repeat(1.0));
        assert_relative_eq!(b3.distance(&Point::<3>::new(2.0, 2.0, 2.0)), 3f64.sqrt());
    }

    #[test]
    fn half_space_and_rotated_box_match_closed_forms() {
        let h = HalfSpace::new(Point::<2>::new(0.0, 1.0), Point::<2>::new(0.0, 2.0));
        assert_relative_eq!(h.distance(&Point::<2>::new(5.0, 0.25)), -0.75);
        let r = RotatedBox {
            centre: Vector2::new(1.0, 1.0),
            half: Vector2::new(1.0, 0.5),
            angle: std::f64::consts::FRAC_PI_2,
        };
        // Rotated by 90°: the long axis is along y.
        assert_relative_eq!(r.distance(&Point::<2>::new(1.0, 2.5)), 0.5, epsilon = 1e-12);
        assert_relative_eq!(r.distance(&Point::<2>::new(2.0, 1.0)), 0.5, epsilon = 1e-12);
        assert!((r.gradient(&Point::<2>::new(2.0, 1.0)) - Point::<2>::new(1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn polygon_distance_matches_the_box_it_describes() {
        let square = Polygon::new(vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(2.0, 0.0),
            Vector2::new(2.0, 1.0),
            Vector2::new(0.0, 1.0),
        ]);
        let b = AxisBox::new(Point::<2>::new(0.0, 0.0), Point::<2>::new(2.0, 1.0));
        for &(x, y) in &[
            (1.0, 0.25),
            (3.0, 0.5),
            (3.0, 2.0),
            (-0.5, 0.7),
            (1.9, 0.95),
            (0.5, -3.0),
        ] {
            let p = Point::<2>::new(x, y);
            assert_relative_eq!(square.distance(&p), b.distance(&p), epsilon = 1e-14);
            assert!(
                (square.gradient(&p) - b.gradient(&p)).norm() < 1e-12,
                "normal at ({x}, {y})"
            );
        }
        // An L-shaped (non-convex) polygon: the notch is outside.
        let l = Polygon::new(vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(2.0, 0.0),
            Vector2::new(2.0, 1.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(1.0, 2.0),
            Vector2::new(0.0, 2.0),
        ]);
        assert_relative_eq!(l.distance(&Point::<2>::new(1.5, 1.5)), 0.5);
        assert_relative_eq!(l.distance(&Point::<2>::new(2.5, 2.5)), 0.5f64.hypot(1.5));
        assert_relative_eq!(l.distance(&Point::<2>::new(0.5, 1.5)), -0.5);
    }
}
