//! The transitions of an open boundary (paper §3), one step at a time: a
//! buffer particle that crosses the threshold produces exactly one new
//! buffer particle R beyond it with its state (and one in the widest gap of
//! its track, where that track is short); of two closer than Δx/4 the one
//! nearer the threshold stays; one past the far end is deleted exactly once,
//! when an image takes its place; a fluid particle that enters a buffer
//! joins it (a guided one on its nearest track; one beside its duct's walls,
//! up to Δx/2 past their surface, too); prescribed quantities hold against
//! the rates; a developed
//! outflow takes the fluid's profile beside it; an inflow holding its flux
//! keeps the start's mean u·n; every buffer
//! particle has one image R beyond it; a free-surface level sets the
//! buffer's mean pressure. Hooks are called directly.

use sph_boundary::{BufferRole, NonReflectingSurface, OpenBoundary, Prescription, Threshold};
use sph_core::prelude::*;
use sph_core::rates::Rates;

const DX: f64 = 0.1;
const R: f64 = 0.4;

fn parameters() -> Parameters<2> {
    Parameters::<2>::new(DX, 10.0, 1.0, 1.0)
}

fn context<'a>(
    parameters: &'a Parameters<2>,
    periodicity: &'a Periodicity<2>,
    time: f64,
) -> HookContext<'a, 2> {
    HookContext {
        time,
        step: 0,
        parameters,
        eos: EquationOfState {
            sound_speed: parameters.sound_speed,
            reference_density: parameters.reference_density,
            background_pressure: 0.0,
        },
        periodicity,
        dt: 0.01,
        terms: Terms::NONE,
    }
}

/// Slots of the particles that are not images.
fn real(particles: &Particles<2>) -> Vec<usize> {
    (0..particles.len())
        .filter(|&i| particles.kind[i] != ParticleKind::Image)
        .collect()
}

fn particle(x: f64, y: f64, kind: ParticleKind, group: u32) -> Particle<2> {
    Particle {
        position: Vector::<2>::new(x, y),
        velocity: Vector::<2>::new(0.7, -0.1),
        density: 1000.5,
        pressure: 50.0,
        mass: 10.0,
        kind,
        group,
    }
}

/// An inflow at x = 0 whose buffer is x ∈ [−R, 0).
fn inflow() -> OpenBoundary<2> {
    let threshold = Threshold::new(Vector::<2>::zeros(), Vector::<2>::new(-1.0, 0.0));
    OpenBoundary::new("inlet", BufferRole::Inflow, 1, threshold, R)
}

/// An outflow at x = 1 whose buffer is x ∈ (1, 1 + R].
fn outflow() -> OpenBoundary<2> {
    let threshold = Threshold::new(Vector::<2>::new(1.0, 0.0), Vector::<2>::new(1.0, 0.0));
    OpenBoundary::new("outlet", BufferRole::Outflow, 2, threshold, R)
}

#[test]
fn a_particle_crossing_the_inflow_threshold_spawns_exactly_one_copy_r_upstream() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let crossing = particles.push(particle(0.01, 0.3, ParticleKind::Inflow, 1));
    // The rest of its track, one every Δx.
    for k in 1..4 {
        particles.push(particle(0.01 - k as f64 * DX, 0.3, ParticleKind::Inflow, 1));
    }
    particles.push(particle(0.5, 0.3, ParticleKind::Fluid, 0));
    let mut inlet = inflow();
    inlet.after_shifting(&mut particles, &ctx).unwrap();
    assert_eq!(real(&particles).len(), 6, "exactly one particle is created");
    let slot = |id: u64| particles.id.iter().position(|&k| k == id).unwrap();
    let c = slot(crossing);
    assert_eq!(particles.kind[c], ParticleKind::Fluid);
    assert_eq!(particles.group[c], 0);
    let newest = real(&particles)
        .into_iter()
        .max_by_key(|&i| particles.id[i])
        .unwrap();
    let new = particles.get(newest);
    assert_eq!(new.kind, ParticleKind::Inflow);
    assert_eq!(new.group, 1);
    assert!((new.position - Vector::<2>::new(0.01 - R, 0.3)).norm() < 1e-15);
    let old = particles.get(c);
    assert_eq!(
        (new.velocity, new.density, new.pressure, new.mass),
        (old.velocity, old.density, old.pressure, old.mass)
    );
    let totals = inlet.totals();
    assert_eq!(
        (totals.created, totals.filled, totals.to_fluid, totals.deleted),
        (1, 0, 1, 0)
    );
    // A second call changes nothing: the new fluid particle is not counted again.
    inlet.after_shifting(&mut particles, &ctx).unwrap();
    assert_eq!(real(&particles).len(), 6);
    assert_eq!(inlet.totals(), totals);
}

