//! # fvpm — Finite Volume Particle Method for repeated-impact erosion
//!
//! (crate documentation is completed with the solver; see README.md)
#![warn(missing_docs)]

pub mod case;
pub mod cli;
pub mod contact;
pub mod correlations;
pub mod diagnostics;
pub mod error;
pub mod geometry;
pub mod io;
pub mod material;
pub mod math;
pub mod neighbours;
pub mod par;
pub mod particles;
pub mod run;
pub mod solver;

/// Floating-point type of the whole crate.
pub type Real = f64;
