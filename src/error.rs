//! Typed errors of the library; the CLI maps them to exit codes (2 input, 1 failed run).

use thiserror::Error;

/// Invalid user input, located by file and key path. Displayed as the one-line
/// `file: key: reason` message of the contract (exit code 2).
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{file}: {key}: {reason}")]
pub struct InputError {
    /// The file (case, material, sweep or checkpoint) the problem is in.
    pub file: String,
    /// Dotted key path (`erodent.velocity`), or a location such as `line 3, column 7`.
    pub key: String,
    /// Why it is rejected, with the offending value where there is one.
    pub reason: String,
}

impl InputError {
    /// Builds an error from its three parts. The key and reason are folded onto one line
    /// (whitespace runs, newlines included, become one space): the contract is one stderr line.
    pub fn new(file: impl Into<String>, key: impl Into<String>, reason: impl Into<String>) -> Self {
        let fold =
            |s: String| if s.contains(['\n', '\r']) { s.split_whitespace().collect::<Vec<_>>().join(" ") } else { s };
        InputError { file: file.into(), key: fold(key.into()), reason: fold(reason.into()) }
    }
}

/// Any error the top level can return.
#[derive(Debug, Error)]
pub enum FvpmError {
    /// Bad input (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// A run that started and failed (exit code 1).
    #[error("run failed: {0}")]
    Run(String),
    /// I/O outside of input validation (exit code 1).
    #[error("{path}: {reason}")]
    Io {
        /// File or folder.
        path: String,
        /// What went wrong.
        reason: String,
    },
}

impl FvpmError {
    /// Process exit code of the contract: 2 for invalid input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            FvpmError::Input(_) => 2,
            _ => 1,
        }
    }
}
