//! Scenes in one JSON file: the numerics ([`Parameters`]), the domain, the
//! fluid regions with their initial state, the walls, the open boundaries
//! with their modes, the run length and the outputs. A scene turns on only
//! what it names: free-surface detection only with `parameters.free_surface`,
//! a wall pass only with `walls`, a body force only with
//! `parameters.body_force`.
//!
//! Every field is checked before anything runs ([`Scene::validate`],
//! [`Scene::build`]); an error names the field as spelled in the file, the
//! value given and what is allowed. Unknown and missing fields are refused
//! by the parser, with their line and column.

use serde::{Deserialize, Serialize};
use sph_boundary::{
    wall_particles, BufferLog, BufferRole, ForceHistory, NonReflecting, NonReflectingSurface, OpenBoundary,
    Prescription, Threshold, Wall, WallCondition,
};
use sph_core::prelude::*;
use sph_geometry::{
    fitted_fluid_particles, fluid_particles, wall_layers, Aabb, AxisBox, Ball, Difference, FluidParticle,
    HalfSpace, Implicit, Intersection, Lattice, Point, Polygon, Solid, Union,
};
use std::fmt;
use std::path::Path;

/// A scene: everything a run needs (module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name of the run (output files carry it).
    pub name: String,
    /// What the scene is, where it comes from, and the choices it makes.
    #[serde(default)]
    pub description: String,
    /// Numerics and fluid properties.
    pub parameters: Parameters<2>,
    /// The region particles live in (walls are generated inside it).
    pub domain: Domain,
    /// Fluid regions with their initial state.
    pub fluid: Vec<FluidRegion>,
    /// Solid walls.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Inflow and outflow buffers.
    #[serde(default)]
    pub open_boundaries: Vec<OpenBoundarySpec>,
    /// Initial particle packing of the fluid before the first step (none if
    /// absent; [`Packing`]).
    #[serde(default)]
    pub packing: Option<Packing>,
    /// How long to run.
    pub run: RunSpec,
    /// What to write.
    #[serde(default)]
    pub output: OutputSpec,
}

/// The box particles live in, and its periodic axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower corner (m).
    pub lower: [f64; 2],
    /// Upper corner (m).
    pub upper: [f64; 2],
    /// Whether x and y wrap around.
    #[serde(default)]
    pub periodic: [bool; 2],
}

/// An implicit solid or region, with constructive solid geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// An axis-aligned box.
    Box {
        /// Lower corner.
        lower: [f64; 2],
        /// Upper corner.
        upper: [f64; 2],
    },
    /// A disc.
    Ball {
        /// Centre.
        centre: [f64; 2],
        /// Radius.
        radius: f64,
    },
    /// The side of a line opposite to its normal.
    HalfSpace {
        /// A point of the line.
        point: [f64; 2],
        /// Outward normal.
        normal: [f64; 2],
    },
    /// A simple polygon, vertices in order.
    Polygon {
        /// Its vertices.
        vertices: Vec<[f64; 2]>,
    },
    /// Inside any of the shapes.
    Union(Vec<Shape>),
    /// Inside all of the shapes.
    Intersection(Vec<Shape>),
    /// Inside `keep` and outside `cut`.
    Difference {
        /// The shape cut from.
        keep: std::boxed::Box<Shape>,
        /// The shape removed.
        cut: std::boxed::Box<Shape>,
    },
}

fn point(p: [f64; 2]) -> Point<2> {
    Point::<2>::new(p[0], p[1])
}

impl Shape {
    /// The implicit solid this describes.
    pub fn solid(&self) -> Solid<2> {
        match self {
            Shape::Box { lower, upper } => std::boxed::Box::new(AxisBox::new(point(*lower), point(*upper))),
            Shape::Ball { centre, radius } => std::boxed::Box::new(Ball::new(point(*centre), *radius)),
            Shape::HalfSpace { point: p, normal } => {
                std::boxed::Box::new(HalfSpace::new(point(*p), point(*normal)))
            }
            Shape::Polygon { vertices } => {
                std::boxed::Box::new(Polygon::new(vertices.iter().map(|v| point(*v)).collect()))
            }
            Shape::Union(shapes) => std::boxed::Box::new(Union(shapes.iter().map(Shape::solid).collect())),
            Shape::Intersection(shapes) => {
                std::boxed::Box::new(Intersection(shapes.iter().map(Shape::solid).collect()))
            }
            Shape::Difference { keep, cut } => std::boxed::Box::new(Difference {
                keep: keep.solid(),
                cut: cut.solid(),
            }),
        }
    }
}

/// A scalar field of position and time (pressure).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ScalarField {
    /// The same value everywhere.
    Uniform(f64),
    /// The hydrostatic pressure under a free surface at height `surface`:
    /// p = ρ0 |F_y| (surface − y), F the body force.
    Hydrostatic {
        /// Height of the free surface (m).
        surface: f64,
    },
}

impl Default for ScalarField {
    fn default() -> Self {
        ScalarField::Uniform(0.0)
    }
}

impl ScalarField {
    fn function(&self, parameters: &Parameters<2>) -> impl Fn(&Point<2>, f64) -> f64 + Send + 'static {
        let (field, weight) = (
            self.clone(),
            parameters.reference_density * parameters.body_force.y.abs(),
        );
        move |x, _| match field {
            ScalarField::Uniform(p) => p,
            ScalarField::Hydrostatic { surface } => weight * (surface - x.y),
        }
    }
}

