//! run (in progress)

pub mod steady;
