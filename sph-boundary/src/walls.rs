//! The generalized wall boundary of Adami, Hu & Adams (2012) and the force
//! on a body (Marrone et al. 2013).
//!
//! Before every rate evaluation each wall particle w takes, from its fluid
//! neighbours f (fluid, buffers and the images of buffers),
//!
//!   ũ_w = Σ_f u_f W_wf / Σ_f W_wf,
//!   p_w = [Σ_f p_f W_wf + (F − a_w)·Σ_f ρ_f r_wf W_wf] / Σ_f W_wf,  r_wf = r_w − r_f,
//!
//! (Adami et al. 2012, Eq. 27–28), its density from the inverse equation of
//! state, and the velocities it shows its neighbours:
//! - no-slip: u_wall in continuity, a ghost velocity in the viscous term
//!   (Adami's is 2u_wall − ũ_w, Eq. 23; see the decision below);
//! - free-slip (v = 0, ∂u/∂n = 0 on the wall): the mirror image of ũ_w about
//!   the wall, ũ_w − 2((ũ_w − u_wall)·n) n, in the viscous term, so the
//!   tangential shear vanishes and the normal velocity is reflected; and the
//!   fluid's tangential velocity with the wall's normal velocity in
//!   continuity, so that only normal flow compresses.
//!
//! Decision: the no-slip ghost velocity is not Adami's 2u_wall − ũ_w but the
//! continuation to the wall particle's depth of a weighted least-squares fit
//! u = u_wall + α s + β s² of its fluid neighbours, s their distance from the
//! surface along the wall normal. Adami's Shepard average ũ_w stands for
//! the fluid at its neighbours' mean position, about one Δx from the wall
//! whatever the depth of the wall particle, so deep layers mirror too little
//! velocity and the wall slips (the first fluid row of a Poiseuille flow at
//! 20 particles across ran 13 % fast); mirroring a linear fit instead flips
//! the profile's curvature inside the wall and slips as much. The quadratic
//! through u_wall is exact for Couette and Poiseuille profiles and imposes
//! u = u_wall on the surface itself.
//!
//! Decision: a wall particle keeps the volume V_w of its lattice cell, and
//! its mass follows its density, m_w = ρ_w V_w. Every sum over neighbours
//! weighs a wall particle by m_w/ρ_w; with a fixed mass ρ0 V_w (Adami et
//! al. give wall particles no mass of their own), a wall under the
//! hydrostatic pressure of a depth H counts ρgH/(ρ0 c0²) (1 % at c0 =
//! 10√(gH)) less than the lattice it stands for. Next to it, shifting sees a
//! lower particle concentration and keeps moving the fluid towards the
//! wall: the free surface of a periodic open channel 32 particles deep sank
//! by 0.7 % of H by t√(g/H) = 40 and by 2.2 % by 100, while the particle
//! volumes m/ρ still added up to the depth. With the volume kept it sinks
//! by 0.18 % of H by 40, the pressure force on a submerged disc moves from
//! 0.72 % to 0.25 % below its buoyancy, and the open channel between an
//! inflow and an outflow holds the paper's MSEP (sph-boundary's
//! `open_channel_flow` test).
//!
//! A wall particle with no fluid neighbour keeps the reference state.

use sph_core::prelude::*;
use sph_geometry::{Implicit, WallParticle};
use std::sync::{Arc, Mutex};

/// What a wall imposes on the tangential flow (`no_slip` or `free_slip` in
/// a scene file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallCondition {
    /// u = u_wall on the wall.
    NoSlip,
    /// No shear and no normal flow: v·n = u_wall·n, ∂u_t/∂n = 0.
    FreeSlip,
}

/// The pressure and viscous forces on a body at one momentum evaluation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ForceSample<const D: usize> {
    /// Simulated time of the evaluation (s).
    pub time: f64,
    /// Pressure part of the force on the body (N per unit length in 2D).
    pub pressure: Vector<D>,
    /// Viscous part of the force on the body.
    pub viscous: Vector<D>,
}

impl<const D: usize> ForceSample<D> {
    /// Pressure and viscous parts together.
    pub fn total(&self) -> Vector<D> {
        self.pressure + self.viscous
    }

    /// The force coefficients 2F/(ρU²D) of paper Eq. 15 (C_D, C_L for axes
    /// x and y) for a body of size `diameter` in a stream of density `density`
    /// and speed `speed`.
    pub fn coefficients(&self, density: f64, speed: f64, diameter: f64) -> Vector<D> {
        self.total() * (2.0 / (density * speed * speed * diameter))
    }
}

