//! Case 3 of the paper (§4.3, DESIGN.md §5): flow over a backward-facing
//! step in Armaly's geometry (step S = 4.9, inlet channel h1 = 5.2, H = S + h1
//! downstream; x from the step face, y from the downstream bottom wall), at
//! Re = 389 with the inflow velocity prescribed at the start only (§4.3.1)
//! and at Re = 100 driven by a body force, the inflow never prescribed
//! (§4.3.2).
//!
//! Metrics, against the OpenFOAM grid solutions (mesh S/40, reference-data):
//! the reattachment length x_r/S, where the bottom-wall shear changes sign
//! (the shear fitted through the first two rows of fluid,
//! [`wall_shear_rate`], the sign change found by [`crate::metrics::reattachment`]); the
//! profiles u(y) at x/S = 2.55, 3.57, 4.80, 7.14 (the paper's Figs. 13 and
//! 17), as relative L2 in units of the reference maximum; the fluid mass from the start to the
//! end, with the fluid count over time (Figs. 14 and 18). Reported beside
//! them: the Reynolds number of the flux the run carries (∫u dy over the
//! stations), and the paper's and the experiment's numbers.
//!
//! The scenes' decisions, each with what it was measured against, are in
//! their descriptions (`scenes/backward_facing_step_re*.json`): the fluid
//! fitted across both channels (`fill` `fitted_along` y), guided inflow
//! buffers, developed outflows (`velocity` `developed`), the Re = 100 step
//! placed 24.7 downstream of its inflow, the Re = 389 inflow holding its
//! start's flux (`hold_flux`).
//!
//! Measured (`all --candidates`, one thread beside another run; S/15 with
//! the quick spacing changed in a scratch build):
//!
//! | Re | Δx | x_r/S | profiles (x/S = 2.55, 3.57, 4.80, 7.14) | flux | mass error | cost |
//! |---|---|---|---|---|---|---|
//! | 100 | S/10 | 2.47 (−13.4 %) | 6.3, 6.7, 7.4, 8.2 % | +11 % | 0.11 % | 321 s |
//! | 100 | S/15 | 2.68 (−6.0 %) | 2.6, 2.9, 3.3, 3.5 % | +4.1 % | 0.46 % | 1084 s |
//! | 100 | h1/25 (paper) | 2.52 (−11.6 %) | 5.9, 5.8, 6.0, 6.3 % | −7.5 % | 1.56 % | 2224 s, 2 threads |
//! | 389 | S/10 | 5.96 (−25.5 %) | 6.9, 9.7, 11.9, 17.8 % | +0.3 % | 0.02 % | 238 s |
//! | 389 | S/15 | 6.39 (−20.1 %) | 5.3, 7.5, 7.7, 14.3 % | −1.2 % | 0.88 % | 1131 s |
//! | 389 | S/10, the inflow's taken-in fluid on its nearest track (below) | 5.81 (−27.4 %) | 7.9, 8.6, 11.5, 9.5 % | −2.2 % | 0.39 % | 210 s, 2 threads |
//! | 389 | h1/32 (paper) to t = 600, x_r/S by the wall shear, mean of the last half | 6.76 (−15.5 %) | 2.6, 3.6, 5.9, 12.5 % | −1.4 % | 1.57 % | 5569 s, 2 threads |
//!
//! The x_r/S of this table and of the paragraphs below are the case's
//! first measure, the sign change of u one Δx above the wall at the run's
//! end, which falls short of the wall shear's by an amount that shrinks
//! with Δx (decision at `wall_shear_line`). The case now fits the wall
//! shear through the first two rows and gates the mean of seven instants
//! over the last half of the run (`REATTACHMENT_SAMPLES`); on the gate's
//! S/10 runs that reads x_r/S 2.881 at Re = 100 (+0.95 %; the end's
//! instant 2.853, against 13.2 % short by the first measure on the same
//! run) and 6.14 at Re = 389 (−23.3 %; the end's instant 6.26, against
//! −27.2 %). At Re = 100 the match is partly a compensation: the S/10 flow
//! carries a flux 10 % above the case's (Re 110), and the grid's bubble
//! lengthens with Re.
//! At S/15 (Δx = 4.9/15, `sph-validate run` on the scene, one thread,
//! snapshots every 250 and 50, the same mean of seven instants;
//! 2026-12-17): Re = 100 x_r/S 2.976 (+4.3 %; instants 2.83–3.07 from
//! t = 1500, mass +0.59 %), longer than the grid's as its flux, 4 % above
//! the case's at S/15 by the first measure's table, would make it;
//! Re = 389 6.58 (−17.8 %; instants 6.01–7.35 from t = 300, still rising
//! at t = 600, mass +0.64 %). From the two S/10 trajectories (−23.3 and
//! −20.7 %) that is an order of 0.4–0.7, which would leave Re = 389 some
//! 11–14 % short at the paper's h1/32.
//!
//! Re = 100 converges at about second order (x_r/S: 13.4 → 6.0 %, order 2.0;
//! the profiles' mean 7.2 → 3.1 %, order 2.1; the flux excess 11 → 4.1 %,
//! whose second-order limit is 0.986 of the case's flux, Re ≈ 99): at the
//! paper's h1/25 that order gives about 2.4 % for x_r/S and 1.3 % for the
//! profiles, inside the paper-level 5 %. Its quick tolerances are the S/10
//! errors with a margin of about a fifth (below, `RE100_QUICK`).
//!
//! But the paper level is not steady by t = 3000 (`sph-validate run` on the
//! scene, snapshots every 250, the metrics computed from them by a script
//! that reproduces this case's numbers to four digits on an S/10 run): the
//! Reynolds number of its flux is 95, 103, 107, 107, 105, 101, 97, 93 and
//! 92.5 at t = 1000, 1250, … 3000, and x_r/S 2.36, 2.59, 2.80, 2.90, 2.89,
//! 2.81, 2.74, 2.66, 2.52; at t = 2250 it met the paper's tolerances
//! (x_r/S −1.5 %, profiles 1.3–1.6 %, flux +1.1 %), at its end it does not
//! (the table). At S/10 the same series holds at 108–114 from t = 1250 on
//! (x_r/S 2.30–2.66), so the quick level's numbers are those of a steady
//! state, and the S/15 row may be a phase of the same slow swing: the
//! convergence above is two points of a flow whose finest run still moves.
//! Run on past t = 3000 the paper level does not settle: its flux keeps
//! falling (Re 71.3 at t = 4500) while its fluid grows (mass +3.3 %) and
//! piles up towards the outflow, until a particle enters the bed at
//! t = 4834; S/10 run on to t = 6000 shows the same, later and slower
//! (mass +1.43 %). Traced to the shifts: under the walls' rule that no
//! fluid particle within R of a wall is shifted towards it
//! (`sph_boundary::Wall`) they pack the particles (Σ_j m_j W_ij grows along
//! each path) and Eq. 7's Taylor correction books none of it in ρ, so the
//! pressure never resists the packing. Each remedy tried (the shifts'
//! volume change booked in ρ, in three forms, with the walls' rule kept,
//! cut or dropped) ran the flux fast by a sixth or more at S/10 and S/15;
//! the rule cut to 0.3Δx or 0.55Δx of a wall without the booking lost 10 %
//! of the fluid or gained 4 %. `docs/VALIDATION.md` ("The backward-facing
//! step") has the measurements.
//!
//! Re = 389 at the paper's h1/32 (`all backward-facing-step-re389 --level
//! paper`, 2 threads, 2026-12-23; a 2-core AMD EPYC of family 23), when
//! the scene ended at t = 600 (24 616 steps of 53 988 particles, 5569 s,
//! compiles beside it for some ten minutes), failed: x_r/S 6.759 (−15.5 %
//! against the grid's 8.000; the paper's own 7.84, Armaly's 7.94), its
//! instants 6.09, 6.40, 6.56, 6.70, 7.27, 7.11 and 7.19 every 50 from
//! t = 300, still growing at the end; the profiles 2.6, 3.6, 5.9 and
//! 12.5 % (the last two outside 5 %), the mass error 1.57 % (the paper's
//! 2.13 %; 45 048 → 45 845 particles), the Re of the flux 383.7, and a
//! recirculation on the top wall 4.1 S long at the end that the grid
//! solution does not have. Health: no particle in a solid, the mass
//! balance closed to 8.7 × 10⁻¹³, but the density 5.05 % from ρ0 at step 4
//! (the start's meeting parabolas, `RE389_QUICK`). Run on from that end
//! (its checkpoint with the end moved: the trajectory of a run to the
//! later end), x_r/S reads 7.22 and 7.50 at t = 700 and 800, then
//! 7.51–8.03 over t = 852–1018 (8.03, 7.86, 7.96, 7.77, 7.51, 7.95 and
//! 7.68 at t = 852, 884, 900, 917, 951, 978 and 1018, the case's measure
//! on the run's checkpoints: −6.1 to +0.4 %), while the top wall's bubble
//! shrinks to 1.8–3.4 S: the flow was still developing at t = 600, so the
//! scene now runs to t = 1800 (`RE389_QUICK_END`). The convergence read
//! from the t = 600 runs, the mean x_r/S −21.3 % at S/10 (the gate),
//! −17.8 % at S/15 (2026-12-17, still rising at t = 600) and −15.5 % at
//! h1/32, first order towards about −12.6 %, mixed the S/10 flow, unsteady
//! about its mean by then, with finer flows that had not developed.
//! Run on to t = 1800 (2026-12-24, 73 847 steps in all), the paper level
//! is met: x_r/S 7.7831, −2.7 % (the paper's own 7.84, Armaly's 7.94; the
//! instants 7.96, 7.67, 7.91, 7.83, 7.64, 7.58 and 7.90 every 150 from
//! t = 900), the profiles 2.2, 2.4, 3.5 and 3.8 % of the reference
//! maximum, the mass error 1.53 % (45 048 → 45 831 particles; the paper's
//! 2.13 %), the Re of the flux 383.9; reported, a top-wall bubble 5.2 S
//! long at the end that the grid solution does not have (2.2 S at
//! t = 1477, 1.6–5.5 S over the run-on). The quick level (in the gate)
//! guards only what S/10 gives (`RE389_QUICK`).
//!
//! None of the inflow (its parabola prescribed for the whole run),
//! compressibility (c0 = 20), the time step (halved), the density
//! diffusion (doubled), the viscous operator (Monaghan–Gingold), the
//! background pressure (halved, quartered), the shifting's coefficient
//! (× 0.25 to × 4) or the kernel (Wendland C2) closes the gap at S/10: the
//! means of x_r/S over t = 300–600 read −29 to −20 %. The S/10 flow is
//! noisy (in the inlet channel the transverse velocity's rms is 3–5 % of
//! U_avg) and has a recirculation on the top wall over x/S ≈ 5.5–10 that
//! the grid solution does not have. `docs/VALIDATION.md` ("The
//! backward-facing step") has these runs.
//!
//! Tried and dropped (each at S/10; the history is in the repository's log):
//! - guided outflows whose velocity evolves: fed unevenly by the fluid
//!   crossing at any height, their tracks drift apart, and by t = 200 those
//!   beside the bed flow back into the fluid (Re = 389 stopped at t = 214,
//!   a particle in the bed);
//! - the fluid on one lattice through the bed: S and H are no whole numbers
//!   of Δx, the fluid starts 1.06–1.42Δx from the top wall, 1–6 % of a
//!   cross-section short, and the inflow fills it (Re = 100 gained 4.4 %);
//! - Re = 389 driven by levels at both ends instead of a held flux (see
//!   `sph_boundary::OpenBoundary::holding_flux`): 0.2673 apart it ran 38 %
//!   fast by t = 600, 0.080 apart 24 % slow, neither settled;
//! - Re = 100 with developed inflows as well: its flux within 2.4 % and its
//!   profiles 3.4–4.4 % off, but the fluid mass growing steadily (+2.66 % by
//!   t = 3000); with its inflow pressure evolved instead of levelled, the
//!   flow stayed at 0.01–0.04 against U_avg = 0.14 (the inflow's pressure
//!   fell until its gradient balanced the body force);
//! - a guided buffer's pressure levelled across it: a track no longer
//!   resists its own emptying (Re = 389's inflow ran into a jet with
//!   backflow beside its walls, a particle into the top wall at t = 148).

