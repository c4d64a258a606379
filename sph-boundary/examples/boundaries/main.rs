//! The scenes of the wall and open-boundary tests, run past their checks
//! with their numbers printed as they go: one binary, so that the solver's
//! generic code is compiled once for the three (docs/PERFORMANCE.md,
//! "Compile time").
//!
//!     cargo run --release -p sph-boundary --example boundaries -- SCENE [ARGUMENTS]
//!
//! SCENE: `hydrostatic-tank`, `open-poiseuille` or `open-channel-flow`;
//! each module's doc gives its arguments.

#[path = "../../tests/integration/common/mod.rs"]
mod common;
mod hydrostatic_tank;
mod open_channel_flow;
mod open_poiseuille;

/// What runs a scene, given the arguments after its name.
type Runner = fn(&[String]);

/// The scenes by name, each with what runs it.
const SCENES: [(&str, Runner); 3] = [
    ("hydrostatic-tank", hydrostatic_tank::run),
    ("open-poiseuille", open_poiseuille::run),
    ("open-channel-flow", open_channel_flow::run),
];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = args.first().map(String::as_str);
    match SCENES.iter().find(|(name, _)| Some(*name) == scene) {
        Some((_, run)) => run(&args[1..]),
        None => {
            let names: Vec<&str> = SCENES.iter().map(|(name, _)| *name).collect();
            eprintln!(
                "the scene to run, {}: got {}",
                names.join(", "),
                scene.map_or("none".to_string(), |s| format!("\"{s}\""))
            );
            std::process::exit(2);
        }
    }
}
