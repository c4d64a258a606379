//! Error against cost (`sph-validate sweep CASE`): one case at several
//! resolutions with each kernel and integrator, written as `sweep.csv` and
//! a log–log figure of error against wall time, with the observed
//! convergence order of every kernel–integrator pair.
//!
//! A run that goes unstable is a result, not an abort: its row carries the
//! reason and no error, and the sweep goes on.
//!
//! `sweep.csv` is rewritten after every run, so that it shows the sweep so
//! far; a sweep resumed (`--resume`) takes the runs already in it from it
//! instead of running them again.

use crate::cases::cylinder::CASE as CYLINDER;
use crate::cases::open_channel::{RE10, RE100};
use crate::cases::taylor_green::CASE as TAYLOR_GREEN;
use crate::cases::write_csv;
use crate::figures::{line_chart, Axes, Series};
use crate::registry::{Case, Cost};
use plotters::prelude::SeriesLabelPosition;
use serde::{Deserialize, Serialize};
use sph_core::kernel::KernelChoice;
use sph_core::params::{IntegratorChoice, Parameters};
use std::error::Error;
use std::path::Path;

/// A case that can be run at any resolution with any numerics.
pub trait Sweep: Case {
    /// What a resolution counts, e.g. "particles per side".
    fn resolution_unit(&self) -> &'static str;
    /// The resolutions of a sweep unless told otherwise, coarsest first.
    fn default_resolutions(&self) -> Vec<usize>;
    /// What the error measures (the case's gated metric).
    fn error_metric(&self) -> &'static str;
    /// One run at `resolution` with `numerics`: its error and what it cost.
    fn measure(&self, resolution: usize, numerics: Numerics) -> Result<(f64, Cost), Box<dyn Error>>;
}

/// The cases with a sweep.
pub fn sweepable() -> [&'static dyn Sweep; 4] {
    [&TAYLOR_GREEN, &RE10, &RE100, &CYLINDER]
}

/// The case named `name`, if it has a sweep.
pub fn find(name: &str) -> Option<&'static dyn Sweep> {
    sweepable().into_iter().find(|s| s.name() == name)
}

/// The kernel and integrator of one series of a sweep (by default the
/// solver's: Wendland C2 and the leapfrog).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Numerics {
    /// The smoothing kernel, at [`Numerics::smoothing_ratio`].
    pub kernel: KernelChoice,
    /// The time integrator, at its default Courant number.
    pub integrator: IntegratorChoice,
}

impl Numerics {
    /// Every kernel with every integrator.
    pub fn every() -> Vec<Numerics> {
        Numerics::pairs(
            &[
                KernelChoice::WendlandC2,
                KernelChoice::QuinticSpline,
                KernelChoice::CubicSpline,
            ],
            &[IntegratorChoice::Leapfrog, IntegratorChoice::RungeKutta4],
        )
    }

    /// Each of `kernels` with each of `integrators`, kernel by kernel.
    pub fn pairs(kernels: &[KernelChoice], integrators: &[IntegratorChoice]) -> Vec<Numerics> {
        kernels
            .iter()
            .flat_map(|&kernel| {
                integrators
                    .iter()
                    .map(move |&integrator| Numerics { kernel, integrator })
            })
            .collect()
    }

    /// h/Δx of each kernel in a sweep.
    ///
    /// Decision: each kernel at its customary ratio, since that is how it is
    /// used and what its cost is: Wendland C2 at 2 (δ⁺-SPH, Sun et al. 2017;
    /// the solver's default), the quintic spline at 1.5 (the paper's), the
    /// cubic spline at 1.3 (beyond about 1.5 its pairing instability sets in).
    /// Their supports are 4Δx, 4.5Δx and 2.6Δx: about 50, 64 and 21
    /// neighbours in 2D.
    pub fn smoothing_ratio(self) -> f64 {
        match self.kernel {
            KernelChoice::WendlandC2 => 2.0,
            KernelChoice::QuinticSpline => 1.5,
            KernelChoice::CubicSpline => 1.3,
        }
    }

    /// Sets the kernel, h/Δx, the integrator and its default Courant number.
    pub fn apply<const D: usize>(self, parameters: &mut Parameters<D>) {
        parameters.kernel = self.kernel;
        parameters.smoothing_ratio = self.smoothing_ratio();
        parameters.integrator = self.integrator;
        parameters.cfl = None;
    }

