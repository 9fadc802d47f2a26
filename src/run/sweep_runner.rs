//! Running an expanded [`Sweep`]: one ordinary run folder per case under the sweep folder, a few
//! cases at a time, resumable, and `DIR/sweep.csv` with one row per case.
//!
//! # Layout
//!
//! `DIR/<case name>/` is a normal run folder (`case.toml`, `summary.json`, `impacts.csv`,
//! `fields.vtkhdf`, `checkpoint.h5`); `<case name>` is [`SweepCase::name`]
//! (`target.model=johnson-cook,erodent.angle_deg=15`). `DIR/sweep.csv` ([`sweep_csv_text`]) has
//! the columns `case`, one column per axis key (the values of that case), then
//! [`RESULT_COLUMNS`]; rows are in the sweep's case order whatever the number of jobs. It is
//! rebuilt from the case folders' `summary.json` and written atomically after every finished case
//! and at the end, by the one process that writes the table ([`SweepOptions::writes_table`]).
//!
//! # Jobs and threads
//!
//! `jobs` cases run at the same time ([`SweepOptions::jobs`], capped at the number of cases left
//! to run): `std::thread::scope` workers take the next case index from a shared atomic counter,
//! and each runs its case inside its own rayon pool of `max(1, threads / jobs)` threads
//! ([`threads_per_job`]), `threads` being the case's `numerics.threads` (0 = all cores). The
//! case's `numerics.threads` is set to that number, so each folder's `case.toml` says what ran.
//! The solver's results do not depend on its thread count, so `sweep.csv` is the same for any
//! number of jobs.
//!
//! # Resuming
//!
//! Running a sweep again into the same folder continues it ([`start_mode`]): a case whose
//! `summary.json` says `completed` is skipped (its figures go to `sweep.csv` as they are), unless
//! the sweep changed only `erodent.impacts`, `steady.early_stop_relative_ci` or
//! `steady.min_impacts` and would not have stopped the run where it ended — not steady within a
//! now larger budget, an interval wider than the new target, or a steady part shorter than the
//! new least one ([`StartMode::Extend`]: it continues from its final checkpoint, or,
//! where the checkpoint is gone — the study commits none of completed runs — runs again from
//! the start, whose impacts are the same for the same seed, and goes on); a
//! case that is `running` (interrupted or killed) and has a `checkpoint.h5` resumes from it; any
//! other case (no folder, no summary, no checkpoint, or `failed`, whose last checkpoint may hold
//! the state that blew up) starts fresh. A checkpoint that cannot be resumed (corrupt, another
//! format) is reported and the case starts fresh. A case that fails is recorded with status
//! `failed` and the sweep goes on with the others. SIGINT/SIGTERM interrupt the running cases at
//! their next step boundary (each writes its checkpoint) and no further case starts.
//!
//! # Distribution over processes (feature `mpi`)
//!
//! Which cases a process runs is decided by one function, [`assign_cases`] (round-robin:
//! process `rank` of `size` runs the cases `rank, rank + size, …`). The default build is one
//! process (`rank = 0`, `size = 1`, [`SweepOptions::rank`], [`SweepOptions::size`]). The `mpi`
//! build fills those two from `MPI_COMM_WORLD` (`src/cli/mpi.rs`): every process runs its own
//! cases with its own jobs, and case folders never collide. Only rank 0 writes `sweep.csv`
//! ([`SweepOptions::writes_table`]): after each of its own cases (so the table shows progress,
//! including the other ranks' cases finished so far, since every row is read from its folder) and
//! again after all ranks met at a barrier. For that last table the ranks combine what only they
//! know, which cases failed before writing a summary and whether a signal stopped them
//! ([`outcome_flags`], [`merge_outcomes`]); the case folders must be on a file system all ranks
//! share.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use crate::case::sweep::{Sweep, SweepCase};
use crate::case::ResolvedCase;
use crate::error::{FvpmError, InputError};
use crate::io::atomic::write_atomic;
use crate::io::summary::{format_f64, read_summary, RunStatus, Summary};
use crate::run::RunOutcome;

/// `eprintln!` as one `write` of the whole line: under `mpirun` the lines of several processes
/// reach one terminal, and a line written in pieces (as `eprintln!` does) can be cut by another
/// process's line.
macro_rules! log_line {
    ($($arg:tt)*) => {{
        let mut line = format!($($arg)*);
        line.push('\n');
        let _ = std::io::Write::write_all(&mut std::io::stderr().lock(), line.as_bytes());
    }};
}

/// File name of the sweep table inside the sweep folder.
pub const SWEEP_CSV: &str = "sweep.csv";

/// The result columns of `sweep.csv`, after `case` and the axis keys.
pub const RESULT_COLUMNS: [&str; 9] = [
    "erosion_rate_mg_per_g",
    "erosion_rate_ci95_mg_per_g",
    "steady",
    "steady_from_impact",
    "n_impacts",
    "mean_plastic_work_density_at_failure_J_per_m3",
    "mean_ultimate_stress_Pa",
    "mean_failure_plastic_strain",
    "status",
];

