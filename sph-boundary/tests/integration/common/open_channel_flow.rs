//! The viscous open-channel flow of the paper's §4.1: water of depth H on a
//! bed of slope s0, a free surface on top, an inflow buffer upstream and an
//! outflow buffer downstream, L = 2H between the thresholds.

use super::{attach_buffers, channel_buffers, lattice_fluid, simulation, WallSpec};
use sph_boundary::{BufferLog, Prescription, WallCondition};
use sph_core::prelude::*;
use sph_geometry::{Aabb, AxisBox, Point};

/// Depth H (m).
pub const DEPTH: f64 = 1.0;
/// Length between the thresholds, L = 2H (m).
pub const LENGTH: f64 = 2.0 * DEPTH;
/// Bed slope s0.
pub const SLOPE: f64 = 0.001;
/// Gravity (m/s²).
pub const G: f64 = 9.81;
/// Water density (kg/m³).
pub const RHO: f64 = 1000.0;

/// The inflow's treatment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Inflow {
    /// The paper's: u and p of Eq. 12 imposed on every inflow particle for
    /// the whole run; the outflow evolved.
    Proposed,
    /// Federico et al. (2012): each buffer particle keeps the values it had
    /// on entering its buffer (at the start, those of Eq. 12), inflow and
    /// outflow alike.
    Federico,
}

/// The flow: Reynolds number, resolution and inflow.
pub struct Settings {
    /// Re = ρUH/μ, U the mean velocity (Eq. 10–11).
    pub reynolds: f64,
    /// Particles across the depth.
    pub across: usize,
    /// The inflow's treatment.
    pub inflow: Inflow,
}

/// Kinematic viscosity for the Reynolds number: U = g s0 H²/(3ν), Re = UH/ν.
pub fn viscosity(reynolds: f64) -> f64 {
    (G * SLOPE * DEPTH.powi(3) / (3.0 * reynolds)).sqrt()
}

/// Eq. 9: u(y) = g s0 (2Hy − y²)/(2ν).
pub fn velocity(y: f64, nu: f64) -> f64 {
    G * SLOPE * (2.0 * DEPTH * y - y * y) / (2.0 * nu)
}

/// The hydrostatic pressure ρ g (H − y). (Eq. 12 prints ρg(y − H), negative
/// under the surface: a sign slip.)
pub fn pressure(y: f64) -> f64 {
    RHO * G * (DEPTH - y)
}

/// The channel at t = 0; returns the simulation and the (inflow, outflow)
/// bookkeeping series.
///
/// Decision: c0 = 10 √(gH), not the paper's 10 u(H). The paper's own Eq. 4
/// asks for c0 ≥ 10 max(U_max, √(p_max/ρ0)); at Re = 10, 10 u(H) = 2.7 m/s
/// against √(gH) = 3.1 m/s, which would compress the bed's water by 130 %.
/// The shifting's Mach number (Eq. 6) is the flow's, u(H)/c0.
pub fn open_channel_flow(settings: &Settings) -> (Simulation<2>, BufferLog, BufferLog) {
    let nu = viscosity(settings.reynolds);
    let dx = DEPTH / settings.across as f64;
    let surface_speed = velocity(DEPTH, nu);
    let c0 = 10.0 * (G * DEPTH).sqrt().max(surface_speed);
    let mut parameters = Parameters::<2>::new(dx, c0, surface_speed, RHO * nu);
    parameters.reference_density = RHO;
    parameters.body_force = Vector::<2>::new(G * SLOPE, -G);
    parameters.free_surface = Some(FreeSurfaceParameters::default());
    let r = parameters.support_radius();
    let region = AxisBox::new(Point::<2>::new(-r, 0.0), Point::<2>::new(LENGTH + r, DEPTH));
    let fluid = lattice_fluid(&region, None, dx);
    let bed = WallSpec {
        solid: Box::new(AxisBox::new(
            Point::<2>::new(-r - 1.0, -1.0),
            Point::<2>::new(LENGTH + r + 1.0, 0.0),
        )),
        condition: WallCondition::NoSlip,
        velocity: Vector::zeros(),
    };
    let window = Aabb::new(
        Point::<2>::new(-2.0 * r, -r),
        Point::<2>::new(LENGTH + 2.0 * r, DEPTH),
    );
    let eos = EquationOfState {
        sound_speed: c0,
        reference_density: RHO,
        background_pressure: 0.0,
    };
    let (mut sim, built) = simulation(
        &fluid,
        |x| eos.density(pressure(x.y)),
        |x| Vector::<2>::new(velocity(x.y, nu), 0.0),
        vec![bed],
        &window,
        parameters,
        Periodicity::none(),
    );
    for w in built {
        sim.add_boundary(Box::new(w));
    }
    let (mut inflow, mut outflow) = channel_buffers(LENGTH, r);
    match settings.inflow {
        Inflow::Proposed => {
            inflow = inflow
                .velocity(Prescription::Prescribed(Box::new(move |x, _| {
                    Vector::<2>::new(velocity(x.y, nu), 0.0)
                })))
                .pressure(Prescription::Prescribed(Box::new(|x, _| pressure(x.y))));
        }
        Inflow::Federico => {
            inflow = inflow
                .velocity(Prescription::Frozen)
                .pressure(Prescription::Frozen);
            outflow = outflow
                .velocity(Prescription::Frozen)
                .pressure(Prescription::Frozen);
        }
    }
    let logs = attach_buffers(&mut sim, inflow, outflow);
    (sim, logs.0, logs.1)
}

/// Eq. 13 at x = `station`: the mean over the rows of the fluid particles
/// within Δx of the station of ((u_a − u_n)/u_a)², in per cent.
pub fn msep(p: &Particles<2>, across: usize, nu: f64, station: f64) -> f64 {
    let dx = DEPTH / across as f64;
    let rows = super::row_means_in(p, dx, across, |i| p.velocity[i].x, |x| (x.x - station).abs() < dx);
    let sum: f64 = rows
        .iter()
        .map(|&(y, u)| ((velocity(y, nu) - u) / velocity(y, nu)).powi(2))
        .sum();
    100.0 * sum / rows.len() as f64
}
