//! Fluid and wall particles of the paper's geometries (a confined channel,
//! the open channel's bed, the cylinder in its channel, the backward-facing
//! step), checked for spacing, clearance, kernel coverage and volume.

use sph_geometry::channels::{backward_facing_step, channel_bed, cylinder_in_channel, straight_channel};
use sph_geometry::{
    conforming_fluid_particles, fluid_particles, wall_lattice_band, wall_layers, Aabb, AxisBox, Ball,
    FluidParticle, Implicit, Lattice, Point, Union, WallParticle,
};
use std::f64::consts::PI;

/// Wendland C2 in 2D, W(r, h) = 7/(4πh²) (1 − q/2)⁴ (2q + 1), support 2h.
fn wendland(r: f64, h: f64) -> f64 {
    let q = r / h;
    let a = (1.0 - 0.5 * q).max(0.0);
    7.0 / (4.0 * PI * h * h) * a.powi(4) * (2.0 * q + 1.0)
}

struct Scene {
    name: &'static str,
    solids: Union<2>,
    fluid: Vec<FluidParticle<2>>,
    walls: Vec<WallParticle<2>>,
    spacing: f64,
    /// Fluid domain (without solids removed).
    domain: Aabb<2>,
    /// Area of the fluid region.
    fluid_area: f64,
}

/// The scene of `solids` in `domain`; the fluid follows `curved` (if any)
/// and fills the rest on the lattice.
fn scene(
    name: &'static str,
    solids: Union<2>,
    curved: Option<&dyn Implicit<2>>,
    domain: Aabb<2>,
    spacing: f64,
    fluid_area: f64,
) -> Scene {
    let depth = 4.0 * spacing; // covers R = 2h for h up to 2Δx
    let region = AxisBox::new(domain.lower, domain.upper);
    let lattice = Lattice {
        origin: Point::<2>::zeros(),
        spacing,
    };
    // The seam with the lattice lies beyond the support (2R) of every fluid
    // particle within R of a wall.
    let fluid = match curved {
        Some(c) => conforming_fluid_particles(&region, &solids, c, &lattice, 2.0 * depth + spacing),
        None => fluid_particles(&region, Some(&solids), &lattice)
            .into_iter()
            .map(|position| FluidParticle {
                position,
                volume: spacing * spacing,
            })
            .collect(),
    };
    let mut window = domain;
    window.lower.y -= depth;
    window.upper.y += depth;
    let walls = wall_layers(&solids, &window, spacing, depth);
    Scene {
        name,
        solids,
        fluid,
        walls,
        spacing,
        domain,
        fluid_area,
    }
}

fn channel() -> Scene {
    let dx = 0.05;
    let domain = Aabb::new(Point::<2>::new(0.0, 0.0), Point::<2>::new(2.0, 1.0));
    scene(
        "channel",
        straight_channel((0.0, 2.0), 1.0, 0.3),
        None,
        domain,
        dx,
        2.0,
    )
}

fn open_channel() -> Scene {
    // The paper's Δx = H/31.25 leaves a quarter row at the free surface;
    // a whole number of rows across the depth keeps the area exact.
    let dx = 1.0 / 32.0;
    let domain = Aabb::new(Point::<2>::new(0.0, 0.0), Point::<2>::new(2.0, 1.0));
    scene(
        "open channel",
        channel_bed((0.0, 2.0), 0.3),
        None,
        domain,
        dx,
        2.0,
    )
}

fn cylinder() -> Scene {
    let d = 0.1;
    let dx = d / 20.0;
    let domain = Aabb::new(Point::<2>::new(0.0, 0.0), Point::<2>::new(15.0 * d, 8.0 * d));
    let centre = Point::<2>::new(5.0 * d, 4.0 * d);
    let solids = cylinder_in_channel((0.0, 15.0 * d), 8.0 * d, centre, d, 0.3 * d);
    let body = Ball::new(centre, 0.5 * d);
    scene(
        "cylinder",
        solids,
        Some(&body),
        domain,
        dx,
        120.0 * d * d - PI * d * d / 4.0,
    )
}

fn step() -> Scene {
    // Armaly's step S = 4.9, inlet 5.2; Δx = 0.1 puts both walls on the lattice.
    let dx = 0.1;
    let domain = Aabb::new(Point::<2>::new(-6.0, 0.0), Point::<2>::new(12.0, 10.1));
    let solids = backward_facing_step((-6.0, 12.0), 0.0, 4.9, 5.2, 1.0);
    scene("step", solids, None, domain, dx, 6.0 * 5.2 + 12.0 * 10.1)
}

fn scenes() -> Vec<Scene> {
    vec![channel(), open_channel(), cylinder(), step()]
}

#[test]
fn wall_particles_are_evenly_spaced_along_every_layer() {
    for s in scenes() {
        let mut checked = 0;
        for pair in s.walls.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            // Consecutive particles of one piece, where the layer runs straight
            // or curves gently (it may turn sharply inside a convex corner).
            if a.piece != b.piece || a.normal.dot(&b.normal) < (10f64).to_radians().cos() {
                continue;
            }
            let gap = (a.position - b.position).norm();
            assert!(
                (gap / s.spacing - 1.0).abs() < 0.05,
                "{}: spacing {:.4} Δx on layer {} at {:?}",
                s.name,
                gap / s.spacing,
                a.layer,
                a.position
            );
            checked += 1;
        }
        assert!(checked > 100, "{}: only {checked} spacings checked", s.name);
    }
}