use crate::cases::{graded, run_monitored, smoke_steps, write_csv, Checkpoints};
use crate::figures::{flow_snapshot, line_chart, Axes, Series};
use crate::metrics::{
    fluid_mass, recirculation, relative_change, relative_l2, streamwise_velocity, wall_shear_rate,
};
use crate::registry::{Case, Check, Level, Outcome};
use plotters::prelude::SeriesLabelPosition;
use reference_data::{quoted, step_profile, step_reattachment, StepReynolds, STEP_STATIONS};
use sph_core::prelude::*;
use sph_io::Scene;
use std::error::Error;
use std::path::Path;

/// Step height S.
pub(crate) const STEP: f64 = 4.9;
/// Inlet channel height h1.
const INLET: f64 = 5.2;
/// The top of the snapshot's colour scale, |u|/U_avg: the inlet parabola
/// peaks at 1.5.
pub(crate) const SNAPSHOT_TOP: f64 = 1.6;
/// How far downstream of the step the wall line reaches, in S (the outflow
/// thresholds stand at 19.9 S and 21.3 S).
const WALL_LINE: f64 = 18.0;
/// Samples of the fluid count and mass over a run.
const HISTORY_SAMPLES: usize = 200;

/// Instants of x_r/S, equally spaced over the last half of a run (its
/// end the last): the gated x_r/S is their mean.
///
/// Decision: a mean, not the end's value alone. The S/10 flows are
/// unsteady: at Re = 389 the gate's run reads x_r/S 5.49, 5.95, 5.98,
/// 6.76, 5.14, 6.58, 6.31 and 6.26 every 50 from t = 250 to its end at 600
/// (−36 to −16 %), and a run one ulp of Δx away (0.49 instead of
/// 4.9/10), whose flow parts from it at round-off, 5.43–6.92; the means
/// over t = 300–600 are 6.14 and 6.34, 2.5 % of the reference apart,
/// where the instants of one run spread over 20 % of it. At Re = 100,
/// steadier, the two runs' means over t = 1500–3000 are 3.4 % apart, their
/// instants spread over 16 %.
pub(crate) const REATTACHMENT_SAMPLES: usize = 7;

