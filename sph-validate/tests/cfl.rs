//! The default Courant numbers are stable, with the margin the stability
//! search found (`sph-validate cfl`: leapfrog stable at 1.44, unstable at
//! 1.59; RK4 stable at 3). A change that shrinks the stable range below the
//! defaults, or the leapfrog limit found, fails here.

use sph_core::params::IntegratorChoice;
use sph_validate::cfl::is_stable;

#[test]
fn leapfrog_is_stable_at_its_default_cfl_and_unstable_beyond_the_limit_found() {
    let lf = IntegratorChoice::Leapfrog;
    assert!(is_stable(lf, lf.default_cfl(), 50));
    assert!(is_stable(lf, 1.4, 50), "the limit found was 1.44");
    assert!(!is_stable(lf, 1.8, 50), "the limit found was 1.59");
}

#[test]
fn rk4_is_stable_at_its_default_cfl_and_at_twice_it() {
    let rk = IntegratorChoice::RungeKutta4;
    assert!(is_stable(rk, rk.default_cfl(), 50));
    assert!(is_stable(rk, 3.0, 50));
}
