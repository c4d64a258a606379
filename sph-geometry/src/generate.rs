//! Fluid and wall particles from implicit solids (Bui & Nakata 2020): fluid
//! on a lattice outside every solid, walls on the offset surfaces
//! f = −Δx/2, −3Δx/2, … inside them.

use crate::contour::{level_curves, project};
use crate::implicit::{Aabb, Implicit, Point};

/// A Cartesian lattice: points origin + (k + ½)Δx.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice<const D: usize> {
    /// The corner the cells are counted from.
    pub origin: Point<D>,
    /// Spacing Δx.
    pub spacing: f64,
}

impl<const D: usize> Lattice<D> {
    /// The lattice points inside the (bounded) box `bounds`, axis 0 fastest.
    pub fn points_in(&self, bounds: &Aabb<D>) -> Vec<Point<D>> {
        assert!(bounds.is_bounded(), "a lattice can only fill a bounded box");
        let dx = self.spacing;
        let first: [i64; D] =
            std::array::from_fn(|d| ((bounds.lower[d] - self.origin[d]) / dx - 0.5).ceil() as i64);
        let last: [i64; D] =
            std::array::from_fn(|d| ((bounds.upper[d] - self.origin[d]) / dx - 0.5).floor() as i64);
        let counts: [usize; D] = std::array::from_fn(|d| (last[d] - first[d] + 1).max(0) as usize);
        let total: usize = counts.iter().product();
        (0..total)
            .map(|flat| {
                let mut rest = flat;
                Point::<D>::from_fn(|d, _| {
                    let k = first[d] + (rest % counts[d]) as i64;
                    rest /= counts[d];
                    self.origin[d] + (k as f64 + 0.5) * dx
                })
            })
            .collect()
    }
}

/// The fluid particles of `region` (its f < 0) on `lattice`: outside
/// `solids` and at least Δx/2 from their surface.
pub fn fluid_particles<const D: usize>(
    region: &dyn Implicit<D>,
    solids: Option<&dyn Implicit<D>>,
    lattice: &Lattice<D>,
) -> Vec<Point<D>> {
    // A lattice point exactly Δx/2 from a lattice-aligned wall belongs to the fluid.
    let clearance = 0.5 * lattice.spacing * (1.0 - 1e-9);
    lattice
        .points_in(&region.bounds())
        .into_iter()
        .filter(|x| region.distance(x) < 0.0 && solids.is_none_or(|s| s.distance(x) >= clearance))
        .collect()
}

/// A wall particle inside a solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallParticle<const D: usize> {
    /// Position.
    pub position: Point<D>,
    /// Outward unit normal of the solid, ∇f at the particle.
    pub normal: Point<D>,
    /// Distance to the surface, −f (> 0).
    pub depth: f64,
    /// The volume the particle stands for (m^D).
    pub volume: f64,
    /// Offset layer: 0 at f = −Δx/2, 1 at f = −3Δx/2, … (0 for the lattice band).
    pub layer: u32,
    /// Which connected piece of its layer the particle lies on; particles of
    /// one piece are stored in order along it.
    pub piece: u32,
}

/// The number of offset layers that cover a kernel support `depth`:
/// layers at (k + ½)Δx for every k with (k + ½)Δx < depth.
pub fn layer_count(spacing: f64, depth: f64) -> usize {
    (depth / spacing - 0.5).ceil().max(0.0) as usize
}

/// Wall particles on the offset curves f = −(k + ½)Δx of a 2D `solid`,
/// k = 0 … [`layer_count`] − 1, inside `window`: each connected curve
/// carries n = round(L/Δx) particles evenly spaced in arc length (a circle
/// of radius r gives rings of round(2π r_k/Δx) particles, r_k = r − (k + ½)Δx),
/// and each stands for the area (L/n)·Δx of its strip of the layer. A curve
/// that leaves the window starts and ends half a spacing from its edge, like
/// a lattice aligned with the window.
///
/// Every face of the solid inside the window gets layers: a wall must be at
/// least 2 × `depth` thick there, or the layers of its far face mix with
/// those of the near one; cut the window to the near faces.
pub fn wall_layers(
    solid: &dyn Implicit<2>,
    window: &Aabb<2>,
    spacing: f64,
    depth: f64,
) -> Vec<WallParticle<2>> {
    let mut out = Vec::new();
    let mut piece = 0;
    for layer in 0..layer_count(spacing, depth) {
        let level = -(layer as f64 + 0.5) * spacing;
        for curve in offset_curve_points(solid, level, window, spacing) {
            out.extend(curve.into_iter().map(|(x, volume)| WallParticle {
                position: x,
                normal: solid.gradient(&x),
                depth: -level,
                volume,
                layer: layer as u32,
                piece,
            }));
            piece += 1;
        }
    }
    out
}