/// What a level runs and must meet.
#[derive(Debug, Clone, Copy)]
struct Settings {
    /// Δx, or `None` for the scene's own (the paper's).
    spacing: Option<f64>,
    /// The end time, or `None` for the scene's own (the paper's).
    end: Option<f64>,
    /// Largest |x_r/x_r,ref − 1|.
    reattachment: f64,
    /// Largest relative L2 of a profile, in units of the reference maximum.
    profile: f64,
    /// Largest |M_fluid(end)/M_fluid(0) − 1|.
    mass: f64,
}

/// The tolerances at the paper level: x_r/S within 5 % of the grid
/// solution, every profile within 5 % of its maximum, mass error ≤ 2 %.
const PAPER: Settings = Settings {
    spacing: None,
    end: None,
    reattachment: 0.05,
    profile: 0.05,
    mass: 0.02,
};

/// The quick level: Δx = S/10 (10.6 particles across the inlet channel).
pub(crate) const QUICK_SPACING: f64 = STEP / 10.0;

/// Re = 100 at the quick level: x_r/S within 6 %, the profiles within
/// 10 %, the mass error the paper level's 2 %. By the wall shear, averaged
/// over the last half ([`REATTACHMENT_SAMPLES`]), the gate's S/10 run
/// reads x_r/S 2.881 (+0.95 %; its instants 2.59, 2.83, 3.04, 2.94, 2.91,
/// 3.00 and 2.85 every 250 from t = 1500 to its end at 3000), and a run of
/// the scene at Δx = 0.49 (`sph-validate run`; the case's S/10 is
/// 4.9/10 = 0.49000000000000005, one ulp away, and the two flows part at
/// round-off) 2.783 (−2.5 %; instants 2.72–2.84): the tolerance is the
/// larger of those two errors with a margin for a third trajectory, since
/// round-off alone moves the mean by 3.5 points. The profiles read 5.0,
/// 5.7, 5.5 and 5.3 % off with the linear-fit probe of
/// `sph_core::interpolation` (5.8–7.1 % with the Shepard average it
/// replaced, 6.3–8.2 % before the trimmed stencil of `sph_core::neighbours`
/// reordered the sums at round-off), within 10 %: their S/10 errors with a
/// margin of about a fifth. By the case's first measure, u one Δx above
/// the wall at the end, x_r/S read 13.4 % short, 13.2 % after the
/// reordering and 11.7 % with the stencil's intermediate cells (R/8 ×
/// R/4), and its tolerance was 16 %. These errors fall at about second
/// order to S/15 (module doc; by the first measure); the finer runs still
/// move at t = 3000 (module doc). Mass error 0.30 % at S/10 (0.46 % at
/// S/15, 1.56 % at h1/25). Since each particle keeps its own density rate
/// (`sph_core::simulation::Simulation::shift_and_finish`, 2026-12-22) the
/// gate's run reads x_r/S −1.3 %, the profiles 4.1, 4.0, 4.9 and 5.0 %,
/// the mass error 0.20 %.
const RE100_QUICK: Settings = Settings {
    spacing: Some(QUICK_SPACING),
    end: None,
    reattachment: 0.06,
    profile: 0.10,
    mass: 0.02,
};