#[test]
fn cylinder_layers_are_concentric_rings_with_exact_normals() {
    let s = cylinder();
    let (centre, r, dx) = (Point::<2>::new(0.5, 0.4), 0.05, s.spacing);
    for layer in 0..4u32 {
        let ring: Vec<_> = s
            .walls
            .iter()
            .filter(|w| w.layer == layer && (w.position - centre).norm() < 2.0 * r)
            .collect();
        let r_k = r - (layer as f64 + 0.5) * dx;
        assert_eq!(ring.len(), (2.0 * PI * r_k / dx).round() as usize, "ring {layer}");
        for w in ring {
            let radial = (w.position - centre) / (w.position - centre).norm();
            assert!(
                (w.normal - radial).norm() < 1e-12,
                "ring {layer}: normal {}",
                w.normal
            );
            assert!(
                ((w.position - centre).norm() - r_k).abs() < 1e-12,
                "ring {layer}: radius"
            );
        }
    }
}

#[test]
fn fluid_particles_keep_half_a_spacing_from_every_surface() {
    for s in scenes() {
        for x in s.fluid.iter().map(|p| &p.position) {
            let f = s.solids.distance(x);
            assert!(
                f >= 0.5 * s.spacing * (1.0 - 1e-9),
                "{}: fluid particle at {x:?} has f = {f}",
                s.name
            );
        }
        for w in &s.walls {
            assert!(
                w.depth > 0.0 && s.solids.distance(&w.position) < 0.0,
                "{}: wall particle outside",
                s.name
            );
        }
    }
}

#[test]
fn fluid_particle_volume_equals_the_fluid_area() {
    for s in scenes() {
        let volume: f64 = s.fluid.iter().map(|p| p.volume).sum();
        assert!(
            (volume / s.fluid_area - 1.0).abs() < 0.01,
            "{}: particle volume {volume} vs area {}",
            s.name,
            s.fluid_area
        );
    }
}

/// Σ_j V_j W_ij over fluid and wall particles, for the fluid particles
/// within R of a wall and at least R from the open ends of the domain.
fn worst_coverage(s: &Scene, h: f64) -> (f64, Point<2>) {
    let radius = 2.0 * h;
    let mut sources: Vec<(Point<2>, f64)> = s.fluid.iter().map(|p| (p.position, p.volume)).collect();
    sources.extend(s.walls.iter().map(|w| (w.position, w.volume)));
    let mut worst = (0.0, Point::<2>::zeros());
    for x in s.fluid.iter().map(|p| &p.position) {
        let near_wall = s.solids.distance(x) < radius;
        let away_from_ends = x.x - s.domain.lower.x > radius && s.domain.upper.x - x.x > radius;
        if !(near_wall && away_from_ends) {
            continue;
        }
        let sum: f64 = sources
            .iter()
            .filter(|(y, _)| (x - y).norm_squared() < radius * radius)
            .map(|(y, v)| v * wendland((x - y).norm(), h))
            .sum();
        if (sum - 1.0).abs() > worst.0 {
            worst = ((sum - 1.0).abs(), *x);
        }
    }
    worst
}

#[test]
fn fluid_and_wall_particles_cover_the_kernel_support_next_to_every_wall() {
    for s in scenes() {
        for ratio in [1.5, 2.0] {
            let (error, at) = worst_coverage(&s, ratio * s.spacing);
            println!(
                "{} h = {ratio}Δx: worst |Σ V W − 1| = {:.3} %",
                s.name,
                100.0 * error
            );
            assert!(
                error < 0.02,
                "{} (h = {ratio}Δx): Σ V W off by {:.2} % at {at:?}",
                s.name,
                100.0 * error
            );
        }
    }
}

#[test]
fn the_lattice_band_variant_covers_the_cylinder_less_well_than_offset_layers() {
    let layered = cylinder();
    let mut band = cylinder();
    let lattice = Lattice {
        origin: Point::<2>::zeros(),
        spacing: band.spacing,
    };
    let mut window = band.domain;
    window.lower.y -= 4.0 * band.spacing;
    window.upper.y += 4.0 * band.spacing;
    band.walls = wall_lattice_band(&band.solids, &window, &lattice, 4.0 * band.spacing);
    band.fluid = fluid_particles(
        &AxisBox::new(band.domain.lower, band.domain.upper),
        Some(&band.solids),
        &lattice,
    )
    .into_iter()
    .map(|position| FluidParticle {
        position,
        volume: band.spacing * band.spacing,
    })
    .collect();
    let h = 1.5 * band.spacing;
    let (layers_error, _) = worst_coverage(&layered, h);
    let (band_error, _) = worst_coverage(&band, h);
    println!(
        "cylinder h = 1.5Δx: offset layers {:.2} %, lattice band {:.2} %",
        100.0 * layers_error,
        100.0 * band_error
    );
    assert!(band_error > 2.0 * layers_error);
}