/// How to run a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// The sweep folder `DIR`; case `k` runs in `DIR/<name of case k>`.
    pub out_dir: PathBuf,
    /// The sweep file (names the cases in `summary.json`'s `case` field, and locates
    /// `materials/` when the base case is inline).
    pub sweep_path: PathBuf,
    /// Cases run at the same time (≥ 1; 0 is taken as 1).
    pub jobs: usize,
    /// Verbosity of the sweep's own progress lines (−1: silent). The cases' own per-impact
    /// lines are shown only with one job (they would interleave otherwise).
    pub verbosity: i8,
    /// This process's rank among `size` processes sharing the sweep (see [`assign_cases`]).
    pub rank: usize,
    /// Number of processes sharing the sweep (≥ 1).
    pub size: usize,
    /// Whether this process writes `sweep.csv` (true for a single process; under MPI only rank
    /// 0, so that no two processes write the same file).
    pub writes_table: bool,
    /// Stop each case after this many solver steps in this session, leaving it `running` with a
    /// checkpoint (tests of interruption and resume); `None` runs to the end.
    pub max_steps_per_case: Option<u64>,
    /// Run only the cases with index below this (the first cases in the sweep's order, e.g. the
    /// priority points of a study); the others stay `pending` in `sweep.csv`. `None`: all.
    pub first: Option<usize>,
    /// Run only the cases with these indices (`fvpm sweep --case`); the others are left as
    /// they are. `None`: all (within `first`).
    pub only: Option<Vec<usize>>,
    /// Solver threads in all, shared by the jobs (overrides the cases' `numerics.threads`;
    /// `None` keeps them). Results do not depend on it.
    pub threads: Option<usize>,
}

impl SweepOptions {
    /// Options of a single-process sweep into `out_dir` with `jobs` concurrent cases.
    pub fn new(out_dir: impl Into<PathBuf>, sweep_path: impl Into<PathBuf>, jobs: usize) -> Self {
        SweepOptions {
            out_dir: out_dir.into(),
            sweep_path: sweep_path.into(),
            jobs,
            verbosity: 0,
            rank: 0,
            size: 1,
            writes_table: true,
            max_steps_per_case: None,
            first: None,
            only: None,
            threads: None,
        }
    }
}

/// How a case starts, from what its folder holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartMode {
    /// `summary.json` says `completed`: nothing to run.
    Skip,
    /// `summary.json` says `running` and `checkpoint.h5` exists: continue from it.
    Resume,
    /// Anything else: a new run (overwrites what the folder holds).
    Fresh,
    /// `summary.json` says `completed` after `ran` impacts, `checkpoint.h5` exists, and the
    /// sweep's case would not have stopped there (without the checkpoint: [`StartMode::Fresh`]):
    /// a larger impact budget for a run that ended not steady, or a tighter `steady.early_stop_relative_ci` than its interval met
    /// ([`start_mode_for`]). It continues from its checkpoint.
    /// (With overlapping impacts the continued run launches its first new sphere once the
    /// old budget's last one has left, so it is not bitwise the run with the larger budget
    /// from the start; with sequential impacts it is.)
    Extend {
        /// Impacts of the completed run.
        ran: usize,
    },
}

/// What a case folder calls for, without knowing the sweep's case (no [`StartMode::Extend`]):
/// see the module docs, "Resuming".
pub fn start_mode(case_dir: &Path) -> StartMode {
    match read_summary(case_dir) {
        Ok(s) if s.status == RunStatus::Completed => StartMode::Skip,
        Ok(s) if s.status == RunStatus::Running && case_dir.join("checkpoint.h5").is_file() => StartMode::Resume,
        _ => StartMode::Fresh,
    }
}

/// What the folder of sweep case `sc` calls for: [`start_mode`], and [`StartMode::Extend`] for a
/// completed run that the sweep's case would not have stopped where it ended (the two cases
/// may differ only in `erodent.impacts` and `steady.early_stop_relative_ci`) — or
/// [`StartMode::Fresh`] for such a run whose checkpoint is gone: the same seed gives the same
/// impacts again, so running it from the start costs time, not results.
pub fn start_mode_for(case_dir: &Path, sc: &SweepCase) -> StartMode {
    let mode = start_mode(case_dir);
    if mode != StartMode::Skip {
        return mode;
    }
    match read_summary(case_dir) {
        Ok(s) if continues_under(case_dir, sc, &s) => {
            if case_dir.join("checkpoint.h5").is_file() {
                StartMode::Extend { ran: s.n_impacts }
            } else {
                StartMode::Fresh
            }
        }
        _ => StartMode::Skip,
    }
}

/// Whether a completed run (its folder's `case.toml` and summary `s`) goes on under the sweep's
/// case `sc`: the two cases differ at most in `erodent.impacts`, `steady.early_stop_relative_ci`
/// and `steady.min_impacts` (and the thread count), `sc` allows more impacts than ran, and `sc`
/// would not have stopped where the run ended — it was not steady, its steady part is shorter
/// than `sc`'s `min_impacts`, or its interval is wider than `sc`'s target
/// ([`crate::run::steady::stops_early`]), or `sc` has no early stop.
fn continues_under(case_dir: &Path, sc: &SweepCase, s: &Summary) -> bool {
    let Ok(mut ran) = crate::case::load_case(&case_dir.join("case.toml")) else { return false };
    let mut want = sc.case.clone();
    ran.numerics.threads = 0;
    want.numerics.threads = 0;
    ran.erodent.impacts = want.erodent.impacts;
    ran.steady.early_stop_relative_ci = want.steady.early_stop_relative_ci;
    ran.steady.min_impacts = want.steady.min_impacts;
    if ran != want || s.n_impacts >= want.erodent.impacts as usize {
        return false;
    }
    // A longer least steady part than the run's verdict rested on would not have called it
    // steady there.
    let least = want.steady.min_impacts as usize;
    let long_enough = s.steady_from_impact.is_some_and(|b| s.n_impacts.saturating_sub(b) >= least);
    let stops = want.steady.early_stop
        && long_enough
        && crate::run::steady::stops_early(
            s.steady,
            s.erosion_rate_mg_per_g,
            s.erosion_rate_ci95_mg_per_g,
            want.steady.early_stop_relative_ci,
        );
    !stops
}