/// Re = 389 at the quick level: x_r/S within 28 % and the profiles within
/// 23 %, the largest errors of seven S/10 trajectories with a margin of
/// about a fifth; the mass error the paper level's 2 %.
///
/// The profiles are of the end's instant of an unsteady flow, and round-off
/// picks which: the case run with its Δx moved by ±1 and +2 ulp gives
/// trajectories as far apart as different schemes do (2026-12-22). With
/// the density rates kept by slot (before 2026-12-22, which handed a new
/// inflow particle another particle's rate in the steps whose additions
/// and removals balanced) the largest profile error read 11.1 % at the
/// case's Δx, 16.8 % at +1 ulp and 15.9 % at −1 ulp; with each particle
/// keeping its own (`Simulation::shift_and_finish`) 19.0, 15.8, 17.2 and
/// 18.5 % at 0, +1, −1 and +2 ulp (always at x/S = 4.80 or 7.14). x_r/S
/// read −23.3, −23.5, −20.7 % and −21.3, −24.9, −21.3, −23.8 %, the mass
/// error 0.45, 0.97, 1.25 % and 1.19, 0.14, 0.37, 0.36 %. The profiles'
/// tolerance was 14 %, set from the first trajectory alone, which its
/// neighbours one ulp away already missed. What follows was measured with
/// the rates kept by slot. By the wall shear, averaged over the last half
/// ([`REATTACHMENT_SAMPLES`]), the gate's S/10 run read x_r/S 6.14
/// (−23.3 %; its instants 5.95, 5.98, 6.76, 5.14, 6.58, 6.31 and 6.26 every
/// 50 from t = 300 to its end at 600), and a run of the scene at Δx = 0.49,
/// one ulp from the case's (as for Re = 100), 6.34 (−20.7 %; instants
/// 5.43–6.92). The profiles read 6.5, 9.5, 10.0 and 11.1 % off with the
/// linear-fit probe of `sph_core::interpolation` (7.5, 9.6, 10.1 and
/// 11.4 % with the Shepard average it replaced), the mass
/// error 0.45 %, the Re of the flux 391.5. By the case's first measure, u
/// one Δx above the wall at the end, x_r/S read 5.81 (−27.4 %), 5.83
/// (−27.2 %) after the trimmed stencil of `sph_core::neighbours` reordered
/// the sums at round-off and 6.36 (−20.5 %) with its intermediate cells
/// (R/8 × R/4, profiles 8.8–13.3 %: the unsteady S/10 flow caught at
/// another phase), and its tolerance was 33 %. These errors fall at about
/// order 0.6 (x_r/S 25.5 → 20.1 % short from S/10 to S/15, by the first
/// measure), which would have left some 14 % at the paper's resolution;
/// measured there, x_r/S read −15.5 % at t = 600, but that flow was still
/// developing (module doc, [`RE389_QUICK_END`]); this level only guards
/// what S/10 gives.
///
/// The scene's start has the inlet channel's parabola meet the downstream
/// one at the step face, which rarefies the fluid there by 4 % of ρ0
/// within three steps (the health monitor's; beyond 1 % for some 40
/// steps). Started instead with the divergence-free transition of the
/// Re = 600 scene (`sph_io::scene::VectorField::Transition` over
/// x ∈ [0, 8S]; 0.1–0.4 % over the start), the gate's run (2026-12-17)
/// reads x_r/S −25.9 % (instants 4.67, 6.64, 6.69, 7.08, 1.90, 8.75, 5.75)
/// and the profiles 9.4, 10.1, 14.6 and 8.5 %, the one at x/S = 4.80 past
/// the 14 % of then: another trajectory of the unsteady S/10 flow, whose profiles
/// are taken at the end's instant alone. Averaging the profiles over the
/// seven instants of x_r/S does not cure that (measured 2026-12-21 on the
/// gate's run with the scene's own start): 8.3, 10.6, 15.8 and 18.4 %,
/// against 7.5, 9.6, 10.1 and 11.4 % at the end, since the bubble still
/// grows through the last half (instants 5.95 at t = 300 to 6.26 at 600;
/// at S/15 still rising at t = 600, module doc) and the mean mixes that
/// growth into the profiles behind it (x/S = 4.80, 7.14); at Re = 100,
/// steady, the mean read 6.2–7.6 % against the end's 5.8–7.1 %. So the
/// profiles stay the end's, and the scene keeps its start; its density
/// also leaves 1 % during the run (1.67 % at step 8041 with the
/// transition).
///
/// Nor is the shortfall the evolved inflow's. With the inlet parabola
/// prescribed for the whole run instead (as the Re = 600 hard case has it,
/// `scenes/backward_facing_step_re600.json`; a scratch build of the scene,
/// the gate's run, 2026-12-22) x_r/S reads −20.1 % (instants 5.57–7.05),
/// the profiles 6.8, 9.0, 11.8 and 14.8 %, the mass error 1.46 % and the
/// Re of the flux 384.2, against −23.3 %, 7.5–11.4 %, 0.45 % and 391.5
/// with the paper's inflow, evolved from its start: within the spread of
/// the unsteady S/10 flow. The evolved inflow's buffer does delete 582
/// particles over the run (the prescribed one none), as the Re = 600
/// scene's evolved inflow deleted 902 in the run whose reversal through
/// the inflow its description records.
const RE389_QUICK: Settings = Settings {
    spacing: Some(QUICK_SPACING),
    end: Some(RE389_QUICK_END),
    reattachment: 0.28,
    profile: 0.23,
    mass: 0.02,
};

