//! Level curves f = c of a 2D implicit function inside a window, as
//! polylines whose vertices lie on the curve (marching squares, then Newton
//! projection of every vertex).

use crate::implicit::{Aabb, Implicit, Point};
use std::collections::{HashMap, HashSet};

/// A connected piece of a level curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// Vertices on the curve, in order.
    pub points: Vec<Point<2>>,
    /// Whether the last vertex connects back to the first.
    pub closed: bool,
}

impl Polyline {
    /// Length along the vertices (including the closing segment).
    pub fn length(&self) -> f64 {
        self.segments().map(|(a, b)| (b - a).norm()).sum()
    }

    fn segments(&self) -> impl Iterator<Item = (Point<2>, Point<2>)> + '_ {
        let n = self.points.len();
        let count = if self.closed { n } else { n.saturating_sub(1) };
        (0..count).map(move |k| (self.points[k], self.points[(k + 1) % n]))
    }

    /// The point at arc length `s` from the first vertex.
    pub fn point_at(&self, s: f64) -> Point<2> {
        let mut left = s;
        for (a, b) in self.segments() {
            let len = (b - a).norm();
            if left <= len {
                return a + (b - a) * (left / len.max(f64::MIN_POSITIVE));
            }
            left -= len;
        }
        *self.points.last().expect("a polyline has points")
    }
}

/// Moves `x` onto the level set f = `level` by Newton steps along ∇f.
pub fn project<S: Implicit<2> + ?Sized>(solid: &S, x: Point<2>, level: f64) -> Point<2> {
    let mut x = x;
    for _ in 0..8 {
        let r = solid.distance(&x) - level;
        if r.abs() < 1e-13 {
            break;
        }
        let g = solid.gradient(&x);
        let g2 = g.norm_squared();
        if g2 == 0.0 {
            break;
        }
        x -= g * (r / g2);
    }
    x
}

/// An edge of the sampling grid that the curve crosses: (i, j, horizontal?).
type EdgeId = (usize, usize, bool);

/// The level curves f = `level` inside `window`, sampled on a grid of
/// spacing at most `resolution`.
pub fn level_curves<S: Implicit<2> + ?Sized>(
    solid: &S,
    level: f64,
    window: &Aabb<2>,
    resolution: f64,
) -> Vec<Polyline> {
    let size = window.upper - window.lower;
    let nx = (size.x / resolution).ceil().max(1.0) as usize;
    let ny = (size.y / resolution).ceil().max(1.0) as usize;
    let (hx, hy) = (size.x / nx as f64, size.y / ny as f64);
    let node = |i: usize, j: usize| window.lower + Point::<2>::new(i as f64 * hx, j as f64 * hy);
    let values: Vec<f64> = (0..=ny)
        .flat_map(|j| (0..=nx).map(move |i| (i, j)))
        .map(|(i, j)| solid.distance(&node(i, j)) - level)
        .collect();
    let value = |i: usize, j: usize| values[j * (nx + 1) + i];

    // Where the curve crosses a grid edge, by linear interpolation.
    let crossing = |e: EdgeId| -> Point<2> {
        let (i, j, horizontal) = e;
        let (a, b) = if horizontal {
            ((i, j), (i + 1, j))
        } else {
            ((i, j), (i, j + 1))
        };
        let (va, vb) = (value(a.0, a.1), value(b.0, b.1));
        let t = va / (va - vb);
        node(a.0, a.1) + (node(b.0, b.1) - node(a.0, a.1)) * t
    };

    // Segments per cell; a node exactly on the level counts as outside (≥ 0).
    let mut links: HashMap<EdgeId, Vec<EdgeId>> = HashMap::new();
    for j in 0..ny {
        for i in 0..nx {
            let inside = |a: usize, b: usize| value(a, b) < 0.0;
            let corners = [
                inside(i, j),
                inside(i + 1, j),
                inside(i + 1, j + 1),
                inside(i, j + 1),
            ];
            let edges: [EdgeId; 4] = [(i, j, true), (i + 1, j, false), (i, j + 1, true), (i, j, false)];
            let crossed: Vec<usize> = (0..4).filter(|&k| corners[k] != corners[(k + 1) % 4]).collect();
            let pairs: Vec<(usize, usize)> = match crossed.len() {
                2 => vec![(crossed[0], crossed[1])],
                4 => {
                    // Saddle: decide by the value at the cell centre.
                    let centre = solid.distance(&(node(i, j) + Point::<2>::new(0.5 * hx, 0.5 * hy))) - level;
                    if (centre < 0.0) == corners[0] {
                        vec![(0, 1), (2, 3)]
                    } else {
                        vec![(0, 3), (1, 2)]
                    }
                }
                _ => vec![],
            };
            for (a, b) in pairs {
                links.entry(edges[a]).or_default().push(edges[b]);
                links.entry(edges[b]).or_default().push(edges[a]);
            }
        }
    }
    chain(links)
        .into_iter()
        .map(|(edges, closed)| Polyline {
            points: edges
                .into_iter()
                .map(|e| project(solid, crossing(e), level))
                .collect(),
            closed,
        })
        .collect()
}

/// Joins linked edges into chains: open chains from their ends first, then
/// the loops that remain, in a deterministic order.
fn chain(links: HashMap<EdgeId, Vec<EdgeId>>) -> Vec<(Vec<EdgeId>, bool)> {
    let mut ends: Vec<EdgeId> = links
        .iter()
        .filter(|(_, v)| v.len() == 1)
        .map(|(k, _)| *k)
        .collect();
    ends.sort();
    let mut rest: Vec<EdgeId> = links.keys().copied().collect();
    rest.sort();
    let mut visited: HashSet<EdgeId> = HashSet::new();
    let mut out = Vec::new();
    for start in ends.into_iter().chain(rest) {
        if !visited.insert(start) {
            continue;
        }
        let mut path = vec![start];
        let mut current = start;
        while let Some(&next) = links[&current].iter().find(|e| !visited.contains(e)) {
            visited.insert(next);
            path.push(next);
            current = next;
        }
        let closed = path.len() > 2 && links[&current].contains(&start);
        out.push((path, closed));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{AxisBox, Ball};
    use approx::assert_relative_eq;

    #[test]
    fn circle_level_curve_is_one_closed_loop_of_the_right_length() {
        let c = Ball::new(Point::<2>::new(0.5, 0.4), 0.2);
        let window = Aabb::new(Point::<2>::zeros(), Point::<2>::new(1.0, 1.0));
        let curves = level_curves(&c, -0.05, &window, 0.01);
        assert_eq!(curves.len(), 1);
        assert!(curves[0].closed);
        assert_relative_eq!(
            curves[0].length(),
            2.0 * std::f64::consts::PI * 0.15,
            max_relative = 1e-3
        );
        for p in &curves[0].points {
            assert_relative_eq!(c.distance(p), -0.05, epsilon = 1e-12);
        }
    }

    #[test]
    fn wall_level_curve_crossing_the_window_is_open() {
        let b = AxisBox::new(Point::<2>::new(-10.0, -1.0), Point::<2>::new(10.0, 0.0));
        let window = Aabb::new(Point::<2>::new(0.0, -0.5), Point::<2>::new(2.0, 0.5));
        let curves = level_curves(&b, -0.1, &window, 0.05);
        assert_eq!(curves.len(), 1);
        assert!(!curves[0].closed);
        assert_relative_eq!(curves[0].length(), 2.0, max_relative = 1e-2);
    }
}
