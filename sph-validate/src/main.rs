//! `sph-validate`: run the validation cases, the benchmark and the
//! time-step stability search, the sweeps of error against cost.

use clap::{Parser, Subcommand};
use sph_core::kernel::KernelChoice;
use sph_core::params::IntegratorChoice;
use sph_validate::bench::{self, BenchNumerics, BenchScene};
use sph_validate::jobs::Jobs;
use sph_validate::registry::{self, Level};
use sph_validate::report::{number, write_report, CaseResult};
use sph_validate::sweep::{self, Numerics};
use sph_validate::{cfl, snapshot};
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about = "Validation harness of the δ⁺-SPH open-boundary solver")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Integrator {
    Leapfrog,
    Rk4,
}

impl From<Integrator> for IntegratorChoice {
    fn from(i: Integrator) -> Self {
        match i {
            Integrator::Leapfrog => IntegratorChoice::Leapfrog,
            Integrator::Rk4 => IntegratorChoice::RungeKutta4,
        }
    }
}

/// The kernels a sweep can take (`sph_core::kernel::KernelChoice`).
#[derive(Clone, Copy, clap::ValueEnum)]
enum Kernel {
    WendlandC2,
    QuinticSpline,
    CubicSpline,
}

impl From<Kernel> for KernelChoice {
    fn from(k: Kernel) -> Self {
        match k {
            Kernel::WendlandC2 => KernelChoice::WendlandC2,
            Kernel::QuinticSpline => KernelChoice::QuinticSpline,
            Kernel::CubicSpline => KernelChoice::CubicSpline,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run every case (or those whose name contains FILTER) against its
    /// reference; write a report; exit non-zero if any case fails.
    All {
        /// Only the cases whose name contains this.
        filter: Option<String>,
        /// Resolution and run length.
        #[arg(long, value_enum, default_value = "quick")]
        level: Level,
        /// List the cases and exit.
        #[arg(long)]
        list: bool,
        /// Run the cases written but not yet in the gate instead (no
        /// snapshot comparison).
        #[arg(long)]
        candidates: bool,
        /// Continue each case from the checkpoint its last run left in
        /// OUT/CASE/ (without: every case starts afresh).
        #[arg(long)]
        resume: bool,
        /// Cases run at once, each on an equal share of the cores (default:
        /// one, on every core).
        #[arg(long)]
        jobs: Option<NonZeroUsize>,
        /// Output folder.
        #[arg(long, default_value = "output")]
        out: PathBuf,
    },
    /// Fixed-step throughput of the validation scenes, by phase, on 1 and 2
    /// threads.
    Bench {
        /// The scenes (each is run).
        #[arg(long, value_enum, value_delimiter = ',', default_values_t = [BenchScene::Cylinder20, BenchScene::Cylinder40, BenchScene::OpenChannel])]
        scenes: Vec<BenchScene>,
        /// Thread counts (each is run).
        #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
        threads: Vec<usize>,
        /// Untimed steps before the timed ones.
        #[arg(long, default_value_t = 5)]
        warmup: u64,
        /// Timed steps per configuration.
        #[arg(long, default_value_t = 20)]
        steps: u64,
        /// Time integrator.
        #[arg(long, value_enum, default_value = "leapfrog")]
        integrator: Integrator,
        /// Kernel, at its customary h/Δx (default: each scene's own; the
        /// cylinder's is the paper's quintic spline at h = 1.5Δx).
        #[arg(long, value_enum)]
        kernel: Option<Kernel>,
    },
    /// Run one scene file to its end time: snapshots for ParaView, particle
    /// counts and a run summary in OUT/NAME/.
    Run {
        /// The scene (JSON; see the README and scenes/).
        scene: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "output")]
        out: PathBuf,
        /// Continue from the run's last checkpoint in OUT/NAME/.
        #[arg(long)]
        resume: bool,
    },
    /// Error against cost: one case at several resolutions with each kernel
    /// and integrator; writes OUT/sweep-CASE/sweep.csv and sweep.png and
    /// prints the observed convergence orders.
    Sweep {
        /// The case (taylor-green, open-channel-re10, open-channel-re100, cylinder-re200).
        case: String,
        /// Resolutions in the case's unit (default: the case's three).
        #[arg(long, value_delimiter = ',')]
        resolutions: Vec<usize>,
        /// Kernels, each at its customary h/Δx.
        #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Kernel::WendlandC2, Kernel::QuinticSpline, Kernel::CubicSpline])]
        kernels: Vec<Kernel>,
        /// Integrators, each at its default Courant number.
        #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Integrator::Leapfrog, Integrator::Rk4])]
        integrators: Vec<Integrator>,
        /// Take the runs already in OUT/sweep-CASE/sweep.csv from it.
        #[arg(long)]
        resume: bool,
        /// Output folder.
        #[arg(long, default_value = "output")]
        out: PathBuf,
    },
    /// The hard cases (or those whose name contains FILTER): long runs,
    /// impulsive starts, the largest stable Courant numbers; each watched
    /// for density, particles in solids and the mass balance. Writes a
    /// report; exits non-zero if any case fails.
    Stability {
        /// Only the cases whose name contains this.
        filter: Option<String>,
        /// List the cases and exit.
        #[arg(long)]
        list: bool,
        /// Continue each case from the checkpoint its last run left in
        /// OUT/CASE/ (without: every case starts afresh).
        #[arg(long)]
        resume: bool,
        /// Cases run at once, each on an equal share of the cores (default:
        /// one, on every core).
        #[arg(long)]
        jobs: Option<NonZeroUsize>,
        /// Output folder.
        #[arg(long, default_value = "output/stability")]
        out: PathBuf,
    },
    /// The largest stable Courant number of each integrator (bisection on
    /// the Taylor–Green vortex).
    Cfl {
        /// Particles per side.
        #[arg(long, default_value_t = 50)]
        side: usize,
        /// Bisection steps.
        #[arg(long, default_value_t = 5)]
        iterations: usize,
    },
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::All {
            filter,
            level,
            list,
            candidates,
            resume,
            jobs,
            out,
        } => run_all(
            filter.as_deref(),
            level,
            Selection {
                list,
                candidates,
                resume,
                jobs,
            },
            &out,
        ),
        Command::Bench {
            scenes,
            threads,
            warmup,
            steps,
            integrator,
            kernel,
        } => {
            let numerics = BenchNumerics {
                integrator: integrator.into(),
                kernel: kernel.map(Into::into),
            };
            let mut rows = Vec::new();
            for scene in scenes {
                for &t in &threads {
                    match bench::measure(scene, t, numerics, warmup, steps) {
                        Ok(m) => rows.push(m),
                        Err(e) => {
                            eprintln!("bench {scene:?} on {t} threads: {e}");
                            return ExitCode::FAILURE;
                        }
                    }
                }
            }
            bench::print_table(numerics.integrator, &rows);
            ExitCode::SUCCESS
        }
        Command::Run { scene, out, resume } => run_one(&scene, &out, resume),
        Command::Stability {
            filter,
            list,
            resume,
            jobs,
            out,
        } => {
            let cases = registry::stability_cases()
                .into_iter()
                .filter(|c| filter.as_deref().is_none_or(|f| c.name().contains(f)))
                .collect();
            let how = Selection {
                list,
                candidates: false,
                resume,
                jobs,
            };
            run_cases(cases, Level::Paper, how, false, &out)
        }
        Command::Sweep {
            case,
            resolutions,
            kernels,
            integrators,
            resume,
            out,
        } => {
            let kernels: Vec<KernelChoice> = kernels.into_iter().map(Into::into).collect();
            let integrators: Vec<IntegratorChoice> = integrators.into_iter().map(Into::into).collect();
            let numerics = Numerics::pairs(&kernels, &integrators);
            run_sweep_of(&case, (&resolutions, &numerics), &out, resume)
        }
        Command::Cfl { side, iterations } => {
            for (integrator, low, high) in [
                (IntegratorChoice::Leapfrog, 0.5, 3.0),
                (IntegratorChoice::RungeKutta4, 1.0, 3.0),
            ] {
                let found = cfl::bisect(low, high, iterations, |c| cfl::is_stable(integrator, c, side));
                let (stable, unstable) = match found {
                    Ok(bracket) => bracket,
                    Err(e) => {
                        eprintln!("{integrator:?}: {e}");
                        return ExitCode::FAILURE;
                    }
                };
                println!(
                    "{integrator:?}: stable at CFL {stable:.3}, unstable at {unstable:.3} (default {})",
                    integrator.default_cfl()
                );
            }
            ExitCode::SUCCESS
        }
    }
}

