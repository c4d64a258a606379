//! # reference-data
//!
//! Reference curves for the validation cases, copied byte for byte with their
//! provenance headers from the project's shared reference set into `data/`,
//! and read here behind typed accessors. The files are compiled in, so a case
//! never depends on where it runs. The table of files, sources and caveats is
//! in this crate's README.
//!
//! Values quoted in papers without a data file (the paper's own results,
//! Armaly's experiment as the paper quotes it) are constants in [`quoted`].

use std::error::Error;

pub mod quoted;

/// An OpenFOAM grid file or a literature file, as compiled in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReferenceFile {
    /// Path under `data/`, e.g. `openfoam/bfs_Re389_profiles.csv`.
    pub path: &'static str,
    /// The whole file, provenance header included.
    pub text: &'static str,
}

macro_rules! reference_file {
    ($path:literal) => {
        ReferenceFile {
            path: $path,
            text: include_str!(concat!("../data/", $path)),
        }
    };
}

/// Every stored file, in the order of the README's table.
pub const FILES: [ReferenceFile; 9] = [
    reference_file!("openfoam/bfs_Re100_profiles.csv"),
    reference_file!("openfoam/bfs_Re389_profiles.csv"),
    reference_file!("openfoam/bfs_reattachment_summary.csv"),
    reference_file!("openfoam/bfs_Re389_mesh_convergence.csv"),
    reference_file!("openfoam/cylinder_Re200_history_M1.csv"),
    reference_file!("openfoam/cylinder_Re200_history_M2.csv"),
    reference_file!("openfoam/cylinder_Re200_summary.csv"),
    reference_file!("literature/lethe_bfs_reattachment_benchmark-data.txt"),
    reference_file!("literature/trixiparticles_vortex_street_2d_Re200_resulting_force.csv"),
];

fn file(path: &str) -> &'static str {
    FILES
        .iter()
        .find(|f| f.path == path)
        .map(|f| f.text)
        .unwrap_or_else(|| panic!("{path} is not one of the stored reference files"))
}

/// The stored files are fixed at compile time and checked by the tests, so a
/// parse failure is a broken build, not a user error.
fn parse<T: serde::de::DeserializeOwned>(path: &str) -> Vec<T> {
    try_parse(path).unwrap_or_else(|e| panic!("reference file {path}: {e}"))
}

fn try_parse<T: serde::de::DeserializeOwned>(path: &str) -> Result<Vec<T>, Box<dyn Error>> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(file(path).as_bytes());
    Ok(reader.deserialize().collect::<Result<_, _>>()?)
}

/// The Reynolds numbers of the backward-facing step grid solutions,
/// Re = U_avg·2h/ν (Armaly's definition).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepReynolds {
    /// Re = 100 (the paper's body-force driven case, §4.3.2).
    Re100,
    /// Re = 389 (the paper's case prescribed at the start, §4.3.1).
    Re389,
}

impl StepReynolds {
    /// The Reynolds number.
    pub fn value(self) -> f64 {
        match self {
            Self::Re100 => 100.0,
            Self::Re389 => 389.0,
        }
    }
}

/// One point of a step velocity profile (OpenFOAM, mesh S/40). x from the
/// step face, y from the bottom wall of the downstream channel.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct StepProfilePoint {
    /// x/S.
    #[serde(rename = "x_over_S")]
    pub x_over_s: f64,
    /// y/S.
    #[serde(rename = "y_over_S")]
    pub y_over_s: f64,
    /// u/U_avg, U_avg the mean inlet velocity.
    #[serde(rename = "u_over_Uavg")]
    pub u_over_u_avg: f64,
    /// u/U_max of the inlet parabola (1.5 U_avg).
    #[serde(rename = "u_over_Umax_inlet")]
    pub u_over_u_max_inlet: f64,
    /// v/U_avg.
    #[serde(rename = "v_over_Uavg")]
    pub v_over_u_avg: f64,
}

