//! Particles as a typed structure of arrays.
//!
//! One `Vec` per field keeps every pass reading only what it needs, contiguously.
//! Fields that are recomputed from the state at every rate evaluation
//! (renormalization matrices, rates, shifting sums) live in the
//! [`crate::simulation::Simulation`] that evaluates them; what is here is
//! the state that a checkpoint must hold, the density rate that the
//! leapfrog carries from one step to the next included.
//!
//! Every operation that moves particles ([`Particles::permute`],
//! [`Particles::swap_remove`], [`Particles::push`]) destructures the struct
//! without `..`, so that a field added later and forgotten there is a compile
//! error, not a silently scrambled array.

use crate::math::Vector;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The role of a particle (paper Fig. 1: fluid, wall, inflow and outflow sets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ParticleKind {
    /// Evolved by the δ⁺-SPH equations, shifted.
    Fluid,
    /// Fixed or moving boundary particle: never integrated by the core, its
    /// pressure, density and velocity are set by a boundary hook before the rates.
    Wall,
    /// Inflow buffer particle (paper §3): evolved or prescribed by its boundary.
    Inflow,
    /// Outflow buffer particle (paper §3): evolved like fluid until deleted.
    Outflow,
    /// The image of a buffer particle one buffer width beyond the buffer's
    /// far end, so that the far end has a full kernel support: never
    /// integrated, its position and state set by its open boundary before
    /// every neighbour search.
    Image,
}

impl ParticleKind {
    /// Whether the integrator advances this particle with its rates (fluid
    /// and buffers; walls and images are placed by their boundary).
    #[inline]
    pub fn is_integrated(self) -> bool {
        matches!(
            self,
            ParticleKind::Fluid | ParticleKind::Inflow | ParticleKind::Outflow
        )
    }

    /// Whether the particle carries the flow's state (fluid, buffers and
    /// their images): what a wall extrapolates from.
    #[inline]
    pub fn carries_flow(self) -> bool {
        !matches!(self, ParticleKind::Wall)
    }

    /// Whether particle shifting (paper Eq. 6) moves this particle: fluid
    /// only. Buffer particles take part as neighbours.
    ///
    /// Decision: buffers are not shifted. Shifted along their threshold (the
    /// remedy DESIGN.md §6 reports from a peer for gaps in buffers), the
    /// inflow of a body-driven channel 20 particles across with a prescribed
    /// parabola gathered particles towards the fast centre rows and the
    /// fluid's mean velocity rose 60 % in 5 flow-through times; unshifted it
    /// stayed within 4 % (`open_poiseuille` example, mode `fed`).
    #[inline]
    pub fn is_shifted(self) -> bool {
        matches!(self, ParticleKind::Fluid)
    }
}

/// How boundaries restrict the shift of a particle near them: at most two
/// "never towards" normals (one wall, or two at a corner).
///
/// Each boundary adds its own restriction in `before_rates` without undoing
/// another's; the core clears them before every evaluation. A third "never
/// towards" normal is dropped: a particle within R of three faces at once
/// has a far bigger problem than its shift.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct ShiftConstraint<const D: usize> {
    away_from: [Option<Vector<D>>; 2],
}

impl<const D: usize> ShiftConstraint<D> {
    /// No restriction.
    pub const FREE: Self = Self {
        away_from: [None, None],
    };

    /// This restriction and "never towards the solid (or buffer) whose
    /// outward unit normal is n": the part of δr along −n is removed.
    #[inline]
    pub fn and_no_inflow(mut self, n: Vector<D>) -> Self {
        if let Some(slot) = self.away_from.iter_mut().find(|slot| slot.is_none()) {
            *slot = Some(n);
        }
        self
    }

    /// The shift `dr` with the restrictions applied.
    #[inline]
    pub fn apply(&self, mut dr: Vector<D>) -> Vector<D> {
        for n in self.away_from.iter().flatten() {
            dr -= n * dr.dot(n).min(0.0);
        }
        dr
    }
}