/// What happened to one case in this invocation.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseOutcome {
    /// Not run by this process (another rank's case, or the sweep was interrupted first).
    NotRun,
    /// Already completed in an earlier invocation; skipped.
    Skipped,
    /// Ran (fresh or resumed) to completion.
    Completed {
        /// Whether it continued from a checkpoint.
        resumed: bool,
        /// Wall-clock seconds of this invocation's part.
        wall_s: f64,
    },
    /// Stopped before completion with a checkpoint (signal or step limit).
    Interrupted,
    /// Failed; the reason (also in its `summary.json` when the run had started).
    Failed(String),
}

/// The result of [`run_sweep`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepReport {
    /// One outcome per case, in the sweep's case order.
    pub outcomes: Vec<CaseOutcome>,
    /// Where `sweep.csv` is (written by this process only with [`SweepOptions::writes_table`]).
    pub csv_path: PathBuf,
    /// Whether a signal stopped the sweep.
    pub interrupted: bool,
}

impl SweepReport {
    /// Number of cases that failed in this invocation.
    pub fn failed(&self) -> usize {
        self.outcomes.iter().filter(|o| matches!(o, CaseOutcome::Failed(_))).count()
    }

    /// Names of the failed cases, in case order.
    pub fn failed_names<'a>(&self, sweep: &'a Sweep) -> Vec<&'a str> {
        self.outcomes
            .iter()
            .zip(&sweep.cases)
            .filter(|(o, _)| matches!(o, CaseOutcome::Failed(_)))
            .map(|(_, c)| c.name.as_str())
            .collect()
    }
}

/// Creates a study's `--out` folder (and its parents); failure is an input error naming it.
pub(crate) fn create_out_dir(dir: &Path) -> Result<(), FvpmError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        FvpmError::Input(InputError::new(dir.display().to_string(), "--out", format!("cannot be created: {e}")))
    })
}

/// The cases process `rank` of `size` runs: `rank, rank + size, rank + 2·size, …` below
/// `n_cases` (round-robin, so every process gets a spread of the axes). Empty when
/// `rank >= size`; `size = 0` is taken as 1.
pub fn assign_cases(n_cases: usize, rank: usize, size: usize) -> Vec<usize> {
    let size = size.max(1);
    if rank >= size {
        return Vec::new();
    }
    (rank..n_cases).step_by(size).collect()
}

/// Solver threads of each of `jobs` concurrent cases: `max(1, ⌊threads / jobs⌋)`, `threads = 0`
/// meaning all cores.
pub fn threads_per_job(threads: usize, jobs: usize) -> usize {
    let total = if threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { threads };
    (total / jobs.max(1)).max(1)
}

/// The folder of case `case` of a sweep into `out_dir`.
pub fn case_dir(out_dir: &Path, case: &SweepCase) -> PathBuf {
    out_dir.join(&case.name)
}

