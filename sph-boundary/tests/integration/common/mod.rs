//! Scenes for the wall tests: fluid and walls generated from implicit solids.

#![allow(dead_code)]

pub mod open_channel;
pub mod open_channel_flow;
pub mod tank;

use sph_boundary::{wall_particles, BufferLog, BufferRole, OpenBoundary, Threshold, Wall, WallCondition};
use sph_core::prelude::*;
use sph_geometry::{fluid_particles, wall_layers, Aabb, FluidParticle, Implicit, Lattice, Point};

/// Fluid particles of volume Δx² on the lattice through the origin inside
/// `region` and clear of `solids`.
pub fn lattice_fluid(
    region: &dyn Implicit<2>,
    solids: Option<&dyn Implicit<2>>,
    dx: f64,
) -> Vec<FluidParticle<2>> {
    let lattice = Lattice {
        origin: Point::<2>::zeros(),
        spacing: dx,
    };
    fluid_particles(region, solids, &lattice)
        .into_iter()
        .map(|position| FluidParticle {
            position,
            volume: dx * dx,
        })
        .collect()
}

/// An inflow (group 10) at x = 0 and an outflow (group 11) at x = `length`,
/// both of width `width`, with everything evolved.
pub fn channel_buffers(length: f64, width: f64) -> (OpenBoundary<2>, OpenBoundary<2>) {
    let upstream = Threshold::new(Point::<2>::zeros(), Vector::<2>::new(-1.0, 0.0));
    let downstream = Threshold::new(Point::<2>::new(length, 0.0), Vector::<2>::new(1.0, 0.0));
    (
        OpenBoundary::new("inflow", BufferRole::Inflow, 10, upstream, width),
        OpenBoundary::new("outflow", BufferRole::Outflow, 11, downstream, width),
    )
}

/// Claims the buffers' particles from the fluid, records their bookkeeping
/// and adds them to `sim`; returns the (inflow, outflow) series.
pub fn attach_buffers(
    sim: &mut Simulation<2>,
    mut inflow: OpenBoundary<2>,
    mut outflow: OpenBoundary<2>,
) -> (BufferLog, BufferLog) {
    inflow.claim(sim.particles_mut());
    outflow.claim(sim.particles_mut());
    let logs = (inflow.record(), outflow.record());
    sim.add_boundary(Box::new(inflow));
    sim.add_boundary(Box::new(outflow));
    logs
}

/// One wall of a scene: its solid, condition and (optional) velocity.
pub struct WallSpec {
    pub solid: Box<dyn Implicit<2>>,
    pub condition: WallCondition,
    pub velocity: Vector<2>,
}

/// Builds a simulation of `fluid` (with `density(x)` as initial density and
/// `velocity(x)` as initial velocity) and `walls`, whose particles are
/// generated inside `window` to the depth of the kernel support. Returns the
/// simulation and the walls' groups (1, 2, …).
pub fn simulation(
    fluid: &[FluidParticle<2>],
    density: impl Fn(&Point<2>) -> f64,
    velocity: impl Fn(&Point<2>) -> Vector<2>,
    walls: Vec<WallSpec>,
    window: &Aabb<2>,
    parameters: Parameters<2>,
    periodicity: Periodicity<2>,
) -> (Simulation<2>, Vec<Wall<2>>) {
    let mut particles = Particles::new();
    for f in fluid {
        let rho = density(&f.position);
        particles.push(Particle {
            position: f.position,
            velocity: velocity(&f.position),
            density: rho,
            pressure: 0.0,
            mass: rho * f.volume,
            kind: ParticleKind::Fluid,
            group: 0,
        });
    }
    let mut built = Vec::new();
    for (k, spec) in walls.into_iter().enumerate() {
        let group = k as u32 + 1;
        let generated = wall_layers(
            spec.solid.as_ref(),
            window,
            parameters.particle_spacing,
            parameters.support_radius(),
        );
        for p in wall_particles(&generated, group, parameters.reference_density) {
            particles.push(Particle {
                velocity: spec.velocity,
                ..p
            });
        }
        built.push(
            Wall::new(&format!("wall {group}"), group, spec.solid, spec.condition).moving(spec.velocity),
        );
    }
    let sim = Simulation::new(particles, parameters, periodicity).expect("valid scene");
    (sim, built)
}

/// Mean of `value` over the fluid particles in each horizontal row of
/// height `dx` starting at y = 0: (mean y, mean value) per row.
pub fn row_means(p: &Particles<2>, dx: f64, rows: usize, value: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    row_means_in(p, dx, rows, value, |_| true)
}

/// [`row_means`] over the fluid particles at positions where `within` holds.
pub fn row_means_in(
    p: &Particles<2>,
    dx: f64,
    rows: usize,
    value: impl Fn(usize) -> f64,
    within: impl Fn(&Vector<2>) -> bool,
) -> Vec<(f64, f64)> {
    let mut sums = vec![(0.0, 0.0, 0usize); rows];
    for i in 0..p.len() {
        if p.kind[i] != ParticleKind::Fluid || !within(&p.position[i]) {
            continue;
        }
        let row = (p.position[i].y / dx).floor();
        if row >= 0.0 && (row as usize) < rows {
            let s = &mut sums[row as usize];
            s.0 += p.position[i].y;
            s.1 += value(i);
            s.2 += 1;
        }
    }
    sums.into_iter()
        .filter(|s| s.2 > 0)
        .map(|(y, v, n)| (y / n as f64, v / n as f64))
        .collect()
}

/// Relative L2 distance between measured and exact row values.
pub fn relative_l2(rows: &[(f64, f64)], exact: impl Fn(f64) -> f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for &(y, v) in rows {
        num += (v - exact(y)).powi(2);
        den += exact(y).powi(2);
    }
    (num / den).sqrt()
}