#[test]
fn a_spawn_that_opens_a_gap_in_its_track_fills_it() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    particles.push(particle(0.01, 0.3, ParticleKind::Inflow, 1));
    // Its track has lost the particle Δx short of the far end.
    particles.push(particle(0.01 - DX, 0.3, ParticleKind::Inflow, 1));
    particles.push(particle(0.01 - 2.0 * DX, 0.3, ParticleKind::Inflow, 1));
    let mut inlet = inflow();
    inlet.after_shifting(&mut particles, &ctx).unwrap();
    let buffer: Vec<f64> = real(&particles)
        .into_iter()
        .filter(|&i| particles.kind[i] == ParticleKind::Inflow)
        .map(|i| particles.position[i].x)
        .collect();
    let expected = [0.01 - DX, 0.01 - 2.0 * DX, 0.01 - R, 0.01 - R + DX];
    assert_eq!(
        buffer.len(),
        expected.len(),
        "the spawn and the particle filling its gap"
    );
    for (x, e) in buffer.iter().zip(expected) {
        assert!((x - e).abs() < 1e-15, "{x} against {e}");
    }
    let totals = inlet.totals();
    assert_eq!((totals.created, totals.filled, totals.to_fluid), (2, 1, 1));
    assert_eq!(totals.mass_created, 20.0);
}

#[test]
fn a_spawn_on_an_evenly_stretched_track_brings_it_back_to_its_count() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    // Three particles R/3 apart where R/Δx = 4 should stand; the first crosses.
    let gap = R / 3.0;
    for k in 0..3 {
        particles.push(particle(0.01 - k as f64 * gap, 0.3, ParticleKind::Inflow, 1));
    }
    let mut inlet = inflow();
    inlet.after_shifting(&mut particles, &ctx).unwrap();
    let track = real(&particles)
        .into_iter()
        .filter(|&i| particles.kind[i] == ParticleKind::Inflow)
        .count();
    assert_eq!(track, 4, "the spawn and the particle its track lacked");
    assert_eq!((inlet.totals().created, inlet.totals().filled), (2, 1));
}

#[test]
fn oblique_buffers_spawn_along_their_normal_and_keep_to_their_own_particles() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    // An inflow whose normal points down and to the left, and a second one
    // pointing up, in one scene.
    let n = Vector::<2>::new(-1.0, -1.0).normalize();
    let oblique = Threshold::new(Vector::<2>::new(0.5, 0.5), n);
    let mut first = OpenBoundary::new("oblique", BufferRole::Inflow, 1, oblique, R);
    let upward = Threshold::new(Vector::<2>::new(0.0, 2.0), Vector::<2>::new(0.0, 1.0));
    let mut second = OpenBoundary::new("upward", BufferRole::Inflow, 3, upward, R);
    let mut particles = Particles::new();
    let start = Vector::<2>::new(0.5, 0.5) - n * 0.01;
    let crossing = particles.push(particle(start.x, start.y, ParticleKind::Inflow, 1));
    let mut track = Vec::new();
    for k in 1..4 {
        let x = start + n * (k as f64 * DX);
        track.push(particles.push(particle(x.x, x.y, ParticleKind::Inflow, 1)));
    }
    let other = particles.push(particle(0.0, 2.0 - 0.01, ParticleKind::Inflow, 3));
    first.after_shifting(&mut particles, &ctx).unwrap();
    let slot = |p: &Particles<2>, id: u64| p.id.iter().position(|&k| k == id).unwrap();
    assert_eq!(particles.kind[slot(&particles, crossing)], ParticleKind::Fluid);
    assert_eq!(
        particles.kind[slot(&particles, other)],
        ParticleKind::Inflow,
        "the other buffer's particle is not the oblique buffer's business"
    );
    let spawned: Vec<usize> = real(&particles)
        .into_iter()
        .filter(|&i| ![crossing, other].contains(&particles.id[i]) && !track.contains(&particles.id[i]))
        .collect();
    assert_eq!(spawned.len(), 1);
    let new = particles.get(spawned[0]);
    assert!(
        (new.position - (start + n * R)).norm() < 1e-15,
        "R along the normal"
    );
    assert_eq!(new.group, 1);
    second.after_shifting(&mut particles, &ctx).unwrap();
    assert_eq!(particles.kind[slot(&particles, other)], ParticleKind::Fluid);
    // The upward buffer's particle had no track behind it: its spawn and the
    // particle filling the gap behind that.
    assert_eq!((first.totals().created, second.totals().created), (1, 2));
    assert_eq!((first.totals().filled, second.totals().filled), (0, 1));
}