/// A vector field of position and time (velocity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum VectorField {
    /// The same vector everywhere.
    Uniform([f64; 2]),
    /// A parabola across the segment `from`–`to`: 4 s (1 − s) `peak`, s the
    /// position along the segment (zero beyond its ends). From a no-slip bed
    /// to twice the depth it is the open channel's half parabola (Eq. 9).
    Parabolic {
        /// Where the profile is zero.
        from: [f64; 2],
        /// Where it is zero again.
        to: [f64; 2],
        /// The velocity midway.
        peak: [f64; 2],
    },
    /// The divergence-free change from one channel profile to another
    /// along x, between x = `start` and `end`: with ψ_u, ψ_d the stream
    /// functions of the `upstream` and `downstream` profiles (each a
    /// `parabolic` field across y, along x, carrying the same flux), ψ =
    /// (1 − w) ψ_u + w ψ_d, w rising linearly from 0 at `start` to 1 at
    /// `end`, and u = ∂ψ/∂y, v = −∂ψ/∂x = −w′ (ψ_d − ψ_u).
    ///
    /// Why (the step's start at Re = 600): a fluid that starts with the
    /// inflow's flux cannot change from the inlet channel's parabola to the
    /// downstream channel's at the step face: the jump in u there, beside
    /// the face's no-penetration, opens a rarefaction of 4 % of ρ0 within
    /// three steps (the Re = 389 scene, which still starts so, at S/10),
    /// beyond the weakly compressible 1 % for some 40 steps. The
    /// divergence-free transition leaves only the flow's own acceleration
    /// to the pressure: max |ρ − ρ0|/ρ0 0.1–0.4 % to t = 20.
    Transition {
        /// The profile upstream of `start`.
        upstream: std::boxed::Box<VectorField>,
        /// The profile downstream of `end`.
        downstream: std::boxed::Box<VectorField>,
        /// Where the change begins (x).
        start: f64,
        /// Where it is complete (x).
        end: f64,
    },
    /// The potential flow of a uniform stream `velocity` past a circular
    /// cylinder (centre, radius), zero inside it: with z measured from the
    /// centre and q = u∞ + i v∞, u − i v = q̄ − q R²/z². The flow an
    /// impulsive start sets up at t = 0⁺: divergence-free and tangent to
    /// the cylinder, where the stream itself (started at once against the
    /// no-penetration of the cylinder's face) is a water hammer of
    /// ρ c0 U, 5 % of ρ0 at the cylinder scene's Ma = 0.05.
    PastCylinder {
        /// The cylinder's centre.
        centre: [f64; 2],
        /// Its radius.
        radius: f64,
        /// The stream far from it.
        velocity: [f64; 2],
    },
    /// `field` times min(t/duration, 1): a linear ramp from rest.
    Ramped {
        /// Ramp time (s).
        duration: f64,
        /// The field reached at the end of the ramp.
        field: std::boxed::Box<VectorField>,
    },
}

impl Default for VectorField {
    fn default() -> Self {
        VectorField::Uniform([0.0, 0.0])
    }
}

impl VectorField {
    /// The value at `x` and `t`.
    pub fn at(&self, x: &Point<2>, t: f64) -> Vector<2> {
        match self {
            VectorField::Uniform(u) => point(*u),
            VectorField::Parabolic { from, to, peak } => {
                let (a, b) = (point(*from), point(*to));
                let s = (x - a).dot(&(b - a)) / (b - a).norm_squared();
                if (0.0..=1.0).contains(&s) {
                    point(*peak) * (4.0 * s * (1.0 - s))
                } else {
                    Vector::zeros()
                }
            }
            VectorField::Transition {
                upstream,
                downstream,
                start,
                end,
            } => {
                let length = end - start;
                let w = ((x.x - start) / length).clamp(0.0, 1.0);
                let slope = if (*start..*end).contains(&x.x) {
                    1.0 / length
                } else {
                    0.0
                };
                let (psi_u, psi_d) = (
                    upstream.stream_function(x.y).unwrap_or(0.0),
                    downstream.stream_function(x.y).unwrap_or(0.0),
                );
                let u = (1.0 - w) * upstream.at(x, t).x + w * downstream.at(x, t).x;
                Vector::<2>::new(u, -slope * (psi_d - psi_u))
            }
            VectorField::PastCylinder {
                centre,
                radius,
                velocity,
            } => past_cylinder(x - point(*centre), *radius, point(*velocity)),
            VectorField::Ramped { duration, field } => field.at(x, t) * (t / duration).min(1.0),
        }
    }

    /// Refuses a `past_cylinder` field whose radius is not positive.
    fn validate_cylinder(&self, field: &str) -> Result<(), SceneError> {
        match self {
            VectorField::PastCylinder { radius, .. } if !positive(*radius) => Err(refuse(
                format!("{field}.past_cylinder.radius"),
                radius,
                "must be positive",
            )),
            _ => Ok(()),
        }
    }