/// Runs the cases of `sweep` that this process owns ([`assign_cases`]) into
/// `opts.out_dir`, `opts.jobs` at a time, and writes `sweep.csv`.
///
/// Returns `Err` only when the sweep itself cannot go on (the sweep folder or `sweep.csv` cannot
/// be written); a failing case is an outcome, not an error.
pub fn run_sweep(sweep: &Sweep, opts: &SweepOptions) -> Result<SweepReport, FvpmError> {
    create_out_dir(&opts.out_dir)?;
    let n = sweep.cases.len();
    let csv_path = opts.out_dir.join(SWEEP_CSV);
    let first = opts.first.unwrap_or(n).min(n);
    let selected = |k: usize| k < first && opts.only.as_ref().is_none_or(|only| only.contains(&k));
    let mine: Vec<usize> = assign_cases(n, opts.rank, opts.size).into_iter().filter(|&k| selected(k)).collect();

    let mut outcomes = vec![CaseOutcome::NotRun; n];
    let mut todo: Vec<(usize, StartMode)> = Vec::new();
    for &k in &mine {
        match start_mode_for(&case_dir(&opts.out_dir, &sweep.cases[k]), &sweep.cases[k]) {
            StartMode::Skip => {
                outcomes[k] = CaseOutcome::Skipped;
                warn_if_case_changed(sweep, k, opts);
            }
            mode => todo.push((k, mode)),
        }
    }
    let jobs = opts.jobs.max(1).min(todo.len().max(1));
    let who = process_label(opts);
    if opts.verbosity >= 0 {
        let of = if opts.size > 1 { format!("{} of {n}", mine.len()) } else { n.to_string() };
        log_line!(
            "{who}: {of} cases into {} ({} skipped as completed, {} to run, {jobs} at a time)",
            opts.out_dir.display(),
            outcomes.iter().filter(|o| **o == CaseOutcome::Skipped).count(),
            todo.len()
        );
    }

    // The table from the start (pending and interrupted cases included), so that a long study
    // shows what it holds before its first case ends.
    if opts.writes_table {
        write_atomic(&csv_path, sweep_csv_text(sweep, &opts.out_dir, &outcomes).as_bytes())?;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let sig_ids: Vec<_> = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM]
        .into_iter()
        .filter_map(|s| signal_hook::flag::register(s, Arc::clone(&stop)).ok())
        .collect();

    let shared = Mutex::new(Shared { outcomes, csv_error: None });
    let next = AtomicUsize::new(0);
    let started = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let t = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(k, mode)) = todo.get(t) else { break };
                let outcome = run_one(sweep, k, mode, jobs, opts, &stop, t + 1, todo.len());
                let mut sh = shared.lock().unwrap_or_else(PoisonError::into_inner);
                sh.outcomes[k] = outcome;
                if opts.writes_table {
                    let text = sweep_csv_text(sweep, &opts.out_dir, &sh.outcomes);
                    if let Err(e) = write_atomic(&csv_path, text.as_bytes()) {
                        sh.csv_error = Some(e.into());
                    }
                }
            });
        }
    });
    for id in sig_ids {
        signal_hook::low_level::unregister(id);
    }

    let sh = shared.into_inner().unwrap_or_else(PoisonError::into_inner);
    if let Some(e) = sh.csv_error {
        return Err(e);
    }
    if opts.writes_table {
        write_sweep_csv(sweep, &opts.out_dir, &sh.outcomes)?;
    }
    let report = SweepReport { outcomes: sh.outcomes, csv_path, interrupted: stop.load(Ordering::Relaxed) };
    if opts.verbosity >= 0 {
        let count = |f: fn(&CaseOutcome) -> bool| report.outcomes.iter().filter(|o| f(o)).count();
        let table = if opts.writes_table { format!("; table {}", report.csv_path.display()) } else { String::new() };
        log_line!(
            "{who}: done in {:.1} s: {} completed, {} skipped, {} interrupted, {} failed, {} not run{table}",
            started.elapsed().as_secs_f64(),
            count(|o| matches!(o, CaseOutcome::Completed { .. })),
            count(|o| matches!(o, CaseOutcome::Skipped)),
            count(|o| matches!(o, CaseOutcome::Interrupted)),
            count(|o| matches!(o, CaseOutcome::Failed(_))),
            count(|o| matches!(o, CaseOutcome::NotRun)),
        );
    }
    Ok(report)
}

/// `sweep` in progress lines, `sweep (rank r of R)` when several processes share the sweep.
fn process_label(opts: &SweepOptions) -> String {
    if opts.size > 1 {
        format!("sweep (rank {} of {})", opts.rank, opts.size)
    } else {
        "sweep".to_owned()
    }
}

/// Writes `DIR/sweep.csv` ([`sweep_csv_text`]) atomically.
pub fn write_sweep_csv(sweep: &Sweep, out_dir: &Path, outcomes: &[CaseOutcome]) -> Result<(), FvpmError> {
    let text = sweep_csv_text(sweep, out_dir, outcomes);
    write_atomic(&out_dir.join(SWEEP_CSV), text.as_bytes())?;
    Ok(())
}

/// What one process knows that the case folders do not say, as flags for an element-wise
/// maximum over processes: entry `k < n` is 1 when case `k` failed in this process (it may have
/// failed before writing a summary), entry `n` is 1 when a signal stopped this process, entry
/// `n + 1` is 1 when the sweep itself could not go on here (`run_sweep` returned an error, so
/// `report` is `None`). `n` is the number of cases.
pub fn outcome_flags(n_cases: usize, report: Option<&SweepReport>) -> Vec<u8> {
    let mut flags = vec![0u8; n_cases + 2];
    match report {
        Some(r) => {
            for (f, o) in flags.iter_mut().zip(&r.outcomes) {
                *f = u8::from(matches!(o, CaseOutcome::Failed(_)));
            }
            flags[n_cases] = u8::from(r.interrupted);
        }
        None => flags[n_cases + 1] = 1,
    }
    flags
}

/// What all processes together did, from this process's outcomes `own` and the maximum of every
/// process's [`outcome_flags`] (`global`): this process's outcome for its own cases, `Failed`
/// for a case that failed in another process, `NotRun` otherwise (its row is then read from its
/// folder alone). Also returns whether any process was stopped by a signal and whether the sweep
/// could not go on in some process.
pub fn merge_outcomes(own: &[CaseOutcome], global: &[u8]) -> (Vec<CaseOutcome>, bool, bool) {
    let n = own.len();
    let flag = |i: usize| global.get(i).copied().unwrap_or(0) != 0;
    let merged = own
        .iter()
        .enumerate()
        .map(|(k, o)| match o {
            CaseOutcome::NotRun if flag(k) => CaseOutcome::Failed("failed in another process".to_owned()),
            other => other.clone(),
        })
        .collect();
    (merged, flag(n), flag(n + 1))
}

/// State shared by the workers.
struct Shared {
    outcomes: Vec<CaseOutcome>,
    csv_error: Option<FvpmError>,
}

/// The case as it runs in the sweep: `numerics.threads` set to the job's share of
/// `threads` (the sweep's `--threads`, else the case's own `numerics.threads`).
fn job_case(case: &ResolvedCase, jobs: usize, threads: Option<usize>) -> ResolvedCase {
    let mut c = case.clone();
    c.numerics.threads = threads_per_job(threads.unwrap_or(case.numerics.threads), jobs);
    c
}