/// The end of the Re = 389 quick level, t = 600; the scene runs the paper
/// level to t = 1800.
///
/// Decision: the paper level runs three times longer than the quick one.
/// At the paper's h1/32 the bottom wall's recirculation is still growing
/// at t = 600 (x_r/S 6.09 at t = 300, 7.19 at 600; run on from that
/// checkpoint, 7.22 at 700, 7.50 at 800, then 7.51–8.03 over t = 852–1018,
/// against the grid's 8.00; its mean over t = 900–1800 is 7.78, −2.7 %,
/// and the paper level is met at t = 1800), while the top wall's shrinks
/// (4.1 S long at t = 600, 1.6–5.5 S after), and the paper itself reaches
/// its steady state "after around 120 000 steps" (this scene's 1800 are
/// about 74 000). The S/10 flow of the quick level is unsteady about a mean
/// that t = 600 already shows: run on to t = 1800 (2026-12-17,
/// `docs/VALIDATION.md`, "Re = 389: the shortfall of x_r/S") its x_r/S
/// read 5.59–6.46 from t = 1000 to 1800 (mean 6.17) against the mean of
/// 6.14 over the gate's t = 300–600, so the quick level keeps its end and
/// its snapshot.
const RE389_QUICK_END: f64 = 600.0;

/// The step at one Reynolds number.
pub struct BackwardFacingStep {
    name: &'static str,
    description: &'static str,
    /// The scene file's text (the repository's `scenes/`).
    scene: &'static str,
    reynolds: StepReynolds,
    /// What the quick level runs and must meet.
    quick: Settings,
    /// Values quoted in the literature, reported beside the gated checks:
    /// (metric, value, source).
    quoted: &'static [(&'static str, f64, &'static str)],
}

/// Re = 389, the inflow prescribed at the start only (§4.3.1).
pub static RE389: BackwardFacingStep = BackwardFacingStep {
    name: "backward-facing-step-re389",
    description:
        "Backward-facing step, Re = 389 (§4.3.1): x_r/S, profiles and mass against the grid solution",
    scene: include_str!("../../../scenes/backward_facing_step_re389.json"),
    reynolds: StepReynolds::Re389,
    quick: RE389_QUICK,
    quoted: &[
        ("x_r/S", quoted::PAPER_STEP_REATTACHMENT_RE389, "the paper"),
        (
            "x_r/S",
            quoted::ARMALY_STEP_REATTACHMENT_RE389,
            "Armaly et al. (1983), as the paper quotes it",
        ),
        ("mass error", quoted::PAPER_STEP_MASS_ERROR_RE389, "the paper"),
    ],
};

/// Re = 100, driven by a body force, the inflow never prescribed (§4.3.2).
pub static RE100: BackwardFacingStep = BackwardFacingStep {
    name: "backward-facing-step-re100",
    description:
        "Backward-facing step, Re = 100 (§4.3.2): x_r/S, profiles and mass against the grid solution",
    scene: include_str!("../../../scenes/backward_facing_step_re100.json"),
    reynolds: StepReynolds::Re100,
    quick: RE100_QUICK,
    quoted: &[("mass error", quoted::PAPER_STEP_MASS_ERROR_RE100, "the paper")],
};

/// One sample of the run's history.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct HistoryRow {
    /// Time (s).
    t: f64,
    /// Fluid particles.
    fluid: usize,
    /// Fluid mass (kg/m).
    fluid_mass: f64,
}

impl HistoryRow {
    fn of(sim: &Simulation<2>) -> Self {
        Self {
            t: sim.time(),
            fluid: sim.particles().count(ParticleKind::Fluid),
            fluid_mass: fluid_mass(sim.particles()),
        }
    }
}

/// One instant of the reattachment length.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct ReattachmentSample {
    /// Time (s).
    t: f64,
    /// x_r/S, or none where no bubble ends on the wall line.
    xr_over_s: Option<f64>,
}

/// A profile at one station x/S: (y/S, u/U_avg of this run, of the grid).
type Profile = (f64, Vec<(f64, f64, f64)>);

/// The bottom wall's shear: (x/S, ∂u/∂y · S/U_avg).
pub(crate) type WallLine = Vec<(f64, f64)>;