/// The state of one particle, used to add particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle<const D: usize> {
    /// Position r (m).
    pub position: Vector<D>,
    /// Velocity u (m/s).
    pub velocity: Vector<D>,
    /// Density ρ (kg/m^D).
    pub density: f64,
    /// Pressure p (Pa), consistent with the density through the equation of state.
    pub pressure: f64,
    /// Mass m (kg), constant over the particle's life.
    pub mass: f64,
    /// Role of the particle.
    pub kind: ParticleKind,
    /// The boundary or body the particle belongs to (0 for plain fluid), so
    /// that a scene with several walls or buffers can tell its particles apart.
    pub group: u32,
}

/// All particles, one array per field, all of the same length.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Particles<const D: usize> {
    /// Positions r_i.
    pub position: Vec<Vector<D>>,
    /// Velocities u_i.
    pub velocity: Vec<Vector<D>>,
    /// Densities ρ_i.
    pub density: Vec<f64>,
    /// Pressures p_i.
    pub pressure: Vec<f64>,
    /// Masses m_i.
    pub mass: Vec<f64>,
    /// Roles.
    pub kind: Vec<ParticleKind>,
    /// Boundary or body of each particle ([`Particle::group`]).
    pub group: Vec<u32>,
    /// The velocity a particle shows its neighbours in the viscous term:
    /// its own velocity for integrated particles (set by the core before every
    /// rate evaluation); for a wall particle, the ghost velocity its boundary
    /// sets (2u_wall − ũ for no-slip, Adami et al. 2012).
    pub viscous_velocity: Vec<Vector<D>>,
    /// A restriction of the particle's shift (Eq. 6) set by a boundary in
    /// `before_rates` (the core resets it to none for integrated particles
    /// before every rate evaluation).
    pub shift_constraint: Vec<ShiftConstraint<D>>,
    /// Dρ_i/dt of the continuity evaluation that ended the last leapfrog
    /// step: the Dρ^n of the next step's first half-kick
    /// ([`crate::simulation`]). It is kept with its particle so that sorting,
    /// removals and the particles a boundary adds between two steps cannot
    /// hand it to another. A particle added since has none (zero): the
    /// next step evaluates it first.
    ///
    /// (`serde(default)`: a checkpoint of format 1 had none, and is then
    /// refused by its format number rather than by a missing field.)
    #[serde(default)]
    pub density_rate: Vec<f64>,
    /// Stable identifiers: unchanged by sorting and removal, never reused.
    pub id: Vec<u64>,
    next_id: u64,
}