/// The label of case `k` in its `summary.json`: `<sweep file>#<case name>`.
fn case_label(opts: &SweepOptions, case: &SweepCase) -> String {
    format!("{}#{}", opts.sweep_path.display(), case.name)
}

/// The path given to the run for locating `materials/`: the base case file when there is one,
/// else the sweep file.
fn material_anchor(sweep: &Sweep, opts: &SweepOptions) -> PathBuf {
    material_anchor_of(&sweep.base_label, &opts.sweep_path)
}

/// The path that locates `materials/` for a sweep whose base is `base_label` in the sweep (or
/// calibration) file `file`: the base case file when there is one, else `file`.
pub fn material_anchor_of(base_label: &str, file: &Path) -> PathBuf {
    let base = PathBuf::from(base_label);
    if base.is_file() {
        base
    } else {
        file.to_path_buf()
    }
}

/// The `case.toml` in case `sc`'s folder under `out_dir` when it describes another case than
/// `sc` (the thread count aside, which the sweep sets per job); `None` when it matches, or when
/// there is no readable `case.toml`.
pub fn recorded_case_differs(out_dir: &Path, sc: &SweepCase) -> Option<PathBuf> {
    let path = case_dir(out_dir, sc).join("case.toml");
    let mut ran = crate::case::load_case(&path).ok()?;
    let mut want = sc.case.clone();
    ran.numerics.threads = 0;
    want.numerics.threads = 0;
    (ran != want).then_some(path)
}

/// Warns when a skipped case's `case.toml` no longer matches the sweep (thread count aside).
fn warn_if_case_changed(sweep: &Sweep, k: usize, opts: &SweepOptions) {
    if opts.verbosity < 0 {
        return;
    }
    let sc = &sweep.cases[k];
    if let Some(path) = recorded_case_differs(&opts.out_dir, sc) {
        log_line!(
            "sweep: warning: {} differs from the sweep's case {}; keeping its completed result (delete the folder to \
             run it again)",
            path.display(),
            sc.name
        );
    }
}

/// Runs case `k` (the `pos`-th of `total` to run) in its own rayon pool; never panics out.
#[allow(clippy::too_many_arguments)]
fn run_one(
    sweep: &Sweep,
    k: usize,
    mode: StartMode,
    jobs: usize,
    opts: &SweepOptions,
    stop: &Arc<AtomicBool>,
    pos: usize,
    total: usize,
) -> CaseOutcome {
    let sc = &sweep.cases[k];
    let dir = case_dir(&opts.out_dir, sc);
    let case = job_case(&sc.case, jobs, opts.threads);
    let threads = case.numerics.threads;
    let tag = format!("{} [{pos}/{total}] {}", process_label(opts), sc.name);
    if opts.verbosity >= 0 {
        let how = match mode {
            StartMode::Resume => "resuming from its checkpoint".to_owned(),
            StartMode::Extend { ran } => format!(
                "continuing from its checkpoint after {ran} impacts (its case now would not have stopped there: \
                 budget {}, interval target {}, least steady part {} impacts)",
                case.erodent.impacts, case.steady.early_stop_relative_ci, case.steady.min_impacts
            ),
            _ => "starting".to_owned(),
        };
        log_line!("{tag}: {how} ({threads} threads)");
    }
    if mode == StartMode::Fresh {
        // Best effort; a failure to write shows again, with its reason, when the case ends.
        let _ = std::fs::create_dir_all(&dir).map_err(|e| e.to_string()).and_then(|_| {
            crate::io::summary::write_summary(&dir, &Summary::placeholder(&case_label(opts, sc), case.model_name()))
                .map_err(|e| e.to_string())
        });
    }
    let start = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| run_case_in_pool(sweep, sc, &case, &dir, mode, jobs, opts, stop)));
    let outcome = match result {
        Ok(Ok((RunOutcome::Completed, resumed))) => {
            CaseOutcome::Completed { resumed, wall_s: start.elapsed().as_secs_f64() }
        }
        Ok(Ok((RunOutcome::Interrupted, _))) => CaseOutcome::Interrupted,
        Ok(Err(e)) => CaseOutcome::Failed(e.to_string().replace('\n', " ")),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            CaseOutcome::Failed(format!("solver panicked: {msg}"))
        }
    };
    if let CaseOutcome::Failed(reason) = &outcome {
        // A case never ends without a summary that says why: a run that failed inside its loop
        // wrote one itself; one that could not be prepared, or panicked, gets it here.
        let written = read_summary(&dir).is_ok_and(|s| s.status == RunStatus::Failed);
        if !written {
            let label = case_label(opts, sc);
            let s = Summary::failed_before_start(&label, case.model_name(), reason);
            if let Err(e) = std::fs::create_dir_all(&dir)
                .map_err(|e| e.to_string())
                .and_then(|_| crate::io::summary::write_summary(&dir, &s).map_err(|e| e.to_string()))
            {
                // The only record left of why the case failed: said whatever the verbosity.
                log_line!("{tag}: FAILED ({reason}), and its failed summary cannot be written: {e}");
            }
        }
    }
    if opts.verbosity >= 0 {
        match &outcome {
            CaseOutcome::Completed { wall_s, .. } => {
                let rate = read_summary(&dir).map(|s| s.erosion_rate_mg_per_g).unwrap_or(f64::NAN);
                log_line!("{tag}: completed in {wall_s:.1} s, erosion rate {rate:.4e} mg/g");
            }
            CaseOutcome::Interrupted => log_line!("{tag}: interrupted, checkpoint in {}", dir.display()),
            CaseOutcome::Failed(reason) => log_line!("{tag}: FAILED: {reason}"),
            CaseOutcome::NotRun | CaseOutcome::Skipped => {}
        }
    }
    outcome
}

