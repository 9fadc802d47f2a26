//! The MPI build of `fvpm sweep` (cargo feature `mpi`) end to end, with the real binary and
//! OpenMPI's `mpirun`: `cargo test --features mpi --test sweep_mpi -- --test-threads=1`.
//!
//! - the tiny 2×2 sweep gives the same `sweep.csv` (and per-case `impacts.csv`) with `--jobs 1`,
//!   `--jobs 2` (the featured binary started without `mpirun`: a one-process MPI world) and under
//!   `mpirun -n 2` with one and two jobs per rank;
//! - an MPI sweep stopped by SIGTERM to `mpirun` leaves checkpoints and resumes; a sweep with a
//!   finished case marked `running` and a lost summary redoes only those two cases, leaving the
//!   finished folders untouched, and ends with the same table;
//! - a case that fails on rank 1 (before writing any summary) is `failed` in rank 0's table and
//!   makes `mpirun` exit non-zero; bad input exits 2 under `mpirun` too, and so does
//!   `fvpm calibrate` (one process only).
//!
//! `env!("CARGO_BIN_EXE_fvpm")` is the binary built with this test's features, i.e. with MPI.
//! `mpirun` must be OpenMPI's (`scripts/install-deps` installs `openmpi-bin`); it is run with
//! `--oversubscribe` (two ranks on a machine that may have fewer free cores) and, for root in CI
//! containers, with `OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1`.
#![cfg(feature = "mpi")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

const TINY: &str = include_str!("../cases/sweeps/tiny-model-angle.toml");
const BIN: &str = env!("CARGO_BIN_EXE_fvpm");

/// The case folder names of the tiny sweep, in case order (rank 0 runs 0 and 2, rank 1 runs 1
/// and 3).
const CASES: [&str; 4] = [
    "target.model=cowper-symonds,erodent.angle_deg=45",
    "target.model=cowper-symonds,erodent.angle_deg=90",
    "target.model=johnson-cook,erodent.angle_deg=45",
    "target.model=johnson-cook,erodent.angle_deg=90",
];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fvpm-sweep-mpi-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).and_then(|m| m.modified()).unwrap()
}

/// OpenMPI refuses to start as root without these (CI containers run as root).
fn with_mpi_env(cmd: &mut Command) -> &mut Command {
    cmd.env("OMPI_ALLOW_RUN_AS_ROOT", "1").env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
}

/// `fvpm sweep SWEEP --out OUT --jobs J` with the MPI-featured binary, without `mpirun`.
fn sweep_alone(sweep: &Path, out: &Path, jobs: u32) -> Output {
    with_mpi_env(Command::new(BIN).args(sweep_args(sweep, out, jobs))).output().unwrap()
}

/// `mpirun --oversubscribe -n RANKS fvpm sweep SWEEP --out OUT --jobs J`.
fn mpirun_command(ranks: u32, sweep: &Path, out: &Path, jobs: u32) -> Command {
    let mut cmd = Command::new("mpirun");
    cmd.args(["--oversubscribe", "-n", &ranks.to_string(), BIN]).args(sweep_args(sweep, out, jobs));
    with_mpi_env(&mut cmd);
    cmd
}

fn mpirun(ranks: u32, sweep: &Path, out: &Path, jobs: u32) -> Output {
    mpirun_command(ranks, sweep, out, jobs)
        .output()
        .unwrap_or_else(|e| panic!("cannot start mpirun ({e}); scripts/install-deps installs openmpi-bin"))
}

