//! A plane channel between no-slip plates with an inflow buffer upstream
//! and an outflow buffer downstream, not periodic: the open-boundary scenes.

use super::{attach_buffers, channel_buffers, lattice_fluid, simulation, WallSpec};
use sph_boundary::{BufferLog, NonReflecting, OpenBoundary, Prescription, WallCondition};
use sph_core::prelude::*;
use sph_geometry::{Aabb, AxisBox, Point};

/// Channel height H (m).
pub const HEIGHT: f64 = 1.0;
/// Length of the fluid region between the thresholds (m).
pub const LENGTH: f64 = 3.0;

/// What drives the channel and what its buffers impose.
pub struct Settings {
    /// Particles across the channel.
    pub across: usize,
    /// Kinematic viscosity (m²/s).
    pub viscosity: f64,
    /// Velocity scale of the parameters and c0/10 (m/s).
    pub velocity_scale: f64,
    /// Body force along the channel as a function of time (m/s²).
    pub body_force: fn(f64) -> f64,
    /// Initial velocity u(y) along the channel.
    pub initial_velocity: fn(f64) -> f64,
    /// The inflow's velocity prescription (evolved if `None`).
    pub inflow_velocity: Option<fn(f64, f64) -> f64>,
    /// The inflow's pressure prescription (evolved if `None`).
    pub inflow_pressure: Option<f64>,
    /// The outflow's pressure prescription (evolved if `None`).
    pub outflow_pressure: Option<f64>,
    /// What the plates impose.
    pub walls: WallCondition,
    /// Particle shifting on or off.
    pub shifting: bool,
    /// Whether both buffers are guided (`OpenBoundary::guided`).
    pub guided: bool,
    /// With a relaxation time τ, the inflow and outflow pressures are
    /// non-reflecting levels (`NonReflecting`) instead of held values.
    pub non_reflecting: Option<f64>,
}

fn plate(y0: f64, y1: f64, reach: f64) -> Box<AxisBox<2>> {
    Box::new(AxisBox::new(
        Point::<2>::new(-reach - 1.0, y0),
        Point::<2>::new(LENGTH + reach + 1.0, y1),
    ))
}

/// The channel, its buffers claimed from one lattice over [−R, L + R] × [0, H];
/// returns the simulation and the (inflow, outflow) bookkeeping series.
pub fn open_channel(settings: &Settings) -> (Simulation<2>, BufferLog, BufferLog) {
    let dx = HEIGHT / settings.across as f64;
    let mut parameters = Parameters::<2>::new(
        dx,
        10.0 * settings.velocity_scale,
        settings.velocity_scale,
        1000.0 * settings.viscosity,
    );
    parameters.body_force = Vector::<2>::new((settings.body_force)(0.0), 0.0);
    parameters.shifting.enabled = settings.shifting;
    let r = parameters.support_radius();
    let region = AxisBox::new(Point::<2>::new(-r, 0.0), Point::<2>::new(LENGTH + r, HEIGHT));
    let fluid = lattice_fluid(&region, None, dx);
    let walls = vec![
        WallSpec {
            solid: plate(-1.0, 0.0, r),
            condition: settings.walls,
            velocity: Vector::zeros(),
        },
        WallSpec {
            solid: plate(HEIGHT, HEIGHT + 1.0, r),
            condition: settings.walls,
            velocity: Vector::zeros(),
        },
    ];
    let window = Aabb::new(
        Point::<2>::new(-2.0 * r, -r),
        Point::<2>::new(LENGTH + 2.0 * r, HEIGHT + r),
    );
    let initial = settings.initial_velocity;
    let (mut sim, built) = simulation(
        &fluid,
        |_| 1000.0,
        |x| Vector::<2>::new(initial(x.y), 0.0),
        walls,
        &window,
        parameters,
        Periodicity::none(),
    );
    for w in built {
        sim.add_boundary(Box::new(w));
    }
    let (mut inflow, mut outflow) = channel_buffers(LENGTH, r);
    if let Some(profile) = settings.inflow_velocity {
        inflow = inflow.velocity(Prescription::Prescribed(Box::new(move |x, t| {
            Vector::<2>::new(profile(x.y, t), 0.0)
        })));
    }
    let pressure = |buffer: OpenBoundary<2>, p: Option<f64>| match (p, settings.non_reflecting) {
        (None, _) => buffer,
        (Some(p), None) => buffer.pressure(Prescription::Prescribed(Box::new(move |_, _| p))),
        (Some(p), Some(tau)) => buffer.non_reflecting(NonReflecting {
            pressure: p,
            relaxation_time: tau,
        }),
    };
    inflow = pressure(inflow, settings.inflow_pressure);
    outflow = pressure(outflow, settings.outflow_pressure);
    if settings.guided {
        (inflow, outflow) = (inflow.guided(), outflow.guided());
    }
    let logs = attach_buffers(&mut sim, inflow, outflow);
    (sim, logs.0, logs.1)
}