#[test]
fn a_particle_r_past_the_outflow_threshold_is_deleted_exactly_once() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    particles.push(particle(0.9, 0.3, ParticleKind::Fluid, 0));
    let leaving = particles.push(particle(1.0 + R + 1e-9, 0.3, ParticleKind::Outflow, 2));
    particles.push(particle(1.0 + R - 0.6 * DX, 0.3, ParticleKind::Outflow, 2));
    let entering = particles.push(particle(1.0 + 1e-9, 0.3, ParticleKind::Fluid, 0));
    let mut outlet = outflow();
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    assert_eq!(real(&particles).len(), 3);
    assert!(!particles.id.contains(&leaving));
    let e = particles.id.iter().position(|&k| k == entering).unwrap();
    assert_eq!(
        (particles.kind[e], particles.group[e]),
        (ParticleKind::Outflow, 2)
    );
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    assert_eq!(real(&particles).len(), 3, "nothing is deleted twice");
    let totals = outlet.totals();
    assert_eq!((totals.deleted, totals.from_fluid, totals.created), (1, 1, 0));
    assert_eq!(totals.mass_deleted, 10.0);
}

#[test]
fn a_particle_past_the_far_end_stays_until_an_image_takes_its_place() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let waiting = particles.push(particle(1.0 + R + 0.4 * DX, 0.3, ParticleKind::Outflow, 2));
    let gone = particles.push(particle(1.0 + R + 0.51 * DX, 0.6, ParticleKind::Outflow, 2));
    let mut outlet = outflow();
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    assert!(particles.id.contains(&waiting), "no image has reached it yet");
    assert!(!particles.id.contains(&gone), "more than Δx/2 past the far end");
    // A particle entering at the threshold puts its image 0.2 Δx from it.
    particles.push(particle(1.0 + 0.6 * DX, 0.3, ParticleKind::Fluid, 0));
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    assert!(!particles.id.contains(&waiting), "replaced by the image");
    assert_eq!(real(&particles).len(), 1);
    assert_eq!(outlet.totals().deleted, 2);
}

#[test]
fn an_image_arriving_just_before_the_far_end_replaces_the_particle_there() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let replaced = particles.push(particle(1.0 + R - 0.3 * DX, 0.3, ParticleKind::Outflow, 2));
    let kept = particles.push(particle(1.0 + R - 0.3 * DX, 0.4, ParticleKind::Outflow, 2));
    particles.push(particle(1.0 + 0.1 * DX, 0.3, ParticleKind::Fluid, 0));
    let mut outlet = outflow();
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    assert!(!particles.id.contains(&replaced), "an image 0.4 Δx away");
    assert!(particles.id.contains(&kept), "no image within Δx/2");
    assert_eq!(outlet.totals().deleted, 1);
}

#[test]
fn a_particle_moving_in_at_the_far_end_is_not_replaced() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let incoming = particles.push(Particle {
        velocity: Vector::<2>::new(-0.7, 0.0),
        ..particle(1.0 + R - 0.3 * DX, 0.3, ParticleKind::Outflow, 2)
    });
    particles.push(particle(1.0 + 0.1 * DX, 0.3, ParticleKind::Fluid, 0));
    let mut outlet = outflow();
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    assert!(particles.id.contains(&incoming), "it flows back into the buffer");
    assert_eq!(outlet.totals().deleted, 0);
}