    /// E.g. "WendlandC2 h=2Δx, Leapfrog".
    pub fn label(self) -> String {
        format!(
            "{:?} h={}Δx, {:?}",
            self.kernel,
            self.smoothing_ratio(),
            self.integrator
        )
    }
}

/// One run of a sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepRow {
    /// The kernel and integrator of the run (the CSV has them by name; a
    /// row read back from it has the default until matched to its run).
    #[serde(skip)]
    pub numerics: Numerics,
    /// The kernel (its name).
    pub kernel: String,
    /// h/Δx.
    pub smoothing_ratio: f64,
    /// The integrator (its name).
    pub integrator: String,
    /// The resolution, in the case's unit.
    pub resolution: usize,
    /// Particles at the start.
    pub particles: usize,
    /// Time steps taken.
    pub steps: u64,
    /// Wall time of the time loop (s).
    pub wall_time_s: f64,
    /// Rayon threads of the run.
    pub threads: usize,
    /// Particle-steps per second.
    pub particle_steps_per_second: f64,
    /// The error (NaN where the run failed).
    pub error: f64,
    /// Why the run failed; empty where it completed.
    pub failure: String,
}

/// The observed order p of error ∝ resolution^(−p): the least-squares slope
/// of ln(error) against ln(resolution), negated, over the finite positive
/// errors; none with fewer than two of them.
pub fn convergence_order(points: &[(usize, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(_, e)| e.is_finite() && *e > 0.0)
        .map(|&(n, e)| ((n as f64).ln(), e.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let count = logs.len() as f64;
    let mean_x = logs.iter().map(|p| p.0).sum::<f64>() / count;
    let mean_y = logs.iter().map(|p| p.1).sum::<f64>() / count;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    Some(-sxy / sxx)
}

/// Runs `case` at every resolution with every numerics, printing each run,
/// and writes `sweep.csv` (after every run) and `sweep.png` into `out`;
/// with `resume`, the runs already in `out`'s `sweep.csv` are taken from it.
pub fn run_sweep(
    case: &dyn Sweep,
    resolutions: &[usize],
    numerics: &[Numerics],
    out: &Path,
    resume: bool,
) -> Result<Vec<SweepRow>, Box<dyn Error>> {
    let csv = out.join("sweep.csv");
    let done = if resume { rows_in(&csv)? } else { Vec::new() };
    std::fs::create_dir_all(out)?;
    let mut rows = Vec::new();
    for &n in numerics {
        for &resolution in resolutions {
            eprintln!(
                "sweep {}: {}, {resolution} {}",
                case.name(),
                n.label(),
                case.resolution_unit()
            );
            let planned = row(n, resolution, Cost::default(), f64::NAN, String::new());
            let row = match done.iter().find(|r| r.is_run_of(&planned)) {
                Some(r) => {
                    eprintln!("(from {})", csv.display());
                    SweepRow {
                        numerics: n,
                        ..r.clone()
                    }
                }
                None => match case.measure(resolution, n) {
                    Ok((error, cost)) => row(n, resolution, cost, error, String::new()),
                    Err(e) => SweepRow {
                        failure: e.to_string(),
                        ..planned
                    },
                },
            };
            println!("{}", describe(&row));
            rows.push(row);
            write_csv(&csv, &[], &rows)?;
        }
    }
    figure(case, numerics, &rows, &out.join("sweep.png"))?;
    for &n in numerics {
        let order = convergence_order(&series(&rows, n, |r| (r.resolution, r.error)));
        match order {
            Some(p) => println!(
                "{}: observed order {p:.2} in {}",
                n.label(),
                case.resolution_unit()
            ),
            None => println!("{}: no order (fewer than two completed runs)", n.label()),
        }
    }
    Ok(rows)
}

/// The rows of the sweep CSV at `path`; none where there is no file.
fn rows_in(path: &Path) -> Result<Vec<SweepRow>, Box<dyn Error>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let mut reader = csv::Reader::from_path(path)?;
    let rows = reader.deserialize().collect::<Result<_, _>>();
    rows.map_err(|e| format!("{} is not a sweep's CSV: {e}", path.display()).into())
}

impl SweepRow {
    /// Whether this row is the run that `planned` names: the same kernel,
    /// h/Δx, integrator and resolution.
    fn is_run_of(&self, planned: &SweepRow) -> bool {
        (
            &self.kernel,
            self.smoothing_ratio,
            &self.integrator,
            self.resolution,
        ) == (
            &planned.kernel,
            planned.smoothing_ratio,
            &planned.integrator,
            planned.resolution,
        )
    }
}

fn row(n: Numerics, resolution: usize, cost: Cost, error: f64, failure: String) -> SweepRow {
    SweepRow {
        numerics: n,
        kernel: format!("{:?}", n.kernel),
        smoothing_ratio: n.smoothing_ratio(),
        integrator: format!("{:?}", n.integrator),
        resolution,
        particles: cost.particles,
        steps: cost.steps,
        wall_time_s: cost.wall_time_s,
        threads: cost.threads,
        particle_steps_per_second: cost.particle_steps_per_second,
        error,
        failure,
    }
}

fn describe(r: &SweepRow) -> String {
    let head = format!(
        "{} h={}Δx {} at {}",
        r.kernel, r.smoothing_ratio, r.integrator, r.resolution
    );
    if r.failure.is_empty() {
        format!(
            "{head}: error {:.4e}, {} particles, {} steps, {:.1} s ({} thread(s)), {:.3e} particle-steps/s",
            r.error, r.particles, r.steps, r.wall_time_s, r.threads, r.particle_steps_per_second
        )
    } else {
        format!("{head}: failed: {}", r.failure)
    }
}

/// The rows of one numerics, mapped by `f`.
fn series<T>(rows: &[SweepRow], n: Numerics, f: impl Fn(&SweepRow) -> T) -> Vec<T> {
    rows.iter().filter(|r| r.numerics == n).map(f).collect()
}

/// log10 error against log10 wall time, one line per numerics.
fn figure(
    case: &dyn Sweep,
    numerics: &[Numerics],
    rows: &[SweepRow],
    path: &Path,
) -> Result<(), Box<dyn Error>> {
    let lines: Vec<Series> = numerics
        .iter()
        .map(|&n| {
            let points = series(rows, n, |r| (r.wall_time_s.log10(), r.error.log10()));
            Series::line(&n.label(), points)
        })
        .collect();
    line_chart(
        path,
        Axes {
            title: &format!("{}: error against cost", case.name()),
            x: "log10 wall time of the time loop (s)",
            y: &format!("log10 {}", case.error_metric()),
            legend: SeriesLabelPosition::UpperRight,
        },
        &lines,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_of_a_power_law_is_its_exponent() {
        let points: Vec<(usize, f64)> = [25, 50, 100, 200]
            .map(|n| (n, 3.0 * (n as f64).powf(-1.7)))
            .to_vec();
        let p = convergence_order(&points).expect("four points");
        assert!((p - 1.7).abs() < 1e-12, "order {p}");
    }

    #[test]
    fn failed_and_zero_errors_do_not_enter_the_order() {
        assert_eq!(convergence_order(&[(50, f64::NAN), (100, 0.01)]), None);
        let p = convergence_order(&[(50, 0.04), (100, f64::NAN), (200, 0.0025), (400, 0.0)]);
        assert!((p.expect("two points") - 2.0).abs() < 1e-12);
    }

    #[test]
    fn numerics_set_kernel_ratio_and_integrator() {
        let mut p = Parameters::<2>::new(0.01, 10.0, 1.0, 1e-3);
        p.cfl = Some(0.3);
        let n = Numerics {
            kernel: KernelChoice::QuinticSpline,
            integrator: IntegratorChoice::RungeKutta4,
        };
        n.apply(&mut p);
        assert_eq!(p.kernel, KernelChoice::QuinticSpline);
        assert_eq!(p.smoothing_ratio, 1.5);
        assert_eq!(p.integrator, IntegratorChoice::RungeKutta4);
        assert_eq!(p.courant_number(), IntegratorChoice::RungeKutta4.default_cfl());
    }

    #[test]
    fn every_sweepable_case_is_registered_under_its_name() {
        for s in sweepable() {
            let registered = |candidates| {
                crate::registry::select(Some(s.name()), candidates)
                    .iter()
                    .any(|c| c.name() == s.name())
            };
            assert!(registered(false) || registered(true), "{}", s.name());
            assert_eq!(find(s.name()).map(|f| f.name()), Some(s.name()));
        }
        assert!(find("no-such-case").is_none());
    }
}
