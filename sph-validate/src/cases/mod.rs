//! The validation and verification cases.

pub mod cylinder;
pub mod open_channel;
pub mod taylor_green;