/// Past the far end the images stand for the flow: a particle there that
/// turns back is deleted (inside the buffer it is kept, above).
#[test]
fn a_particle_turning_back_past_the_far_end_is_deleted() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let back = Vector::<2>::new(-0.1, 0.0);
    let turned = particles.push(Particle {
        velocity: back,
        ..particle(1.0 + R + 0.4 * DX, 0.3, ParticleKind::Outflow, 2)
    });
    let inside = particles.push(Particle {
        velocity: back,
        ..particle(1.0 + R - 0.3 * DX, 0.6, ParticleKind::Outflow, 2)
    });
    let mut outlet = outflow();
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    assert!(!particles.id.contains(&turned), "past the far end, moving back");
    assert!(particles.id.contains(&inside), "inside the buffer, moving back");
    assert_eq!(outlet.totals().deleted, 1);
}

#[test]
fn backflow_turns_fluid_into_inflow_and_deletes_what_leaves_upstream() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let back = particles.push(particle(-0.01, 0.3, ParticleKind::Fluid, 0));
    particles.push(particle(-R - 0.01, 0.3, ParticleKind::Inflow, 1));
    // The flow runs upstream, out through the inflow's far end.
    particles.velocity.fill(Vector::<2>::new(-0.7, 0.1));
    let mut inlet = inflow();
    inlet.after_shifting(&mut particles, &ctx).unwrap();
    assert_eq!(real(&particles).len(), 1);
    assert_eq!(particles.id[0], back);
    assert_eq!(particles.kind[0], ParticleKind::Inflow);
    let totals = inlet.totals();
    assert_eq!((totals.from_fluid, totals.deleted), (1, 1));
    assert_eq!(totals.net_mass_into_fluid(), -10.0);
}

/// Where a fluid particle entering an inflow whose tracks are y = 0.25 and
/// 0.35 ends up, and as what.
fn taken_in(mut inlet: OpenBoundary<2>) -> (Vector<2>, Vector<2>, ParticleKind) {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    particles.push(particle(-0.2, 0.25, ParticleKind::Inflow, 1));
    particles.push(particle(-0.3, 0.35, ParticleKind::Inflow, 1));
    let entering = particles.push(particle(-0.01, 0.32, ParticleKind::Fluid, 0));
    inlet.after_shifting(&mut particles, &ctx).unwrap();
    let slot = particles.id.iter().position(|&id| id == entering).unwrap();
    (
        particles.position[slot],
        particles.velocity[slot],
        particles.kind[slot],
    )
}

/// Whether a fluid particle just inside the outflow at height `y` joins
/// it, for a buffer whose extent is y ∈ [0, 1] (the surfaces of the walls
/// of its duct).
fn joins_a_duct_outflow(y: f64) -> bool {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let entering = particles.push(particle(1.01, y, ParticleKind::Fluid, 0));
    let threshold = Threshold::new(Vector::<2>::new(1.0, 0.5), Vector::<2>::new(1.0, 0.0)).within(0.5);
    let mut outlet = OpenBoundary::new("outlet", BufferRole::Outflow, 2, threshold, R);
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    let slot = particles.id.iter().position(|&id| id == entering).unwrap();
    particles.kind[slot] == ParticleKind::Outflow
}

#[test]
fn fluid_entering_a_duct_outflow_beside_its_walls_joins_it() {
    assert!(joins_a_duct_outflow(0.5));
    // Crossing a wall's surface by less than the gap to its first layer
    // (Δx/2) is still inside the duct.
    assert!(joins_a_duct_outflow(1.0 + 0.01 * DX));
    assert!(joins_a_duct_outflow(-0.45 * DX));
    assert!(
        !joins_a_duct_outflow(1.0 + 0.55 * DX),
        "past the wall's first layer"
    );
}

#[test]
fn fluid_entering_a_guided_buffer_moves_onto_its_nearest_track_and_along_n() {
    let (x, u, kind) = taken_in(inflow().guided());
    assert_eq!(kind, ParticleKind::Inflow);
    assert!((x - Vector::<2>::new(-0.01, 0.35)).norm() < 1e-15, "at {x}");
    assert_eq!(u, Vector::<2>::new(0.7, 0.0), "moving along n only");
    let (x, u, kind) = taken_in(inflow());
    assert_eq!(kind, ParticleKind::Inflow);
    assert_eq!(
        x,
        Vector::<2>::new(-0.01, 0.32),
        "a free buffer takes it where it is"
    );
    assert_eq!(u, Vector::<2>::new(0.7, -0.1));
}

