//! # reference-data
//!
//! Reference curves for the validation cases, copied with their provenance
//! headers from the project's shared reference set, behind typed accessors.
