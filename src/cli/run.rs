//! `fvpm run`: placeholder until the solver is merged (this file is replaced at merge).
#![deny(clippy::unwrap_used, clippy::expect_used)]

use crate::error::FvpmError;

/// Runs `fvpm run`: loads and validates the case (exit 2 on bad input), then reports that the
/// solver is not merged yet (exit 1).
pub fn run_command(args: &super::RunArgs) -> Result<(), FvpmError> {
    let _setup = args.setup()?;
    Err(FvpmError::Run("the solver is not merged yet".into()))
}