#[test]
fn a_respawn_onto_another_buffer_particle_is_skipped_and_counted() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    particles.push(particle(0.01, 0.3, ParticleKind::Inflow, 1));
    particles.push(particle(0.01 - R + 0.001, 0.3, ParticleKind::Inflow, 1));
    let mut inlet = inflow();
    inlet.after_shifting(&mut particles, &ctx).unwrap();
    assert_eq!(
        real(&particles).len(),
        2,
        "no particle is created on top of another"
    );
    let totals = inlet.totals();
    assert_eq!((totals.created, totals.skipped, totals.to_fluid), (0, 1, 1));
}

#[test]
fn of_two_buffer_particles_within_a_quarter_spacing_the_one_farther_from_the_fluid_goes() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let near = particles.push(particle(1.1, 0.3, ParticleKind::Outflow, 2));
    let crowding = particles.push(particle(1.1 + 0.2 * DX, 0.3 + 0.1 * DX, ParticleKind::Outflow, 2));
    let apart = particles.push(particle(1.1 + 0.3 * DX, 0.3, ParticleKind::Outflow, 2));
    let mut outlet = outflow();
    outlet.after_shifting(&mut particles, &ctx).unwrap();
    let ids: Vec<u64> = real(&particles).iter().map(|&i| particles.id[i]).collect();
    assert!(ids.contains(&near), "the particle nearer the threshold stays");
    assert!(
        !ids.contains(&crowding),
        "the one within Δx/4 of it farther out goes"
    );
    assert!(
        ids.contains(&apart),
        "one 0.3 Δx from the kept particle stays, though within Δx/4 of the removed one"
    );
    let totals = outlet.totals();
    assert_eq!((totals.deleted, totals.crowded), (1, 1));
    assert_eq!(totals.mass_deleted, 10.0);
}

#[test]
fn a_respawn_outside_the_buffer_is_an_error() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    // A buffer 0.6 wide about y = 0, and one of its particles that drifted
    // beyond its side before crossing: its spawn would be outside.
    particles.push(particle(0.01, 0.35, ParticleKind::Inflow, 1));
    let narrow = Threshold::new(Vector::<2>::zeros(), Vector::<2>::new(-1.0, 0.0)).within(0.3);
    let mut inlet = OpenBoundary::new("narrow", BufferRole::Inflow, 1, narrow, R);
    let error = inlet.after_shifting(&mut particles, &ctx).unwrap_err();
    assert!(error.to_string().contains("outside the buffer"), "{error}");
}

#[test]
fn prescribed_quantities_are_imposed_and_held_against_the_rates() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 2.0);
    let mut particles = Particles::new();
    particles.push(particle(-0.1, 0.3, ParticleKind::Inflow, 1));
    particles.push(particle(0.5, 0.3, ParticleKind::Fluid, 0));
    let mut inlet = inflow()
        .velocity(Prescription::Prescribed(Box::new(|x, t| {
            Vector::<2>::new(x.y * t, 0.0)
        })))
        .pressure(Prescription::Prescribed(Box::new(|x, _| 100.0 * x.y)));
    inlet.before_neighbours(&mut particles, &ctx).unwrap();
    let kernel = ScaledKernel::<WendlandC2, 2>::new(prm.smoothing_length());
    let neighbours = NeighbourList::for_positions(&particles.position, &kernel, &periodic).unwrap();
    inlet.before_rates(&mut particles, &neighbours, &ctx).unwrap();
    assert!((particles.velocity[0] - Vector::<2>::new(0.6, 0.0)).norm() < 1e-12);
    assert!((particles.pressure[0] - 30.0).abs() < 1e-12);
    assert!((ctx.eos.pressure(particles.density[0]) - 30.0).abs() < 1e-9);
    assert_eq!(
        particles.velocity[1],
        Vector::<2>::new(0.7, -0.1),
        "fluid untouched"
    );
    let busy = Rates {
        density_rate: 1.0,
        acceleration: Vector::<2>::new(1.0, 1.0),
    };
    let mut rates = vec![busy; 2];
    inlet.after_rates(&particles, &mut rates, &ctx).unwrap();
    assert_eq!(rates[0], Rates::default());
    assert_eq!(rates[1], busy);
}

