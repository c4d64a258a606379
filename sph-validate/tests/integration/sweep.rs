//! A sweep writes one row per run, its figure, and orders from its errors.

use sph_core::kernel::KernelChoice;
use sph_core::params::IntegratorChoice;
use sph_validate::sweep::{self, Numerics};

#[test]
fn a_taylor_green_sweep_writes_every_run_and_its_figure() {
    let out = std::env::temp_dir().join(format!("sph-sweep-{}", std::process::id()));
    let case = sweep::find("taylor-green").expect("the vortex has a sweep");
    let numerics = [IntegratorChoice::Leapfrog, IntegratorChoice::RungeKutta4].map(|integrator| Numerics {
        kernel: KernelChoice::WendlandC2,
        integrator,
    });
    let rows = sweep::run_sweep(case, &[16, 24], &numerics, &out, false).expect("the sweep runs");
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert!(r.failure.is_empty(), "{r:?}");
        assert!(r.error.is_finite() && r.error > 0.0, "{r:?}");
        assert_eq!(r.particles, r.resolution * r.resolution);
        assert!(r.steps > 0 && r.wall_time_s > 0.0);
    }
    // RK4 takes 1.5/1.0 the leapfrog's time step: fewer steps to the same end.
    assert!(rows[2].steps < rows[0].steps, "{rows:?}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).expect("sweep.csv");
    assert_eq!(csv.lines().count(), 1 + rows.len(), "{csv}");
    assert!(
        csv.starts_with("kernel,smoothing_ratio,integrator,resolution"),
        "{csv}"
    );
    assert!(std::fs::metadata(out.join("sweep.png")).expect("sweep.png").len() > 1000);
    // Resumed with one more resolution: the four runs are read back from
    // the CSV (their wall times those measured, not those of new runs),
    // and only the new one is run.
    let resumed = sweep::run_sweep(case, &[16, 24, 12], &numerics, &out, true).expect("the sweep resumes");
    assert_eq!(resumed.len(), 6);
    let kept: Vec<_> = resumed.iter().filter(|r| r.resolution != 12).collect();
    for (old, new) in rows.iter().zip(&kept) {
        assert_eq!(
            (
                old.numerics,
                old.resolution,
                old.steps,
                old.wall_time_s.to_bits(),
                old.error.to_bits()
            ),
            (
                new.numerics,
                new.resolution,
                new.steps,
                new.wall_time_s.to_bits(),
                new.error.to_bits()
            )
        );
    }
    assert!(resumed.iter().filter(|r| r.resolution == 12).all(|r| r.steps > 0));
    std::fs::remove_dir_all(&out).ok();
}