    /// The stream function ψ(y) = ∫ u dy from the profile's lower end, for a
    /// `parabolic` field across y along x: peak · L · (2s² − 4s³/3), s the
    /// position across it clamped to [0, 1], L its width. None for any
    /// other field.
    fn stream_function(&self, y: f64) -> Option<f64> {
        let VectorField::Parabolic { from, to, peak } = self else {
            return None;
        };
        let across_y = from[0] == to[0] && peak[1] == 0.0 && to[1] > from[1];
        across_y.then(|| {
            let width = to[1] - from[1];
            let s = ((y - from[1]) / width).clamp(0.0, 1.0);
            peak[0] * width * (2.0 * s * s - 4.0 * s * s * s / 3.0)
        })
    }

    /// Refuses a `transition` whose profiles are not parabolic across y
    /// or carry different fluxes, or whose `start` is not before `end`.
    fn validate(&self, field: &str) -> Result<(), SceneError> {
        match self {
            VectorField::Transition {
                upstream,
                downstream,
                start,
                end,
            } => {
                let ordered = start < end;
                if !ordered {
                    return Err(refuse(
                        format!("{field}.transition"),
                        (start, end),
                        "start must be before end",
                    ));
                }
                let fluxes = [upstream, downstream].map(|p| p.stream_function(f64::INFINITY));
                let [Some(a), Some(b)] = fluxes else {
                    return Err(refuse(
                        format!("{field}.transition"),
                        "(its profiles)",
                        "upstream and downstream must be parabolic profiles across y (from and to at one x) \
                         along x (peak [u, 0])",
                    ));
                };
                if (a - b).abs() > 1e-5 * a.abs().max(b.abs()) {
                    return Err(refuse(
                        format!("{field}.transition"),
                        format!("fluxes {a} and {b}"),
                        "the two profiles must carry the same flux (2/3 · peak · width)",
                    ));
                }
                Ok(())
            }
            VectorField::Ramped { field: inner, .. } => inner.validate(field),
            VectorField::PastCylinder { .. } => self.validate_cylinder(field),
            VectorField::Uniform(_) | VectorField::Parabolic { .. } => Ok(()),
        }
    }
}

/// u − i v = q̄ − q R²/z² at z = `r` from the centre of a cylinder of
/// radius `radius` in the stream q = `stream` (complex numbers written out:
/// q R²/z² = R² q conj(z²)/|z|⁴); zero inside the cylinder.
fn past_cylinder(r: Vector<2>, radius: f64, stream: Vector<2>) -> Vector<2> {
    let r2 = r.norm_squared();
    if r2 < radius * radius {
        return Vector::zeros();
    }
    let (zr, zi) = (r.x * r.x - r.y * r.y, 2.0 * r.x * r.y);
    let scale = radius * radius / (r2 * r2);
    let (mr, mi) = (stream.x * zr + stream.y * zi, stream.y * zr - stream.x * zi);
    Vector::<2>::new(stream.x - scale * mr, stream.y + scale * mi)
}

/// One region of fluid on the lattice of spacing Δx through the origin, or
/// fitted along an axis to its walls ([`Fill`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidRegion {
    /// Where the fluid is (minus every wall's solid).
    pub shape: Shape,
    /// Initial velocity (default at rest).
    #[serde(default)]
    pub velocity: VectorField,
    /// Initial pressure (default 0); the density follows from the equation of state.
    #[serde(default)]
    pub pressure: ScalarField,
    /// How the particles are laid (default the lattice).
    #[serde(default)]
    pub fill: Fill,
}

/// How a fluid region's particles are laid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Fill {
    /// On the lattice, at least Δx/2 from every wall
    /// (`sph_geometry::fluid_particles`).
    #[default]
    Lattice,
    /// On the lattice across the axis, and along it n = round(ℓ/Δx)
    /// particles spaced evenly over each line's fluid length ℓ, from wall
    /// to wall (`sph_geometry::fitted_fluid_particles`): for channel walls
    /// across the axis that the lattice does not fit.
    FittedAlong(Axis),
}

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// Axis 0.
    X,
    /// Axis 1.
    Y,
}

impl Axis {
    /// The axis' index.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
        }
    }
}

/// A wall: its solid, condition and velocity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// The solid; its particles fill it to the kernel support inside the domain.
    pub solid: Shape,
    /// No-slip or free-slip.
    pub condition: WallCondition,
    /// Velocity of the wall (m/s; default at rest).
    #[serde(default)]
    pub velocity: [f64; 2],
    /// Whether to record the force on it (Marrone et al. 2013) as a series.
    #[serde(default)]
    pub record_force: bool,
}

/// How a buffer sets one quantity (sph_boundary's [`Prescription`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Mode<F> {
    /// Computed by SPH like the fluid.
    #[default]
    Evolved,
    /// The field on every buffer particle for the whole run.
    Prescribed(F),
    /// The field at the start only, evolved after.
    AtStart(F),
    /// Each particle keeps its value from when it entered (Federico et al. 2012).
    Frozen,
    /// The pressure only: the non-reflecting (characteristic) pressure of
    /// sph_boundary's [`NonReflecting`], `{"pressure": p∞, "relaxation_time": τ}`.
    NonReflecting(NonReflecting),
    /// The pressure only, under a free surface: the non-reflecting level of
    /// sph_boundary's [`NonReflectingSurface`], `{"surface": η∞, "depth": h∞,
    /// "relaxation_time": τ}`.
    NonReflectingSurface(NonReflectingSurface),
    /// The velocity only: a developed flow, each particle moving along the
    /// normal with the fluid's normal velocity beside the threshold at its
    /// place across it (sph_boundary's `Prescription::Developed`).
    Developed,
}

