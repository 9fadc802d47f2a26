//! `fvpm sweep` end to end on tiny cases (one impact on a 256-particle block, a few seconds each).
//!
//! - the same `sweep.csv` (and per-case `impacts.csv`) with `--jobs 1` and `--jobs 2`;
//! - a sweep run again after losing one summary and with one case marked `running` redoes only
//!   those two, leaving the finished folders untouched;
//! - a case stopped mid-run (step limit) resumes from its checkpoint to the same result as an
//!   uninterrupted run;
//! - a failing case is recorded as `failed`, the other cases still run, and the command exits 1.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::OnceLock;
use std::time::SystemTime;

use fvpm::case::sweep::load_sweep;
use fvpm::io::summary::{read_summary, RunStatus};
use fvpm::run::sweep_runner::{run_sweep, CaseOutcome, SweepOptions, RESULT_COLUMNS};

const TINY: &str = include_str!("../cases/sweeps/tiny-model-angle.toml");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fvpm-sweep-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` as `dir/tiny.toml` and returns its path.
fn sweep_file(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("tiny.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn fvpm_sweep(sweep: &Path, out: &Path, jobs: u32) -> ExitCode {
    fvpm::cli::main_with_args([
        "fvpm".to_owned(),
        "sweep".to_owned(),
        sweep.display().to_string(),
        "--out".to_owned(),
        out.display().to_string(),
        "--jobs".to_owned(),
        jobs.to_string(),
    ])
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).and_then(|m| m.modified()).unwrap()
}

/// The tiny 2×2 sweep run once with `--jobs 1` (shared by the tests: it is the reference).
fn reference() -> &'static (PathBuf, PathBuf) {
    static REF: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = scratch("reference");
        let sweep = sweep_file(&dir, TINY);
        let out = dir.join("out");
        assert_eq!(fvpm_sweep(&sweep, &out, 1), ExitCode::SUCCESS);
        (sweep, out)
    })
}

#[test]
fn jobs_do_not_change_the_table_and_resume_skips_finished_cases() {
    let (sweep_path, out1) = reference();
    let sweep = load_sweep(sweep_path).unwrap();
    assert_eq!(sweep.cases.len(), 4);
    let csv1 = read(&out1.join("sweep.csv"));

    // Shape of the table: header, one row per case in sweep order, all completed.
    let lines: Vec<&str> = csv1.lines().collect();
    let mut header = vec!["case", "target.model", "erodent.angle_deg"];
    header.extend(RESULT_COLUMNS);
    assert_eq!(lines[0], header.join(","));
    assert_eq!(lines.len(), 5, "{csv1}");
    for (line, case) in lines[1..].iter().zip(&sweep.cases) {
        assert!(line.starts_with(&format!("\"{}\",", case.name)), "{line}");
        assert!(line.ends_with(",completed"), "{line}");
        assert!(line.contains(",1,"), "n_impacts 1: {line}");
    }
    assert!(lines[3].contains(",johnson-cook,45,"), "{}", lines[3]);

    // --jobs 2: the same table and the same per-impact records, bit for bit.
    let dir = scratch("jobs2");
    let out2 = dir.join("out");
    assert_eq!(fvpm_sweep(sweep_path, &out2, 2), ExitCode::SUCCESS);
    assert_eq!(read(&out2.join("sweep.csv")), csv1);
    for c in &sweep.cases {
        assert_eq!(read(&out2.join(&c.name).join("impacts.csv")), read(&out1.join(&c.name).join("impacts.csv")));
        assert_eq!(read_summary(&out2.join(&c.name)).unwrap().threads, 1, "2 jobs share the cores");
    }

    // Interrupt: case 0 marked running (it has its checkpoint), case 3's summary lost.
    let dirs: Vec<PathBuf> = sweep.cases.iter().map(|c| out2.join(&c.name)).collect();
    let s0 = dirs[0].join("summary.json");
    std::fs::write(&s0, read(&s0).replacen("\"status\": \"completed\"", "\"status\": \"running\"", 1)).unwrap();
    assert_eq!(read_summary(&dirs[0]).unwrap().status, RunStatus::Running);
    std::fs::remove_file(dirs[3].join("summary.json")).unwrap();
    let before: Vec<(String, SystemTime)> =
        dirs[1..3].iter().map(|d| (read(&d.join("summary.json")), mtime(&d.join("summary.json")))).collect();
    let ck0 = mtime(&dirs[0].join("checkpoint.h5"));
    std::thread::sleep(std::time::Duration::from_millis(20));

    let mut opts = SweepOptions::new(&out2, sweep_path, 2);
    opts.verbosity = -1;
    let report = run_sweep(&sweep, &opts).unwrap();
    assert_eq!(report.outcomes[1], CaseOutcome::Skipped);
    assert_eq!(report.outcomes[2], CaseOutcome::Skipped);
    assert!(matches!(report.outcomes[0], CaseOutcome::Completed { resumed: true, .. }), "{:?}", report.outcomes);
    assert!(matches!(report.outcomes[3], CaseOutcome::Completed { resumed: false, .. }), "{:?}", report.outcomes);
    for (d, (text, t)) in dirs[1..3].iter().zip(&before) {
        assert_eq!(&read(&d.join("summary.json")), text, "finished case rewritten");
        assert_eq!(mtime(&d.join("summary.json")), *t, "finished case touched");
    }
    assert_ne!(mtime(&dirs[0].join("checkpoint.h5")), ck0, "case 0 did not resume");
    assert_eq!(read(&out2.join("sweep.csv")), csv1, "resumed sweep gives another table");
    for d in [&dirs[0], &dirs[3]] {
        let name = d.file_name().unwrap();
        assert_eq!(read(&d.join("impacts.csv")), read(&out1.join(name).join("impacts.csv")));
    }
}

/// Runs only case `k` of the tiny sweep (rank k of 4 processes) into a fresh `name` folder,
/// stopped after `steps` steps; returns the sweep, the options (step limit still set) and the
/// case folder.
fn stopped_case(name: &str, k: usize, steps: u64) -> (fvpm::case::sweep::Sweep, SweepOptions, PathBuf) {
    let (sweep_path, _) = reference();
    let sweep = load_sweep(sweep_path).unwrap();
    let out = scratch(name).join("out");
    let mut opts = SweepOptions::new(&out, sweep_path, 1);
    opts.verbosity = -1;
    (opts.rank, opts.size) = (k, 4);
    opts.max_steps_per_case = Some(steps);
    let report = run_sweep(&sweep, &opts).unwrap();
    assert_eq!(report.outcomes[k], CaseOutcome::Interrupted);
    assert!(report.outcomes.iter().enumerate().all(|(j, o)| j == k || *o == CaseOutcome::NotRun));
    let case_dir = out.join(&sweep.cases[k].name);
    (sweep, opts, case_dir)
}

#[test]
fn a_case_stopped_mid_run_resumes_to_the_uninterrupted_result() {
    let (_, out1) = reference();
    // Only case 2, stopped after 25 of its ~57 steps.
    let (sweep, mut opts, case_dir) = stopped_case("stop", 2, 25);
    let out = opts.out_dir.clone();
    assert!(case_dir.join("checkpoint.h5").is_file());
    let csv = read(&out.join("sweep.csv"));
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows[2].ends_with(",running"), "{csv}");
    for k in [0, 1, 3] {
        assert!(rows[k].ends_with(",,,,,,,,,pending"), "{csv}");
    }

    opts.max_steps_per_case = None;
    let report = run_sweep(&sweep, &opts).unwrap();
    assert!(matches!(report.outcomes[2], CaseOutcome::Completed { resumed: true, .. }), "{:?}", report.outcomes);
    let name = &sweep.cases[2].name;
    assert_eq!(read(&case_dir.join("impacts.csv")), read(&out1.join(name).join("impacts.csv")));
    let (a, b) = (read_summary(&case_dir).unwrap(), read_summary(&out1.join(name)).unwrap());
    assert_eq!((a.steps, a.eroded_mass_kg, a.target_mass_kg), (b.steps, b.eroded_mass_kg, b.target_mass_kg));
    let row = |csv: &str| csv.lines().nth(3).map(str::to_owned);
    assert_eq!(row(&read(&out.join("sweep.csv"))), row(&read(&out1.join("sweep.csv"))));
}

#[test]
fn a_process_that_does_not_write_the_table_leaves_no_sweep_csv() {
    // Rank 1 of 4 under MPI: it runs case 1 only and leaves sweep.csv to rank 0.
    let (sweep_path, _) = reference();
    let sweep = load_sweep(sweep_path).unwrap();
    let out = scratch("no-table").join("out");
    let mut opts = SweepOptions::new(&out, sweep_path, 1);
    opts.verbosity = -1;
    (opts.rank, opts.size, opts.writes_table) = (1, 4, false);
    opts.max_steps_per_case = Some(5);
    let report = run_sweep(&sweep, &opts).unwrap();
    assert_eq!(report.outcomes[1], CaseOutcome::Interrupted);
    assert!(out.join(&sweep.cases[1].name).join("checkpoint.h5").is_file());
    assert!(!out.join("sweep.csv").exists(), "a process without the table wrote it");
}

#[test]
fn a_failing_case_is_recorded_and_the_others_still_run() {
    let dir = scratch("fail");
    // The second material does not exist: that case fails when it starts, after validation.
    let text = TINY
        .split("[[axis]]")
        .next()
        .map(|base| {
            format!(
                "{base}[[axis]]\nkey = \"target.material\"\nvalues = [\"no-such-alloy\", \"ti-6al-4v\"]\n\n\
                 [[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [90]\n"
            )
        })
        .unwrap();
    let sweep_path = sweep_file(&dir, &text);
    let out = dir.join("out");
    assert_eq!(fvpm_sweep(&sweep_path, &out, 2), ExitCode::from(1));
    let csv = read(&out.join("sweep.csv"));
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert!(rows[1].starts_with("\"target.material=no-such-alloy,erodent.angle_deg=90\",no-such-alloy,90,"), "{csv}");
    assert!(rows[1].ends_with(",failed"), "{csv}");
    assert!(rows[2].ends_with(",completed"), "{csv}");
    // The case that failed before its run began still has a summary that says why.
    let sweep = load_sweep(&sweep_path).unwrap();
    let failed = read_summary(&out.join(&sweep.cases[0].name)).expect("a failed case has a summary");
    assert_eq!(failed.status, RunStatus::Failed);
    let why = failed.failure_reason.unwrap_or_default();
    assert!(why.contains("no-such-alloy"), "failure reason {why:?}");
    // Bad input is still exit 2, with nothing run.
    let bad = sweep_file(&dir, &TINY.replace("values = [45, 90]", "values = [45, 95]"));
    let out_bad = dir.join("bad");
    assert_eq!(fvpm_sweep(&bad, &out_bad, 1), ExitCode::from(2));
    assert!(!out_bad.exists());
}

#[test]
fn assign_cases_splits_a_sweep_round_robin() {
    use fvpm::run::sweep_runner::assign_cases;
    assert_eq!(assign_cases(4, 0, 1), [0, 1, 2, 3]);
    assert_eq!(assign_cases(5, 1, 2), [1, 3]);
    let mut all: Vec<usize> = (0..3).flat_map(|r| assign_cases(20, r, 3)).collect();
    all.sort_unstable();
    assert_eq!(all, (0..20).collect::<Vec<_>>());
}

#[test]
fn a_case_whose_checkpoint_cannot_be_written_ends_failed_with_a_summary_saying_why() {
    // An output that cannot be written (here `checkpoint.h5` is a folder, so the atomic rename
    // onto it fails at the end of the first impact) stops the case; its folder must still hold
    // a `failed` summary with the reason, not only `case.toml` and `fields.vtkhdf`.
    let (sweep_path, _) = reference();
    let sweep = load_sweep(sweep_path).unwrap();
    let out = scratch("unwritable").join("out");
    let name = &sweep.cases[0].name;
    std::fs::create_dir_all(out.join(name).join("checkpoint.h5").join("blocker")).unwrap();
    let mut opts = SweepOptions::new(&out, sweep_path, 1);
    opts.verbosity = -1;
    let report = run_sweep(&sweep, &opts).unwrap();
    assert!(matches!(report.outcomes[0], CaseOutcome::Failed(_)), "{:?}", report.outcomes[0]);
    let s = read_summary(&out.join(name)).expect("summary.json of the failed case");
    assert_eq!(s.status, RunStatus::Failed);
    let why = s.failure_reason.unwrap_or_default();
    assert!(why.contains("checkpoint"), "failure reason {why:?}");
    assert!(matches!(report.outcomes[1], CaseOutcome::Completed { .. }), "the other cases still run");
}

#[test]
fn a_checkpoint_that_cannot_be_resumed_is_kept_and_the_case_starts_afresh() {
    let (sweep_path, out1) = reference();
    let sweep = load_sweep(sweep_path).unwrap();
    let dir = scratch("unresumed");
    let out = dir.join("out");
    // Only case 1 (rank 1 of 4 processes): marked running, with a checkpoint this binary cannot
    // read (as one written by a newer fvpm would be).
    let case_dir = out.join(&sweep.cases[1].name);
    std::fs::create_dir_all(&case_dir).unwrap();
    let s = read(&out1.join(&sweep.cases[1].name).join("summary.json"));
    std::fs::write(
        case_dir.join("summary.json"),
        s.replacen("\"status\": \"completed\"", "\"status\": \"running\"", 1),
    )
    .unwrap();
    let junk = b"not an HDF5 file: a checkpoint of another format".to_vec();
    std::fs::write(case_dir.join("checkpoint.h5"), &junk).unwrap();
    let mut opts = SweepOptions::new(&out, sweep_path, 1);
    opts.verbosity = -1;
    (opts.rank, opts.size) = (1, 4);
    let report = run_sweep(&sweep, &opts).unwrap();
    assert!(matches!(report.outcomes[1], CaseOutcome::Completed { resumed: false, .. }), "{:?}", report.outcomes);
    let kept = case_dir.join(fvpm::run::sweep_runner::UNRESUMED_CHECKPOINT);
    assert_eq!(std::fs::read(&kept).unwrap(), junk, "the unreadable checkpoint was not kept");
    let name = &sweep.cases[1].name;
    assert_eq!(read(&case_dir.join("impacts.csv")), read(&out1.join(name).join("impacts.csv")));
}

#[test]
fn a_run_resumed_with_changed_settings_keeps_the_case_its_impacts_ran_with() {
    // Case 0 stopped after 20 of its ~57 steps, with its checkpoint.
    let (sweep, _, case_dir) = stopped_case("changed", 0, 20);
    let before = read(&case_dir.join("case.toml"));
    // Resumed with another CFL: it goes on, and the old case file is kept beside the new one.
    let mut case = sweep.cases[0].case.clone();
    case.numerics.cfl = 0.2;
    let sim = fvpm::run::prepare(case, "changed", None, &case_dir, true, -1).expect("the resume is accepted");
    // (An interrupted impact restarts from its checkpointed beginning, so the state has no
    // steps here; what matters is that the resume was accepted and recorded.)
    drop(sim);
    assert_eq!(read(&case_dir.join(fvpm::run::setup::PREVIOUS_CASE_FILE)), before);
    assert!(read(&case_dir.join("case.toml")).contains("cfl = 0.2"));
}

#[test]
fn named_cases_run_alone_with_the_full_sweeps_results_and_an_unknown_name_is_bad_input() {
    let (sweep_path, out_ref) = reference();
    let sweep = load_sweep(sweep_path).unwrap();
    let dir = scratch("named-cases");
    let out = dir.join("out");
    // The last case and the second, named out of order: both run, in the sweep's order.
    let (last, second) = (&sweep.cases[3].name, &sweep.cases[1].name);
    let code = fvpm::cli::main_with_args(
        [
            "fvpm",
            "sweep",
            &sweep_path.display().to_string(),
            "--out",
            &out.display().to_string(),
            "--case",
            last,
            "--case",
            second,
        ]
        .map(str::to_owned),
    );
    assert_eq!(code, ExitCode::SUCCESS);
    for (k, sc) in sweep.cases.iter().enumerate() {
        let ran = out.join(&sc.name).join("impacts.csv");
        if k == 1 || k == 3 {
            assert_eq!(read(&ran), read(&out_ref.join(&sc.name).join("impacts.csv")), "{}", sc.name);
        } else {
            assert!(!out.join(&sc.name).exists(), "{} ran without being named", sc.name);
        }
    }
    let csv = read(&out.join("sweep.csv"));
    let status: Vec<&str> = csv.lines().skip(1).map(|l| l.rsplit(',').next().unwrap()).collect();
    assert_eq!(status, ["pending", "completed", "pending", "completed"], "{csv}");

    let bad = fvpm::cli::main_with_args(
        ["fvpm", "sweep", &sweep_path.display().to_string(), "--out", &out.display().to_string(), "--case", "no-such"]
            .map(str::to_owned),
    );
    assert_eq!(bad, ExitCode::from(2));
}

/// A completed case that ended not steady continues from its final checkpoint when the sweep
/// raises `erodent.impacts` and nothing else: its `impacts.csv` then equals that of a run with
/// the larger budget from the start (sequential impacts), and the old case is kept as
/// `case.previous.toml`. A case with another key changed is kept as it is; a steady one without
/// early stop continues as well.
#[test]
fn a_completed_run_that_is_not_steady_continues_when_its_budget_is_raised() {
    let dir = scratch("extend");
    let one = TINY.replacen(
        "[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [45, 90]",
        "[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [90]",
        1,
    );
    assert_ne!(one, TINY);
    let short = sweep_file(&dir, &one);
    let out = dir.join("out");
    assert_eq!(fvpm_sweep(&short, &out, 1), ExitCode::SUCCESS);
    let sweep = load_sweep(&short).unwrap();
    let names: Vec<PathBuf> = sweep.cases.iter().map(|c| out.join(&c.name)).collect();
    for d in &names {
        let s = read_summary(d).unwrap();
        assert_eq!((s.status, s.steady, s.n_impacts), (RunStatus::Completed, false, 1), "{}", d.display());
    }
    let first_rows = read(&names[0].join("impacts.csv"));

    // The same sweep with two impacts: both cases continue.
    let two = one.replacen("impacts = 1\n", "impacts = 2\n", 1);
    let longer = dir.join("longer.toml");
    std::fs::write(&longer, &two).unwrap();
    assert_eq!(fvpm_sweep(&longer, &out, 1), ExitCode::SUCCESS);
    let fresh = dir.join("fresh");
    assert_eq!(fvpm_sweep(&longer, &fresh, 1), ExitCode::SUCCESS);
    for (d, sc) in names.iter().zip(&sweep.cases) {
        let s = read_summary(d).unwrap();
        assert_eq!((s.status, s.n_impacts), (RunStatus::Completed, 2), "{}", d.display());
        assert_eq!(read(&d.join("impacts.csv")), read(&fresh.join(&sc.name).join("impacts.csv")), "{}", sc.name);
        assert!(read(&d.join("case.previous.toml")).contains("impacts = 1\n"), "{}", d.display());
    }
    assert!(read(&names[0].join("impacts.csv")).starts_with(&first_rows));

    // Another key changed as well (the seed): kept as it is.
    let before = mtime(&names[0].join("summary.json"));
    let other = two.replacen("impacts = 2\n", "impacts = 3\nseed = 2\n", 1).replacen("seed = 1\n", "", 1);
    let changed = dir.join("changed.toml");
    std::fs::write(&changed, &other).unwrap();
    assert_eq!(fvpm_sweep(&changed, &out, 1), ExitCode::SUCCESS);
    assert_eq!(mtime(&names[0].join("summary.json")), before, "a case with another key changed ran again");
    assert_eq!(read_summary(&names[0]).unwrap().n_impacts, 2);

    // A steady one (its summary says so) continues too: the tiny case has no early stop, so
    // the run with the larger budget from the start would have gone on (a steady case with an
    // early stop is kept: the unit test of `start_mode_for`).
    let summary = names[1].join("summary.json");
    let text = read(&summary);
    assert!(text.contains("\"steady\": false"));
    std::fs::write(&summary, text.replacen("\"steady\": false", "\"steady\": true", 1)).unwrap();
    let three = two.replacen("impacts = 2\n", "impacts = 3\n", 1);
    let more = dir.join("more.toml");
    std::fs::write(&more, &three).unwrap();
    assert_eq!(fvpm_sweep(&more, &out, 1), ExitCode::SUCCESS);
    assert_eq!(read_summary(&names[1]).unwrap().n_impacts, 3, "a steady case without early stop was not continued");
    assert_eq!(read_summary(&names[0]).unwrap().n_impacts, 3, "the not-steady case was not continued");
}

/// A stopped case's checkpoint carries the wall time it ran, and the resumed run's summary
/// reports the earlier sessions' wall time plus its own (it reported its last session alone).
#[test]
fn a_resumed_case_reports_the_wall_time_of_all_its_sessions() {
    let (sweep, mut opts, case_dir) = stopped_case("wall", 1, 30);
    let stopped = read_summary(&case_dir).unwrap().wall_time_s;
    let (_, json) = fvpm::io::checkpoint::read_checkpoint(&case_dir.join("checkpoint.h5")).unwrap();
    let state: serde_json::Value = serde_json::from_str(&json).unwrap();
    let carried = state["wall_time_before"].as_f64().unwrap();
    assert!(carried > 0.0 && carried >= 0.5 * stopped, "checkpoint carries {carried} s, the run had {stopped} s");
    opts.max_steps_per_case = None;
    run_sweep(&sweep, &opts).unwrap();
    let total = read_summary(&case_dir).unwrap().wall_time_s;
    assert!(total > carried, "resumed run reports {total} s, less than the {carried} s before it");
}
