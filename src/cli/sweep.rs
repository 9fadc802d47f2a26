//! `fvpm sweep SWEEP.toml [--out DIR] [--jobs N] [--threads N] [--first N] [--case NAME]…`: runs a parameter study, one run folder per case
//! plus `DIR/sweep.csv` (see [`crate::run::sweep_runner`]). Built with the `mpi` feature and
//! started by `mpirun -n R`, the cases are spread over the R processes ([`super::mpi`]).
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::SweepArgs;
use crate::case::sweep::{load_sweep, Sweep};
use crate::error::{FvpmError, InputError};
use crate::run::sweep_runner::{run_sweep, SweepOptions, SweepReport};

/// Runs `fvpm sweep`: the sweep file and every expanded case are validated first (exit 2 on bad
/// input, nothing run); then the cases run `--jobs` at a time into `DIR/<case name>/`, completed
/// ones are skipped and interrupted ones resumed. Exit 1 (an `Err`) when any case failed, after
/// every other case ran and `DIR/sweep.csv` was written; 0 otherwise, also when interrupted by a
/// signal (the sweep resumes when run again).
///
/// Under MPI (feature `mpi`, more than one process) each process runs its share of the cases;
/// all meet at the end, and rank 0 writes the final `sweep.csv` and reports for all of them: its
/// exit code is 1 when a case failed in any process, which makes `mpirun`'s exit code non-zero.
/// Bad input is found by every process alike (each prints the line and exits 2).
pub(crate) fn sweep_command(args: &SweepArgs, verbosity: i8) -> Result<(), FvpmError> {
    #[cfg(feature = "mpi")]
    let world = super::mpi::MpiWorld::init()?;
    let sweep = load_sweep(&args.sweep)?;
    let jobs = usize::try_from(args.jobs).unwrap_or(1);
    let mut opts = SweepOptions::new(args.out_dir(), &args.sweep, jobs);
    opts.verbosity = verbosity;
    opts.threads = args.threads.map(|t| t as usize);
    opts.first = args.first.map(|f| f as usize);
    opts.only = selected_cases(&sweep, &args.sweep, &args.cases)?;
    #[cfg(feature = "mpi")]
    {
        (opts.rank, opts.size) = (world.rank(), world.size());
        opts.writes_table = opts.rank == 0;
    }
    let result = run_sweep(&sweep, &opts);
    #[cfg(feature = "mpi")]
    if opts.size > 1 {
        return finish_distributed(&world, &sweep, &opts, result);
    }
    report(&sweep, &result?)
}

/// The indices of the cases named by `--case` (`None` without it: all); a name that is not a
/// case of the sweep is bad input, naming the sweep file and the cases it has.
fn selected_cases(sweep: &Sweep, file: &std::path::Path, names: &[String]) -> Result<Option<Vec<usize>>, FvpmError> {
    if names.is_empty() {
        return Ok(None);
    }
    let mut picked = Vec::with_capacity(names.len());
    for name in names {
        let Some(k) = sweep.cases.iter().position(|c| &c.name == name) else {
            let known: Vec<&str> = sweep.cases.iter().map(|c| c.name.as_str()).collect();
            return Err(FvpmError::Input(InputError::new(
                file.display().to_string(),
                "--case",
                format!("'{name}' is not a case of this sweep (its cases: {})", known.join("; ")),
            )));
        };
        picked.push(k);
    }
    picked.sort_unstable();
    picked.dedup();
    Ok(Some(picked))
}

/// Exit status and last message of a sweep from its (combined) report.
fn report(sweep: &Sweep, report: &SweepReport) -> Result<(), FvpmError> {
    let failed = report.failed_names(sweep);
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

/// The end of a sweep shared by several MPI processes: a barrier, the failure and signal flags
/// combined over the ranks, then rank 0 writes `sweep.csv` and reports for everyone. Every
/// process gets here, also one whose own sweep could not go on (`result` is `Err`), so that the
/// others do not wait for it forever.
#[cfg(feature = "mpi")]
fn finish_distributed(
    world: &super::mpi::MpiWorld,
    sweep: &Sweep,
    opts: &SweepOptions,
    result: Result<SweepReport, FvpmError>,
) -> Result<(), FvpmError> {
    use crate::run::sweep_runner::{merge_outcomes, outcome_flags, write_sweep_csv, CaseOutcome, SWEEP_CSV};

    world.wait_for_all();
    let n = sweep.cases.len();
    let global = world.max_over_ranks(&outcome_flags(n, result.as_ref().ok()));
    let own = match &result {
        Ok(r) => r.outcomes.clone(),
        Err(_) => vec![CaseOutcome::NotRun; n],
    };
    let (outcomes, interrupted, broken) = merge_outcomes(&own, &global);
    // This process's own error (it printed nothing yet): reported by this process.
    result?;
    if opts.rank != 0 {
        return Ok(());
    }
    write_sweep_csv(sweep, &opts.out_dir, &outcomes)?;
    let combined = SweepReport { outcomes, csv_path: opts.out_dir.join(SWEEP_CSV), interrupted };
    if broken {
        return Err(FvpmError::Run(format!(
            "the sweep could not go on in another process (its error is above); {} lists what ran",
            combined.csv_path.display()
        )));
    }
    report(sweep, &combined)
}
