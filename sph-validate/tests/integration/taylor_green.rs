//! The Taylor–Green vortex at Re = 100 against its exact decay.
//!
//! Analytic solution on the periodic box [0, L)², k = 2π/L, ν = U L/Re:
//!   u = −U cos(kx) sin(ky) e^{−2νk²t},  v = U sin(kx) cos(ky) e^{−2νk²t},
//!   p = −(ρ0 U²/4)(cos 2kx + cos 2ky) e^{−4νk²t},
//! so the kinetic energy is E(t) = E(0) exp(−16π²νt/L²), i.e. E(L/U)/E(0) =
//! exp(−16π²/Re) ≈ 0.206 at Re = 100.
//!
//! The measured error is max over every step up to t U/L = 1 of
//! |E_SPH(t)/E_SPH(0) / (E(t)/E(0)) − 1|, with the default numerics
//! (Wendland C2, h = 2Δx, leapfrog at its default CFL, δ = 0.1, shifting).

use sph_validate::cases::taylor_green::{energy_decay_error, TaylorGreen};

#[test]
fn taylor_green_vortex_energy_decay_is_within_3_percent_at_100_squared_and_converges() {
    let fine = TaylorGreen::new(100);
    let coarse = TaylorGreen::new(50);
    let fine_error = energy_decay_error(&fine, fine.parameters(), 1.0);
    let coarse_error = energy_decay_error(&coarse, coarse.parameters(), 1.0);
    println!(
        "energy error: 50² {:.2} %, 100² {:.2} %",
        100.0 * coarse_error,
        100.0 * fine_error
    );
    assert!(
        fine_error < 0.03,
        "100²: energy error {:.2} % ≥ 3 %",
        100.0 * fine_error
    );
    assert!(
        fine_error < coarse_error,
        "error must fall with resolution: 50² {coarse_error:.4}, 100² {fine_error:.4}"
    );
}