impl<F> Mode<F> {
    /// Whether the mode holds the quantity against the SPH rates (sph_boundary's
    /// held prescriptions): prescribed, frozen or developed.
    fn is_held(&self) -> bool {
        matches!(self, Mode::Prescribed(_) | Mode::Frozen | Mode::Developed)
    }
}

/// An inflow or outflow buffer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OpenBoundarySpec {
    /// Name in messages and outputs.
    pub name: String,
    /// `inflow` or `outflow`.
    pub role: BufferRole,
    /// A point of the threshold.
    pub point: [f64; 2],
    /// Normal from the fluid into the buffer.
    pub normal: [f64; 2],
    /// Half the buffer's extent along the threshold (default: unbounded).
    #[serde(default)]
    pub half_width: Option<f64>,
    /// Buffer width (m); default the kernel support R = κh rounded up to
    /// whole layers of Δx ([`default_buffer_width`]); at least R.
    #[serde(default)]
    pub width: Option<f64>,
    /// How the buffer sets the velocity.
    #[serde(default)]
    pub velocity: Mode<VectorField>,
    /// How the buffer sets the pressure.
    #[serde(default)]
    pub pressure: Mode<ScalarField>,
    /// Whether the buffer's particles move along its normal only
    /// (sph_boundary's `OpenBoundary::guided`; default false): for a developed
    /// duct flow, with an evolved velocity and no free surface.
    #[serde(default)]
    pub guided: bool,
    /// Whether the flux through the buffer is held at its start
    /// (sph_boundary's `OpenBoundary::holding_flux`; default false).
    #[serde(default)]
    pub hold_flux: bool,
}

impl OpenBoundarySpec {
    /// Refuses a zero normal, a buffer narrower than the kernel `support`, a
    /// mode given to the quantity it does not set, the combinations that
    /// cannot hold together, and a level's bad parameters (`free_surface`:
    /// the scene has one); `k` is the boundary's index in the scene's list,
    /// for the field's name.
    fn validate(&self, k: usize, support: f64, free_surface: bool) -> Result<(), SceneError> {
        self.validate_extent(k, support)?;
        self.validate_modes(k, free_surface)?;
        self.validate_levels(k, free_surface)
    }

    /// The normal, the width against the kernel `support` and the half-width.
    fn validate_extent(&self, k: usize, support: f64) -> Result<(), SceneError> {
        let at = |f: &str| format!("open_boundaries[{k}].{f}");
        if !positive(self.normal[0].hypot(self.normal[1])) {
            return Err(refuse(at("normal"), self.normal, "must be a non-zero vector"));
        }
        if let Some(width) = self.width {
            if width < support * (1.0 - 1e-12) {
                return Err(refuse(
                    at("width"),
                    width,
                    format!(
                        "narrower than the kernel support R = κh = {support:e} m; a buffer must be at least R wide"
                    ),
                ));
            }
        }
        if let Some(h) = self.half_width {
            if !positive(h) {
                return Err(refuse(at("half_width"), h, "must be positive"));
            }
        }
        Ok(())
    }

    /// Each mode on a quantity it sets, and the modes that hold together.
    fn validate_modes(&self, k: usize, free_surface: bool) -> Result<(), SceneError> {
        let at = |f: &str| format!("open_boundaries[{k}].{f}");
        if matches!(
            self.velocity,
            Mode::NonReflecting(_) | Mode::NonReflectingSurface(_)
        ) {
            return Err(refuse(
                at("velocity"),
                "non_reflecting",
                "non_reflecting and non_reflecting_surface set the pressure only; the velocity is \
                 evolved, prescribed, at_start, frozen or developed",
            ));
        }
        if matches!(self.pressure, Mode::Developed) {
            return Err(refuse(
                at("pressure"),
                "developed",
                "developed sets the velocity only; the pressure is evolved, prescribed, at_start, \
                 frozen, non_reflecting or non_reflecting_surface",
            ));
        }
        if self.guided && self.velocity.is_held() {
            return Err(refuse(
                at("guided"),
                true,
                "guides an evolved velocity (evolved or at_start); a prescribed, frozen or developed one \
                 is held",
            ));
        }
        if self.hold_flux && self.velocity.is_held() {
            return Err(refuse(
                at("hold_flux"),
                true,
                "holds the flux of an evolved velocity (evolved or at_start); a prescribed, frozen or \
                 developed one sets its own",
            ));
        }
        if self.hold_flux
            && matches!(
                self.pressure,
                Mode::NonReflecting(_) | Mode::NonReflectingSurface(_)
            )
        {
            return Err(refuse(
                at("hold_flux"),
                true,
                "not with a non-reflecting level: a held flux reflects the waves the level lets out; \
                 the pressure is evolved, prescribed, at_start or frozen",
            ));
        }
        if self.guided && free_surface {
            return Err(refuse(
                at("guided"),
                true,
                "not under a free surface: its particles must rise and fall with the level",
            ));
        }
        Ok(())
    }

