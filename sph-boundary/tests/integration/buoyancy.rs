//! The pressure force on a disc submerged in a tank of water at rest equals
//! its buoyancy ρ g π r² (the force on a body of Marrone et al. 2013, with
//! the generalized wall condition's hydrostatic pressure on the body).
//!
//! The tank is 40 particles deep, c0 = 10√(gH), filled to the brim (its
//! walls end at the water surface: wall particles above the water take
//! negative extrapolated pressures that stir the surface). The force is
//! averaged over the second half of the run, after the start-up waves.
//! Measured: −0.25 % (−0.72 % before the walls kept their particle volumes).

use crate::common;

use common::tank::{settled_tank, Settings, DEPTH, G, RHO};

#[test]
fn pressure_force_on_a_submerged_disc_equals_its_buoyancy() {
    let radius = 0.1 * DEPTH;
    let settings = Settings {
        across: 40,
        sound_speed: 10.0,
        end: 10.0,
        shifting: true,
        disc: Some(radius),
        wall_above_surface: 0.0,
    };
    let (sim, history) = settled_tank(&settings);
    let samples = history.expect("the disc records its force");
    let samples = samples.lock().unwrap();
    let late: Vec<_> = samples.iter().filter(|s| s.time > 0.5 * sim.time()).collect();
    let lift = late.iter().map(|s| s.pressure.y).sum::<f64>() / late.len() as f64;
    let buoyancy = RHO * G * std::f64::consts::PI * radius * radius;
    println!(
        "submerged disc: pressure force {lift:.3} N/m, buoyancy {buoyancy:.3} N/m ({:+.2} %)",
        100.0 * (lift / buoyancy - 1.0)
    );
    assert!(
        (lift / buoyancy - 1.0).abs() < 0.02,
        "force {lift} vs buoyancy {buoyancy}"
    );
}
