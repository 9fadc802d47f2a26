//! Command-line interface: `fvpm run | check | sweep | calibrate | correlations`.
//!
//! [`main_with_args`] is the whole program: `src/main.rs` only passes `std::env::args_os()` to
//! it, and tests call it in-process. It never calls `process::exit`. Exit codes (contract):
//! 0 success, 2 invalid input (one line `file: key: reason` on stderr; clap usage errors print
//! clap's own message), 1 a failed run.
#![deny(clippy::unwrap_used, clippy::expect_used)]

mod calibrate;
pub mod check;
mod correlations;
#[cfg(feature = "mpi")]
mod mpi;
pub mod run;
mod sweep;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{ArgAction, Args, Parser, Subcommand};

use crate::case::{self, ResolvedCase};
use crate::error::FvpmError;

pub use check::report_lines;

/// Folder under the working directory that holds the default output folders (`fvpm-out/<stem>`).
pub const DEFAULT_OUT_ROOT: &str = "fvpm-out";

/// `fvpm`: meshless FVPM simulation of repeated rigid-sphere impacts on a metal target.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "fvpm", version, about, propagate_version = true)]
pub struct Cli {
    /// More log output on stderr (repeat for more: -v, -vv).
    #[arg(short = 'v', action = ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Only errors on stderr.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

impl Cli {
    /// Log verbosity: −1 with `-q`, otherwise the number of `-v` (0 = progress and warnings).
    pub fn verbosity(&self) -> i8 {
        if self.quiet {
            -1
        } else {
            i8::try_from(self.verbose).unwrap_or(i8::MAX)
        }
    }
}

/// The subcommands.
#[derive(Debug, Clone, PartialEq, Subcommand)]
pub enum Command {
    /// Run a case (the built-in quickstart case when none is given).
    Run(RunArgs),
    /// Parse and validate a case; print the resolved case on stdout.
    Check(CheckArgs),
    /// Run a parameter study: one sub-folder per case plus DIR/sweep.csv.
    Sweep(SweepArgs),
    /// Fit case parameters (e.g. J-C D2, D3) to a measured erosion-vs-angle table (Nelder-Mead over sweeps).
    Calibrate(CalibrateArgs),
    /// Analytical erosion models for given impact conditions or a finished run.
    Correlations(CorrelationsArgs),
}

/// `fvpm run [CASE.toml] [--out DIR] [--threads N] [--impacts N] [--resume]`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct RunArgs {
    /// Case file; without it the built-in quickstart case runs.
    pub case: Option<PathBuf>,
    /// Output folder [default: ./fvpm-out/STEM, STEM the case file's stem; ./fvpm-out/quickstart without a case].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Solver threads, overriding numerics.threads (0 = all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Number of impacts, overriding erodent.impacts (≥ 1).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub impacts: Option<u32>,
    /// Continue from DIR/checkpoint.h5.
    #[arg(long)]
    pub resume: bool,
}

/// What `fvpm run` needs after the command line and the case file are read.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSetup {
    /// The resolved case with `--impacts` and `--threads` applied (written as `DIR/case.toml`).
    pub case: ResolvedCase,
    /// The case as named by the user (`cases/x.toml`), or [`case::QUICKSTART_LABEL`]: the `case`
    /// field of `summary.json`.
    pub case_label: String,
    /// The output folder `DIR`.
    pub out_dir: PathBuf,
    /// Continue from `DIR/checkpoint.h5`.
    pub resume: bool,
}

impl RunArgs {
    /// The output folder: `--out`, else `fvpm-out/<case file stem>` (`fvpm-out/quickstart`
    /// without a case), relative to the working directory.
    pub fn out_dir(&self) -> PathBuf {
        match (&self.out, &self.case) {
            (Some(out), _) => out.clone(),
            (None, Some(case)) => Path::new(DEFAULT_OUT_ROOT).join(case_stem(case)),
            (None, None) => Path::new(DEFAULT_OUT_ROOT).join(case::QUICKSTART_LABEL),
        }
    }