/// A developed outflow's particles move along n with the fluid's u·n
/// within R upstream at their own height: for a linear profile exactly,
/// whatever the fluid's transverse velocity and the fluid farther away.
#[test]
fn a_developed_outflow_takes_the_fluids_profile_beside_its_threshold() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    for column in 0..4 {
        for row in 0..10 {
            let (x, y) = (0.65 + column as f64 * DX, 0.05 + row as f64 * DX);
            particles.push(Particle {
                velocity: Vector::<2>::new(0.2 + y, 0.3),
                ..particle(x, y, ParticleKind::Fluid, 0)
            });
        }
    }
    particles.push(Particle {
        velocity: Vector::<2>::new(100.0, 0.0),
        ..particle(0.3, 0.5, ParticleKind::Fluid, 0)
    });
    let buffer: Vec<usize> = [(1.1, 0.5), (1.25, 0.23), (1.35, 0.05)]
        .iter()
        .map(|&(x, y)| {
            particles.push(particle(x, y, ParticleKind::Outflow, 2));
            particles.len() - 1
        })
        .collect();
    let mut outlet = outflow().velocity(Prescription::Developed);
    outlet.before_neighbours(&mut particles, &ctx).unwrap();
    let kernel = ScaledKernel::<WendlandC2, 2>::new(prm.smoothing_length());
    let neighbours = NeighbourList::for_positions(&particles.position, &kernel, &periodic).unwrap();
    outlet.before_rates(&mut particles, &neighbours, &ctx).unwrap();
    for &i in &buffer {
        let expected = Vector::<2>::new(0.2 + particles.position[i].y, 0.0);
        assert!(
            (particles.velocity[i] - expected).norm() < 1e-12,
            "at y = {}: {:?}",
            particles.position[i].y,
            particles.velocity[i]
        );
    }
    let mut rates = vec![
        Rates {
            density_rate: 1.0,
            acceleration: Vector::<2>::new(1.0, 1.0),
        };
        particles.len()
    ];
    outlet.after_rates(&particles, &mut rates, &ctx).unwrap();
    assert_eq!(
        rates[buffer[0]].acceleration,
        Vector::<2>::zeros(),
        "held against the rates"
    );
    assert_eq!(rates[buffer[0]].density_rate, 1.0, "the pressure evolves");
}

/// The volume-weighted mean of u·n over particles `slots` (n = −x).
fn inflow_flux(particles: &Particles<2>, slots: &[usize], u: impl Fn(usize) -> Vector<2>) -> f64 {
    let volume: f64 = slots
        .iter()
        .map(|&i| particles.mass[i] / particles.density[i])
        .sum();
    let flux: f64 = slots
        .iter()
        .map(|&i| particles.mass[i] / particles.density[i] * -u(i).x)
        .sum();
    flux / volume
}

#[test]
fn an_inflow_holding_its_flux_keeps_the_starts_mean_and_lets_the_profile_evolve() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    let buffer: Vec<usize> = [(-0.05, 0.1, 10.0), (-0.15, 0.3, 12.0), (-0.25, 0.5, 9.0)]
        .iter()
        .map(|&(x, y, mass)| {
            particles.push(Particle {
                mass,
                ..particle(x, y, ParticleKind::Inflow, 1)
            });
            particles.len() - 1
        })
        .collect();
    let at_start = |x: &Vector<2>, _: f64| Vector::<2>::new(0.5 + x.y, 0.1);
    let mut inlet = inflow()
        .velocity(Prescription::AtStart(Box::new(at_start)))
        .holding_flux();
    inlet.before_neighbours(&mut particles, &ctx).unwrap();
    let start = inflow_flux(&particles, &buffer, |i| particles.velocity[i]);
    let evolved = |y: f64| Vector::<2>::new(0.3 + 2.0 * y, 0.2);
    for &i in &buffer {
        let y = particles.position[i].y;
        particles.velocity[i] += evolved(y);
    }
    inlet.before_neighbours(&mut particles, &ctx).unwrap();
    let held = inflow_flux(&particles, &buffer, |i| particles.velocity[i]);
    assert!(
        (held - start).abs() < 1e-12,
        "flux {held} against the start's {start}"
    );
    let (a, b) = (buffer[0], buffer[2]);
    let (ya, yb) = (particles.position[a].y, particles.position[b].y);
    let difference = particles.velocity[b].x - particles.velocity[a].x;
    assert!(
        (difference - 3.0 * (yb - ya)).abs() < 1e-12,
        "the profile evolves: {difference}"
    );
    assert!(
        (particles.velocity[a].y - 0.3).abs() < 1e-12,
        "across n untouched"
    );
    let kernel = ScaledKernel::<WendlandC2, 2>::new(prm.smoothing_length());
    let neighbours = NeighbourList::for_positions(&particles.position, &kernel, &periodic).unwrap();
    inlet.before_rates(&mut particles, &neighbours, &ctx).unwrap();
    let mut rates: Vec<Rates<2>> = (0..particles.len())
        .map(|i| Rates {
            density_rate: 1.0,
            acceleration: Vector::<2>::new(1.0 + particles.position[i].y, 1.0),
        })
        .collect();
    inlet.after_rates(&particles, &mut rates, &ctx).unwrap();
    let mean = inflow_flux(&particles, &buffer, |i| rates[i].acceleration);
    assert!(mean.abs() < 1e-12, "mean acceleration along n {mean}");
    assert_eq!(rates[a].acceleration.y, 1.0, "across n untouched");
}

