//! The validation and verification cases.

pub mod taylor_green;