/// File name under which a case folder keeps a checkpoint the sweep could not resume from
/// before it starts the case afresh.
pub const UNRESUMED_CHECKPOINT: &str = "checkpoint.unresumed.h5";

/// Prepares and runs one case inside a rayon pool of `case.numerics.threads` threads; returns
/// the run's outcome and whether it resumed.
#[allow(clippy::too_many_arguments)]
fn run_case_in_pool(
    sweep: &Sweep,
    sc: &SweepCase,
    case: &ResolvedCase,
    dir: &Path,
    mode: StartMode,
    jobs: usize,
    opts: &SweepOptions,
    stop: &Arc<AtomicBool>,
) -> Result<(RunOutcome, bool), FvpmError> {
    let threads = case.numerics.threads;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| FvpmError::Run(format!("cannot start {threads} threads: {e}")))?;
    let label = case_label(opts, sc);
    let anchor = material_anchor(sweep, opts);
    // Per-impact lines of concurrent cases (several jobs, or several processes) would interleave.
    let verbosity = if jobs == 1 && opts.size <= 1 { opts.verbosity } else { opts.verbosity.min(-1) };
    pool.install(|| {
        let mut resumed = matches!(mode, StartMode::Resume | StartMode::Extend { .. });
        let mut sim = if resumed {
            match crate::run::prepare(case.clone(), &label, Some(&anchor), dir, true, verbosity) {
                Ok(sim) => sim,
                Err(FvpmError::Input(e)) => {
                    // Nothing written is lost: a checkpoint this binary cannot read (a newer
                    // format, another case) is kept beside the fresh run instead of overwritten.
                    let kept = dir.join(UNRESUMED_CHECKPOINT);
                    let moved = std::fs::rename(dir.join("checkpoint.h5"), &kept).is_ok();
                    if opts.verbosity >= 0 {
                        let note = if moved { format!("; kept as {}", kept.display()) } else { String::new() };
                        log_line!("{}: {}: cannot resume ({e}); starting it fresh{note}", process_label(opts), sc.name);
                    }
                    resumed = false;
                    crate::run::prepare(case.clone(), &label, Some(&anchor), dir, false, verbosity)?
                }
                Err(e) => return Err(e),
            }
        } else {
            crate::run::prepare(case.clone(), &label, Some(&anchor), dir, false, verbosity)?
        };
        sim.max_steps = opts.max_steps_per_case;
        // The sweep's flag (set by its SIGINT/SIGTERM handlers) stops the case too.
        sim.stop = Arc::clone(stop);
        let outcome = sim.run()?;
        Ok((outcome, resumed))
    })
}

