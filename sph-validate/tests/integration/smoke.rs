//! Every case, registered, candidate or hard, builds its set-up and takes a few
//! steps, so that a broken case is caught by `cargo test` without the gate.

use sph_validate::registry::{all_cases, candidate_cases, stability_cases, Level};

#[test]
fn every_case_builds_and_steps() {
    for case in all_cases().into_iter().chain(candidate_cases()) {
        case.smoke(Level::Quick)
            .unwrap_or_else(|e| panic!("{}: {e}", case.name()));
    }
    // Among them every paper case at the coarse level.
    for case in stability_cases() {
        case.smoke(Level::Paper)
            .unwrap_or_else(|e| panic!("{}: {e}", case.name()));
    }
}

#[test]
fn case_names_are_unique_and_usable_as_folders() {
    let mut names: Vec<_> = all_cases()
        .into_iter()
        .chain(candidate_cases())
        .chain(stability_cases())
        .map(|c| c.name())
        .collect();
    assert!(names
        .iter()
        .all(|n| n.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')));
    names.sort_unstable();
    let count = names.len();
    names.dedup();
    assert_eq!(names.len(), count, "case names are unique");
}