/// How deep (in Δx) a particle must be inside a solid to have entered it.
///
/// Decision: a quarter of Δx, not zero. The solid's surface lies Δx/2 in
/// front of its first layer of wall particles; a fluid particle is pushed
/// back by that layer, not by the surface, and one that grazes a corner or
/// is carried along a wall can cross the surface by a small fraction of Δx
/// and leave again. Counted at zero depth, runs of the step and the cylinder
/// stopped on particles 0.3–7.5 % of Δx inside (a fluid particle turning
/// round the step's corner at Re = 389, 0.003Δx deep). A quarter of Δx
/// deep, a particle stands closer to the first wall layer than a quarter
/// spacing: it has crossed into the wall's lattice, which is a leak.
pub const PENETRATION_DEPTH: f64 = 0.25;

/// The force history of a wall, shared with whoever reads it during the run.
pub type ForceHistory<const D: usize> = Arc<Mutex<Vec<ForceSample<D>>>>;

/// A wall: the particles of one `group` inside an implicit `solid`.
pub struct Wall<const D: usize> {
    name: String,
    group: u32,
    solid: Box<dyn Implicit<D>>,
    condition: WallCondition,
    velocity: Vector<D>,
    forces: Option<ForceHistory<D>>,
    /// (slot, p_w, velocity in continuity, velocity in the viscous term) of
    /// the last extrapolation, reused between calls.
    scratch: Vec<(usize, f64, Vector<D>, Vector<D>)>,
    /// Slots of the fluid particles within R of the wall.
    near: Vec<usize>,
}

impl<const D: usize> Wall<D> {
    /// A fixed wall of the particles in `group`, which lie inside `solid`.
    pub fn new(name: &str, group: u32, solid: Box<dyn Implicit<D>>, condition: WallCondition) -> Self {
        Self {
            name: name.to_string(),
            group,
            solid,
            condition,
            velocity: Vector::zeros(),
            forces: None,
            scratch: Vec::new(),
            near: Vec::new(),
        }
    }

    /// The wall moving at the constant `velocity` (its particles are carried
    /// along; a wall moving along itself in a periodic channel stays in place).
    pub fn moving(mut self, velocity: Vector<D>) -> Self {
        self.velocity = velocity;
        self
    }

    /// Records the force the fluid exerts on the wall at every momentum
    /// evaluation, and returns the history to read it from.
    pub fn record_forces(&mut self) -> ForceHistory<D> {
        let history = Arc::new(Mutex::new(Vec::new()));
        self.forces = Some(history.clone());
        history
    }

    /// The wall's particle group.
    pub fn group(&self) -> u32 {
        self.group
    }

    /// Integrated particles that entered the solid, deeper than
    /// [`PENETRATION_DEPTH`] × Δx: (id, position) of each.
    pub fn particles_inside(&self, particles: &Particles<D>, spacing: f64) -> Vec<(u64, Vector<D>)> {
        self.inside(particles, spacing).collect()
    }