/// The stations x/S of the step profiles: 2.55, 3.57, 4.80, 7.14.
pub const STEP_STATIONS: [f64; 4] = [2.55, 3.57, 4.80, 7.14];

/// The grid solution's profile u(y) at station `x_over_s` (one of
/// [`STEP_STATIONS`]), from the bottom wall to the top wall.
///
/// # Panics
/// If `x_over_s` is not a stored station.
pub fn step_profile(re: StepReynolds, x_over_s: f64) -> Vec<StepProfilePoint> {
    let path = match re {
        StepReynolds::Re100 => "openfoam/bfs_Re100_profiles.csv",
        StepReynolds::Re389 => "openfoam/bfs_Re389_profiles.csv",
    };
    let points: Vec<StepProfilePoint> = parse::<StepProfilePoint>(path)
        .into_iter()
        .filter(|p| (p.x_over_s - x_over_s).abs() < 1e-9)
        .collect();
    assert!(
        !points.is_empty(),
        "no profile at x/S = {x_over_s} in {path}; stations: {STEP_STATIONS:?}"
    );
    points
}

/// Reattachment and separation points of a step grid solution.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct StepReattachment {
    /// Reynolds number.
    #[serde(rename = "Re")]
    pub reynolds: f64,
    /// Cells per step height S.
    #[serde(rename = "n_per_S")]
    pub cells_per_step: u32,
    /// Primary reattachment length x_r/S (last − to + sign change of the
    /// bottom-wall shear).
    #[serde(rename = "xr_over_S")]
    pub xr_over_s: f64,
    /// End of the corner eddy at the step foot (not mesh-converged).
    #[serde(rename = "corner_eddy_end_over_S")]
    pub corner_eddy_end_over_s: Option<f64>,
    /// Start of the recirculation on the top wall, if any.
    #[serde(rename = "upper_sep_start_over_S")]
    pub upper_separation_start_over_s: Option<f64>,
    /// End of the recirculation on the top wall, if any.
    #[serde(rename = "upper_sep_end_over_S")]
    pub upper_separation_end_over_s: Option<f64>,
}

/// The grid solution's reattachment at `re` (mesh S/40).
pub fn step_reattachment(re: StepReynolds) -> StepReattachment {
    parse::<StepReattachment>("openfoam/bfs_reattachment_summary.csv")
        .into_iter()
        .find(|r| r.reynolds == re.value())
        .expect("both Reynolds numbers are stored")
}

/// x_r/S at Re = 389 on each mesh of the convergence study (S/20, S/40).
pub fn step_mesh_convergence() -> Vec<StepReattachment> {
    parse("openfoam/bfs_Re389_mesh_convergence.csv")
}

/// The meshes of the cylinder grid solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CylinderMesh {
    /// 15 320 cells, 128 around the cylinder.
    M1,
    /// 34 344 cells, 192 around the cylinder: the one to compare with.
    M2,
}

impl CylinderMesh {
    fn name(self) -> &'static str {
        match self {
            Self::M1 => "M1",
            Self::M2 => "M2",
        }
    }
}

/// One sample of the cylinder's force history, t* = tU/D.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct ForceCoefficients {
    /// t U/D.
    #[serde(rename = "t_star")]
    pub t_star: f64,
    /// C_D = 2F_x/(ρU²D).
    #[serde(rename = "C_D")]
    pub drag: f64,
    /// C_L = 2F_y/(ρU²D).
    #[serde(rename = "C_L")]
    pub lift: f64,
}

/// C_D(t), C_L(t) of the confined cylinder at Re = 200 on `mesh`. Its
/// shedding onset was triggered by a spin pulse: compare the periodic state.
pub fn cylinder_history(mesh: CylinderMesh) -> Vec<ForceCoefficients> {
    parse(&format!("openfoam/cylinder_Re200_history_{}.csv", mesh.name()))
}

