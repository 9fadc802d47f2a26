//! `fvpm sweep SWEEP.toml`: reads and validates the sweep; the runner is merged with the solver.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::SweepArgs;
use crate::case::sweep::load_sweep;
use crate::error::FvpmError;

/// Runs `fvpm sweep`: the sweep file and every expanded case are validated first (exit 2 on bad
/// input); running the cases needs the solver, which is not merged yet.
pub(crate) fn sweep_command(args: &SweepArgs) -> Result<(), FvpmError> {
    let sweep = load_sweep(&args.sweep)?;
    Err(FvpmError::Run(format!(
        "the sweep runner is not built yet ({} cases validated, output would go to {})",
        sweep.cases.len(),
        args.out_dir().display()
    )))
}