impl BackwardFacingStep {
    fn settings(&self, level: Level) -> Settings {
        match level {
            Level::Quick => self.quick,
            Level::Paper => PAPER,
            // S/5: 5.3 particles across the inlet channel.
            Level::Coarse => Settings {
                spacing: Some(2.0 * QUICK_SPACING),
                ..self.quick
            },
        }
    }

    /// The case's scene at `level`'s resolution and run length.
    pub fn scene(&self, level: Level) -> Result<Scene, Box<dyn Error>> {
        let settings = self.settings(level);
        let mut scene = Scene::from_json(self.scene, self.name)?;
        if let Some(dx) = settings.spacing {
            scene = scene.with_particle_spacing(dx);
        }
        if let Some(end) = settings.end {
            scene.run.end_time = end;
        }
        Ok(scene)
    }

    /// U_avg = Re ν / (2 h1), the mean inlet velocity of Armaly's Re.
    fn mean_inlet_velocity(&self, parameters: &Parameters<2>) -> f64 {
        let nu = parameters.dynamic_viscosity / parameters.reference_density;
        self.reynolds.value() * nu / (2.0 * INLET)
    }

    /// The profiles at the stations, written to `profiles.csv`.
    fn profiles(&self, sim: &Simulation<2>, u_avg: f64, out: &Path) -> Result<Vec<Profile>, Box<dyn Error>> {
        let mut profiles = Vec::new();
        for station in STEP_STATIONS {
            let grid = step_profile(self.reynolds, station);
            let points: Vec<Vector<2>> = grid
                .iter()
                .map(|g| Vector::<2>::new(station * STEP, g.y_over_s * STEP))
                .collect();
            let u = streamwise_velocity(sim, &points)?;
            let rows: Vec<_> = grid
                .iter()
                .zip(u)
                .map(|(g, u)| (g.y_over_s, u / u_avg, g.u_over_u_avg))
                .collect();
            profiles.push((station, rows));
        }
        let table = profiles
            .iter()
            .flat_map(|(x, rows)| rows.iter().map(move |r| (*x, r.0, r.1, r.2)));
        write_csv(
            &out.join("profiles.csv"),
            &["x_over_S", "y_over_S", "u_over_Uavg_sph", "u_over_Uavg_grid"],
            table,
        )?;
        Ok(profiles)
    }

    fn checks(
        &self,
        lv: Settings,
        xr_samples: &[ReattachmentSample],
        profiles: &[Profile],
        history: &[HistoryRow],
    ) -> Vec<Check> {
        let grid = "OpenFOAM, mesh S/40 (reference-data)";
        let reference = step_reattachment(self.reynolds).xr_over_s;
        // NaN, and so a failed check, if any instant has no reattachment.
        let instants: Vec<f64> = xr_samples
            .iter()
            .map(|s| s.xr_over_s.unwrap_or(f64::NAN))
            .collect();
        let xr = instants.iter().sum::<f64>() / instants.len() as f64;
        let (least, largest) = instants
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let mut checks = vec![Check::new(
            "x_r/S / reference − 1 (bottom-wall shear sign change, mean over the last half)",
            xr / reference - 1.0,
            0.0,
            lv.reattachment,
            grid,
        )];
        for (station, rows) in profiles {
            let (u, exact): (Vec<f64>, Vec<f64>) = rows.iter().map(|r| (r.1, r.2)).unzip();
            let scale = exact.iter().copied().fold(0.0, f64::max);
            checks.push(Check::new(
                &format!("profile at x/S = {station:.2}: relative L2 / max u_ref"),
                relative_l2(&u, &exact, scale),
                0.0,
                lv.profile,
                grid,
            ));
        }
        let (first, last) = (history[0], history[history.len() - 1]);
        let mass = relative_change(last.fluid_mass, first.fluid_mass);
        checks.push(Check::new(
            "|M_fluid(end)/M_fluid(0) − 1|",
            mass,
            0.0,
            lv.mass,
            "mass bookkeeping",
        ));
        checks.push(Check::reported(
            "Re = U_avg·2h1/ν, U_avg = ∫u dy / h1 over the stations",
            self.reynolds.value() * measured_flux(profiles),
            self.reynolds.value(),
            "the case's definition",
        ));
        checks.push(Check::reported("x_r/S", xr, reference, grid));
        checks.push(Check::reported(
            "x_r/S, least instant of the last half",
            least,
            reference,
            grid,
        ));
        checks.push(Check::reported(
            "x_r/S, largest instant of the last half",
            largest,
            reference,
            grid,
        ));
        for &(metric, value, source) in self.quoted {
            let measured = if metric == "x_r/S" { xr } else { mass };
            checks.push(Check::reported(metric, measured, value, source));
        }
        checks
    }

