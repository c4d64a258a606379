//! The solid walls of the paper's four cases, built from the shapes of this
//! crate: every case gets its wall particles from the same offset-layer
//! machinery ([`crate::wall_layers`]), none by hand.
//!
//! Walls are solids of finite `thickness` (at least the kernel support)
//! below y = 0 and above the channel, running over `x_range` extended by the
//! thickness at both ends, so that offset layers inside the window are
//! straight up to its edges.

use crate::csg::{Solid, Union};
use crate::implicit::Point;
use crate::shapes::{AxisBox, Ball, Polygon};
use nalgebra::Vector2;

fn slab(x_range: (f64, f64), y_range: (f64, f64), thickness: f64) -> Solid<2> {
    Box::new(AxisBox::new(
        Point::<2>::new(x_range.0 - thickness, y_range.0),
        Point::<2>::new(x_range.1 + thickness, y_range.1),
    ))
}

/// A bed below y = 0 (the open-channel case, §4.1: a no-slip bottom and a free surface).
pub fn channel_bed(x_range: (f64, f64), thickness: f64) -> Union<2> {
    Union(vec![slab(x_range, (-thickness, 0.0), thickness)])
}

/// Plane walls below y = 0 and above y = `height` (a confined channel).
pub fn straight_channel(x_range: (f64, f64), height: f64, thickness: f64) -> Union<2> {
    Union(vec![
        slab(x_range, (-thickness, 0.0), thickness),
        slab(x_range, (height, height + thickness), thickness),
    ])
}

/// The confined channel of the cylinder case (§4.2) with the cylinder of
/// diameter `diameter` at `centre` (paper Eq. 14).
pub fn cylinder_in_channel(
    x_range: (f64, f64),
    height: f64,
    centre: Point<2>,
    diameter: f64,
    thickness: f64,
) -> Union<2> {
    let mut walls = straight_channel(x_range, height, thickness).0;
    walls.push(Box::new(Ball::new(centre, 0.5 * diameter)));
    Union(walls)
}

/// The backward-facing step (§4.3, Armaly et al. 1983): the floor at y = 0,
/// the step of height `step` filling x < `step_x`, and the top wall at
/// y = `step` + `inlet_width`. The floor and step are one L-shaped polygon,
/// so its signed distance is exact on both sides of both corners: the
/// offset layers turn sharply inside the step's convex corner and follow
/// quarter circles inside the concave one at its foot.
pub fn backward_facing_step(
    x_range: (f64, f64),
    step_x: f64,
    step: f64,
    inlet_width: f64,
    thickness: f64,
) -> Union<2> {
    let (x0, x1) = (x_range.0 - thickness, x_range.1 + thickness);
    let floor_and_step = Polygon::new(vec![
        Vector2::new(x0, -thickness),
        Vector2::new(x1, -thickness),
        Vector2::new(x1, 0.0),
        Vector2::new(step_x, 0.0),
        Vector2::new(step_x, step),
        Vector2::new(x0, step),
    ]);
    let top = step + inlet_width;
    Union(vec![
        Box::new(floor_and_step),
        slab(x_range, (top, top + thickness), thickness),
    ])
}