/// How `all` and `stability` take their cases.
#[derive(Clone, Copy)]
struct Selection {
    /// List them instead of running them.
    list: bool,
    /// The candidates instead of the gated cases.
    candidates: bool,
    /// Continue each from its checkpoint.
    resume: bool,
    /// Cases at once (`Jobs::new`; one without a request).
    jobs: Option<NonZeroUsize>,
}

fn run_all(filter: Option<&str>, level: Level, how: Selection, out: &std::path::Path) -> ExitCode {
    let Selection { list, candidates, .. } = how;
    let cases = registry::select(filter, candidates);
    if cases.is_empty() && !list {
        if candidates && filter.is_none() {
            eprintln!("no candidate cases: every case written is in the gate (`sph-validate all --list`)");
            return ExitCode::SUCCESS;
        }
        let filter = filter.unwrap_or_default();
        eprintln!("no case matches \"{filter}\"; `sph-validate all --list` shows them");
        return ExitCode::FAILURE;
    }
    let gate = level == Level::Quick && !candidates;
    let validation = run_cases(cases, level, how, gate, out);
    if list || level != Level::Paper || candidates {
        return validation;
    }
    run_paper_sweeps(filter, out, how.resume);
    let hard: Vec<_> = registry::stability_cases()
        .into_iter()
        .filter(|c| filter.is_none_or(|f| c.name().contains(f)))
        .collect();
    let stability = if hard.is_empty() {
        ExitCode::SUCCESS
    } else {
        let how = Selection { list: false, ..how };
        run_cases(hard, level, how, false, &out.join("stability"))
    };
    if validation == ExitCode::SUCCESS {
        stability
    } else {
        validation
    }
}

