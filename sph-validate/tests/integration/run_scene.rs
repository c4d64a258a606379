//! `sph-validate run`: a scene file runs to its end time and leaves its
//! snapshots, collection, counts and summary; a scene made to blow up stops
//! with the step, the particle and the quantity, and says so in its summary.

use serde_json::{json, Value};
use sph_validate::run::run_scene;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The repository's open channel, shortened to `end` seconds, written into `dir`.
fn channel_scene(dir: &Path, end: f64, change: impl Fn(&mut Value)) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/open_channel_re10.json");
    let mut scene: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    scene["run"]["end_time"] = json!(end);
    scene["output"]["snapshot_interval"] = json!(0.02);
    change(&mut scene);
    let file = dir.join("scene.json");
    std::fs::write(&file, scene.to_string()).unwrap();
    file
}

#[test]
fn a_scene_runs_to_its_end_and_leaves_its_outputs() {
    let dir = scratch("ok");
    let scene = channel_scene(&dir, 0.04, |s| {
        s["walls"][0]["record_force"] = json!(true);
        s["output"]["probes"] = json!([[1.0, 0.5], [5.0, 5.0]]);
        s["output"]["profiles"] =
            json!([{ "name": "middle", "from": [1.0, 0.1], "to": [1.0, 0.9], "points": 9 }]);
    });
    let summary = run_scene(&scene, &dir, false).expect("the scene starts");
    assert!(summary.completed(), "{}", summary.status);
    assert!(summary.time >= 0.04);
    let folder = dir.join("open-channel-re10");
    let written: Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap()).unwrap();
    assert_eq!(written["status"], "completed");
    assert_eq!(written["steps"], summary.steps);
    assert!(written["particle_steps_per_second"].as_f64().unwrap() > 0.0);
    assert_eq!(written["parameters"]["particle_spacing"], 0.03125);
    let pvd = std::fs::read_to_string(folder.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), summary.snapshots);
    assert_eq!(summary.snapshots, 3, "at t = 0, 0.02 and 0.04");
    for k in 0..summary.snapshots {
        assert!(folder.join(format!("particles_{k:06}.vtp")).exists());
    }
    let counts = std::fs::read_to_string(folder.join("counts.csv")).unwrap();
    assert_eq!(counts.lines().count(), 1 + summary.snapshots);
    assert!(counts.starts_with("time,fluid,inflow,outflow,wall,fluid_mass"));
    // One momentum evaluation per leapfrog step, each recording the force on the bed.
    let forces = std::fs::read_to_string(folder.join("force_wall_0.csv")).unwrap();
    assert_eq!(forces.lines().count() as u64, 1 + summary.steps);
    // The probes, one row per snapshot; the second lies outside the fluid.
    let probes = std::fs::read_to_string(folder.join("probes.csv")).unwrap();
    let rows: Vec<&str> = probes.lines().collect();
    assert_eq!(rows[0], "time,u_0,v_0,p_0,u_1,v_1,p_1");
    assert_eq!(rows.len(), 1 + summary.snapshots);
    assert!(rows[1].ends_with("NaN,NaN,NaN"), "{}", rows[1]);
    // The profile at x = H still follows Eq. 9 this early: u(H)(2y − y²).
    let profile = std::fs::read_to_string(folder.join("profile_middle.csv")).unwrap();
    assert_eq!(profile.lines().count(), 1 + 9 * summary.snapshots);
    let surface_speed = 0.2712471198003769;
    for line in profile.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let (y, u) = (v[3], v[4]);
        let exact = surface_speed * (2.0 * y - y * y);
        assert!(
            (u / exact - 1.0).abs() < 0.02,
            "u = {u} at y = {y}, Eq. 9: {exact}"
        );
    }
    for buffer in ["inflow", "outflow"] {
        let series = std::fs::read_to_string(folder.join(format!("boundary_{buffer}.csv"))).unwrap();
        assert_eq!(series.lines().count() as u64, 1 + summary.steps, "one row a step");
        assert!(series.starts_with("time,buffer_particles,mass_flux,created,filled,deleted,skipped,crowded"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_scene_made_to_blow_up_stops_with_the_step_the_particle_and_the_quantity() {
    let dir = scratch("blow-up");
    // The whole channel thrown at its bed at 20 m/s.
    let scene = channel_scene(&dir, 0.04, |s| {
        s["fluid"][0]["velocity"] = json!({ "uniform": [0.0, -20.0] });
    });
    let summary = run_scene(&scene, &dir, false).expect("the scene starts");
    assert!(!summary.completed());
    assert!(summary.status.starts_with("stopped: step "), "{}", summary.status);
    assert!(summary.status.contains("particle "), "{}", summary.status);
    assert!(summary.status.contains("entered the solid"), "{}", summary.status);
    let written = std::fs::read_to_string(dir.join("open-channel-re10/summary.json")).unwrap();
    assert!(written.contains("entered the solid"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_scene_does_not_start() {
    let dir = scratch("bad");
    let scene = channel_scene(&dir, 0.04, |s| {
        s["parameters"]["particle_spacing"] = json!(0.0);
    });
    let e = run_scene(&scene, &dir, false).unwrap_err();
    assert!(e.contains("parameters.particle_spacing"), "{e}");
    assert!(!dir.join("open-channel-re10").exists(), "nothing was written");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_stopped_and_resumed_from_its_checkpoint_ends_as_an_uninterrupted_one() {
    let with_checkpoints = |s: &mut Value| s["output"]["checkpoint_interval"] = json!(0.02);
    let straight = scratch("straight");
    let scene = channel_scene(&straight, 0.06, with_checkpoints);
    assert!(run_scene(&scene, &straight, false).unwrap().completed());

    let resumed = scratch("resumed");
    let first = channel_scene(&resumed, 0.03, with_checkpoints);
    assert!(run_scene(&first, &resumed, false).unwrap().completed());
    let rest = channel_scene(&resumed, 0.06, with_checkpoints);
    let summary = run_scene(&rest, &resumed, true).unwrap();
    assert!(summary.completed());

    let last = |dir: &Path| {
        let folder = dir.join("open-channel-re10");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "vtp"))
            .collect();
        files.sort();
        std::fs::read(files.last().unwrap()).unwrap()
    };
    assert!(last(&straight) == last(&resumed), "the final snapshots differ");
    let pvd = std::fs::read_to_string(resumed.join("open-channel-re10/particles.pvd")).unwrap();
    assert_eq!(
        pvd.matches("<DataSet").count(),
        summary.snapshots,
        "the series goes on"
    );
    assert_eq!(
        summary.snapshots, 5,
        "0, 0.02 and the end at 0.03, then 0.04 and 0.06"
    );
    std::fs::remove_dir_all(&straight).unwrap();
    std::fs::remove_dir_all(&resumed).unwrap();
}

#[test]
fn resuming_without_a_checkpoint_says_where_it_looked() {
    let dir = scratch("no-checkpoint");
    let scene = channel_scene(&dir, 0.04, |_| {});
    let e = run_scene(&scene, &dir, true).unwrap_err();
    assert!(e.contains("no checkpoint to resume from at"), "{e}");
    assert!(e.contains("checkpoint.json"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn snapshots_can_be_taken_every_n_steps() {
    let dir = scratch("every-steps");
    let scene = channel_scene(&dir, 0.04, |s| {
        s["output"].as_object_mut().unwrap().remove("snapshot_interval");
        s["output"]["snapshot_every_steps"] = json!(10);
    });
    let summary = run_scene(&scene, &dir, false).unwrap();
    assert!(summary.completed());
    // At the start, every 10 steps, and at the end.
    let expected = 1 + summary.steps / 10 + u64::from(summary.steps % 10 != 0);
    assert_eq!(summary.snapshots as u64, expected, "{} steps", summary.steps);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_that_goes_unstable_keeps_its_last_good_checkpoint() {
    let dir = scratch("last-good");
    // Thrown at its bed at 2 m/s, the channel is compressed beyond the
    // density limit within a few steps, after its first checkpoints.
    let scene = channel_scene(&dir, 0.1, |s| {
        s["fluid"][0]["velocity"] = json!({ "uniform": [0.0, -2.0] });
        s["output"]["checkpoint_interval"] = json!(0.004);
    });
    let failed = run_scene(&scene, &dir, false).unwrap();
    assert!(
        failed.status.contains("max_density_variation"),
        "{}",
        failed.status
    );
    let file = dir.join("open-channel-re10/checkpoint.json");
    let saved: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let saved_step = saved["simulation"]["step"].as_u64().unwrap();
    assert!(
        saved_step > 0 && saved_step < failed.steps + 1,
        "saved at step {saved_step}"
    );
    assert!(saved["simulation"]["time"].as_f64().unwrap() < failed.time);
    // Resumed from it, the run fails again at the same step, the same way.
    let again = run_scene(&scene, &dir, true).unwrap();
    assert_eq!(again.status, failed.status);
    std::fs::remove_dir_all(&dir).unwrap();
}