    /// Loads and validates the case (or the quickstart case) and applies `--impacts` and
    /// `--threads`.
    pub fn setup(&self) -> Result<RunSetup, FvpmError> {
        let (mut resolved, case_label) = match &self.case {
            Some(path) => (case::load_case(path)?, path.display().to_string()),
            None => (case::quickstart()?, case::QUICKSTART_LABEL.to_owned()),
        };
        if let Some(impacts) = self.impacts {
            resolved.erodent.impacts = impacts;
        }
        if let Some(threads) = self.threads {
            resolved.numerics.threads = threads;
        }
        case::validate(&resolved, &case_label)?;
        Ok(RunSetup { case: resolved, case_label, out_dir: self.out_dir(), resume: self.resume })
    }
}

/// The file stem of a case path, `case` when it has none.
fn case_stem(path: &Path) -> String {
    path.file_stem().map_or_else(|| "case".to_owned(), |s| s.to_string_lossy().into_owned())
}

/// `fvpm check CASE.toml [--geometry [--json]]`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct CheckArgs {
    /// Case file to validate.
    pub case: PathBuf,
    /// Also build the initial target and its interaction vectors, and report their quality.
    #[arg(long)]
    pub geometry: bool,
    /// With --geometry: print the geometry report as one JSON object.
    #[arg(long, requires = "geometry")]
    pub json: bool,
}

/// `fvpm sweep SWEEP.toml [--out DIR] [--jobs N] [--threads N] [--first N] [--case NAME]…`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct SweepArgs {
    /// Sweep file (a base case plus the axes to vary).
    pub sweep: PathBuf,
    /// Output folder [default: ./fvpm-out/STEM, STEM the sweep file's stem].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Cases run at the same time, each with ⌊threads / jobs⌋ solver threads (≥ 1).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: u32,
    /// Solver threads in all, shared by the jobs [default: each case's `numerics.threads`].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// Run only the first N cases in the sweep's order (the others stay `pending`; run again
    /// without it to go on with them).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub first: Option<u32>,
    /// Run only the case named NAME (its folder name under DIR; repeat for several). The others
    /// are left as they are, so two processes can share one sweep folder when they name
    /// different cases.
    #[arg(long = "case", value_name = "NAME")]
    pub cases: Vec<String>,
}

impl SweepArgs {
    /// The output folder: `--out`, else `fvpm-out/<sweep file stem>`.
    pub fn out_dir(&self) -> PathBuf {
        match &self.out {
            Some(out) => out.clone(),
            None => Path::new(DEFAULT_OUT_ROOT).join(case_stem(&self.sweep)),
        }
    }
}

/// `fvpm calibrate CALIBRATION.toml [--out DIR] [--jobs N]`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct CalibrateArgs {
    /// Calibration file (a base case, the measured CSV, the parameters with their ranges).
    pub calibration: PathBuf,
    /// Output folder [default: ./fvpm-out/STEM, STEM the calibration file's stem].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Angles run at the same time in each evaluation, each with ⌊threads / jobs⌋ solver threads (≥ 1).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: u32,
}

impl CalibrateArgs {
    /// The output folder: `--out`, else `fvpm-out/<calibration file stem>`.
    pub fn out_dir(&self) -> PathBuf {
        match &self.out {
            Some(out) => out.clone(),
            None => Path::new(DEFAULT_OUT_ROOT).join(case_stem(&self.calibration)),
        }
    }
}

/// `fvpm correlations`: either impact conditions, or `--run DIR` for a finished run's impacts.
#[derive(Debug, Clone, PartialEq, Args)]
#[command(allow_negative_numbers = true)]
pub struct CorrelationsArgs {
    /// Impact speed, m/s.
    #[arg(long, value_name = "M_PER_S", conflicts_with = "run", required_unless_present = "run")]
    pub velocity: Option<f64>,
    /// Impact angle from the surface, degrees, (0, 90].
    #[arg(long, value_name = "DEG", conflicts_with = "run", required_unless_present = "run")]
    pub angle_deg: Option<f64>,
    /// Erodent diameter, m [1.0e-4].
    #[arg(long, value_name = "M", conflicts_with = "run")]
    pub diameter: Option<f64>,
    /// Erodent density, kg/m³ [3100.0].
    #[arg(long, value_name = "KG_PER_M3", conflicts_with = "run")]
    pub density: Option<f64>,
    /// A finished run's folder: evaluate the models for each recorded impact (erodent from
    /// DIR/case.toml) and write DIR/correlations.csv.
    #[arg(long, value_name = "DIR")]
    pub run: Option<PathBuf>,
    /// Constants of the correlations (TOML) [the built-in correlations/ti64-sic.toml].
    #[arg(long, value_name = "FILE")]
    pub constants: Option<PathBuf>,
}

