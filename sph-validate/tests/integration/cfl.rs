//! The default Courant numbers are stable, with the margin the stability
//! search found (`sph-validate cfl`: leapfrog stable at 1.52, unstable at
//! 1.59; RK4 stable at 2.69, unstable at 2.75). A change that shrinks the
//! stable range below the defaults, or moves the limits found, fails here.

use sph_core::params::IntegratorChoice;
use sph_validate::cfl::is_stable;

#[test]
fn leapfrog_is_stable_at_its_default_cfl_and_unstable_beyond_the_limit_found() {
    let lf = IntegratorChoice::Leapfrog;
    assert!(is_stable(lf, lf.default_cfl(), 50));
    assert!(is_stable(lf, 1.45, 50), "the limit found was 1.52");
    assert!(!is_stable(lf, 1.8, 50), "the limit found was 1.59");
}

#[test]
fn rk4_is_stable_at_its_default_cfl_and_unstable_beyond_the_limit_found() {
    let rk = IntegratorChoice::RungeKutta4;
    assert!(is_stable(rk, rk.default_cfl(), 50));
    assert!(is_stable(rk, 2.6, 50), "the limit found was 2.69");
    assert!(!is_stable(rk, 3.0, 50), "the limit found was 2.75");
}