impl<const D: usize> Particles<D> {
    /// An empty set.
    pub fn new() -> Self {
        Self {
            position: Vec::new(),
            velocity: Vec::new(),
            density: Vec::new(),
            pressure: Vec::new(),
            mass: Vec::new(),
            kind: Vec::new(),
            group: Vec::new(),
            viscous_velocity: Vec::new(),
            shift_constraint: Vec::new(),
            density_rate: Vec::new(),
            id: Vec::new(),
            next_id: 0,
        }
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are no particles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a particle, with no density rate, and returns its new stable id.
    pub fn push(&mut self, p: Particle<D>) -> u64 {
        let Self {
            position,
            velocity,
            density,
            pressure,
            mass,
            kind,
            group,
            viscous_velocity,
            shift_constraint,
            density_rate,
            id,
            next_id,
        } = self;
        position.push(p.position);
        velocity.push(p.velocity);
        density.push(p.density);
        pressure.push(p.pressure);
        mass.push(p.mass);
        kind.push(p.kind);
        group.push(p.group);
        viscous_velocity.push(p.velocity);
        shift_constraint.push(ShiftConstraint::FREE);
        density_rate.push(0.0);
        id.push(*next_id);
        *next_id += 1;
        *next_id - 1
    }

    /// The state of particle `i`.
    pub fn get(&self, i: usize) -> Particle<D> {
        Particle {
            position: self.position[i],
            velocity: self.velocity[i],
            density: self.density[i],
            pressure: self.pressure[i],
            mass: self.mass[i],
            kind: self.kind[i],
            group: self.group[i],
        }
    }

    /// Removes particle `i` in O(1) by moving the last particle into its slot.
    pub fn swap_remove(&mut self, i: usize) {
        let Self {
            position,
            velocity,
            density,
            pressure,
            mass,
            kind,
            group,
            viscous_velocity,
            shift_constraint,
            density_rate,
            id,
            next_id: _,
        } = self;
        position.swap_remove(i);
        velocity.swap_remove(i);
        density.swap_remove(i);
        pressure.swap_remove(i);
        mass.swap_remove(i);
        kind.swap_remove(i);
        group.swap_remove(i);
        viscous_velocity.swap_remove(i);
        shift_constraint.swap_remove(i);
        density_rate.swap_remove(i);
        id.swap_remove(i);
    }

    /// Reorders every field so that new slot `k` holds old particle `order[k]`.
    ///
    /// `order` must be a permutation of `0..len`. `scratch` is reused between
    /// calls so that the per-step re-sort by cell allocates nothing.
    pub fn permute(&mut self, order: &[u32], scratch: &mut PermutationScratch<D>) {
        assert_eq!(order.len(), self.len(), "permutation of the wrong length");
        let Self {
            position,
            velocity,
            density,
            pressure,
            mass,
            kind,
            group,
            viscous_velocity,
            shift_constraint,
            density_rate,
            id,
            next_id: _,
        } = self;
        gather(position, &mut scratch.vectors, order);
        gather(velocity, &mut scratch.vectors, order);
        gather(density, &mut scratch.scalars, order);
        gather(pressure, &mut scratch.scalars, order);
        gather(mass, &mut scratch.scalars, order);
        gather(kind, &mut scratch.kinds, order);
        gather(group, &mut scratch.groups, order);
        gather(viscous_velocity, &mut scratch.vectors, order);
        gather(shift_constraint, &mut scratch.constraints, order);
        gather(density_rate, &mut scratch.scalars, order);
        gather(id, &mut scratch.ids, order);
    }

    /// V_i = m_i/ρ_i of every particle, into `out`: the neighbour volume of
    /// the SPH sums (Eq. 3, and the renormalization matrix of the δ⁺ terms),
    /// formed once per rate evaluation so that no pass divides per pair.
    pub fn volumes_into(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.mass.iter().zip(&self.density).map(|(m, rho)| m / rho));
    }

    /// [`Particles::volumes_into`] into a new vector, for the tests.
    #[cfg(test)]
    pub(crate) fn volumes(&self) -> Vec<f64> {
        let mut out = Vec::new();
        self.volumes_into(&mut out);
        out
    }

    /// The id the next particle pushed will get.
    pub fn next_id(&self) -> u64 {
        self.next_id
    }

    /// Whether an integrated particle ([`ParticleKind::is_integrated`]) with
    /// an id of at least `first` is here: one pushed since
    /// [`Particles::next_id`] was `first`.
    pub fn any_integrated_since(&self, first: u64) -> bool {
        self.id
            .par_iter()
            .zip(self.kind.par_iter())
            .any(|(&id, kind)| id >= first && kind.is_integrated())
    }

    /// Number of particles of the given kind.
    pub fn count(&self, kind: ParticleKind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }
}

/// Reusable buffers for [`Particles::permute`].
#[derive(Debug, Default)]
pub struct PermutationScratch<const D: usize> {
    vectors: Vec<Vector<D>>,
    scalars: Vec<f64>,
    kinds: Vec<ParticleKind>,
    groups: Vec<u32>,
    constraints: Vec<ShiftConstraint<D>>,
    ids: Vec<u64>,
}