/// A fluid particle and the volume it stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidParticle<const D: usize> {
    /// Position.
    pub position: Point<D>,
    /// Volume (m^D): Δx^D on the lattice, (L/n)·Δx on an offset layer.
    pub volume: f64,
}

/// Fluid particles of `region` outside `solids`, following the surface of
/// `curved` (one of the solids, or a part of them): on the offset curves
/// f = +(k + ½)Δx of `curved` up to `conforming_depth` from it, evenly
/// spaced like [`wall_layers`], and on `lattice` beyond and everywhere else.
///
/// Decision: a Cartesian lattice next to a curved wall leaves gaps between
/// Δx/2 and 3Δx/2 wide between the fluid and the first wall layer, which
/// puts Σ V_j W_ij 15 % off one next to the cylinder at h = 1.5Δx. Layers
/// that follow the surface on both sides close that gap; the seam with the
/// lattice lies `conforming_depth` away, beyond the support of the particles
/// next to the wall. Plane channel walls keep the lattice, fitted across
/// the channel where they do not lie on it ([`fitted_fluid_particles`]):
/// offset curves of a concave fluid corner turn sharply, and evenly spaced
/// points on them fall off the lattice (3 % off one at the step's foot).
pub fn conforming_fluid_particles(
    region: &dyn Implicit<2>,
    solids: &dyn Implicit<2>,
    curved: &dyn Implicit<2>,
    lattice: &Lattice<2>,
    conforming_depth: f64,
) -> Vec<FluidParticle<2>> {
    let dx = lattice.spacing;
    let clearance = 0.5 * dx * (1.0 - 1e-9);
    let layers = layer_count(dx, conforming_depth);
    let window = region.bounds();
    let mut out: Vec<FluidParticle<2>> = (0..layers)
        .flat_map(|k| offset_curve_points(curved, (k as f64 + 0.5) * dx, &window, dx))
        .flatten()
        .filter(|(x, _)| region.distance(x) < 0.0 && solids.distance(x) >= clearance)
        .map(|(position, volume)| FluidParticle { position, volume })
        .collect();
    let band = layers as f64 * dx * (1.0 - 1e-9);
    out.extend(
        lattice
            .points_in(&window)
            .into_iter()
            .filter(|x| {
                region.distance(x) < 0.0 && solids.distance(x) >= clearance && curved.distance(x) >= band
            })
            .map(|position| FluidParticle {
                position,
                volume: dx * dx,
            }),
    );
    out
}

/// The fluid particles of `region` outside `solids`, on `lattice` across
/// `axis` and fitted to the fluid along it: every lattice line along `axis`
/// is cut into its fluid intervals (inside `region`, outside `solids`), and
/// an interval of length ℓ carries n = round(ℓ/Δx) particles spaced ℓ/n,
/// the first and last ℓ/2n from its ends, each standing for Δx^(D−1)·ℓ/n.
///
/// Decision: a lattice leaves a wall that it does not fit between Δx/2 and
/// 3Δx/2 from the fluid (the backward-facing step's top wall at
/// H/Δx = 20.6, its step at h1/Δx = 25 over S/Δx = 23.56), so the channel
/// starts short of fluid beside it (1–6 % of its cross-section) and the
/// open boundaries spend the first flow-through times filling the gap: a
/// gain of mass that belongs to no flow, and a layer the flow slips
/// through. Fitted lines start half their spacing from both ends and stretch
/// the spacing by at most 1/2n (2.4 % for n = 21), which the shifting
/// smooths; their volumes add up to the intervals' lengths. A line's ends
/// meet the walls across `axis` at ℓ/2n; a wall slanted to the axis is met
/// along the axis, not its normal, so fit across channel walls, and leave
/// curved bodies to [`conforming_fluid_particles`].
pub fn fitted_fluid_particles<const D: usize>(
    region: &dyn Implicit<D>,
    solids: Option<&dyn Implicit<D>>,
    lattice: &Lattice<D>,
    axis: usize,
) -> Vec<FluidParticle<D>> {
    assert!(axis < D, "axis {axis} of a {D}-dimensional lattice");
    let dx = lattice.spacing;
    let bounds = region.bounds();
    // One lattice point per line: the cross-section's points, at the
    // lattice's first position along `axis`.
    let mut section = bounds;
    section.lower[axis] = lattice.origin[axis];
    section.upper[axis] = lattice.origin[axis] + dx;
    let is_fluid = |x: &Point<D>| region.distance(x) < 0.0 && solids.is_none_or(|s| s.distance(x) > 0.0);
    let mut out = Vec::new();
    for start in lattice.points_in(&section) {
        let along = |t: f64| {
            let mut x = start;
            x[axis] = t;
            x
        };
        for (a, b) in intervals(
            |t| is_fluid(&along(t)),
            bounds.lower[axis],
            bounds.upper[axis],
            dx / 16.0,
        ) {
            let n = ((b - a) / dx).round() as usize;
            let step = (b - a) / n.max(1) as f64;
            out.extend((0..n).map(|k| FluidParticle {
                position: along(a + (k as f64 + 0.5) * step),
                volume: dx.powi(D as i32 - 1) * step,
            }));
        }
    }
    out
}