    fn inside<'a>(
        &'a self,
        particles: &'a Particles<D>,
        spacing: f64,
    ) -> impl Iterator<Item = (u64, Vector<D>)> + 'a {
        let depth = PENETRATION_DEPTH * spacing;
        (0..particles.len())
            .filter(move |&i| {
                particles.kind[i].is_integrated() && self.solid.distance(&particles.position[i]) < -depth
            })
            .map(|i| (particles.id[i], particles.position[i]))
    }

    /// Eq. 27–28 of Adami et al. (2012) for every particle of the wall, with
    /// the ghost velocity taken at the wall particle's mirror image.
    fn extrapolate(
        &mut self,
        particles: &mut Particles<D>,
        neighbours: &NeighbourList<D>,
        ctx: &HookContext<D>,
    ) {
        let body_force = ctx.parameters.body_force_at(ctx.time);
        let (group, u_wall, solid, condition) = (self.group, self.velocity, &self.solid, self.condition);
        let p = &*particles;
        self.scratch.clear();
        self.scratch.extend(
            (0..p.len())
                .filter(|&w| p.kind[w] == ParticleKind::Wall && p.group[w] == group)
                .map(|w| {
                    let x = p.position[w];
                    let (normal, depth) = (solid.gradient(&x), -solid.distance(&x));
                    let fit = FluidFit::gather(p, neighbours, w, &normal, depth, &u_wall);
                    if fit.weight == 0.0 {
                        return (w, ctx.eos.pressure(ctx.eos.reference_density), u_wall, u_wall);
                    }
                    // a_w = 0: the wall moves at constant velocity.
                    let pressure = (fit.pressure + body_force.dot(&fit.density_offset)) / fit.weight;
                    let (continuity, viscous) = match condition {
                        WallCondition::NoSlip => (u_wall, fit.ghost_velocity(depth, &u_wall)),
                        WallCondition::FreeSlip => {
                            // The fluid's mean velocity: keep its tangential
                            // part, reflect its normal part.
                            let relative = fit.velocity / fit.weight - u_wall;
                            let along_normal = normal * relative.dot(&normal);
                            (
                                u_wall + relative - along_normal,
                                u_wall + relative - along_normal * 2.0,
                            )
                        }
                    };
                    (w, pressure, continuity, viscous)
                }),
        );
        for &(w, pressure, continuity, viscous) in &self.scratch {
            // m_w = ρ_w V_w with V_w fixed (module doc).
            let volume = particles.mass[w] / particles.density[w];
            particles.pressure[w] = pressure;
            particles.density[w] = ctx.eos.density(pressure);
            particles.mass[w] = particles.density[w] * volume;
            particles.velocity[w] = continuity;
            particles.viscous_velocity[w] = viscous;
        }
    }

    /// Shifting never moves a fluid particle within R of the wall towards it.
    ///
    /// Decision: shifting moves particles towards lower particle
    /// concentration, and the wall particles around a concave corner of the
    /// fluid are a little sparser than a lattice would be; with nothing in
    /// the generalized wall condition pushing back, the corner particle of a
    /// hydrostatic tank crept into the wall after 1600 steps. The tangential
    /// part of its shift and the part away from the wall stay. The price:
    /// the Poiseuille error at 20 particles across rises from 0.095 % to 0.22 %.
    fn forbid_shifting_inwards(&mut self, particles: &mut Particles<D>, neighbours: &NeighbourList<D>) {
        self.near.clear();
        for &(w, ..) in &self.scratch {
            self.near.extend(
                neighbours
                    .of(w)
                    .iter()
                    .map(|pair| pair.j as usize)
                    .filter(|&f| particles.kind[f].is_shifted()),
            );
        }
        self.near.sort_unstable();
        self.near.dedup();
        for &f in &self.near {
            let n = self.solid.gradient(&particles.position[f]);
            particles.shift_constraint[f] = particles.shift_constraint[f].and_no_inflow(n);
        }
    }

    /// The force on the wall: minus the pressure and viscous contributions
    /// of its particles to the fluid's momentum (Marrone et al. 2013), summed
    /// in slot order.
    fn measure_force(
        &self,
        particles: &Particles<D>,
        neighbours: &NeighbourList<D>,
        ctx: &HookContext<D>,
    ) -> ForceSample<D> {
        let prm = ctx.parameters;
        let eta2 = prm.viscous_regularisation();
        let (mut pressure, mut viscous) = (Vector::<D>::zeros(), Vector::<D>::zeros());
        for &(w, ..) in &self.scratch {
            let v_w = particles.mass[w] / particles.density[w];
            for pair in neighbours.of(w) {
                let f = pair.j as usize;
                if !particles.kind[f].is_integrated() {
                    continue;
                }
                // Seen from the fluid particle f: ∇_f W_fw = −∇_w W_wf, r_wf = r_ij of this pair.
                let grad_v = -pair.grad_w() * v_w;
                let m_over_rho = particles.mass[f] / particles.density[f];
                pressure += grad_v * (m_over_rho * (particles.pressure[f] + particles.pressure[w]));
                // The viscous term of the rates with i = f, j = w: r_fw = −r_ij.
                let u_wf = particles.viscous_velocity[w] - particles.velocity[f];
                let r2 = pair.distance_squared();
                let laplacian = prm.viscous_term.pair(&u_wf, &(-pair.r_ij), r2, eta2, &grad_v);
                viscous -= laplacian * (prm.dynamic_viscosity * m_over_rho);
            }
        }
        ForceSample {
            time: ctx.time,
            pressure,
            viscous,
        }
    }
}

impl<const D: usize> Boundary<D> for Wall<D> {
    fn name(&self) -> &str {
        &self.name
    }