/// `field` reordered so that slot k holds what slot `order[k]` held, in
/// parallel (each slot is a plain copy: the same on any number of threads).
fn gather<T: Copy + Send + Sync>(field: &mut Vec<T>, spare: &mut Vec<T>, order: &[u32]) {
    spare.clear();
    let source = &*field;
    spare.par_extend(order.par_iter().map(|&k| source[k as usize]));
    std::mem::swap(field, spare);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle whose every field is a distinct function of `k`, so that a
    /// scrambled field is detected whatever the permutation.
    fn tagged(k: usize) -> Particle<2> {
        let x = k as f64;
        Particle {
            position: Vector::<2>::new(x, -x),
            velocity: Vector::<2>::new(2.0 * x, 3.0 * x),
            density: 1000.0 + x,
            pressure: 5.0 * x,
            mass: 7.0 + x,
            kind: [
                ParticleKind::Fluid,
                ParticleKind::Wall,
                ParticleKind::Inflow,
                ParticleKind::Outflow,
            ][k % 4],
            group: k as u32 * 3,
        }
    }

    /// The density rate that [`push_tagged`] gives particle `k`.
    fn tagged_rate(k: usize) -> f64 {
        -0.5 - k as f64
    }

    /// Pushes [`tagged`]`(k)` and gives it [`tagged_rate`]`(k)`, as a step would.
    fn push_tagged(p: &mut Particles<2>, k: usize) -> u64 {
        let id = p.push(tagged(k));
        let last = p.len() - 1;
        assert_eq!(p.density_rate[last], 0.0, "a new particle has no density rate");
        p.density_rate[last] = tagged_rate(k);
        id
    }

    fn assert_consistent(p: &Particles<2>) {
        for i in 0..p.len() {
            let k = p.id[i] as usize;
            assert_eq!(p.get(i), tagged(k), "slot {i} holds mixed fields");
            assert_eq!(
                p.density_rate[i],
                tagged_rate(k),
                "slot {i} holds another's density rate"
            );
        }
    }

    #[test]
    fn shift_constraints_remove_the_forbidden_part() {
        let n = Vector::<2>::new(0.0, 1.0);
        let into_wall = Vector::<2>::new(0.3, -0.2);
        let free = ShiftConstraint::<2>::FREE;
        assert_eq!(free.apply(into_wall), into_wall);
        assert_eq!(free.and_no_inflow(n).apply(into_wall), Vector::<2>::new(0.3, 0.0));
        let away = Vector::<2>::new(0.3, 0.2);
        assert_eq!(free.and_no_inflow(n).apply(away), away);
        // A corner: a wall below (n) and one to the right (−x).
        let corner = free.and_no_inflow(n).and_no_inflow(Vector::<2>::new(-1.0, 0.0));
        assert_eq!(corner.apply(into_wall), Vector::<2>::zeros());
        assert_eq!(
            corner.apply(Vector::<2>::new(-0.3, -0.2)),
            Vector::<2>::new(-0.3, 0.0)
        );
        // A third is dropped.
        let crowded = corner.and_no_inflow(Vector::<2>::new(1.0, 0.0));
        assert_eq!(crowded, corner);
    }

    #[test]
    fn permute_moves_every_field_together() {
        let mut p = Particles::<2>::new();
        for k in 0..17 {
            push_tagged(&mut p, k);
        }
        let order: Vec<u32> = (0..17u32).map(|k| (k * 5) % 17).collect();
        p.permute(&order, &mut PermutationScratch::default());
        assert_consistent(&p);
        assert_eq!(p.id[1], 5);
    }

    #[test]
    fn swap_remove_moves_every_field_together_and_ids_are_not_reused() {
        let mut p = Particles::<2>::new();
        for k in 0..6 {
            push_tagged(&mut p, k);
        }
        p.swap_remove(1);
        p.swap_remove(0);
        assert_eq!(p.len(), 4);
        assert_consistent(&p);
        let new_id = push_tagged(&mut p, 6);
        assert_eq!(new_id, 6);
        assert_consistent(&p);
    }
}
