//! Without a free surface the passes form their pairs on the fly
//! (`sph_core::neighbours::PairStream`) instead of reading a stored list:
//! the renormalization, the rates and the shifting sums must be those of
//! the stored list bit for bit, walls included (they get zero rates),
//! whether the rates' pass scans the cells or replays the neighbours the
//! renormalization's pass recorded (`StreamMode`).

use crate::common;

use sph_core::kernel::{QuinticSpline, ScaledKernel};
use sph_core::momentum::{PressureForm, ViscousTerm};
use sph_core::neighbours::{CellGrid, FormedPairs, NeighbourList, PairStream, StreamMode};
use sph_core::prelude::*;
use sph_core::random::SplitMix64;
use sph_core::rates::{evaluate_rates, RateConstants, Terms};
use sph_core::renormalisation::renormalise;

#[test]
fn streamed_passes_equal_the_stored_lists_bit_for_bit() {
    let dx = 1.0 / 30.0;
    let (mut particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.3, 11);
    let mut rng = SplitMix64::new(12);
    for i in 0..particles.len() {
        particles.velocity[i] = Vector::<2>::new(rng.normal(), rng.normal());
        particles.viscous_velocity[i] = particles.velocity[i];
        particles.density[i] = 1000.0 * (1.0 + 0.01 * rng.normal());
        particles.pressure[i] = 100.0 * rng.normal();
        if particles.position[i].y < 0.1 {
            particles.kind[i] = ParticleKind::Wall;
            particles.viscous_velocity[i] = Vector::<2>::new(rng.normal(), 0.0);
        }
    }
    let kernel = ScaledKernel::<QuinticSpline, 2>::new(1.5 * dx);
    let mut grid = CellGrid::default();
    grid.build(&particles.position, kernel.radius(), &periodic)
        .unwrap();
    let mut list = NeighbourList::default();
    list.build(&grid, &particles.position, &kernel);
    let constants = RateConstants {
        diffusion_scale: 0.1 * 1.5 * dx * 10.0,
        viscosity: 1e-3,
        regularisation: 0.01 * (1.5 * dx) * (1.5 * dx),
        viscous_term: ViscousTerm::Morris,
        body_force: Vector::<2>::new(0.5, -9.81),
        inv_w_dx: 1.0 / kernel.value(dx),
        buffer_pressure_form: PressureForm::Symmetric,
    };
    let (mut renormalised, mut streamed_renormalised) = (Vec::new(), Vec::new());
    let mut stream = PairStream::default();
    let mut volume = Vec::new();
    particles.volumes_into(&mut volume);
    let fallbacks = renormalise(&particles, &volume, &list, 1e-3, &mut renormalised);
    let pairs = FormedPairs {
        grid: &grid,
        kernel: &kernel,
        stream: &mut stream,
        mode: StreamMode::Scan,
    };
    let streamed_fallbacks = renormalise(&particles, &volume, pairs, 1e-3, &mut streamed_renormalised);
    assert_eq!(fallbacks, streamed_fallbacks);
    assert_eq!(renormalised, streamed_renormalised);
    let walls = particles
        .kind
        .iter()
        .filter(|k| **k == ParticleKind::Wall)
        .count();
    assert!(walls > 50, "the set must have walls ({walls})");
    for terms in [Terms::MOMENTUM, Terms::CONTINUITY_AND_SHIFTING, Terms::RATES] {
        let (mut stored, mut stored_shift) = (Vec::new(), Vec::new());
        evaluate_rates(
            &particles,
            &volume,
            &list,
            &renormalised,
            &constants,
            terms,
            &mut stored,
            &mut stored_shift,
        );
        // Scanned twice (the second pass reuses the grown buffers), then
        // replayed after a recording renormalization, twice.
        for mode in [
            StreamMode::Scan,
            StreamMode::Scan,
            StreamMode::Replay,
            StreamMode::Replay,
        ] {
            if mode == StreamMode::Replay {
                let recording = FormedPairs {
                    grid: &grid,
                    kernel: &kernel,
                    stream: &mut stream,
                    mode: StreamMode::ScanAndRecord,
                };
                let mut recorded = Vec::new();
                renormalise(&particles, &volume, recording, 1e-3, &mut recorded);
                assert_eq!(recorded, renormalised, "the recording pass forms the same pairs");
            }
            let (mut streamed, mut streamed_shift) = (Vec::new(), Vec::new());
            let pairs = FormedPairs {
                grid: &grid,
                kernel: &kernel,
                stream: &mut stream,
                mode,
            };
            evaluate_rates(
                &particles,
                &volume,
                pairs,
                &renormalised,
                &constants,
                terms,
                &mut streamed,
                &mut streamed_shift,
            );
            assert_eq!(stored_shift, streamed_shift, "{terms:?}, {mode:?}: shifting sums");
            assert_eq!(stored.len(), streamed.len());
            for (i, (a, b)) in stored.iter().zip(&streamed).enumerate() {
                assert_eq!(a.acceleration, b.acceleration, "{terms:?}, {mode:?}: slot {i}");
                assert_eq!(
                    a.density_rate.to_bits(),
                    b.density_rate.to_bits(),
                    "{terms:?}, {mode:?}: slot {i}"
                );
                if particles.kind[i] == ParticleKind::Fluid {
                    let rate = a.acceleration.norm() + a.density_rate.abs();
                    assert!(rate > 0.0, "{terms:?}, {mode:?}: slot {i} must have a rate");
                }
            }
        }
    }
}

#[test]
#[should_panic(expected = "needs the pass before")]
fn a_replay_without_a_recording_pass_before_it_is_refused() {
    let dx = 1.0 / 30.0;
    let (particles, periodic) = common::box_at_rest::<2>(1.0, dx, 0.3, 11);
    let kernel = ScaledKernel::<QuinticSpline, 2>::new(1.5 * dx);
    let mut grid = CellGrid::default();
    grid.build(&particles.position, kernel.radius(), &periodic)
        .unwrap();
    let mut stream = PairStream::default();
    let mut volume = Vec::new();
    particles.volumes_into(&mut volume);
    let mut out = Vec::new();
    for mode in [StreamMode::ScanAndRecord, StreamMode::Replay, StreamMode::Replay] {
        // The second replay has no record left: each serves one pass.
        let pairs = FormedPairs {
            grid: &grid,
            kernel: &kernel,
            stream: &mut stream,
            mode,
        };
        renormalise(&particles, &volume, pairs, 1e-3, &mut out);
    }
}
