//! `fvpm run`: a case (or the built-in quickstart) through the impact loop.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use crate::error::FvpmError;
use crate::run::RunOutcome;

/// Runs `fvpm run`: exit 2 on bad input, 1 on a failed run, 0 when done or interrupted cleanly.
pub fn run_command(args: &super::RunArgs, verbosity: i8) -> Result<(), FvpmError> {
    let setup = args.setup()?;
    let threads = setup.case.numerics.threads;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| FvpmError::Run(format!("cannot start {threads} threads: {e}")))?;
    pool.install(|| {
        let mut sim = crate::run::prepare(
            setup.case.clone(),
            &setup.case_label,
            args.case.as_deref(),
            &setup.out_dir,
            setup.resume,
            verbosity,
        )?;
        match sim.run()? {
            RunOutcome::Completed => Ok(()),
            RunOutcome::Interrupted => {
                if verbosity >= 0 {
                    eprintln!(
                        "interrupted: checkpoint written to {}; continue with --resume",
                        sim.out.checkpoint().display()
                    );
                }
                Ok(())
            }
        }
    })
}
