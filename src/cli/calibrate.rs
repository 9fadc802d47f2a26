//! `fvpm calibrate CALIBRATION.toml [--out DIR] [--jobs N]`: fits case parameters to a measured
//! erosion-against-angle table (see [`crate::run::calibrate`]).
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::CalibrateArgs;
use crate::case::calibration::load_calibration;
use crate::error::FvpmError;
use crate::run::calibrate::{eval_folder, run_calibration, CalibrateOptions, CalibrationStatus, CALIBRATION_JSON};

/// Runs `fvpm calibrate`: the calibration file, its base case and its measured table are
/// validated first (exit 2, nothing run); then Nelder–Mead evaluates points, each one sweep over
/// the measured angles into `DIR/eval-NNN/`. Exit 0 when it converged or spent
/// `max_evaluations` (the last line says which, with the best point), also when interrupted by
/// a signal (running it again continues); exit 1 when a case failed.
///
/// Built with the `mpi` feature, it refuses to run as one of several MPI processes: the
/// processes would all run the same evaluations into the same folder.
pub(crate) fn calibrate_command(args: &CalibrateArgs, verbosity: i8) -> Result<(), FvpmError> {
    #[cfg(feature = "mpi")]
    {
        let world = super::mpi::MpiWorld::init()?;
        if world.size() > 1 {
            return Err(FvpmError::Input(crate::error::InputError::new(
                "mpirun",
                "-n",
                format!(
                    "fvpm calibrate runs in one process, got {} processes; start it without mpirun (--jobs runs the \
                     angles side by side)",
                    world.size()
                ),
            )));
        }
    }
    let cal = load_calibration(&args.calibration)?;
    let opts = CalibrateOptions {
        out_dir: args.out_dir(),
        calibration_path: args.calibration.clone(),
        jobs: usize::try_from(args.jobs).unwrap_or(1),
        verbosity,
    };
    let report = run_calibration(&cal, &opts)?;
    let json = opts.out_dir.join(CALIBRATION_JSON);
    if let CalibrationStatus::Failed = report.status {
        return Err(FvpmError::Run(format!(
            "calibration stopped: {}; the points so far are in {}",
            report.failure.as_deref().unwrap_or("a case failed"),
            json.display()
        )));
    }
    if verbosity >= 0 {
        let best = report.best.and_then(|b| report.evaluations.get(b)).and_then(|e| {
            let point = cal.parameters.iter().zip(&e.parameters).map(|(p, v)| format!("{}={v}", p.key));
            e.objective.map(|j| {
                format!(
                    "best {} at {} (objective {j:.4e}, rms residual {:.3})",
                    point.collect::<Vec<_>>().join(", "),
                    eval_folder(e.index),
                    j.sqrt()
                )
            })
        });
        let best = best.unwrap_or_else(|| "no point evaluated to the end yet".to_owned());
        let how = match report.status {
            CalibrationStatus::Converged => "converged",
            CalibrationStatus::MaxEvaluations => "not converged: max_evaluations spent (raise it to continue)",
            CalibrationStatus::Interrupted => "interrupted: run the same command again to continue",
            CalibrationStatus::Running | CalibrationStatus::Failed => "stopped",
        };
        eprintln!("calibrate: {how} after {} evaluations; {best}; see {}", report.evaluations.len(), json.display());
    }
    Ok(())
}