/// Velocity and acceleration of an evolved inflow buffer, and of a fluid
/// particle beside it, after `before_neighbours` and `after_rates` (the
/// acceleration of every particle is (1, 1)).
fn evolved_inflow_motion(mut inlet: OpenBoundary<2>) -> [(Vector<2>, Vector<2>); 2] {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    particles.push(particle(-0.1, 0.3, ParticleKind::Inflow, 1));
    particles.push(particle(0.5, 0.3, ParticleKind::Fluid, 0));
    inlet.before_neighbours(&mut particles, &ctx).unwrap();
    let kernel = ScaledKernel::<WendlandC2, 2>::new(prm.smoothing_length());
    let neighbours = NeighbourList::for_positions(&particles.position, &kernel, &periodic).unwrap();
    inlet.before_rates(&mut particles, &neighbours, &ctx).unwrap();
    let busy = Rates {
        density_rate: 1.0,
        acceleration: Vector::<2>::new(1.0, 1.0),
    };
    let mut rates = vec![busy; 2];
    inlet.after_rates(&particles, &mut rates, &ctx).unwrap();
    [0, 1].map(|i| (particles.velocity[i], rates[i].acceleration))
}

#[test]
fn a_guided_buffer_moves_along_its_normal_only() {
    let [buffer, fluid] = evolved_inflow_motion(inflow().guided());
    let along = (Vector::<2>::new(0.7, 0.0), Vector::<2>::new(1.0, 0.0));
    assert_eq!(buffer, along, "(u, a) projected on the normal");
    let untouched = (Vector::<2>::new(0.7, -0.1), Vector::<2>::new(1.0, 1.0));
    assert_eq!(fluid, untouched, "fluid untouched");
}

#[test]
fn a_buffer_not_guided_moves_freely() {
    let [buffer, _] = evolved_inflow_motion(inflow());
    let free = (Vector::<2>::new(0.7, -0.1), Vector::<2>::new(1.0, 1.0));
    assert_eq!(buffer, free);
}

#[test]
fn every_buffer_particle_has_one_image_r_beyond_it_with_its_state() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let mut particles = Particles::new();
    particles.push(particle(0.05, 0.3, ParticleKind::Fluid, 0));
    particles.push(particle(-0.05, 0.3, ParticleKind::Fluid, 0));
    particles.push(particle(-0.25, 0.4, ParticleKind::Fluid, 0));
    let mut inlet = inflow();
    assert_eq!(inlet.claim(&mut particles), 2);
    let images: Vec<usize> = (0..particles.len())
        .filter(|&i| particles.kind[i] == ParticleKind::Image)
        .collect();
    assert_eq!(images.len(), 2);
    // The buffer particles move and change state; the images follow.
    particles.position[1].x = -0.06;
    particles.pressure[1] = 77.0;
    inlet.before_neighbours(&mut particles, &ctx).unwrap();
    let image = (0..particles.len())
        .find(|&i| particles.kind[i] == ParticleKind::Image && (particles.position[i].y - 0.3).abs() < 1e-12)
        .unwrap();
    assert!((particles.position[image] - Vector::<2>::new(-0.06 - R, 0.3)).norm() < 1e-15);
    assert_eq!(particles.pressure[image], 77.0);
    assert_eq!(particles.group[image], 1);
    // One more step of transitions rebuilds them: still one per buffer particle.
    inlet.after_shifting(&mut particles, &ctx).unwrap();
    let count = |k: ParticleKind| particles.kind.iter().filter(|&&q| q == k).count();
    assert_eq!(count(ParticleKind::Image), count(ParticleKind::Inflow));
}

