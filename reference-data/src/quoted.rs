//! Values quoted in the literature without a data file: reported beside the
//! gated grid comparisons, never gated on (the shared reference README's
//! tables).

/// The paper's MSEP (Eq. 13) at x = H of the open channel at Re = 10,
/// Δx = H/31.25 (about 0.1 %).
pub const PAPER_OPEN_CHANNEL_MSEP_RE10: f64 = 0.001;

/// The paper's MSEP at x = H of the open channel at Re = 100 (about 0.12 %).
pub const PAPER_OPEN_CHANNEL_MSEP_RE100: f64 = 0.0012;

/// The paper's mean C_D of the confined cylinder at Re = 200.
pub const PAPER_CYLINDER_DRAG: f64 = 1.46;

/// The paper's C_L amplitude of the confined cylinder at Re = 200 (±0.73).
pub const PAPER_CYLINDER_LIFT_AMPLITUDE: f64 = 0.73;

/// The paper's reattachment length x_r/S of the step at Re = 389.
pub const PAPER_STEP_REATTACHMENT_RE389: f64 = 7.84;

/// Armaly et al. (1983)'s measured x_r/S at Re = 389, as the paper quotes it.
pub const ARMALY_STEP_REATTACHMENT_RE389: f64 = 7.94;

/// The paper's mass error of the step at Re = 389 (44 550 → 43 599 particles).
pub const PAPER_STEP_MASS_ERROR_RE389: f64 = 0.0213;

/// The paper's mass error of the step at Re = 100 (26 160 → 26 281 particles).
pub const PAPER_STEP_MASS_ERROR_RE100: f64 = 0.0046;
