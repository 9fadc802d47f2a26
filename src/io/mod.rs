//! Files of a run (contracts.md, "Files of a run"): `summary.json` and `impacts.csv`
//! ([`summary`]), `failures.csv` ([`failures`]), `fields.vtkhdf` ([`vtkhdf`]), `checkpoint.h5`
//! ([`checkpoint`]), all written through [`atomic`] where a file is replaced as a whole.
//!
//! Every error of this module names the file it concerns and displays as `path: reason`.

pub mod atomic;
pub mod checkpoint;
pub mod failures;
pub mod summary;
pub mod vtkhdf;
pub mod xdmf;

use std::path::Path;

/// An I/O failure on one file or folder; displays as `path: reason`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct IoError {
    /// The file or folder concerned, as given by the caller.
    pub path: String,
    /// What went wrong.
    pub reason: String,
}

impl IoError {
    /// Builds an error for `path` with a reason.
    pub fn new(path: &Path, reason: impl std::fmt::Display) -> Self {
        IoError { path: path.display().to_string(), reason: reason.to_string() }
    }
}

impl From<IoError> for crate::error::FvpmError {
    fn from(e: IoError) -> Self {
        crate::error::FvpmError::Io { path: e.path, reason: e.reason }
    }
}