    fn figures(
        &self,
        out: &Path,
        sim: &Simulation<2>,
        u_avg: f64,
        (profiles, wall, history): (&[Profile], &WallLine, &[HistoryRow]),
    ) -> Result<Vec<String>, Box<dyn Error>> {
        let mut figures = Vec::new();
        for (station, rows) in profiles {
            let file = format!("profile_x{station:.2}.png");
            line_chart(
                &out.join(&file),
                Axes {
                    title: &format!("{}: u(y) at x/S = {station:.2}", self.name),
                    x: "u / U_avg",
                    y: "y / S",
                    legend: SeriesLabelPosition::UpperLeft,
                },
                &[
                    Series::line("this solver", rows.iter().map(|r| (r.1, r.0)).collect()),
                    Series::points("OpenFOAM S/40", rows.iter().map(|r| (r.2, r.0)).collect()),
                ],
            )?;
            figures.push(file);
        }
        line_chart(
            &out.join("wall.png"),
            Axes {
                title: &format!("{}: shear rate on the bottom wall", self.name),
                x: "x / S",
                y: "∂u/∂y · S / U_avg",
                legend: SeriesLabelPosition::LowerRight,
            },
            &[Series::line("this solver", wall.clone())],
        )?;
        line_chart(
            &out.join("count.png"),
            Axes {
                title: &format!("{}: fluid particles", self.name),
                x: "t (s)",
                y: "N_fluid",
                legend: SeriesLabelPosition::LowerRight,
            },
            &[Series::line(
                "fluid particles",
                history.iter().map(|r| (r.t, r.fluid as f64)).collect(),
            )],
        )?;
        flow_snapshot(
            &out.join("snapshot.png"),
            &format!("{}: t = {:.0} (x/S, y/S)", self.name, sim.time()),
            sim.particles(),
            (STEP, u_avg),
            SNAPSHOT_TOP,
        )?;
        figures.extend(["wall.png", "count.png", "snapshot.png"].map(String::from));
        Ok(figures)
    }
}

/// The length of the top wall's recirculation at the end, in S (0 where
/// there is none), reported beside the grid's (which has none at Re = 100
/// and 389).
fn top_bubble_check(sim: &Simulation<2>, u_avg: f64, reynolds: StepReynolds) -> Check {
    let grid = step_reattachment(reynolds);
    let length = |bubble: Option<(f64, f64)>| bubble.map_or(0.0, |(start, end)| end - start);
    let reference = grid
        .upper_separation_start_over_s
        .zip(grid.upper_separation_end_over_s);
    Check::reported(
        "top wall's recirculation at the end: length / S (0: none)",
        length(recirculation_on(sim, u_avg, Side::Top)),
        length(reference),
        "OpenFOAM, mesh S/40 (reference-data)",
    )
}

/// The [`REATTACHMENT_SAMPLES`] instants of the recirculation, equally
/// spaced over the last half of a run to `end`, the end the last.
pub(crate) fn last_half(end: f64) -> Vec<f64> {
    (0..REATTACHMENT_SAMPLES)
        .map(|k| end * (0.5 + 0.5 * k as f64 / (REATTACHMENT_SAMPLES - 1) as f64))
        .collect()
}

/// A wall of the downstream channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Side {
    /// The bottom wall, y = 0.
    Bottom,
    /// The top wall, y = H = S + h1.
    Top,
}

impl Side {
    /// Distance from the wall of a point at height `y`.
    fn distance(self, y: f64) -> f64 {
        match self {
            Side::Bottom => y,
            Side::Top => STEP + INLET - y,
        }
    }
}

/// A wall's shear rate ∂u/∂n · S/U_avg (n into the fluid: negative where
/// the flow beside the wall is reversed) every Δx/2 from the step face to
/// [`WALL_LINE`] S ([`wall_shear_rate`] through the fluid particles of the
/// first two rows, within 2Δx of the wall, within Δx of the station along
/// x): (x/S, shear).
///
/// Decision: the shear itself, as the grid solution's x_r is defined,
/// not u sampled one Δx above the wall (this case's first measure).
/// Upstream of the reattachment the line u = 0 rises from the wall, so
/// u at a height Δx changes sign before τ_w does, by an amount that
/// shrinks with Δx; and a kernel sample at that height also averages
/// the forward flow above the thin reversed layer. Measured on the
/// snapshots of a Re = 389 run at Δx = 0.49 (every 50 from t = 300 to
/// 600): x_r/S 6.00 on average by u one Δx above the wall, 6.34 by this
/// fit (6.46 with three rows).
pub(crate) fn wall_shear_line(sim: &Simulation<2>, u_avg: f64, side: Side) -> WallLine {
    let dx = sim.parameters().particle_spacing;
    let p = sim.particles();
    let mut beside: Vec<(f64, f64, f64)> = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .map(|i| (p.position[i].x, side.distance(p.position[i].y), p.velocity[i].x))
        .filter(|&(x, d, _)| x > -dx && d > 0.0 && d < 2.0 * dx)
        .collect();
    beside.sort_by(|a, b| a.0.total_cmp(&b.0));
    let count = (WALL_LINE * STEP / (0.5 * dx)) as usize;
    (0..=count)
        .filter_map(|k| {
            let x = k as f64 * 0.5 * dx;
            let from = beside.partition_point(|s| s.0 <= x - dx);
            let to = beside.partition_point(|s| s.0 < x + dx);
            let shear = wall_shear_rate(beside[from..to].iter().map(|&(_, d, u)| (d, u)))?;
            Some((x / STEP, shear * STEP / u_avg))
        })
        .collect()
}

/// The longest recirculation on `side` of the flow in `sim`, (start, end)
/// in x/S ([`recirculation`] on its wall shear line): on the bottom wall
/// it ends at x_r/S.
pub(crate) fn recirculation_on(sim: &Simulation<2>, u_avg: f64, side: Side) -> Option<(f64, f64)> {
    let (xs, shear): (Vec<f64>, Vec<f64>) = wall_shear_line(sim, u_avg, side).into_iter().unzip();
    // Bridged over a quarter step height: a sample near zero inside the
    // bubble does not split it; the corner eddy ends by x/S ≈ 0.5.
    recirculation(&xs, &shear, 0.25)
}

/// x_r/S of the flow in `sim`: the end of the bottom wall's recirculation.
fn reattachment_length(sim: &Simulation<2>, u_avg: f64) -> Option<f64> {
    recirculation_on(sim, u_avg, Side::Bottom).map(|(_, end)| end)
}