fn sweep_args(sweep: &Path, out: &Path, jobs: u32) -> Vec<String> {
    vec![
        "sweep".into(),
        sweep.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--jobs".into(),
        jobs.to_string(),
    ]
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_success(what: &str, o: &Output) {
    assert!(o.status.success(), "{what}: {:?}\n{}", o.status, stderr(o));
}

/// The status field of a case folder's `summary.json`, if it has one.
fn status(case_dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(case_dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("status").and_then(|s| s.as_str()).map(str::to_owned)
}

#[test]
fn jobs_and_ranks_give_the_same_table_and_resume_skips_finished_cases() {
    let dir = scratch("same");
    let sweep = write(&dir, "tiny.toml", TINY);

    let runs: [(&str, PathBuf, Output); 4] = [
        ("--jobs 1", dir.join("jobs1"), sweep_alone(&sweep, &dir.join("jobs1"), 1)),
        ("--jobs 2", dir.join("jobs2"), sweep_alone(&sweep, &dir.join("jobs2"), 2)),
        ("mpirun -n 2", dir.join("mpi"), mpirun(2, &sweep, &dir.join("mpi"), 1)),
        ("mpirun -n 2 --jobs 2", dir.join("mpi-jobs2"), mpirun(2, &sweep, &dir.join("mpi-jobs2"), 2)),
    ];
    for (what, _, o) in &runs {
        assert_success(what, o);
    }
    let reference = read(&runs[0].1.join("sweep.csv"));
    let rows: Vec<&str> = reference.lines().collect();
    assert_eq!(rows.len(), 5, "{reference}");
    for (row, name) in rows[1..].iter().zip(CASES) {
        assert!(row.starts_with(&format!("\"{name}\",")) && row.ends_with(",completed"), "{row}");
    }
    for (what, out, o) in &runs[1..] {
        // sweep.csv has no timing columns: the tables must be equal as text.
        assert_eq!(read(&out.join("sweep.csv")), reference, "{what}");
        for name in CASES {
            let impacts = |d: &Path| read(&d.join(name).join("impacts.csv"));
            assert_eq!(impacts(out), impacts(&runs[0].1), "{what}: {name}");
        }
        if what.starts_with("mpirun") {
            // Two processes really shared the sweep: rank 1 ran cases 1 and 3.
            let err = stderr(o);
            assert!(err.contains(&format!("sweep (rank 1 of 2) [1/2] {}: starting", CASES[1])), "{what}: {err}");
            assert!(err.contains(&format!("sweep (rank 0 of 2) [2/2] {}: starting", CASES[2])), "{what}: {err}");
        } else {
            assert!(!stderr(o).contains("rank"), "{what} is one process: {}", stderr(o));
        }
    }

    // Resume under mpirun: case 1 (rank 1's) marked running, case 2's (rank 0's) summary lost.
    let out = &runs[2].1;
    let dirs: Vec<PathBuf> = CASES.iter().map(|c| out.join(c)).collect();
    let s1 = dirs[1].join("summary.json");
    std::fs::write(&s1, read(&s1).replacen("\"status\": \"completed\"", "\"status\": \"running\"", 1)).unwrap();
    std::fs::remove_file(dirs[2].join("summary.json")).unwrap();
    let kept: Vec<(PathBuf, String, SystemTime)> = [0, 3]
        .iter()
        .flat_map(|&k| ["summary.json", "impacts.csv", "checkpoint.h5"].map(|f| dirs[k].join(f)))
        .map(|p| {
            (p.clone(), if p.extension().is_some_and(|e| e == "h5") { String::new() } else { read(&p) }, mtime(&p))
        })
        .collect();
    let ck1 = mtime(&dirs[1].join("checkpoint.h5"));
    std::thread::sleep(Duration::from_millis(20));
    let o = mpirun(2, &sweep, out, 1);
    assert_success("resume", &o);
    let err = stderr(&o);
    assert_eq!(err.matches("(1 skipped as completed, 1 to run").count(), 2, "each rank skips its finished case: {err}");
    assert!(err.contains(&format!("sweep (rank 1 of 2) [1/1] {}: resuming from its checkpoint", CASES[1])), "{err}");
    assert!(err.contains(&format!("sweep (rank 0 of 2) [1/1] {}: starting", CASES[2])), "{err}");
    for (p, text, t) in &kept {
        assert_eq!(mtime(p), *t, "{} of a finished case was touched", p.display());
        if !text.is_empty() {
            assert_eq!(&read(p), text);
        }
    }
    assert_ne!(mtime(&dirs[1].join("checkpoint.h5")), ck1, "case 1 did not resume");
    assert_eq!(read(&out.join("sweep.csv")), reference, "resumed MPI sweep gives another table");
}

#[test]
fn an_mpi_sweep_stopped_by_sigterm_resumes_to_the_same_table() {
    let dir = scratch("sigterm");
    // Forty impacts per case: long enough (seconds per case) to stop in the middle even on a
    // loaded machine, where mpirun forwards SIGTERM late (eight, under a second per case, let
    // every case finish before the signal arrived).
    let text = TINY.replacen("impacts = 1\n", "impacts = 40\n", 1);
    assert_ne!(text, TINY);
    let sweep = write(&dir, "forty.toml", &text);
    let reference = dir.join("reference");
    assert_success("reference", &sweep_alone(&sweep, &reference, 2));

    let out = dir.join("out");
    let mut child = mpirun_command(2, &sweep, &out, 1).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    // Stop once some case has finished an impact (its summary says `running` with n_impacts ≥ 1).
    let started = Instant::now();
    let in_progress = || {
        CASES.iter().any(|c| {
            let p = out.join(c).join("summary.json");
            std::fs::read_to_string(p)
                .is_ok_and(|t| t.contains("\"status\": \"running\"") && !t.contains("\"n_impacts\": 0,"))
        })
    };
    while !in_progress() {
        assert!(started.elapsed() < Duration::from_secs(120), "no impact finished in 2 minutes");
        assert!(child.try_wait().unwrap().is_none(), "mpirun ended before it was stopped");
        std::thread::sleep(Duration::from_millis(20));
    }
    // SIGTERM to mpirun, which forwards it to both ranks; each stops at its next step with a
    // checkpoint, and all meet at the barrier before exiting.
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(err.contains("sweep interrupted: run the same command again to continue"), "{:?}\n{err}", o.status);
    let dirs: Vec<PathBuf> = CASES.iter().map(|c| out.join(c)).collect();
    let stopped: Vec<usize> = (0..4)
        .filter(|&k| status(&dirs[k]).as_deref() == Some("running") && dirs[k].join("checkpoint.h5").is_file())
        .collect();
    assert!(!stopped.is_empty(), "no case was left running with a checkpoint: {err}");
    let finished: Vec<(usize, SystemTime)> = (0..4)
        .filter(|&k| status(&dirs[k]).as_deref() == Some("completed"))
        .map(|k| (k, mtime(&dirs[k].join("summary.json"))))
        .collect();

    let o = mpirun(2, &sweep, &out, 1);
    assert_success("resume after SIGTERM", &o);
    let err = stderr(&o);
    for &k in &stopped {
        assert!(err.contains(&format!("{}: resuming from its checkpoint", CASES[k])), "case {k}: {err}");
    }
    for (k, t) in &finished {
        assert_eq!(mtime(&dirs[*k].join("summary.json")), *t, "finished case {k} was run again");
    }
    assert_eq!(read(&out.join("sweep.csv")), read(&reference.join("sweep.csv")));
    for name in CASES {
        assert_eq!(
            read(&out.join(name).join("impacts.csv")),
            read(&reference.join(name).join("impacts.csv")),
            "{name}"
        );
    }
}

#[test]
fn a_case_failing_on_rank_1_is_in_rank_0s_table_and_fails_mpirun() {
    let dir = scratch("fail");
    // Case 1 (rank 1's) names a material that does not exist: it fails when it starts, before its
    // run exists; rank 1 writes its failed summary and the flags tell rank 0 about it.
    let base = TINY.split("[[axis]]").next().unwrap();
    let text = format!(
        "{base}[[axis]]\nkey = \"target.material\"\nvalues = [\"ti-6al-4v\", \"no-such-alloy\"]\n\n\
         [[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [90]\n"
    );
    let sweep = write(&dir, "fail.toml", &text);
    let out = dir.join("out");
    let o = mpirun(2, &sweep, &out, 1);
    assert!(!o.status.success(), "mpirun exited 0 although a case failed: {}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.matches("1 of 2 sweep cases failed").count(), 1, "rank 0 reports once: {err}");
    assert!(err.contains("sweep (rank 1 of 2) [1/1] target.material=no-such-alloy"), "{err}");
    let csv = read(&out.join("sweep.csv"));
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert!(rows[1].ends_with(",completed"), "{csv}");
    assert!(rows[2].starts_with("\"target.material=no-such-alloy,erodent.angle_deg=90\","), "{csv}");
    assert!(rows[2].ends_with(",failed"), "{csv}");
    // The failed case's folder holds a `failed` summary that says why (written by rank 1).
    let failed = fvpm::io::summary::read_summary(&out.join("target.material=no-such-alloy,erodent.angle_deg=90"))
        .expect("a failed case has a summary");
    assert_eq!(failed.status, fvpm::io::summary::RunStatus::Failed);
    assert!(failed.failure_reason.unwrap_or_default().contains("no-such-alloy"));

    // Bad input: every rank rejects it before running anything; mpirun passes on exit code 2.
    let bad = write(&dir, "bad.toml", &TINY.replace("values = [45, 90]", "values = [45, 95]"));
    let o = mpirun(2, &bad, &dir.join("bad-out"), 1);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("erodent.angle_deg: must be in (0, 90]"), "{}", stderr(&o));
    assert!(!dir.join("bad-out").exists());

    // fvpm calibrate runs in one process: under mpirun it refuses before anything runs.
    let cal_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases").join("calibration");
    let cal_out = dir.join("calibrate-out");
    let o = with_mpi_env(Command::new("mpirun").args(["--oversubscribe", "-n", "2", BIN, "calibrate"]))
        .arg(cal_dir.join("tiny-d2-d3.toml"))
        .arg("--out")
        .arg(&cal_out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("mpirun: -n: fvpm calibrate runs in one process, got 2 processes"), "{}", stderr(&o));
    assert!(!cal_out.exists());
}