    fn phase(&self) -> Phase {
        Phase::Walls
    }

    fn before_rates(
        &mut self,
        particles: &mut Particles<D>,
        neighbours: &NeighbourList<D>,
        ctx: &HookContext<D>,
    ) -> HookResult {
        self.extrapolate(particles, neighbours, ctx);
        // The constraints are read only by the shift that follows a shifting evaluation.
        if ctx.terms.shifting {
            self.forbid_shifting_inwards(particles, neighbours);
        }
        if let (true, Some(history)) = (ctx.terms.momentum, &self.forces) {
            let sample = self.measure_force(particles, neighbours, ctx);
            history.lock().expect("force history lock").push(sample);
        }
        Ok(())
    }

    fn after_drift(&mut self, particles: &mut Particles<D>, ctx: &HookContext<D>) -> HookResult {
        if self.velocity != Vector::<D>::zeros() {
            for i in 0..particles.len() {
                if particles.kind[i] == ParticleKind::Wall && particles.group[i] == self.group {
                    particles.position[i] += self.velocity * ctx.dt;
                    ctx.periodicity.wrap(&mut particles.position[i]);
                }
            }
        }
        Ok(())
    }

    fn after_shifting(&mut self, particles: &mut Particles<D>, ctx: &HookContext<D>) -> HookResult {
        match self.inside(particles, ctx.parameters.particle_spacing).next() {
            None => Ok(()),
            Some((id, x)) => Err(BoundaryError {
                boundary: self.name.clone(),
                id: Some(id),
                message: format!(
                    "entered the solid at {:?} (signed distance {:.3e}) at t = {:.6}",
                    x.as_slice(),
                    self.solid.distance(&x),
                    ctx.time
                ),
            }),
        }
    }
}

/// The kernel-weighted sums of one wall particle's fluid neighbours, with
/// s = the signed distance of a neighbour from the wall surface along the
/// wall particle's normal (s = −d_w + n·(r_f − r_w)).
struct FluidFit<const D: usize> {
    /// Σ W.
    weight: f64,
    /// Σ p W.
    pressure: f64,
    /// Σ ρ r_wf W.
    density_offset: Vector<D>,
    /// Σ u W.
    velocity: Vector<D>,
    /// Σ s² W, Σ s³ W, Σ s⁴ W.
    moments: [f64; 3],
    /// Σ s (u − u_wall) W and Σ s² (u − u_wall) W.
    velocity_moments: [Vector<D>; 2],
}

impl<const D: usize> FluidFit<D> {
    fn empty() -> Self {
        Self {
            weight: 0.0,
            pressure: 0.0,
            density_offset: Vector::zeros(),
            velocity: Vector::zeros(),
            moments: [0.0; 3],
            velocity_moments: [Vector::zeros(); 2],
        }
    }

    fn gather(
        p: &Particles<D>,
        neighbours: &NeighbourList<D>,
        w: usize,
        normal: &Vector<D>,
        depth: f64,
        u_wall: &Vector<D>,
    ) -> Self {
        let mut fit = Self::empty();
        for pair in neighbours.of(w) {
            let f = pair.j as usize;
            // A weightless image (sph_boundary::open) carries nothing.
            if !p.kind[f].carries_flow() || p.mass[f] == 0.0 {
                continue;
            }
            let wf = pair.w;
            fit.weight += wf;
            fit.pressure += p.pressure[f] * wf;
            fit.density_offset += pair.r_ij * (p.density[f] * wf);
            let s = normal.dot(&(-pair.r_ij)) - depth;
            fit.add_velocity(s, &p.velocity[f], u_wall, wf);
        }
        fit
    }

    /// Adds a neighbour at distance s from the surface with velocity u and
    /// kernel weight W to the velocity sums.
    fn add_velocity(&mut self, s: f64, u: &Vector<D>, u_wall: &Vector<D>, w: f64) {
        let s2 = s * s;
        self.velocity += u * w;
        self.moments[0] += s2 * w;
        self.moments[1] += s2 * s * w;
        self.moments[2] += s2 * s2 * w;
        self.velocity_moments[0] += (u - u_wall) * (s * w);
        self.velocity_moments[1] += (u - u_wall) * (s2 * w);
    }

