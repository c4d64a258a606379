//! A run stopped at a checkpoint and resumed from the file, in a freshly
//! built simulation of the same scene, is bit-identical to one that never
//! stopped: the open channel (walls, a prescribed inflow, an evolved
//! outflow with images, free surface, shifting).

use sph_core::prelude::*;
use sph_io::{read_checkpoint, write_checkpoint, Scene};
use std::path::Path;

fn channel() -> Simulation<2> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/open_channel_re10.json");
    Scene::read(&path).unwrap().build().unwrap().simulation
}

fn steps(sim: &mut Simulation<2>, n: usize) {
    for _ in 0..n {
        sim.step().expect("the channel runs");
    }
}

#[test]
fn a_resumed_run_is_bit_identical_to_an_uninterrupted_one() {
    // Long enough for buffer particles to cross, spawn and leave.
    let (before, after) = (150, 150);
    let mut straight = channel();
    steps(&mut straight, before + after);

    let mut first = channel();
    steps(&mut first, before);
    let dir = std::env::temp_dir().join(format!("sph-io-checkpoint-{}", std::process::id()));
    let file = dir.join("checkpoint.json");
    write_checkpoint(&file, &first.checkpoint()).unwrap();
    drop(first);

    let mut resumed = channel();
    resumed.restore(read_checkpoint(&file).unwrap()).unwrap();
    steps(&mut resumed, after);

    let (a, b) = (straight.particles(), resumed.particles());
    assert_eq!(straight.time().to_bits(), resumed.time().to_bits());
    assert_eq!(straight.step_count(), resumed.step_count());
    assert_eq!(a.id, b.id, "same particles in the same order");
    assert_eq!(a.kind, b.kind);
    let bits = |v: &[Vector<2>]| {
        v.iter()
            .flat_map(|x| [x.x.to_bits(), x.y.to_bits()])
            .collect::<Vec<_>>()
    };
    let scalar_bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.position), bits(&b.position));
    assert_eq!(bits(&a.velocity), bits(&b.velocity));
    assert_eq!(scalar_bits(&a.density), scalar_bits(&b.density));
    assert_eq!(scalar_bits(&a.pressure), scalar_bits(&b.pressure));
    assert_eq!(scalar_bits(&a.mass), scalar_bits(&b.mass));
    assert_eq!(scalar_bits(&a.density_rate), scalar_bits(&b.density_rate));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_checkpoint_of_another_scene_is_refused() {
    let mut sim = channel();
    steps(&mut sim, 2);
    let mut other = sim.checkpoint();
    other.boundaries.pop();
    let e = channel().restore(other).unwrap_err();
    assert!(e.to_string().contains("are not the run's"), "{e}");
}

/// A checkpoint of format 1 held the density rates in a list beside the
/// particles: it is refused by its format number, not by a missing field.
#[test]
fn a_checkpoint_of_the_previous_format_is_refused_by_its_number() {
    let mut sim = channel();
    steps(&mut sim, 2);
    let mut old = serde_json::to_value(sim.checkpoint()).unwrap();
    old["format"] = 1.into();
    old["particles"].as_object_mut().unwrap().remove("density_rate");
    old["rates"] = serde_json::Value::Array(Vec::new());
    let old: sph_core::checkpoint::Checkpoint<2> = serde_json::from_value(old).unwrap();
    let e = channel().restore(old).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("checkpoint format 1; this build reads format 2"),
        "{e}"
    );
}

#[test]
fn a_checkpoint_whose_density_rates_do_not_match_its_particles_is_refused() {
    let mut sim = channel();
    steps(&mut sim, 2);
    let mut broken = sim.checkpoint();
    broken.particles.density_rate.pop();
    let n = broken.particles.len();
    let e = channel().restore(broken).unwrap_err();
    let expected = format!("the checkpoint holds {} density rates for {n} particles", n - 1);
    assert_eq!(e.to_string(), expected);
}