/// The intervals of [lower, upper] where `inside` holds, their ends found
/// by bisection between samples `step` apart (an interval shorter than
/// `step` may be missed: it holds no particle).
fn intervals(inside: impl Fn(f64) -> bool, lower: f64, upper: f64, step: f64) -> Vec<(f64, f64)> {
    let edge = |mut a: f64, mut b: f64| {
        // inside(a) != inside(b); narrow to the crossing.
        let at_a = inside(a);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if inside(m) == at_a {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    };
    let samples = ((upper - lower) / step).ceil() as usize + 2;
    let t = |k: usize| lower - step + k as f64 * step;
    let mut out = Vec::new();
    let mut open = None;
    let mut before = inside(t(0));
    for k in 1..=samples {
        let now = inside(t(k));
        match (before, now, open) {
            (false, true, _) => open = Some(edge(t(k - 1), t(k))),
            (true, false, Some(a)) => {
                out.push((a, edge(t(k - 1), t(k))));
                open = None;
            }
            _ => {}
        }
        before = now;
    }
    out
}

/// The points of each connected piece of the level curve f = `level` inside
/// `window`, n = round(L/Δx) of them evenly spaced in arc length and
/// projected onto the curve, each with the area (L/n)·Δx of its strip.
fn offset_curve_points(
    solid: &dyn Implicit<2>,
    level: f64,
    window: &Aabb<2>,
    spacing: f64,
) -> Vec<Vec<(Point<2>, f64)>> {
    level_curves(solid, level, window, 0.25 * spacing)
        .into_iter()
        .map(|curve| {
            let length = curve.length();
            let n = (length / spacing).round().max(1.0) as usize;
            let step = length / n as f64;
            let phase = if curve.closed { 0.0 } else { 0.5 };
            (0..n)
                .map(|k| {
                    let x = project(solid, curve.point_at((k as f64 + phase) * step), level);
                    (x, step * spacing)
                })
                .collect()
        })
        .collect()
}

/// The lattice-band variant: every point of `lattice` inside `window` with
/// −`depth` < f ≤ 0, standing for Δx^D each.
pub fn wall_lattice_band<const D: usize>(
    solid: &dyn Implicit<D>,
    window: &Aabb<D>,
    lattice: &Lattice<D>,
    depth: f64,
) -> Vec<WallParticle<D>> {
    lattice
        .points_in(window)
        .into_iter()
        .filter_map(|x| {
            let f = solid.distance(&x);
            (-depth < f && f <= 0.0).then(|| WallParticle {
                position: x,
                normal: solid.gradient(&x),
                depth: -f,
                volume: lattice.spacing.powi(D as i32),
                layer: 0,
                piece: 0,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{AxisBox, Ball};
    use approx::assert_relative_eq;

    /// The step of §4.3 at the quick spacing: S/Δx = 10, h1/Δx = 10.6,
    /// H/Δx = 20.6, the top wall off the lattice (the ends and the step's
    /// face on it).
    fn step_walls() -> (AxisBox<2>, crate::Union<2>, Lattice<2>) {
        let (s, h) = (4.9, 10.1);
        let region = AxisBox::new(Point::<2>::new(-9.8, 0.0), Point::<2>::new(9.8, h));
        let solids = crate::Union(vec![
            Box::new(AxisBox::new(
                Point::<2>::new(-20.0, -5.0),
                Point::<2>::new(0.0, s),
            )) as crate::Solid<2>,
            Box::new(AxisBox::new(
                Point::<2>::new(-20.0, -5.0),
                Point::<2>::new(20.0, 0.0),
            )),
            Box::new(AxisBox::new(
                Point::<2>::new(-20.0, h),
                Point::<2>::new(20.0, 15.0),
            )),
        ]);
        let lattice = Lattice {
            origin: Point::<2>::zeros(),
            spacing: 0.49,
        };
        (region, solids, lattice)
    }

    #[test]
    fn fitted_columns_fill_both_channels_of_the_step_from_wall_to_wall() {
        let (region, solids, lattice) = step_walls();
        let fluid = fitted_fluid_particles(&region, Some(&solids), &lattice, 1);
        let area = 19.6 * 10.1 - 9.8 * 4.9;
        let volume: f64 = fluid.iter().map(|p| p.volume).sum();
        assert_relative_eq!(volume, area, max_relative = 1e-9);
        for (x_side, bottom, rows) in [(-0.245, 4.9, 11), (0.245, 0.0, 21)] {
            let mut column: Vec<f64> = fluid
                .iter()
                .filter(|p| (p.position.x - x_side).abs() < 1e-9)
                .map(|p| p.position.y)
                .collect();
            column.sort_by(f64::total_cmp);
            assert_eq!(column.len(), rows, "column at x = {x_side}");
            let spacing = (10.1 - bottom) / rows as f64;
            assert_relative_eq!(column[0] - bottom, 0.5 * spacing, epsilon = 1e-9);
            assert_relative_eq!(10.1 - column[rows - 1], 0.5 * spacing, epsilon = 1e-9);
        }
        // The plain lattice leaves the top wall 1.11Δx from the fluid: 3 % of
        // the channel short.
        let lattice_volume = fluid_particles(&region, Some(&solids), &lattice).len() as f64 * 0.49 * 0.49;
        assert!(
            lattice_volume < 0.975 * area,
            "lattice {lattice_volume} of {area}"
        );
    }

    #[test]
    fn fitted_columns_between_walls_on_the_lattice_are_the_lattice() {
        let region = AxisBox::new(Point::<2>::new(-1.0, 0.0), Point::<2>::new(1.0, 1.0));
        let solids = AxisBox::new(Point::<2>::new(-2.0, -1.0), Point::<2>::new(2.0, 0.0));
        let lattice = Lattice {
            origin: Point::<2>::zeros(),
            spacing: 0.05,
        };
        let fitted = fitted_fluid_particles(&region, Some(&solids), &lattice, 1);
        let plain = fluid_particles(&region, Some(&solids), &lattice);
        assert_eq!(fitted.len(), plain.len());
        for x in &plain {
            let nearest = fitted
                .iter()
                .map(|p| (p.position - x).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-9,
                "lattice point {x:?} off the fitted fill by {nearest}"
            );
        }
        assert!(fitted.iter().all(|p| (p.volume - 0.0025).abs() < 1e-12));
    }

    #[test]
    fn three_dimensional_lattice_band_and_fluid_fill_have_the_right_volumes() {
        let dx = 0.01;
        let lattice = Lattice {
            origin: Point::<3>::zeros(),
            spacing: dx,
        };
        let ball = Ball::new(Point::<3>::repeat(0.5), 0.3);
        let window = Aabb::new(Point::<3>::repeat(0.1), Point::<3>::repeat(0.9));
        let band = wall_lattice_band(&ball, &window, &lattice, 0.1);
        let shell: f64 = band.iter().map(|w| w.volume).sum();
        let exact = 4.0 / 3.0 * std::f64::consts::PI * (0.3f64.powi(3) - 0.2f64.powi(3));
        assert!((shell / exact - 1.0).abs() < 0.01, "shell {shell} vs {exact}");
        let region = AxisBox::new(Point::<3>::repeat(0.1), Point::<3>::repeat(0.9));
        let fluid = fluid_particles(&region, Some(&ball), &lattice);
        // A lattice samples the region at least Δx/2 from a curved surface
        // without bias: its volume is that of the box less a ball of r + Δx/2.
        let volume = fluid.len() as f64 * dx.powi(3);
        let exact = 0.8f64.powi(3) - 4.0 / 3.0 * std::f64::consts::PI * (0.3 + 0.5 * dx).powi(3);
        assert!((volume / exact - 1.0).abs() < 0.01, "fluid {volume} vs {exact}");
    }
}