    /// The no-slip ghost velocity at depth d: the weighted least-squares fit
    /// u = u_wall + α s + β s² continued to s = −d, i.e. u_wall − α d + β d².
    /// Where the neighbours span too few distances for a curvature, β = 0
    /// ([`MIN_CURVATURE_CONDITION`]).
    fn ghost_velocity(&self, depth: f64, u_wall: &Vector<D>) -> Vector<D> {
        let [m2, m3, m4] = self.moments;
        let [b1, b2] = self.velocity_moments;
        let det = m2 * m4 - m3 * m3;
        let (alpha, beta) = if det > MIN_CURVATURE_CONDITION * m2 * m4 {
            ((b1 * m4 - b2 * m3) / det, (b2 * m2 - b1 * m3) / det)
        } else {
            (b1 / m2, Vector::zeros())
        };
        u_wall - alpha * depth + beta * (depth * depth)
    }
}

/// The least value of det/(m2 m4) = 1 − m3²/(m2 m4) (0 for neighbours at one
/// distance from the wall, up to 1) at which the ghost velocity's fit takes a
/// curvature.
///
/// Decision: 0.01, i.e. the neighbours must span distinctly more than one
/// row. The deepest wall layers see only the first fluid row, at the edge of
/// their support; a fit of α and β to one row jittered by 1e-4 Δx is
/// singular, and with the former bound of 1e-6 it threw the first fluid row
/// of a channel inflow to 0.3 m/s of vertical velocity within six steps. The
/// periodic channel flows are unchanged by the new bound (Poiseuille 0.221 %
/// at 20 across), and the hydrostatic tank's residual kinetic energy fell
/// from 3.4e-7 to 1.3e-9 gH.
pub const MIN_CURVATURE_CONDITION: f64 = 0.01;

/// Wall particles of `group` at the reference density from generated
/// positions; each keeps its volume (module doc).
pub fn wall_particles<const D: usize>(
    generated: &[WallParticle<D>],
    group: u32,
    reference_density: f64,
) -> impl Iterator<Item = Particle<D>> + '_ {
    generated.iter().map(move |w| Particle {
        position: w.position,
        velocity: Vector::zeros(),
        density: reference_density,
        pressure: 0.0,
        mass: reference_density * w.volume,
        kind: ParticleKind::Wall,
        group,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples (s, u, W) of a velocity along the wall normal.
    fn fit(samples: &[(f64, f64, f64)]) -> FluidFit<2> {
        let mut fit = FluidFit::empty();
        for &(s, u, w) in samples {
            fit.add_velocity(s, &Vector::<2>::new(u, 0.0), &Vector::zeros(), w);
        }
        fit
    }

    #[test]
    fn the_ghost_velocity_continues_a_parabola_through_the_wall() {
        // u = 4s(1 − s) sampled on three rows: the ghost at depth d is 4(−d)(1 + d).
        let profile = |s: f64| 4.0 * s * (1.0 - s);
        let rows = [(0.025, 1.0), (0.075, 0.6), (0.125, 0.2)];
        let samples: Vec<_> = rows.iter().map(|&(s, w)| (s, profile(s), w)).collect();
        let ghost = fit(&samples).ghost_velocity(0.075, &Vector::zeros());
        assert!((ghost.x - profile(-0.075)).abs() < 1e-12, "{}", ghost.x);
    }

    #[test]
    fn one_jittered_row_gives_a_linear_ghost_not_a_singular_curvature() {
        // A deep wall particle sees the first row only, two of its particles
        // 0.25 % apart in s and 1e-4 apart in u (the jitter seen in a channel
        // inflow): no curvature can be told from it.
        let samples = [(0.025, 0.0975, 1.0), (0.0250625, 0.0976, 1.0)];
        let ghost = fit(&samples).ghost_velocity(0.175, &Vector::zeros());
        let linear = -0.0975 / 0.025 * 0.175;
        assert!(
            (ghost.x - linear).abs() < 1e-3 * linear.abs(),
            "{} vs {linear}",
            ghost.x
        );
    }

    #[test]
    fn force_coefficients_follow_eq_15() {
        let sample = ForceSample {
            time: 0.0,
            pressure: Vector::<2>::new(60.0, 30.0),
            viscous: Vector::<2>::new(13.0, 0.0),
        };
        // ρ = 1000, U = 1, D = 0.1: 2F/(ρU²D) = F/50.
        let c = sample.coefficients(1000.0, 1.0, 0.1);
        assert!((c - Vector::<2>::new(1.46, 0.6)).norm() < 1e-12);
    }
}
