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
/// next to the wall. Surfaces that the lattice fits exactly (the channel
/// walls and the step, whose corners sit on lattice points) keep the
/// lattice: offset curves of a concave fluid corner turn sharply, and
/// evenly spaced points on them fall off the lattice (3 % off one at the
/// step's foot).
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
