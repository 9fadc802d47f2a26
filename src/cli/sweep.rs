//! `fvpm sweep SWEEP.toml [--out DIR] [--jobs N]`: runs a parameter study, one run folder per case
//! plus `DIR/sweep.csv` (see [`crate::run::sweep_runner`]).
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::SweepArgs;
use crate::case::sweep::load_sweep;
use crate::error::FvpmError;
use crate::run::sweep_runner::{run_sweep, SweepOptions};

/// Runs `fvpm sweep`: the sweep file and every expanded case are validated first (exit 2 on bad
/// input, nothing run); then the cases run `--jobs` at a time into `DIR/<case name>/`, completed
/// ones are skipped and interrupted ones resumed. Exit 1 (an `Err`) when any case failed, after
/// every other case ran and `DIR/sweep.csv` was written; 0 otherwise, also when interrupted by a
/// signal (the sweep resumes when run again).
pub(crate) fn sweep_command(args: &SweepArgs, verbosity: i8) -> Result<(), FvpmError> {
    let sweep = load_sweep(&args.sweep)?;
    let jobs = usize::try_from(args.jobs).unwrap_or(1);
    let mut opts = SweepOptions::new(args.out_dir(), &args.sweep, jobs);
    opts.verbosity = verbosity;
    let report = run_sweep(&sweep, &opts)?;
    let failed = report.failed_names(&sweep);
    if !failed.is_empty() {
        return Err(FvpmError::Run(format!(
            "{} of {} sweep cases failed ({}); see {}",
            failed.len(),
            sweep.cases.len(),
            failed.join("; "),
            report.csv_path.display()
        )));
    }
    if report.interrupted {
        eprintln!("sweep interrupted: run the same command again to continue");
    }
    Ok(())
}