/// The mean over the stations of ∫ u dy / (U_avg h1), trapezoidal over
/// each profile's samples: the flux the run carries in units of the case's.
fn measured_flux(profiles: &[Profile]) -> f64 {
    let flux = |rows: &[(f64, f64, f64)]| -> f64 {
        rows.windows(2)
            .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
            .sum::<f64>()
            * STEP
            / INLET
    };
    profiles.iter().map(|(_, rows)| flux(rows)).sum::<f64>() / profiles.len() as f64
}

impl Case for BackwardFacingStep {
    fn name(&self) -> &'static str {
        self.name
    }

    fn description(&self) -> &'static str {
        self.description
    }

    fn run(&self, level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        let lv = self.settings(level);
        let scene = self.scene(level)?;
        let u_avg = self.mean_inlet_velocity(&scene.parameters);
        let end = scene.run.end_time;
        let built = scene.build()?;
        let interval = end / HISTORY_SAMPLES as f64;
        let label = format!("{} Δx = {:.3}", self.name, scene.parameters.particle_spacing);
        let xr_times = last_half(end);
        // The run's history and its instants of x_r/S, kept in its checkpoints.
        let mut record: (Vec<HistoryRow>, Vec<ReattachmentSample>) =
            (vec![HistoryRow::of(&built.simulation)], Vec::new());
        let checkpoints = Checkpoints::of_case(out);
        let span = (end, label.as_str());
        let run = run_monitored(
            &scene,
            built,
            span,
            Some(&checkpoints),
            &mut record,
            |sim, record| {
                let (history, xr_samples) = record;
                if sim.time() >= history.len() as f64 * interval * (1.0 - 1e-12) {
                    history.push(HistoryRow::of(sim));
                }
                if xr_times
                    .get(xr_samples.len())
                    .is_some_and(|&t| sim.time() >= t * (1.0 - 1e-12))
                {
                    xr_samples.push(ReattachmentSample {
                        t: sim.time(),
                        xr_over_s: reattachment_length(sim, u_avg),
                    });
                }
                Ok(())
            },
        )?;
        let (history, xr_samples) = record;
        if let Some(stopped) = run.coarse_stop(level, out)? {
            return Ok(stopped);
        }
        let run = run.completed()?;
        std::fs::create_dir_all(out)?;
        write_csv(&out.join("history.csv"), &[], &history)?;
        write_csv(&out.join("reattachment.csv"), &[], &xr_samples)?;
        let profiles = self.profiles(&run.sim, u_avg, out)?;
        let wall = wall_shear_line(&run.sim, u_avg, Side::Bottom);
        write_csv(&out.join("wall.csv"), &["x_over_S", "shear_S_over_Uavg"], &wall)?;
        let mut figures = self.figures(out, &run.sim, u_avg, (&profiles, &wall, &history))?;
        figures.push(run.health.write(out)?);
        let mut checks = self.checks(lv, &xr_samples, &profiles, &history);
        checks.push(top_bubble_check(&run.sim, u_avg, self.reynolds));
        Ok(Outcome {
            checks: graded(level, checks, &run),
            cost: run.cost,
            figures,
        })
    }

    fn smoke(&self, level: Level) -> Result<(), Box<dyn Error>> {
        smoke_steps(self.scene(level)?.build()?.simulation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid solution's own profiles carry its inflow's flux.
    #[test]
    fn the_grid_profiles_carry_the_cases_flux() {
        for reynolds in [StepReynolds::Re100, StepReynolds::Re389] {
            let profiles: Vec<Profile> = STEP_STATIONS
                .iter()
                .map(|&station| {
                    let rows = step_profile(reynolds, station)
                        .iter()
                        .map(|g| (g.y_over_s, g.u_over_u_avg, g.u_over_u_avg))
                        .collect();
                    (station, rows)
                })
                .collect();
            let flux = measured_flux(&profiles);
            assert!((flux - 1.0).abs() < 0.01, "{reynolds:?}: {flux}");
            let doubled: Vec<Profile> = profiles
                .iter()
                .map(|(x, rows)| (*x, rows.iter().map(|r| (r.0, 2.0 * r.1, r.2)).collect()))
                .collect();
            assert!((measured_flux(&doubled) - 2.0 * flux).abs() < 1e-12);
        }
    }

    /// Each level runs its own resolution and end: Re = 389's paper level
    /// the scene's t = 1800, its quick and coarse levels t = 600 (the
    /// snapshot's), Re = 100 the scene's t = 3000 at every level.
    #[test]
    fn each_level_runs_its_resolution_to_its_end() {
        let ends = |case: &BackwardFacingStep| {
            [Level::Quick, Level::Coarse, Level::Paper].map(|level| {
                let scene = case.scene(level).unwrap();
                (scene.parameters.particle_spacing, scene.run.end_time)
            })
        };
        let (h1_32, h1_25) = (INLET / 32.0, INLET / 25.0);
        let re389 = ends(&RE389);
        assert_eq!(re389.map(|(_, end)| end), [600.0, 600.0, 1800.0]);
        assert_eq!(re389[0].0, QUICK_SPACING);
        assert_eq!(re389[1].0, 2.0 * QUICK_SPACING);
        assert!((re389[2].0 - h1_32).abs() < 1e-12, "{}", re389[2].0);
        let re100 = ends(&RE100);
        assert_eq!(re100.map(|(_, end)| end), [3000.0; 3]);
        assert!((re100[2].0 - h1_25).abs() < 1e-12, "{}", re100[2].0);
    }
}
