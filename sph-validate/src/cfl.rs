//! The largest stable Courant number of each integrator, by bisection.
//!
//! A run of the Taylor–Green vortex (Re = 100, 50² particles, to t U/L = 1)
//! counts as unstable when it produces a non-finite value, when its density
//! leaves the weakly compressible range (max |ρ − ρ0|/ρ0 > 5 %, five times
//! the 1 % the method is built for), or when it gains kinetic energy over the
//! exact decay by more than 10 % (a viscous flow cannot gain energy; a stable
//! scheme at this resolution stays below it).

use crate::cases::taylor_green::{kinetic_energy, TaylorGreen};
use sph_core::params::IntegratorChoice;

/// Whether the vortex runs stably at `cfl` with `integrator`.
pub fn is_stable(integrator: IntegratorChoice, cfl: f64, side: usize) -> bool {
    let case = TaylorGreen::new(side);
    let mut parameters = case.parameters();
    parameters.integrator = integrator;
    parameters.cfl = Some(cfl);
    let rho0 = parameters.reference_density;
    let mut sim = case.simulation(parameters);
    let e0 = kinetic_energy(sim.particles());
    while sim.time() < case.side / case.velocity {
        if sim.step().is_err() {
            return false;
        }
        let p = sim.particles();
        let density_ok = p.density.iter().all(|r| ((r - rho0) / rho0).abs() <= 0.05);
        let energy_ok = kinetic_energy(p) / e0 <= 1.1 * case.energy_ratio(sim.time());
        if !(density_ok && energy_ok) {
            return false;
        }
    }
    true
}

/// Bisects between a stable `low` and an unstable `high` Courant number for
/// `iterations` halvings, with `is_stable` deciding each; returns the
/// bracket (stable, unstable), the unstable end infinite when `high` is
/// stable, or an error when `low` is not.
pub fn bisect(
    mut low: f64,
    mut high: f64,
    iterations: usize,
    mut is_stable: impl FnMut(f64) -> bool,
) -> Result<(f64, f64), String> {
    if !is_stable(low) {
        return Err(format!("the lower bound, CFL {low}, is not stable"));
    }
    if is_stable(high) {
        return Ok((high, f64::INFINITY));
    }
    for _ in 0..iterations {
        let mid = 0.5 * (low + high);
        if is_stable(mid) {
            low = mid;
        } else {
            high = mid;
        }
    }
    Ok((low, high))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_brackets_the_threshold() {
        let (stable, unstable) = bisect(0.5, 3.0, 8, |cfl| cfl < 1.7).unwrap();
        assert!(stable < 1.7 && unstable >= 1.7, "{stable} {unstable}");
        assert!(unstable - stable <= 2.5 / 256.0 + 1e-12);
        assert_eq!(bisect(0.5, 3.0, 8, |_| true).unwrap(), (3.0, f64::INFINITY));
        assert!(bisect(0.5, 3.0, 8, |_| false).is_err());
    }
}