/// Periodic-state statistics of the confined cylinder over the last 20 lift
/// periods of the grid run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct CylinderStatistics {
    /// Mean C_D.
    #[serde(rename = "CD_mean")]
    pub drag_mean: f64,
    /// (max C_L − min C_L)/2.
    #[serde(rename = "CL_amplitude")]
    pub lift_amplitude: f64,
    /// Strouhal number f D/U from the lift zero crossings.
    #[serde(rename = "St")]
    pub strouhal: f64,
    /// (max C_D − min C_D)/2.
    #[serde(rename = "CD_amplitude")]
    pub drag_amplitude: f64,
    /// Pressure part of the mean C_D.
    #[serde(rename = "CD_pressure_mean")]
    pub drag_pressure_mean: f64,
    /// Viscous part of the mean C_D.
    #[serde(rename = "CD_viscous_mean")]
    pub drag_viscous_mean: f64,
    /// t U/D where the statistics' window of 20 periods starts.
    #[serde(rename = "window_start")]
    pub window_start: f64,
    /// t U/D where it ends.
    #[serde(rename = "window_end")]
    pub window_end: f64,
}

/// The grid solution's statistics on `mesh`.
pub fn cylinder_statistics(mesh: CylinderMesh) -> CylinderStatistics {
    #[derive(serde::Deserialize)]
    struct Row {
        mesh: String,
        #[serde(flatten)]
        statistics: CylinderStatistics,
    }
    parse::<Row>("openfoam/cylinder_Re200_summary.csv")
        .into_iter()
        .find(|r| r.mesh == mesh.name())
        .map(|r| r.statistics)
        .expect("both meshes are stored")
}

/// A block of the digitised reattachment table (Lethe benchmark data).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReattachmentSource {
    /// Erturk (2008), 2-D Navier–Stokes, expansion ratio 2.
    Erturk2008,
    /// Velivelli & Bryden (2015), two points.
    VelivelliBryden2015,
    /// Armaly et al. (1983), experiment, digitised (8 % above the value the
    /// paper quotes at Re = 389: trend only).
    Armaly1983,
}

/// (Re, x_r/S) of one block of the digitised table, for the trend of x_r/S
/// against Re; not for gating (see the README's caveats).
pub fn reattachment_table(source: ReattachmentSource) -> Vec<(f64, f64)> {
    let marker = match source {
        ReattachmentSource::Erturk2008 => "ERTURK",
        ReattachmentSource::VelivelliBryden2015 => "VELIVELLI",
        ReattachmentSource::Armaly1983 => "ARMALY",
    };
    let text = file("literature/lethe_bfs_reattachment_benchmark-data.txt");
    text.lines()
        .skip_while(|l| !l.contains(marker))
        .skip(1)
        .take_while(|l| !l.starts_with('#'))
        .map(|l| {
            let mut values = l.split_whitespace().map(|v| v.parse::<f64>().expect("a number"));
            (values.next().expect("Re"), values.next().expect("x_r/S"))
        })
        .collect()
}

/// One sample of the TrixiParticles.jl cylinder run (a peer SPH result at
/// D/Δx = 20, pressure-only forces, in an unconfined 25D × 20D domain).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct PeerForceSample {
    /// Time (s), with D = 0.1 m and U = 1 m/s (t* = 10 t).
    pub time: f64,
    /// C_L.
    #[serde(rename = "f_l_fluid_1")]
    pub lift: f64,
    /// C_D.
    #[serde(rename = "f_d_fluid_1")]
    pub drag: f64,
}