    /// The parameters of a non-reflecting level.
    fn validate_levels(&self, k: usize, free_surface: bool) -> Result<(), SceneError> {
        let at = |f: &str| format!("open_boundaries[{k}].{f}");
        if let Mode::NonReflecting(c) = self.pressure {
            if !positive(c.relaxation_time) || !c.pressure.is_finite() {
                return Err(refuse(
                    at("pressure.non_reflecting"),
                    c,
                    "relaxation_time must be finite and > 0, pressure finite",
                ));
            }
        }
        if let Mode::NonReflectingSurface(c) = self.pressure {
            if !free_surface {
                return Err(refuse(
                    at("pressure"),
                    "non_reflecting_surface",
                    "a free-surface level needs parameters.free_surface; without one use non_reflecting",
                ));
            }
            if !positive(c.relaxation_time) || !positive(c.depth) || !c.surface.is_finite() {
                return Err(refuse(
                    at("pressure.non_reflecting_surface"),
                    c,
                    "relaxation_time and depth must be finite and > 0, surface finite",
                ));
            }
        }
        Ok(())
    }
}

/// Initial particle packing (`Simulation::pack_fluid`): the fluid at rest
/// is shifted by Eq. 6–8 `iterations` times before the first step, walls
/// and buffers held, and every region's initial state is then imposed at
/// the packed positions (each particle keeping its region and volume). For
/// a lattice cut by a curved wall, whose first layer the background
/// pressure would otherwise push into the gaps at the wall's rings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Packing {
    /// Shifts applied (1 to 10 000).
    pub iterations: usize,
}

/// The largest number of packing iterations a scene may ask for.
pub const MAX_PACKING_ITERATIONS: usize = 10_000;

/// How long to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Simulated end time (s).
    pub end_time: f64,
}

/// What to write, and how often.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// Simulated time between particle snapshots (s); none if absent.
    pub snapshot_interval: Option<f64>,
    /// Steps between particle snapshots, besides (or instead of) the interval.
    pub snapshot_every_steps: Option<u64>,
    /// Simulated time between checkpoints (s); without it a checkpoint is
    /// written only at the end.
    pub checkpoint_interval: Option<f64>,
    /// Points where velocity and pressure are sampled at every snapshot
    /// (`probes.csv`).
    pub probes: Vec<[f64; 2]>,
    /// Velocity and pressure along segments at every snapshot
    /// (`profile_NAME.csv`).
    pub profiles: Vec<ProfileSpec>,
}

/// A segment sampled at evenly spaced points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileSpec {
    /// Name of the output file.
    pub name: String,
    /// First point.
    pub from: [f64; 2],
    /// Last point.
    pub to: [f64; 2],
    /// Number of points, ends included (at least 2).
    pub points: usize,
}

impl ProfileSpec {
    /// The sampled points.
    pub fn positions(&self) -> Vec<Point<2>> {
        let (a, b) = (point(self.from), point(self.to));
        let last = (self.points.max(2) - 1) as f64;
        (0..self.points)
            .map(|k| a + (b - a) * (k as f64 / last))
            .collect()
    }
}