#[test]
fn a_buffer_narrower_than_the_kernel_support_is_refused_with_both_widths() {
    let (prm, periodic) = (parameters(), Periodicity::none());
    let ctx = context(&prm, &periodic, 0.0);
    let threshold = Threshold::new(Vector::<2>::zeros(), Vector::<2>::new(-1.0, 0.0));
    // R = κh = 2 × 2Δx = 0.4 here.
    let mut narrow = OpenBoundary::new("inlet", BufferRole::Inflow, 1, threshold, 0.3);
    let mut particles = Particles::new();
    particles.push(particle(-0.1, 0.3, ParticleKind::Inflow, 1));
    let error = narrow.before_neighbours(&mut particles, &ctx).unwrap_err();
    let text = error.to_string();
    assert!(text.starts_with("inlet: buffer width 3.000000e-1 m"), "{text}");
    assert!(text.contains("R = κh = 4.000000e-1 m"), "{text}");
    let mut wide = inflow();
    assert!(wide.before_neighbours(&mut particles, &ctx).is_ok());
}

/// The free-surface level shifts the buffer's pressures together so that
/// their mean is the hydrostatic pressure of η∞ + √(h∞/g)(ū_n − ũ_n): at the
/// first evaluation ũ_n = ū_n, the level is η∞; a wave that raises the
/// fluid's u·n upstream by u' raises it by √(h∞/g) u' (1 − Δt/τ), ũ_n having
/// relaxed by Δt/τ towards it.
#[test]
fn a_free_surface_level_sets_the_mean_hydrostatic_pressure_of_the_buffer() {
    let (mut prm, periodic) = (parameters(), Periodicity::none());
    prm.body_force = Vector::<2>::new(0.0, -9.81);
    let level = NonReflectingSurface {
        surface: 0.3,
        depth: 0.3,
        relaxation_time: 1.0,
    };
    let mut outlet = outflow().non_reflecting_surface(level);
    let mut particles = Particles::new();
    for (k, y) in [0.05, 0.15, 0.25].into_iter().enumerate() {
        particles.push(particle(0.9, y, ParticleKind::Fluid, 0));
        let mut p = particle(1.15, y, ParticleKind::Outflow, 2);
        p.pressure = 10.0 * k as f64;
        particles.push(p);
    }
    let buffer: Vec<usize> = (0..6).filter(|i| i % 2 == 1).collect();
    let weight = prm.reference_density * 9.81;
    let mean_pressure = |p: &Particles<2>| buffer.iter().map(|&i| p.pressure[i]).sum::<f64>() / 3.0;
    let ctx = context(&prm, &periodic, 0.0);
    outlet.before_neighbours(&mut particles, &ctx).unwrap();
    assert!((mean_pressure(&particles) - weight * (0.3 - 0.15)).abs() < 1e-9);
    assert!(
        (particles.pressure[3] - particles.pressure[1] - 10.0).abs() < 1e-9,
        "one shift for every particle"
    );
    for &i in &buffer {
        assert!((ctx.eos.pressure(particles.density[i]) - particles.pressure[i]).abs() < 1e-6);
    }
    let wave = 0.05;
    for i in (0..6).filter(|i| i % 2 == 0) {
        particles.velocity[i].x += wave;
    }
    let dt = 0.1;
    outlet
        .before_neighbours(&mut particles, &context(&prm, &periodic, dt))
        .unwrap();
    let raised = (0.3_f64 / 9.81).sqrt() * wave * (1.0 - dt / level.relaxation_time);
    assert!((mean_pressure(&particles) - weight * (0.3 + raised - 0.15)).abs() < 1e-9);
}