/// The peer SPH force history, for comparison in figures only.
pub fn peer_cylinder_history() -> Vec<PeerForceSample> {
    parse("literature/trixiparticles_vortex_street_2d_Re200_resulting_force.csv")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_keeps_its_provenance_header() {
        for f in FILES {
            assert!(
                f.text.starts_with('#') || f.path.contains("trixiparticles"),
                "{}",
                f.path
            );
            assert!(f.text.len() > 300, "{} looks truncated", f.path);
        }
    }

    #[test]
    fn step_profiles_run_wall_to_wall_with_no_slip() {
        for re in [StepReynolds::Re100, StepReynolds::Re389] {
            for x in STEP_STATIONS {
                let p = step_profile(re, x);
                assert_eq!(p.len(), 84, "Re {} x/S {x}", re.value());
                assert_eq!(p[0].y_over_s, 0.0);
                assert!((p.last().unwrap().y_over_s - 10.1 / 4.9).abs() < 1e-5);
                assert_eq!(p[0].u_over_u_avg, 0.0);
                assert!(p.windows(2).all(|w| w[1].y_over_s > w[0].y_over_s));
                let ratio = p[40].u_over_u_avg / p[40].u_over_u_max_inlet;
                assert!((ratio - 1.5).abs() < 1e-3, "U_max = 1.5 U_avg, got {ratio}");
            }
        }
    }

    #[test]
    fn step_reattachment_lengths_are_the_documented_ones() {
        assert_eq!(step_reattachment(StepReynolds::Re389).xr_over_s, 8.00001);
        assert_eq!(step_reattachment(StepReynolds::Re100).xr_over_s, 2.85382);
        assert_eq!(
            step_reattachment(StepReynolds::Re100).upper_separation_start_over_s,
            None
        );
        let meshes = step_mesh_convergence();
        assert_eq!(
            meshes.iter().map(|m| m.cells_per_step).collect::<Vec<_>>(),
            [20, 40]
        );
    }

    #[test]
    fn cylinder_statistics_and_histories_agree_in_kind() {
        let m2 = cylinder_statistics(CylinderMesh::M2);
        assert_eq!(
            (m2.drag_mean, m2.lift_amplitude, m2.strouhal),
            (1.49285, 0.79321, 0.20905)
        );
        assert!((m2.drag_pressure_mean + m2.drag_viscous_mean - m2.drag_mean).abs() < 1e-3);
        for mesh in [CylinderMesh::M1, CylinderMesh::M2] {
            let h = cylinder_history(mesh);
            assert!((h.last().unwrap().t_star - 130.0).abs() < 1e-6);
            let late: Vec<_> = h.iter().filter(|s| s.t_star > 100.0).collect();
            let max = late.iter().map(|s| s.lift).fold(f64::MIN, f64::max);
            let expected = cylinder_statistics(mesh).lift_amplitude;
            assert!(
                (max - expected).abs() < 0.02,
                "{mesh:?}: max C_L {max}, amplitude {expected}"
            );
        }
    }

    #[test]
    fn reattachment_table_has_its_three_blocks() {
        let erturk = reattachment_table(ReattachmentSource::Erturk2008);
        assert_eq!(erturk.len(), 10);
        assert_eq!(erturk[0], (100.0, 2.922));
        assert_eq!(
            reattachment_table(ReattachmentSource::VelivelliBryden2015).len(),
            2
        );
        let armaly = reattachment_table(ReattachmentSource::Armaly1983);
        assert_eq!(armaly.len(), 10);
        assert_eq!(armaly[3], (389.6823, 8.6118));
    }

    #[test]
    fn peer_history_covers_twenty_seconds() {
        let h = peer_cylinder_history();
        assert_eq!(h.first().unwrap().time, 0.0);
        assert!((h.last().unwrap().time - 20.0).abs() < 1e-9);
    }

    /// The copies are byte-identical to the shared reference set where it
    /// stands beside the repository (as in CI); a checkout without it has
    /// nothing to compare with and says so.
    #[test]
    fn copies_match_the_shared_reference_set() {
        let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference-data");
        if !shared.exists() {
            eprintln!(
                "no {} beside the repository: nothing to compare",
                shared.display()
            );
            return;
        }
        for f in FILES {
            let original = std::fs::read_to_string(shared.join(f.path)).expect(f.path);
            assert_eq!(original, f.text, "{} differs from the shared copy", f.path);
        }
    }
}