/// A scene that cannot run: the field (as spelled in the file), the value
/// given and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The field, e.g. `open_boundaries[1].width`.
    pub field: String,
    /// The value given.
    pub value: String,
    /// What is allowed, and why.
    pub allowed: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` = {}: {}", self.field, self.value, self.allowed)
    }
}

impl std::error::Error for SceneError {}

/// Whether `v` is finite and > 0.
fn positive(v: f64) -> bool {
    v > 0.0 && v.is_finite()
}

fn refuse(field: impl Into<String>, value: impl fmt::Debug, allowed: impl Into<String>) -> SceneError {
    SceneError {
        field: field.into(),
        value: format!("{value:?}"),
        allowed: allowed.into(),
    }
}

/// A built scene: the simulation with its boundaries attached, ready to
/// step, and the series its boundaries record.
pub struct BuiltScene {
    /// The simulation.
    pub simulation: Simulation<2>,
    /// (wall name, force series) of each wall with `record_force`.
    pub forces: Vec<(String, ForceHistory<2>)>,
    /// (name, bookkeeping series) of each open boundary.
    pub buffers: Vec<(String, BufferLog)>,
    /// The largest displacement of each packing iteration, in units of Δx
    /// (empty without [`Scene::packing`]).
    pub packing: Vec<f64>,
}

impl Scene {
    /// Parses a scene from JSON text; `source` names it in messages.
    ///
    /// `parameters` may give `mach_number` instead of `sound_speed`:
    /// c0 = reference_velocity / Ma.
    pub fn from_json(text: &str, source: &str) -> Result<Self, SceneError> {
        let invalid = |e: serde_json::Error| SceneError {
            field: source.to_string(),
            value: "(the file)".to_string(),
            allowed: format!("not a valid scene: {e}"),
        };
        let value: serde_json::Value = serde_json::from_str(text).map_err(invalid)?;
        let Some(mach) = value.pointer("/parameters/mach_number").cloned() else {
            // Parsed from the text, so that errors carry their line and column.
            return serde_json::from_str(text).map_err(invalid);
        };
        let mut value = value;
        let parameters = value["parameters"]
            .as_object_mut()
            .expect("parameters is an object");
        if let Some(c0) = parameters.get("sound_speed") {
            return Err(refuse(
                "parameters.mach_number",
                &mach,
                format!("give sound_speed ({c0}) or mach_number, not both"),
            ));
        }
        let ma = mach.as_f64().filter(|&m| m > 0.0 && m <= 0.1).ok_or_else(|| {
            refuse(
                "parameters.mach_number",
                &mach,
                "must be a number in (0, 0.1] (Eq. 4)",
            )
        })?;
        let u = parameters
            .get("reference_velocity")
            .and_then(|u| u.as_f64())
            .ok_or_else(|| {
                refuse(
                    "parameters.reference_velocity",
                    parameters.get("reference_velocity"),
                    "a number is needed with mach_number",
                )
            })?;
        parameters.remove("mach_number");
        parameters.insert("sound_speed".to_string(), serde_json::json!(u / ma));
        serde_json::from_value(value).map_err(invalid)
    }

    /// Reads and parses a scene file.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            field: path.display().to_string(),
            value: "(the file)".to_string(),
            allowed: format!("cannot be read: {e}"),
        })?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// The scene at another resolution: particle spacing `dx`, everything
    /// else as given (buffer widths left to their default follow Δx).
    pub fn with_particle_spacing(mut self, dx: f64) -> Self {
        self.parameters.particle_spacing = dx;
        self
    }

    /// Checks every field that can be checked without generating particles.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.parameters.validate().map_err(|e| SceneError {
            field: format!("parameters.{}", e.field),
            value: e.value,
            allowed: e.allowed,
        })?;
        let d = &self.domain;
        if !(0..2).all(|k| d.lower[k] < d.upper[k]) {
            return Err(refuse(
                "domain",
                (d.lower, d.upper),
                "lower must be below upper on both axes",
            ));
        }
        if self.fluid.is_empty() {
            return Err(refuse("fluid", "[]", "a scene needs at least one fluid region"));
        }
        self.validate_run_and_output()?;
        self.validate_packing()?;
        for (k, region) in self.fluid.iter().enumerate() {
            region.velocity.validate(&format!("fluid[{k}].velocity"))?;
        }
        self.validate_fills()?;
        let support = self.parameters.support_radius();
        let free_surface = self.parameters.free_surface.is_some();
        for (k, b) in self.open_boundaries.iter().enumerate() {
            b.validate(k, support, free_surface)?;
        }
        Ok(())
    }

    /// Refuses a non-positive end time or output interval, and a profile of
    /// fewer than two points.
    fn validate_run_and_output(&self) -> Result<(), SceneError> {
        if !positive(self.run.end_time) {
            return Err(refuse(
                "run.end_time",
                self.run.end_time,
                "must be positive and finite",
            ));
        }
        for (field, interval) in [
            ("output.snapshot_interval", self.output.snapshot_interval),
            ("output.checkpoint_interval", self.output.checkpoint_interval),
        ] {
            if let Some(dt) = interval.filter(|&dt| !positive(dt)) {
                return Err(refuse(field, dt, "must be positive"));
            }
        }
        if self.output.snapshot_every_steps == Some(0) {
            return Err(refuse("output.snapshot_every_steps", 0, "must be at least 1"));
        }
        for (k, profile) in self.output.profiles.iter().enumerate() {
            if profile.points < 2 {
                return Err(refuse(
                    format!("output.profiles[{k}].points"),
                    profile.points,
                    "a profile needs at least 2 points",
                ));
            }
        }
        Ok(())
    }

    /// Refuses a packing of no or too many iterations, or without shifting.
    fn validate_packing(&self) -> Result<(), SceneError> {
        if let Some(packing) = self.packing {
            if !(1..=MAX_PACKING_ITERATIONS).contains(&packing.iterations) {
                return Err(refuse(
                    "packing.iterations",
                    packing.iterations,
                    format!("must lie in 1..={MAX_PACKING_ITERATIONS}"),
                ));
            }
            if !self.parameters.shifting.enabled {
                return Err(refuse(
                    "packing",
                    packing,
                    "packs the fluid by shifting: needs parameters.shifting.enabled",
                ));
            }
        }
        Ok(())
    }

    /// Refuses a region fitted along an axis that an open boundary's normal
    /// has a part of: its buffer's tracks keep Δx along the normal (a spawn
    /// lands the buffer's width behind), and the fitted spacing would not.
    fn validate_fills(&self) -> Result<(), SceneError> {
        for (k, region) in self.fluid.iter().enumerate() {
            let Fill::FittedAlong(axis) = region.fill else {
                continue;
            };
            let a = axis.index();
            for (j, b) in self.open_boundaries.iter().enumerate() {
                if b.normal[a].abs() > 1e-9 * b.normal[0].hypot(b.normal[1]) {
                    return Err(refuse(
                        format!("fluid[{k}].fill"),
                        region.fill,
                        format!(
                            "open_boundaries[{j}] ({}) has its normal {:?} partly along the fitted axis; \
                             fit across the flow (a buffer's tracks keep Δx along its normal)",
                            b.name, b.normal
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Validates the scene and builds its simulation: fluid on the lattice
    /// through the origin, walls to the kernel support inside the domain,
    /// the buffers claiming the fluid inside them. Refuses a scene whose
    /// regions hold no fluid and one whose buffers overlap.
    ///
    /// Decision: fluid regions may reach past an open boundary; what lies
    /// beyond a buffer's far end (s > R, within the threshold's extent: the
    /// complement of what the buffer claims) is not generated. The buffer width depends on Δx (the kernel
    /// support rounded up to whole layers), so a scene whose fluid reaches
    /// far enough builds at any resolution.
    pub fn build(&self) -> Result<BuiltScene, SceneError> {
        self.validate()?;
        let mut buffers = self.open_boundaries();
        let mut particles = Particles::new();
        let regions = self.fill_fluid(&mut particles, &buffers)?;
        let (walls, forces) = self.walls(&mut particles);
        self.check_overlap(&particles, &buffers)?;
        let mut logs = Vec::new();
        for (b, spec) in buffers.iter_mut().zip(&self.open_boundaries) {
            b.claim(&mut particles);
            logs.push((spec.name.clone(), b.record()));
        }
        let mut periodicity = Periodicity::none();
        periodicity.periodic = self.domain.periodic;
        periodicity.lower = point(self.domain.lower);
        periodicity.upper = point(self.domain.upper);
        let mut simulation =
            Simulation::new(particles, self.parameters.clone(), periodicity).map_err(|e| SceneError {
                field: "parameters".to_string(),
                value: "(the scene)".to_string(),
                allowed: e.to_string(),
            })?;
        for w in walls {
            simulation.add_boundary(std::boxed::Box::new(w));
        }
        for b in buffers {
            simulation.add_boundary(std::boxed::Box::new(b));
        }
        let packing = match self.packing {
            Some(packing) => self.pack(&mut simulation, packing, &regions)?,
            None => Vec::new(),
        };
        Ok(BuiltScene {
            simulation,
            forces,
            buffers: logs,
            packing,
        })
    }

    /// Packs the fluid ([`Packing`]) and imposes each region's initial state
    /// at the packed positions, each particle keeping its volume; returns the
    /// largest displacement of each iteration (units of Δx).
    fn pack(
        &self,
        simulation: &mut Simulation<2>,
        packing: Packing,
        regions: &[usize],
    ) -> Result<Vec<f64>, SceneError> {
        let largest = simulation
            .pack_fluid(packing.iterations)
            .map_err(|e| refuse("packing", packing, format!("the packing failed: {e}")))?;
        let prm = &self.parameters;
        let eos = simulation.eos();
        let pressures: Vec<_> = self.fluid.iter().map(|r| r.pressure.function(prm)).collect();
        let p = simulation.particles_mut();
        for i in 0..p.len() {
            if p.kind[i] != ParticleKind::Fluid {
                continue;
            }
            let k = regions[p.id[i] as usize];
            let x = p.position[i];
            let volume = p.mass[i] / p.density[i];
            p.pressure[i] = pressures[k](&x, 0.0);
            p.density[i] = eos.density(p.pressure[i]);
            p.mass[i] = p.density[i] * volume;
            p.velocity[i] = self.fluid[k].velocity.at(&x, 0.0);
            p.viscous_velocity[i] = p.velocity[i];
        }
        Ok(largest)
    }

    fn window(&self) -> Aabb<2> {
        Aabb::new(point(self.domain.lower), point(self.domain.upper))
    }

    /// The fluid of every region, on the lattice of spacing Δx through the
    /// origin (fitted along an axis where its [`Fill`] says), inside the domain, outside every wall and short of every
    /// buffer's far end, with its initial state (density from the pressure by
    /// the equation of state). Returns the region of each fluid particle, by
    /// id (the fluid is pushed first, so its ids count from 0).
    fn fill_fluid(
        &self,
        particles: &mut Particles<2>,
        buffers: &[OpenBoundary<2>],
    ) -> Result<Vec<usize>, SceneError> {
        let mut regions = Vec::new();
        let prm = &self.parameters;
        let dx = prm.particle_spacing;
        let eos = EquationOfState {
            sound_speed: prm.sound_speed,
            reference_density: prm.reference_density,
            background_pressure: prm.background_pressure,
        };
        let solids = Union(self.walls.iter().map(|w| w.solid.solid()).collect());
        let cut = (!self.walls.is_empty()).then_some(&solids as &dyn Implicit<2>);
        let lattice = Lattice {
            origin: Point::<2>::zeros(),
            spacing: dx,
        };
        let window = self.window();
        for (k, region) in self.fluid.iter().enumerate() {
            let shape = Intersection(vec![
                region.shape.solid(),
                std::boxed::Box::new(AxisBox::new(window.lower, window.upper)) as Solid<2>,
            ]);
            let beyond = |x: &Point<2>| {
                buffers.iter().any(|b| {
                    let t = b.threshold();
                    t.spans(x) && t.signed_distance(x) > b.width()
                })
            };
            let mut filled = match region.fill {
                Fill::Lattice => fluid_particles(&shape, cut, &lattice)
                    .into_iter()
                    .map(|position| FluidParticle {
                        position,
                        volume: dx * dx,
                    })
                    .collect(),
                Fill::FittedAlong(axis) => fitted_fluid_particles(&shape, cut, &lattice, axis.index()),
            };
            filled.retain(|p| !beyond(&p.position));
            if filled.is_empty() {
                return Err(refuse(
                    format!("fluid[{k}].shape"),
                    &region.shape,
                    format!("holds no fluid particle on the lattice of Δx = {dx:e} m inside the domain and outside the walls"),
                ));
            }
            let pressure = region.pressure.function(prm);
            for FluidParticle { position: x, volume } in filled {
                let p = pressure(&x, 0.0);
                let rho = eos.density(p);
                let id = particles.push(Particle {
                    position: x,
                    velocity: region.velocity.at(&x, 0.0),
                    density: rho,
                    pressure: p,
                    mass: rho * volume,
                    kind: ParticleKind::Fluid,
                    group: 0,
                });
                debug_assert_eq!(id as usize, regions.len(), "the fluid's ids count from 0");
                regions.push(k);
            }
        }
        Ok(regions)
    }

    /// The walls (groups 1, 2, …) with their particles, to the depth of the
    /// kernel support inside the domain, and the force series of those
    /// that record one.
    fn walls(&self, particles: &mut Particles<2>) -> (Vec<Wall<2>>, Vec<(String, ForceHistory<2>)>) {
        let prm = &self.parameters;
        let window = self.window();
        let (mut walls, mut forces) = (Vec::new(), Vec::new());
        for (k, spec) in self.walls.iter().enumerate() {
            let group = k as u32 + 1;
            let solid = spec.solid.solid();
            let generated = wall_layers(
                solid.as_ref(),
                &window,
                prm.particle_spacing,
                prm.support_radius(),
            );
            let velocity = point(spec.velocity);
            for p in wall_particles(&generated, group, prm.reference_density) {
                particles.push(Particle { velocity, ..p });
            }
            let name = format!("wall {k}");
            let mut wall = Wall::new(&name, group, solid, spec.condition).moving(velocity);
            if spec.record_force {
                forces.push((name, wall.record_forces()));
            }
            walls.push(wall);
        }
        (walls, forces)
    }

    fn open_boundaries(&self) -> Vec<OpenBoundary<2>> {
        let prm = &self.parameters;
        self.open_boundaries
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let mut threshold = Threshold::new(point(b.point), point(b.normal));
                if let Some(h) = b.half_width {
                    threshold = threshold.within(h);
                }
                let width = b.width.unwrap_or_else(|| default_buffer_width(prm));
                let group = 1000 + k as u32;
                let mut buffer = OpenBoundary::new(&b.name, b.role, group, threshold, width)
                    .velocity(vector_mode(&b.velocity))
                    .pressure(scalar_mode(&b.pressure, prm));
                if b.guided {
                    buffer = buffer.guided();
                }
                if b.hold_flux {
                    buffer = buffer.holding_flux();
                }
                match b.pressure {
                    Mode::NonReflecting(condition) => buffer.non_reflecting(condition),
                    Mode::NonReflectingSurface(condition) => buffer.non_reflecting_surface(condition),
                    _ => buffer,
                }
            })
            .collect()
    }

    /// Refuses buffers that share a particle of the initial fill.
    fn check_overlap(&self, particles: &Particles<2>, buffers: &[OpenBoundary<2>]) -> Result<(), SceneError> {
        for i in 0..particles.len() {
            let x = particles.position[i];
            let mut holders = (0..buffers.len()).filter(|&k| buffers[k].contains(&x));
            if let (Some(a), Some(b)) = (holders.next(), holders.next()) {
                return Err(refuse(
                    format!("open_boundaries[{b}]"),
                    &self.open_boundaries[b].name,
                    format!(
                        "overlaps open_boundaries[{a}] (`{}`) at {:?}: buffers must not share particles",
                        self.open_boundaries[a].name,
                        x.as_slice()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The kernel support R = κh rounded up to a whole number of layers Δx.
///
/// Decision: a buffer's images continue it periodically, one buffer width
/// beyond its far end, and a buffer filled from the lattice holds whole
/// layers; with R = 4.5Δx (the quintic kernel at h = 1.5Δx) the images of
/// its four layers would stand 1.5Δx beyond its last layer instead of Δx.
/// Rounding the width up to 5Δx keeps the continuation on the lattice.
pub fn default_buffer_width(parameters: &Parameters<2>) -> f64 {
    let dx = parameters.particle_spacing;
    let layers = (parameters.support_radius() / dx * (1.0 - 1e-12)).ceil();
    layers * dx
}

fn vector_mode(mode: &Mode<VectorField>) -> Prescription<2, Vector<2>> {
    match mode {
        Mode::Evolved => Prescription::Evolved,
        Mode::Frozen => Prescription::Frozen,
        Mode::Prescribed(f) => {
            let f = f.clone();
            Prescription::Prescribed(std::boxed::Box::new(move |x, t| f.at(x, t)))
        }
        Mode::AtStart(f) => {
            let f = f.clone();
            Prescription::AtStart(std::boxed::Box::new(move |x, t| f.at(x, t)))
        }
        Mode::Developed => Prescription::Developed,
        Mode::NonReflecting(_) | Mode::NonReflectingSurface(_) => {
            unreachable!("validate() refuses a non-reflecting velocity")
        }
    }
}

fn scalar_mode(mode: &Mode<ScalarField>, prm: &Parameters<2>) -> Prescription<2, f64> {
    match mode {
        Mode::Evolved => Prescription::Evolved,
        Mode::Frozen => Prescription::Frozen,
        Mode::Prescribed(f) => Prescription::Prescribed(std::boxed::Box::new(f.function(prm))),
        Mode::AtStart(f) => Prescription::AtStart(std::boxed::Box::new(f.function(prm))),
        Mode::NonReflecting(_) | Mode::NonReflectingSurface(_) => Prescription::Evolved,
        Mode::Developed => unreachable!("validate() refuses a developed pressure"),
    }
}