/// A CSV field, quoted (with `"` doubled) when it holds a comma, a quote or a line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// An axis value as a CSV field: numbers in shortest form (`15`, `0.27`), strings as they are.
pub fn value_text(value: &toml::Value) -> String {
    match value {
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// The header of `sweep.csv`: `case`, the axis keys, then [`RESULT_COLUMNS`].
pub fn sweep_csv_header(keys: &[String]) -> Vec<String> {
    let mut h = vec!["case".to_owned()];
    h.extend(keys.iter().cloned());
    h.extend(RESULT_COLUMNS.iter().map(|s| (*s).to_owned()));
    h
}

/// The result fields of one row (the [`RESULT_COLUMNS`]) from a case's summary (if any) and
/// this invocation's outcome. The status is the summary's, `failed` for a case that failed
/// before writing one (the reason is on stderr), and `pending` for a case never started.
pub fn result_fields(summary: Option<&Summary>, outcome: &CaseOutcome) -> Vec<String> {
    let opt = |v: Option<f64>| v.map(format_f64).unwrap_or_default();
    let failed_here = match outcome {
        CaseOutcome::Failed(r) => Some(r.as_str()),
        _ => None,
    };
    match summary {
        // A summary older than this invocation's failure (the run failed before writing one)
        // does not describe it.
        Some(s) if failed_here.is_none() || s.status == RunStatus::Failed => vec![
            format_f64(s.erosion_rate_mg_per_g),
            format_f64(s.erosion_rate_ci95_mg_per_g),
            s.steady.to_string(),
            s.steady_from_impact.map(|i| i.to_string()).unwrap_or_default(),
            s.n_impacts.to_string(),
            opt(s.mean_plastic_work_density_at_failure_j_per_m3),
            opt(s.mean_ultimate_stress_pa),
            opt(s.mean_failure_plastic_strain),
            match s.status {
                RunStatus::Completed => "completed",
                RunStatus::Running => "running",
                RunStatus::Failed => "failed",
            }
            .to_owned(),
        ],
        _ => {
            let mut f = vec![String::new(); RESULT_COLUMNS.len()];
            if let Some(last) = f.last_mut() {
                *last = if failed_here.is_some() { "failed" } else { "pending" }.to_owned();
            }
            f
        }
    }
}

/// The whole text of `sweep.csv`: the header, then one row per case in the sweep's order, built
/// from each case folder's `summary.json` and `outcomes` (one per case).
pub fn sweep_csv_text(sweep: &Sweep, out_dir: &Path, outcomes: &[CaseOutcome]) -> String {
    let mut text = sweep_csv_header(&sweep.keys).iter().map(|h| csv_field(h)).collect::<Vec<_>>().join(",");
    text.push('\n');
    for (k, sc) in sweep.cases.iter().enumerate() {
        let summary = read_summary(&case_dir(out_dir, sc)).ok();
        let outcome = outcomes.get(k).unwrap_or(&CaseOutcome::NotRun);
        let mut row = vec![csv_field(&sc.name)];
        row.extend(sc.values.iter().map(|(_, v)| csv_field(&value_text(v))));
        row.extend(result_fields(summary.as_ref(), outcome).iter().map(|f| csv_field(f)));
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn assign_cases_is_round_robin_and_a_partition() {
        assert_eq!(assign_cases(7, 0, 3), [0, 3, 6]);
        assert_eq!(assign_cases(7, 1, 3), [1, 4]);
        assert_eq!(assign_cases(7, 2, 3), [2, 5]);
        assert_eq!(assign_cases(7, 3, 3), Vec::<usize>::new());
        assert_eq!(assign_cases(2, 0, 0), [0, 1]);
        assert_eq!(assign_cases(0, 0, 1), Vec::<usize>::new());
        for n in 0..20 {
            for size in 1..6 {
                let mut all: Vec<usize> = (0..size).flat_map(|r| assign_cases(n, r, size)).collect();
                all.sort_unstable();
                assert_eq!(all, (0..n).collect::<Vec<_>>(), "n {n} size {size}");
                let counts: Vec<usize> = (0..size).map(|r| assign_cases(n, r, size).len()).collect();
                let (lo, hi) = (counts.iter().min().copied(), counts.iter().max().copied());
                assert!(hi.zip(lo).is_some_and(|(h, l)| h - l <= 1), "unbalanced {counts:?}");
            }
        }
    }

    #[test]
    fn outcome_flags_combine_over_processes() {
        let failed = || CaseOutcome::Failed("boom".into());
        let done = CaseOutcome::Completed { resumed: false, wall_s: 1.0 };
        // Rank 0 of 2 ran cases 0 and 2 (case 2 failed); rank 1 ran 1 and 3 (case 1 failed) and
        // was interrupted.
        let r0 = SweepReport {
            outcomes: vec![done.clone(), CaseOutcome::NotRun, failed(), CaseOutcome::NotRun],
            csv_path: PathBuf::new(),
            interrupted: false,
        };
        let r1 = SweepReport {
            outcomes: vec![CaseOutcome::NotRun, failed(), CaseOutcome::NotRun, CaseOutcome::Interrupted],
            csv_path: PathBuf::new(),
            interrupted: true,
        };
        let (f0, f1) = (outcome_flags(4, Some(&r0)), outcome_flags(4, Some(&r1)));
        assert_eq!(f0, [0, 0, 1, 0, 0, 0]);
        assert_eq!(f1, [0, 1, 0, 0, 1, 0]);
        let global: Vec<u8> = f0.iter().zip(&f1).map(|(a, b)| *a.max(b)).collect();
        let (merged, interrupted, broken) = merge_outcomes(&r0.outcomes, &global);
        assert_eq!(merged[0], done);
        assert!(matches!(merged[1], CaseOutcome::Failed(_)), "{merged:?}");
        assert_eq!(merged[2], failed());
        assert_eq!(merged[3], CaseOutcome::NotRun);
        assert!(interrupted && !broken);
        // The rows follow: case 1 reads `failed` without a summary, case 3 `pending`.
        let last = |o: &CaseOutcome| result_fields(None, o).pop();
        assert_eq!(last(&merged[1]).as_deref(), Some("failed"));
        assert_eq!(last(&merged[3]).as_deref(), Some("pending"));
        // A process whose sweep could not go on raises the last flag.
        assert_eq!(outcome_flags(2, None), [0, 0, 0, 1]);
        let (_, interrupted, broken) = merge_outcomes(&[CaseOutcome::NotRun, CaseOutcome::NotRun], &[0, 0, 0, 1]);
        assert!(!interrupted && broken);
    }

    #[test]
    fn threads_are_shared_between_jobs() {
        assert_eq!(threads_per_job(8, 2), 4);
        assert_eq!(threads_per_job(7, 2), 3);
        assert_eq!(threads_per_job(2, 4), 1);
        assert_eq!(threads_per_job(3, 0), 3);
        assert!(threads_per_job(0, 1) >= 1);
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a=1,b=2"), "\"a=1,b=2\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(value_text(&toml::Value::Float(0.27)), "0.27");
        assert_eq!(value_text(&toml::Value::Integer(15)), "15");
    }

    #[test]
    fn rows_without_summary_are_pending_or_failed() {
        let n = RESULT_COLUMNS.len();
        let f = result_fields(None, &CaseOutcome::NotRun);
        assert_eq!(f.len(), n);
        assert_eq!(f[n - 1], "pending");
        assert!(f[..n - 1].iter().all(String::is_empty), "{f:?}");
        let f = result_fields(None, &CaseOutcome::Failed("boom".into()));
        assert_eq!(f[n - 1], "failed");
    }

    /// A completed case continues when the sweep's case would not have stopped it: a larger
    /// budget for a run that was not steady, or a tighter interval target than it met; never
    /// when another key changed or the budget is used up.
    #[test]
    fn a_completed_case_continues_only_where_the_new_case_would_not_have_stopped() {
        let text = include_str!("../../cases/sweeps/tiny-model-angle.toml");
        let sweep = crate::case::sweep::parse_sweep_str(text, "tiny.toml", Path::new("cases/sweeps")).unwrap();
        let base = &sweep.cases[0];
        let dir = std::env::temp_dir().join(format!("fvpm-continue-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("checkpoint.h5"), b"").unwrap();
        let mode = |ran: &ResolvedCase, want: &ResolvedCase, steady: bool, n: usize, rate: f64, ci: f64| {
            std::fs::write(dir.join("case.toml"), ran.to_toml_string().unwrap()).unwrap();
            let mut s = Summary::placeholder("c", "johnson-cook");
            s.status = RunStatus::Completed;
            (s.steady, s.n_impacts, s.erosion_rate_mg_per_g, s.erosion_rate_ci95_mg_per_g) = (steady, n, rate, ci);
            // Steady over its last 25 impacts.
            s.steady_from_impact = steady.then(|| n - 25);
            crate::io::summary::write_summary(&dir, &s).unwrap();
            start_mode_for(&dir, &SweepCase { case: want.clone(), ..base.clone() })
        };
        let mut ran = base.case.clone();
        ran.erodent.impacts = 100;
        ran.steady.early_stop = true;
        let mut tighter = ran.clone();
        tighter.steady.early_stop_relative_ci = 0.5;
        let mut looser = ran.clone();
        looser.steady.early_stop_relative_ci = 0.9;
        let mut more = ran.clone();
        more.erodent.impacts = 200;
        let mut other = more.clone();
        other.erodent.seed = 7;
        let extend = StartMode::Extend { ran: 60 };
        // Steady at 60 impacts with ± 80 %: only a target tighter than 0.8 continues it.
        assert_eq!(mode(&ran, &ran, true, 60, 1.0, 0.8), StartMode::Skip);
        assert_eq!(mode(&ran, &tighter, true, 60, 1.0, 0.8), extend);
        assert_eq!(mode(&ran, &looser, true, 60, 1.0, 0.8), StartMode::Skip);
        // Not steady after its whole budget: a larger budget continues it, another key does not.
        assert_eq!(mode(&ran, &ran, false, 100, 0.0, 0.0), StartMode::Skip);
        assert_eq!(mode(&ran, &more, false, 100, 0.0, 0.0), StartMode::Extend { ran: 100 });
        assert_eq!(mode(&ran, &other, false, 100, 0.0, 0.0), StartMode::Skip);
        // A least steady part longer than the 25 impacts its verdict rested on continues it;
        // one of 25 or fewer does not.
        let mut longer = ran.clone();
        longer.steady.min_impacts = 40;
        let mut as_long = ran.clone();
        as_long.steady.min_impacts = 25;
        assert_eq!(mode(&ran, &longer, true, 60, 1.0, 0.3), extend);
        assert_eq!(mode(&ran, &as_long, true, 60, 1.0, 0.3), StartMode::Skip);
        // A tighter target with the budget used up: nothing to run.
        assert_eq!(mode(&ran, &tighter, true, 100, 1.0, 0.8), StartMode::Skip);
        // Without its checkpoint a run that would continue starts again from impact 0; one
        // that would not is still skipped.
        std::fs::remove_file(dir.join("checkpoint.h5")).unwrap();
        assert_eq!(mode(&ran, &tighter, true, 60, 1.0, 0.8), StartMode::Fresh);
        assert_eq!(mode(&ran, &more, false, 100, 0.0, 0.0), StartMode::Fresh);
        assert_eq!(mode(&ran, &looser, true, 60, 1.0, 0.8), StartMode::Skip);
        assert_eq!(mode(&ran, &other, false, 100, 0.0, 0.0), StartMode::Skip);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn start_mode_reads_the_folder() {
        let dir = std::env::temp_dir().join(format!("fvpm-start-mode-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(start_mode(&dir), StartMode::Fresh);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        let write = |status: &str| {
            let s = format!(
                "{{\"status\":\"{status}\",\"failure_reason\":null,\"case\":\"c\",\"material\":\"m\",\"model\":\"x\",\
                 \"n_particles\":1,\"n_impacts\":0,\"initial_target_mass_kg\":1.0,\"target_mass_kg\":1.0,\
                 \"erodent_mass_kg\":0.0,\"eroded_mass_kg\":0.0,\"erosion_rate_mg_per_g\":0.0,\
                 \"erosion_rate_ci95_mg_per_g\":0.0,\"steady\":false,\"steady_from_impact\":null,\
                 \"mean_plastic_work_density_at_failure_J_per_m3\":null,\"mean_ultimate_stress_Pa\":null,\
                 \"mean_failure_plastic_strain\":null,\"steps\":0,\"wall_time_s\":0.0,\"particle_steps_per_s\":0.0,\
                 \"threads\":1,\"impacts\":[]}}"
            );
            std::fs::write(dir.join("summary.json"), s).unwrap_or_else(|e| panic!("{e}"));
        };
        write("completed");
        assert_eq!(start_mode(&dir), StartMode::Skip);
        write("running");
        assert_eq!(start_mode(&dir), StartMode::Fresh, "no checkpoint yet");
        std::fs::write(dir.join("checkpoint.h5"), b"x").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(start_mode(&dir), StartMode::Resume);
        write("failed");
        assert_eq!(start_mode(&dir), StartMode::Fresh, "a failed run starts again");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