/// The program: parses `args` (the first item is the program name), runs the command, prints
/// errors as one stderr line, and returns the contract's exit code.
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help/version on stdout (exit 0) and usage errors on stderr (exit 2).
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    match dispatch(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", e.to_string().replace('\n', " "));
            ExitCode::from(e.exit_code())
        }
    }
}

/// Runs the parsed command.
pub fn dispatch(cli: &Cli) -> Result<(), FvpmError> {
    match &cli.command {
        Command::Run(args) => run::run_command(args, cli.verbosity()),
        Command::Check(args) => check::check_command(args),
        Command::Sweep(args) => sweep::sweep_command(args, cli.verbosity()),
        Command::Calibrate(args) => calibrate::calibrate_command(args, cli.verbosity()),
        Command::Correlations(args) => correlations::correlations_command(args),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(args)
    }

    #[test]
    fn run_without_case_goes_to_quickstart_folder() {
        let cli = parse(&["fvpm", "run"]).unwrap_or_else(|e| panic!("{e}"));
        match cli.command {
            Command::Run(a) => {
                assert_eq!(a.out_dir(), Path::new("fvpm-out/quickstart"));
                let s = a.setup().unwrap_or_else(|e| panic!("{e}"));
                assert_eq!(s.case_label, "quickstart");
                assert_eq!(s.case.erodent.impacts, 8);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn run_flags_parse_and_override() {
        let cli =
            parse(&["fvpm", "-vv", "run", "cases/ti64-jc-45deg.toml", "--impacts", "5", "--threads", "2", "--resume"])
                .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(cli.verbosity(), 2);
        match cli.command {
            Command::Run(a) => {
                assert_eq!(a.out_dir(), Path::new("fvpm-out/ti64-jc-45deg"));
                assert_eq!((a.impacts, a.threads, a.resume), (Some(5), Some(2), true));
                let s = a.setup().unwrap_or_else(|e| panic!("{e}"));
                assert_eq!((s.case.erodent.impacts, s.case.numerics.threads), (5, 2));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn usage_errors_are_rejected_by_clap() {
        for bad in [
            &["fvpm"][..],
            &["fvpm", "run", "--impacts", "0"],
            &["fvpm", "check"],
            &["fvpm", "check", "x.toml", "--json"],
            &["fvpm", "-q", "-v", "check", "x.toml"],
            &["fvpm", "sweep", "s.toml", "--jobs", "0"],
            &["fvpm", "calibrate"],
            &["fvpm", "calibrate", "c.toml", "--jobs", "0"],
            &["fvpm", "correlations"],
            &["fvpm", "correlations", "--run", "d", "--velocity", "3"],
            &["fvpm", "frobnicate"],
        ] {
            assert!(parse(bad).is_err(), "{bad:?} accepted");
        }
        assert!(parse(&["fvpm", "check", "x.toml", "--geometry", "--json"]).is_ok());
        assert!(parse(&["fvpm", "correlations", "--velocity", "55", "--angle-deg", "30"]).is_ok());
        // A negative value reaches validation (exit 2 with the flag named), not clap's parser.
        let cli = parse(&["fvpm", "correlations", "--velocity", "-3", "--angle-deg", "30"]);
        match cli.map(|c| dispatch(&c)) {
            Ok(Err(crate::error::FvpmError::Input(e))) => assert_eq!(e.key, "--velocity", "{e}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn help_and_version_exit_zero_and_usage_errors_two() {
        assert_eq!(main_with_args(["fvpm", "--version"]), ExitCode::SUCCESS);
        assert_eq!(main_with_args(["fvpm", "check", "--help"]), ExitCode::SUCCESS);
        assert_eq!(main_with_args(["fvpm", "check"]), ExitCode::from(2));
    }
}
