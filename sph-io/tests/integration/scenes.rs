//! Scene files: the repository's scenes parse and build into the runs they
//! describe, and every bad input gets an error that names the
//! field, the value and what is allowed, before anything runs.

use approx::assert_relative_eq;
use serde_json::{json, Value};
use sph_core::prelude::*;
use sph_io::{Scene, SceneError};
use std::path::Path;

fn repository_scene(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes").join(name);
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn build(scene: &Value) -> Result<Simulation<2>, SceneError> {
    Scene::from_json(&scene.to_string(), "test scene")?
        .build()
        .map(|b| b.simulation)
}

fn refused(scene: &Value) -> SceneError {
    match build(scene) {
        Ok(_) => panic!("the scene was accepted"),
        Err(e) => e,
    }
}

#[test]
fn the_open_channel_scenes_build_the_paper_case_and_run() {
    for file in ["open_channel_re10.json", "open_channel_re100.json"] {
        open_channel_builds_and_runs(file);
    }
}

fn open_channel_builds_and_runs(file: &str) {
    let scene = repository_scene(file);
    let mut sim = build(&scene).expect("the scene builds");
    let p = sim.particles();
    assert_eq!(
        p.count(ParticleKind::Fluid),
        2048,
        "32 × 64 between the thresholds"
    );
    assert_eq!(p.count(ParticleKind::Inflow), 128);
    assert_eq!(p.count(ParticleKind::Outflow), 128);
    assert!(p.count(ParticleKind::Wall) > 0);
    for _ in 0..20 {
        sim.step().expect("the channel runs");
    }
    assert_eq!(sim.particles().count(ParticleKind::Fluid), 2048);
}

/// The fluid box reaches past both buffers and is cut at their far ends, so
/// the same scene builds at half the resolution with buffers of its own
/// width, four layers (R = κh = 4Δx at the default h).
#[test]
fn a_scene_builds_at_another_resolution() {
    let scene = Scene::from_json(&repository_scene("open_channel_re10.json").to_string(), "re10").unwrap();
    let built = scene
        .with_particle_spacing(1.0 / 16.0)
        .build()
        .expect("the scene builds");
    let p = built.simulation.particles();
    assert_eq!(
        p.count(ParticleKind::Fluid),
        16 * 32,
        "16 × 32 between the thresholds"
    );
    assert_eq!(p.count(ParticleKind::Inflow), 4 * 16);
    assert_eq!(p.count(ParticleKind::Outflow), 4 * 16);
    let beyond =
        (0..p.len()).filter(|&i| p.kind[i] != ParticleKind::Wall && p.kind[i] != ParticleKind::Image);
    assert!(beyond
        .map(|i| p.position[i].x)
        .all(|x| (-0.25 - 1e-9..=2.25 + 1e-9).contains(&x)));
}

#[test]
fn an_unknown_field_is_named_with_its_place() {
    let mut scene = repository_scene("open_channel_re10.json");
    scene["parameters"]["particle_spacin"] = json!(0.01);
    let e = refused(&scene);
    assert!(e.allowed.contains("unknown field `particle_spacin`"), "{e}");
    assert!(e.allowed.contains("line"), "{e}");
}

#[test]
fn a_missing_field_is_named() {
    let mut scene = repository_scene("open_channel_re10.json");
    scene.as_object_mut().unwrap().remove("run");
    let e = refused(&scene);
    assert!(e.allowed.contains("missing field `run`"), "{e}");
}

#[test]
fn a_non_positive_particle_spacing_is_refused() {
    let mut scene = repository_scene("open_channel_re10.json");
    scene["parameters"]["particle_spacing"] = json!(-0.01);
    let e = refused(&scene);
    assert_eq!(e.field, "parameters.particle_spacing");
    assert!(e.value.contains("-0.01"), "{e}");
    assert!(e.allowed.contains("> 0"), "{e}");
}

#[test]
fn a_smoothing_ratio_outside_the_kernel_range_is_refused() {
    let mut scene = repository_scene("open_channel_re10.json");
    scene["parameters"]["smoothing_ratio"] = json!(4.0);
    let e = refused(&scene);
    assert_eq!(e.field, "parameters.smoothing_ratio");
    assert!(e.allowed.contains("must lie in"), "{e}");
}

#[test]
fn a_sound_speed_too_small_for_mach_0_1_is_refused() {
    let mut scene = repository_scene("open_channel_re10.json");
    scene["parameters"]["sound_speed"] = json!(1.0);
    let e = refused(&scene);
    assert_eq!(e.field, "parameters.sound_speed");
    assert!(e.allowed.contains("Ma ≤ 0.1"), "{e}");
}

#[test]
fn a_buffer_narrower_than_the_kernel_support_is_refused() {
    let mut scene = repository_scene("open_channel_re10.json");
    scene["open_boundaries"][1]["width"] = json!(0.1);
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[1].width");
    assert!(e.value.contains("0.1"), "{e}");
    assert!(e.allowed.contains("kernel support R = κh = 1.25e-1"), "{e}");
}

#[test]
fn a_geometry_with_no_fluid_is_refused() {
    let mut scene = repository_scene("open_channel_re10.json");
    // The fluid box lies inside the bed's solid.
    scene["fluid"][0]["shape"] = json!({ "box": { "lower": [0.0, -0.5], "upper": [1.0, -0.1] } });
    let e = refused(&scene);
    assert_eq!(e.field, "fluid[0].shape");
    assert!(e.allowed.contains("holds no fluid particle"), "{e}");
}

#[test]
fn overlapping_inflow_and_outflow_zones_are_refused() {
    let mut scene = repository_scene("open_channel_re10.json");
    // An outflow facing the inflow's buffer from inside it.
    scene["open_boundaries"][1]["point"] = json!([-0.2, 0.0]);
    scene["open_boundaries"][1]["normal"] = json!([1.0, 0.0]);
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[1]");
    assert!(
        e.allowed.contains("overlaps open_boundaries[0] (`inflow`)"),
        "{e}"
    );
}

#[test]
fn a_mach_number_may_stand_for_the_sound_speed() {
    let mut scene = repository_scene("open_channel_re10.json");
    let parameters = scene["parameters"].as_object_mut().unwrap();
    parameters.remove("sound_speed");
    parameters.insert("mach_number".into(), json!(0.05));
    let parsed = Scene::from_json(&scene.to_string(), "test scene").unwrap();
    let u = parsed.parameters.reference_velocity;
    assert!((parsed.parameters.sound_speed - u / 0.05).abs() < 1e-12);

    scene["parameters"]["mach_number"] = json!(0.2);
    let e = Scene::from_json(&scene.to_string(), "test scene").unwrap_err();
    assert_eq!(e.field, "parameters.mach_number");
    assert!(e.allowed.contains("(0, 0.1]"), "{e}");

    scene["parameters"]["sound_speed"] = json!(30.0);
    let e = Scene::from_json(&scene.to_string(), "test scene").unwrap_err();
    assert!(e.allowed.contains("not both"), "{e}");
}

#[test]
fn the_cylinder_scene_builds_the_paper_case_and_runs() {
    let mut scene = repository_scene("cylinder_re200.json");
    // The lattice's counts; the packing is tested at a coarser Δx below.
    scene.as_object_mut().unwrap().remove("packing");
    let mut sim = build(&scene).expect("the scene builds");
    let p = sim.particles();
    let fluid = p.count(ParticleKind::Fluid);
    // 600 × 320 lattice points between the thresholds, less those within
    // Δx/2 of the cylinder: π (D/2 + Δx/2)² / Δx² ≈ 1320.
    assert!((192_000 - fluid).abs_diff(1320) < 30, "{fluid} fluid particles");
    // R = 4.5 Δx rounded up to five whole layers.
    assert_eq!(p.count(ParticleKind::Inflow), 5 * 320);
    assert_eq!(p.count(ParticleKind::Outflow), 5 * 320);
    for _ in 0..2 {
        sim.step().expect("the cylinder runs");
    }
}

/// The largest |ρ − ρ0|/ρ0 of the fluid over the cylinder scene's first
/// 160 steps at D/Δx = 10 (past the end of the inflow's ramp, step 134),
/// with or without its packing, and the packing's last displacement (Δx).
fn cylinder_start(packed: bool) -> (f64, f64) {
    let mut scene = repository_scene("cylinder_re200.json");
    if !packed {
        scene.as_object_mut().unwrap().remove("packing");
    }
    let built = Scene::from_json(&scene.to_string(), "cylinder")
        .unwrap()
        .with_particle_spacing(0.01)
        .build()
        .unwrap();
    let (mut sim, last) = (built.simulation, built.packing.last().copied().unwrap_or(0.0));
    let mut worst: f64 = 0.0;
    for _ in 0..160 {
        sim.step().expect("the cylinder runs");
        let p = sim.particles();
        worst = (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .map(|i| (p.density[i] / 1000.0 - 1.0).abs())
            .fold(worst, f64::max);
    }
    (worst, last)
}

/// The packing settles, imposes the start (at rest, p = p_b) at the packed
/// positions, and keeps the start within the weakly compressible 1 %:
/// measured 0.45 % packed against 1.22 % on the bare lattice, whose first
/// layer beside the cylinder p_b pushes into the gaps at its wall rings.
#[test]
fn the_packed_cylinder_start_stays_within_the_weakly_compressible_limit() {
    let scene = Scene::from_json(&repository_scene("cylinder_re200.json").to_string(), "cylinder")
        .unwrap()
        .with_particle_spacing(0.01);
    let built = scene.build().unwrap();
    assert_eq!(built.packing.len(), 100);
    let p = built.simulation.particles();
    for i in (0..p.len()).filter(|&i| p.kind[i] == ParticleKind::Fluid) {
        assert_eq!(
            (p.pressure[i], p.velocity[i].norm()),
            (4000.0, 0.0),
            "particle {}",
            p.id[i]
        );
    }
    let (packed, last) = cylinder_start(true);
    let (bare, _) = cylinder_start(false);
    assert!(last < 0.005, "the packing's last shift {last} Δx: not settled");
    assert!(packed < 0.01, "packed start: max |ρ − ρ0|/ρ0 = {packed}");
    assert!(bare > 2.0 * packed, "bare lattice {bare} against packed {packed}");
}

/// A packing the scene cannot do is refused before anything runs.
#[test]
fn a_packing_without_iterations_or_shifting_is_refused() {
    let mut scene = repository_scene("cylinder_re200.json");
    scene["packing"]["iterations"] = json!(0);
    let e = refused(&scene);
    assert_eq!(e.field, "packing.iterations", "{e}");
    scene["packing"]["iterations"] = json!(100);
    scene["parameters"]["shifting"] = json!({ "enabled": false, "max_displacement": 0.05 });
    let e = refused(&scene);
    assert!(e.field == "packing" && e.allowed.contains("shifting"), "{e}");
}

/// The steps of §4.3: about the paper's particle counts (44 550 and 26 160;
/// the scenes' inlet channel lengths are decisions, see their descriptions),
/// an inflow across the inlet channel only, an outflow across the whole
/// downstream channel, and a few steps.
#[test]
fn the_step_scenes_build_the_paper_cases_and_run() {
    // Rows across the inlet channel (h1/Δx) and the downstream one
    // (round(H/Δx), fitted).
    for (file, paper, across_inlet, across_outlet) in [
        ("backward_facing_step_re389.json", 44_550.0, 32, 62),
        ("backward_facing_step_re100.json", 26_160.0, 25, 49),
    ] {
        let mut sim = build(&repository_scene(file)).expect("the scene builds");
        let p = sim.particles();
        let fluid = p.count(ParticleKind::Fluid) as f64;
        assert!(
            (fluid / paper - 1.0).abs() < 0.05,
            "{file}: {fluid} fluid particles"
        );
        let (inflow, outflow) = (p.count(ParticleKind::Inflow), p.count(ParticleKind::Outflow));
        assert_eq!(inflow % across_inlet, 0, "{file}: whole layers");
        assert_eq!(outflow % across_outlet, 0, "{file}: whole layers");
        assert_eq!(
            inflow / across_inlet,
            outflow / across_outlet,
            "{file}: as many layers"
        );
        for _ in 0..3 {
            sim.step().expect("the step runs");
        }
    }
}

/// S, h1 and H are no whole multiples of the quick spacing S/10 (h1/Δx =
/// 10.6, H/Δx = 20.6): the fluid's rows are fitted across each channel, so
/// its volume Σ m/ρ is the channels' area, where the lattice through the
/// bed leaves 3 % of the downstream channel and 6 % of the inlet channel
/// empty beside the top wall.
#[test]
fn the_step_scenes_fill_both_channels_from_wall_to_wall() {
    let (s, h1, dx) = (4.9, 5.2, 0.49);
    for file in [
        "backward_facing_step_re389.json",
        "backward_facing_step_re100.json",
    ] {
        let scene = Scene::from_json(&repository_scene(file).to_string(), file).unwrap();
        let sim = scene.with_particle_spacing(dx).build().unwrap().simulation;
        let p = sim.particles();
        let volume_over = |from: f64, to: f64| -> f64 {
            (0..p.len())
                .filter(|&i| p.kind[i] != ParticleKind::Wall && (from..to).contains(&p.position[i].x))
                .map(|i| p.mass[i] / p.density[i])
                .sum()
        };
        let (upstream, downstream) = (20.0 * dx, 100.0 * dx);
        assert_relative_eq!(volume_over(-upstream, 0.0), upstream * h1, max_relative = 1e-9);
        assert_relative_eq!(
            volume_over(0.0, downstream),
            downstream * (s + h1),
            max_relative = 1e-9
        );
    }
}

/// A buffer's spawns land its width behind along the normal, on the
/// lattice's spacing; a fill fitted along the normal would not keep it.
#[test]
fn a_fill_fitted_along_an_open_boundarys_normal_is_refused() {
    let mut scene = repository_scene("backward_facing_step_re100.json");
    scene["fluid"][0]["fill"] = json!({ "fitted_along": "x" });
    let e = refused(&scene);
    assert_eq!(e.field, "fluid[0].fill", "{e}");
    assert!(e.allowed.contains("open_boundaries[0] (inflow)"), "{e}");
}

#[test]
fn a_developed_pressure_and_a_guided_developed_velocity_are_refused() {
    let mut scene = repository_scene("backward_facing_step_re100.json");
    scene["open_boundaries"][1]["pressure"] = json!("developed");
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[1].pressure", "{e}");
    assert!(e.allowed.contains("velocity only"), "{e}");
    let mut scene = repository_scene("backward_facing_step_re100.json");
    scene["open_boundaries"][1]["guided"] = json!(true);
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[1].guided", "{e}");
    assert!(e.allowed.contains("developed one is held"), "{e}");
}

#[test]
fn a_held_flux_is_refused_for_a_held_velocity_and_with_a_non_reflecting_level() {
    let mut scene = repository_scene("backward_facing_step_re389.json");
    build(&scene).expect("the inflow holds the flux of its evolved velocity");
    scene["open_boundaries"][0]["velocity"] = json!("developed");
    scene["open_boundaries"][0]["guided"] = json!(false);
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[0].hold_flux", "{e}");
    assert!(e.allowed.contains("evolved velocity"), "{e}");
    let mut scene = repository_scene("backward_facing_step_re389.json");
    scene["open_boundaries"][0]["pressure"] =
        json!({ "non_reflecting": { "pressure": 1.0, "relaxation_time": 13.0 } });
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[0].hold_flux", "{e}");
    assert!(e.allowed.contains("non-reflecting level"), "{e}");
}

#[test]
fn a_non_reflecting_velocity_is_refused() {
    let mut scene = repository_scene("open_channel_re10.json");
    scene["open_boundaries"][1]["velocity"] =
        json!({ "non_reflecting": { "pressure": 0.0, "relaxation_time": 1.0 } });
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[1].velocity", "{e}");
    assert!(e.allowed.contains("pressure only"), "{e}");
    scene["open_boundaries"][1]["velocity"] = json!("evolved");
    scene["open_boundaries"][1]["pressure"] =
        json!({ "non_reflecting": { "pressure": 0.0, "relaxation_time": 0.0 } });
    assert_eq!(
        refused(&scene).field,
        "open_boundaries[1].pressure.non_reflecting"
    );
}

#[test]
fn a_free_surface_level_needs_a_free_surface_and_a_positive_depth() {
    let level = json!({ "non_reflecting_surface": { "surface": 1.0, "depth": 1.0, "relaxation_time": 5.0 } });
    let mut scene = repository_scene("cylinder_re200.json");
    scene["open_boundaries"][1]["pressure"] = level.clone();
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[1].pressure", "{e}");
    assert!(e.allowed.contains("parameters.free_surface"), "{e}");
    let mut scene = repository_scene("open_channel_re100.json");
    scene["open_boundaries"][1]["pressure"] = level;
    build(&scene).expect("the level is accepted under a free surface");
    scene["open_boundaries"][1]["pressure"]["non_reflecting_surface"]["depth"] = json!(0.0);
    assert_eq!(
        refused(&scene).field,
        "open_boundaries[1].pressure.non_reflecting_surface"
    );
}

#[test]
fn a_guided_buffer_is_refused_under_a_free_surface_and_with_a_held_velocity() {
    let mut scene = repository_scene("open_channel_re10.json");
    scene["open_boundaries"][1]["guided"] = json!(true);
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[1].guided", "{e}");
    assert!(e.allowed.contains("free surface"), "{e}");
    let mut scene = repository_scene("backward_facing_step_re389.json");
    scene["open_boundaries"][0]["velocity"] = json!("frozen");
    let e = refused(&scene);
    assert_eq!(e.field, "open_boundaries[0].guided", "{e}");
    assert!(e.allowed.contains("evolved velocity"), "{e}");
}

/// The steps' start: the inlet channel's parabola (y from 4.9 to 10.1,
/// peak 1.005) changing into the downstream channel's (0 to 10.1, the same
/// flux) over x ∈ [0, 39.2].
fn step_transition() -> Value {
    json!({"transition": {
        "upstream": {"parabolic": {"from": [0.0, 4.9], "to": [0.0, 10.1], "peak": [1.005, 0.0]}},
        "downstream": {"parabolic": {"from": [0.0, 0.0], "to": [0.0, 10.1], "peak": [1.005 * 5.2 / 10.1, 0.0]}},
        "start": 0.0,
        "end": 39.2
    }})
}

#[test]
fn a_transition_between_profiles_is_divergence_free_and_joins_them() {
    use sph_io::scene::VectorField;
    let field: VectorField = serde_json::from_value(step_transition()).unwrap();
    let at = |x: f64, y: f64| field.at(&Vector::<2>::new(x, y), 0.0);
    let eps = 1e-5;
    for &(x, y) in &[(1.0, 2.0), (10.0, 5.0), (20.0, 7.3), (38.0, 9.9), (25.0, 0.3)] {
        let divergence =
            (at(x + eps, y).x - at(x - eps, y).x + at(x, y + eps).y - at(x, y - eps).y) / (2.0 * eps);
        assert!(divergence.abs() < 1e-7, "div u = {divergence} at ({x}, {y})");
    }
    let inlet = |y: f64| {
        if y > 4.9 {
            1.005 * 4.0 * (y - 4.9) * (10.1 - y) / 5.2 / 5.2
        } else {
            0.0
        }
    };
    let outlet = |y: f64| 1.005 * 5.2 / 10.1 * 4.0 * y * (10.1 - y) / 10.1 / 10.1;
    for y in [1.0, 5.0, 8.0] {
        assert_relative_eq!(at(-1.0, y).x, inlet(y), epsilon = 1e-12);
        assert_relative_eq!(at(50.0, y).x, outlet(y), epsilon = 1e-12);
        assert_eq!(at(50.0, y).y, 0.0);
    }
    // The step face (x = 0, y < 4.9) is not crossed; v vanishes on both walls.
    assert_eq!(at(0.0, 3.0).x, 0.0);
    assert!(at(10.0, 0.0).y.abs() < 1e-12 && at(10.0, 10.1).y.abs() < 1e-9);
}

#[test]
fn a_transition_between_unequal_fluxes_is_refused() {
    let mut scene = repository_scene("backward_facing_step_re389.json");
    let mut transition = step_transition();
    transition["transition"]["downstream"]["parabolic"]["peak"] = json!([0.6, 0.0]);
    scene["fluid"][1]["velocity"] = transition;
    let e = refused(&scene);
    assert_eq!(e.field, "fluid[1].velocity.transition");
    assert!(e.allowed.contains("same flux"), "{e}");
    scene["fluid"][1]["velocity"] = json!({"transition": {
        "upstream": {"uniform": [1.0, 0.0]},
        "downstream": step_transition()["transition"]["downstream"],
        "start": 0.0, "end": 1.0
    }});
    assert!(refused(&scene).allowed.contains("parabolic profiles across y"));
}

/// The impulsive start's potential flow past a cylinder: divergence-free,
/// tangent to the cylinder, 2U at its shoulders, the stream far from it,
/// zero inside; for a stream in any direction.
#[test]
fn the_potential_flow_past_a_cylinder_is_divergence_free_and_tangent_to_it() {
    use sph_io::scene::VectorField;
    for stream in [[1.0, 0.0], [0.6, -0.8]] {
        let field: VectorField = serde_json::from_value(json!({"past_cylinder": {
            "centre": [0.5, 0.4], "radius": 0.05, "velocity": stream
        }}))
        .unwrap();
        let at = |x: f64, y: f64| field.at(&Vector::<2>::new(0.5 + x, 0.4 + y), 0.0);
        let eps = 1e-7;
        for &(x, y) in &[(0.06, 0.01), (-0.03, 0.07), (0.2, -0.1), (-0.05, -0.05)] {
            let divergence =
                (at(x + eps, y).x - at(x - eps, y).x + at(x, y + eps).y - at(x, y - eps).y) / (2.0 * eps);
            assert!(divergence.abs() < 1e-6, "div u = {divergence} at ({x}, {y})");
        }
        for k in 0..12 {
            let theta = k as f64 * std::f64::consts::PI / 6.0;
            let n = Vector::<2>::new(theta.cos(), theta.sin());
            let u = at(0.05 * n.x * (1.0 + 1e-12), 0.05 * n.y * (1.0 + 1e-12));
            assert!(u.dot(&n).abs() < 1e-9, "u·n = {} at θ = {theta}", u.dot(&n));
        }
        let u_far = at(1e4, 3e4);
        assert!((u_far.x - stream[0]).abs() < 1e-9 && (u_far.y - stream[1]).abs() < 1e-9);
        assert_eq!(at(0.01, 0.02), Vector::<2>::zeros());
    }
    let field: VectorField = serde_json::from_value(
        json!({"past_cylinder": {"centre": [0.0, 0.0], "radius": 1.0, "velocity": [1.0, 0.0]}}),
    )
    .unwrap();
    assert_relative_eq!(field.at(&Vector::<2>::new(0.0, 1.0), 0.0).x, 2.0, epsilon = 1e-12);
    let mut scene = repository_scene("cylinder_re200.json");
    scene["fluid"][0]["velocity"] =
        json!({"past_cylinder": {"centre": [0.5, 0.4], "radius": 0.0, "velocity": [1.0, 0.0]}});
    let e = refused(&scene);
    assert_eq!(e.field, "fluid[0].velocity.past_cylinder.radius", "{e}");
}