/// Runs `cases` at `level` (or lists them), each afresh or from its
/// checkpoint as `how` says, comparing each summary with its snapshot where
/// `compare_snapshots`; writes the report into `out`.
fn run_cases(
    cases: Vec<&'static dyn registry::Case>,
    level: Level,
    how: Selection,
    compare_snapshots: bool,
    out: &std::path::Path,
) -> ExitCode {
    if how.list {
        for c in &cases {
            println!("{:28} {}", c.name(), c.description());
        }
        return ExitCode::SUCCESS;
    }
    let jobs = Jobs::for_this_machine(how.jobs, cases.len());
    let results = match jobs.run(&cases, |case| run_case(*case, level, how, compare_snapshots, out)) {
        Ok(results) => results,
        Err(e) => {
            eprintln!("cannot start {} threads for a case: {e}", jobs.threads_each);
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = write_report(out, level, &results) {
        eprintln!("cannot write the report into {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    let failed = results.iter().filter(|r| !r.passed()).count();
    println!("report: {}", out.join("report.md").display());
    println!("{} passed, {failed} failed", results.len() - failed);
    if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// Runs one case of [`run_cases`] and prints its result.
fn run_case(
    case: &'static dyn registry::Case,
    level: Level,
    how: Selection,
    compare_snapshots: bool,
    out: &std::path::Path,
) -> CaseResult {
    let threads = rayon::current_num_threads();
    let plural = if threads == 1 { "" } else { "s" };
    eprintln!("running {} ({level:?}, {threads} thread{plural})", case.name());
    let folder = out.join(case.name());
    let outcome = start_afresh_unless(how.resume, &folder)
        .and_then(|()| case.run(level, &folder).map_err(|e| e.to_string()));
    let snapshot_change = match &outcome {
        Ok(o) if compare_snapshots => snapshot::compare(case.name(), o).err(),
        _ => None,
    };
    let result = CaseResult {
        name: case.name().to_string(),
        description: case.description().to_string(),
        outcome,
        snapshot_change,
    };
    print_result(&result);
    result
}

/// Removes the checkpoint a case's last run left in `folder`, unless the
/// case is to `resume` from it.
fn start_afresh_unless(resume: bool, folder: &std::path::Path) -> Result<(), String> {
    let path = folder.join(sph_validate::cases::CHECKPOINT_FILE);
    if resume || !path.exists() {
        return Ok(());
    }
    std::fs::remove_file(&path)
        .map_err(|e| format!("cannot remove the old checkpoint {}: {e}", path.display()))
}

/// The paper level's sweeps: every case with one that the filter selects,
/// at its default resolutions, with every kernel and integrator (those
/// already in their CSV taken from it where `resume`). They report; they
/// do not gate.
fn run_paper_sweeps(filter: Option<&str>, out: &std::path::Path, resume: bool) {
    let numerics = Numerics::every();
    for case in sweep::sweepable() {
        if filter.is_some_and(|f| !case.name().contains(f)) {
            continue;
        }
        eprintln!("sweeping {}", case.name());
        let folder = out.join(format!("sweep-{}", case.name()));
        if let Err(e) = sweep::run_sweep(case, &case.default_resolutions(), &numerics, &folder, resume) {
            eprintln!("sweep {}: {e}", case.name());
        }
    }
}

fn run_sweep_of(
    name: &str,
    (resolutions, numerics): (&[usize], &[Numerics]),
    out: &std::path::Path,
    resume: bool,
) -> ExitCode {
    let Some(case) = sweep::find(name) else {
        let names: Vec<_> = sweep::sweepable().iter().map(|s| s.name()).collect();
        eprintln!(
            "no sweep for case {name:?}; the cases with one: {}",
            names.join(", ")
        );
        return ExitCode::FAILURE;
    };
    let resolutions = if resolutions.is_empty() {
        case.default_resolutions()
    } else {
        resolutions.to_vec()
    };
    match sweep::run_sweep(
        case,
        &resolutions,
        numerics,
        &out.join(format!("sweep-{name}")),
        resume,
    ) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sweep {name}: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run_one(scene: &std::path::Path, out: &std::path::Path, resume: bool) -> ExitCode {
    match sph_validate::run::run_scene(scene, out, resume) {
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
        Ok(s) => {
            println!(
                "{}: {}; {} steps to t = {:.4} s, {} → {} particles, {:.1} s, {:.3e} particle-steps/s, {} snapshots in {}",
                s.name,
                s.status,
                s.steps,
                s.time,
                s.particles.0,
                s.particles.1,
                s.wall_time_s,
                s.particle_steps_per_second,
                s.snapshots,
                out.join(&s.name).display()
            );
            if s.completed() {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

fn print_result(r: &CaseResult) {
    match &r.outcome {
        Err(e) => println!("{}: FAILED to run: {e}", r.name),
        Ok(o) => {
            for c in &o.checks {
                let verdict = match (c.gated, c.passed) {
                    (false, _) => "(reported)".to_string(),
                    (true, passed) => {
                        format!(
                            "± {} {}",
                            number(c.tolerance),
                            if passed { "pass" } else { "FAIL" }
                        )
                    }
                };
                println!(
                    "{}: {} = {} (reference {} {verdict})",
                    r.name,
                    c.metric,
                    number(c.value),
                    number(c.reference)
                );
            }
            println!(
                "{}: {} particles, {} steps, {:.1} s, {:.3e} particle-steps/s",
                r.name, o.cost.particles, o.cost.steps, o.cost.wall_time_s, o.cost.particle_steps_per_second
            );
        }
    }
    if let Some(change) = &r.snapshot_change {
        println!("{}: SNAPSHOT CHANGED: {change}", r.name);
    }
}
