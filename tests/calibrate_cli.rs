//! `fvpm calibrate` end to end on the tiny calibration (`cases/calibration/tiny-d2-d3.toml`: two
//! angles of a ~250-particle block, three impacts each, a few seconds per evaluation).
//!
//! - three evaluations write `calibration.csv` (every point, in order, with its objective and
//!   per-angle rates) and `calibration.json` (state, best point, residual); the objective is
//!   the log-residual formula applied to the evaluation folders' own `summary.json` rates, and
//!   the points are Nelder–Mead's initial simplex;
//! - run again with a larger `max_evaluations`, it reuses the finished evaluation folders
//!   untouched, gives the same first rows and adds the new point; run once more, nothing runs;
//! - a calibration stopped by SIGTERM says `interrupted` and completes when run again; one
//!   stopped by an I/O error says `failed` with the error;
//! - bad input (calibration file, measured table, material values at a corner of the box)
//!   exits 2 with one stderr line naming the file and the key, before anything runs;
//! - every shipped calibration file loads.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant, SystemTime};

const TINY: &str = include_str!("../cases/calibration/tiny-d2-d3.toml");
const TWIN: &str = include_str!("../cases/calibration/tiny-twin-erosion.csv");
const MEASURED: [(f64, f64); 2] = [(30.0, 16.0), (90.0, 151.0)];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fvpm-calibrate-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes the tiny calibration with `max_evaluations = n` and its table into `dir`.
fn tiny_file(dir: &Path, n: usize) -> PathBuf {
    std::fs::write(dir.join("tiny-twin-erosion.csv"), TWIN).unwrap();
    let text = TINY.replacen("max_evaluations = 6\n", &format!("max_evaluations = {n}\n"), 1);
    assert_ne!(text, TINY, "the tiny calibration no longer sets max_evaluations = 6");
    let p = dir.join("tiny.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn calibrate(file: &Path, out: &Path) -> ExitCode {
    fvpm::cli::main_with_args([
        "fvpm".to_owned(),
        "-q".to_owned(),
        "calibrate".to_owned(),
        file.display().to_string(),
        "--out".to_owned(),
        out.display().to_string(),
    ])
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&read(p)).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).and_then(|m| m.modified()).unwrap()
}

const CASES: [&str; 2] = ["erodent.angle_deg=30", "erodent.angle_deg=90"];

/// The summary files of evaluation `k`'s cases.
fn summaries(out: &Path, k: usize) -> Vec<PathBuf> {
    CASES.iter().map(|c| out.join(format!("eval-{k:03}")).join(c).join("summary.json")).collect()
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn a_tiny_calibration_writes_every_point_and_resumes_without_rerunning() {
    let dir = scratch("tiny");
    let out = dir.join("out");
    assert_eq!(calibrate(&tiny_file(&dir, 3), &out), ExitCode::SUCCESS);

    // calibration.csv: the initial simplex of Nelder–Mead, D2 and D3 each stepped by 20 % of
    // its range from the start (0.02, 0.48).
    let csv = read(&out.join("calibration.csv"));
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows[0],
        [
            "evaluation",
            "folder",
            "material.johnson-cook.damage.d2",
            "material.johnson-cook.damage.d3",
            "objective",
            "rms_residual",
            "erosion_rate_mg_per_g_at_30deg",
            "erosion_rate_mg_per_g_at_90deg",
            "status"
        ]
    );
    assert_eq!(rows.len(), 4, "{csv}");
    let num = |s: &str| s.parse::<f64>().unwrap_or_else(|e| panic!("{s:?}: {e}"));
    let points: Vec<(f64, f64)> = rows[1..].iter().map(|r| (num(r[2]), num(r[3]))).collect();
    assert_eq!(points[0], (0.02, 0.48));
    assert!((points[1].0 - 0.029).abs() < 1e-15 && points[1].1 == 0.48, "{points:?}");
    assert!(points[2].0 == 0.02 && (points[2].1 - 0.88).abs() < 1e-15, "{points:?}");
    let mut objectives = Vec::new();
    for (k, r) in rows[1..].iter().enumerate() {
        assert_eq!((r[0], r[1], r[8]), (k.to_string().as_str(), format!("eval-{k:03}").as_str(), "completed"));
        // The objective from the evaluation's own summaries: mean of ln²(max(s, floor)/m).
        let floor = 1e-3 * 16.0;
        let mut j = 0.0;
        for ((angle, m), (summary, column)) in MEASURED.iter().zip(summaries(&out, k).iter().zip([6, 7])) {
            let s = json(summary)["erosion_rate_mg_per_g"].as_f64().unwrap();
            assert_eq!(num(r[column]), s, "angle {angle}: csv rate is not the summary's");
            j += (s.max(floor) / m).ln().powi(2) / 2.0;
        }
        let objective = num(r[4]);
        assert!((objective - j).abs() <= 1e-12 * j.max(1.0), "evaluation {k}: {objective} against {j}");
        assert!((num(r[5]) - objective.sqrt()).abs() < 1e-12);
        objectives.push(objective);
    }

    // calibration.json: the state and the best point with its residual.
    let doc = json(&out.join("calibration.json"));
    assert_eq!(doc["status"], "max_evaluations");
    assert_eq!(doc["converged"], false);
    assert_eq!(doc["evaluations"], 3);
    assert_eq!(doc["residual"], "log");
    assert_eq!(doc["optimiser"]["method"], "nelder-mead");
    let best_k = (0..3).min_by(|&a, &b| objectives[a].total_cmp(&objectives[b])).unwrap();
    let best = &doc["best"];
    assert_eq!(best["evaluation"], best_k);
    assert_eq!(best["folder"], format!("eval-{best_k:03}"));
    assert_eq!(best["objective"].as_f64(), Some(objectives[best_k]));
    assert_eq!(best["parameters"]["material.johnson-cook.damage.d2"].as_f64(), Some(points[best_k].0));
    let pts = best["points"].as_array().unwrap();
    assert_eq!(pts.len(), 2);
    for (p, (angle, m)) in pts.iter().zip(MEASURED) {
        assert_eq!((p["angle_deg"].as_f64(), p["measured_mg_per_g"].as_f64()), (Some(angle), Some(m)));
    }
    // Each evaluation folder is an ordinary sweep folder.
    assert!(read(&out.join("eval-001").join("sweep.csv")).contains("erodent.angle_deg"));

    // Again with one more evaluation: the three finished folders are reused untouched.
    let before: Vec<(PathBuf, SystemTime)> =
        (0..3).flat_map(|k| summaries(&out, k)).map(|p| (p.clone(), mtime(&p))).collect();
    std::thread::sleep(Duration::from_millis(20));
    assert_eq!(calibrate(&tiny_file(&dir, 4), &out), ExitCode::SUCCESS);
    for (p, t) in &before {
        assert_eq!(mtime(p), *t, "{} was run again", p.display());
    }
    let csv4 = read(&out.join("calibration.csv"));
    let lines4: Vec<&str> = csv4.lines().collect();
    assert_eq!(lines4.len(), 5, "{csv4}");
    assert_eq!(lines4[..4], csv.lines().collect::<Vec<_>>()[..], "the first points changed on resume");
    assert!(lines4[4].starts_with("3,eval-003,") && lines4[4].ends_with(",completed"), "{csv4}");
    assert_eq!(json(&out.join("calibration.json"))["evaluations"], 4);

    // And once more: nothing runs, same files.
    let s3: Vec<SystemTime> = summaries(&out, 3).iter().map(|p| mtime(p)).collect();
    let json4 = read(&out.join("calibration.json"));
    assert_eq!(calibrate(&tiny_file(&dir, 4), &out), ExitCode::SUCCESS);
    assert_eq!(summaries(&out, 3).iter().map(|p| mtime(p)).collect::<Vec<_>>(), s3);
    assert_eq!(read(&out.join("calibration.csv")), csv4);
    assert_eq!(read(&out.join("calibration.json")), json4);

    // A changed base case is not silently reused.
    let changed = dir.join("changed.toml");
    std::fs::write(&changed, read(&tiny_file(&dir, 4)).replace("velocity = 150.0", "velocity = 140.0")).unwrap();
    assert_eq!(calibrate(&changed, &out), ExitCode::from(2));
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn a_calibration_stopped_by_sigterm_resumes_to_completion() {
    let dir = scratch("sigterm");
    let file = tiny_file(&dir, 1);
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fvpm"))
        .args(["calibrate", &file.display().to_string(), "--out", &out.display().to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Stop once the first case has a checkpoint after its first impact.
    let first = out.join("eval-000").join(CASES[0]);
    let started = Instant::now();
    while !(first.join("checkpoint.h5").is_file()
        && std::fs::read_to_string(first.join("summary.json")).is_ok_and(|t| t.contains("\"status\": \"running\"")))
    {
        assert!(started.elapsed() < Duration::from_secs(120), "no impact finished in 2 minutes");
        assert!(child.try_wait().unwrap().is_none(), "calibrate ended before it was stopped");
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("interrupted: run the same command again to continue"), "{err}");
    let doc = json(&out.join("calibration.json"));
    assert_eq!(doc["status"], "interrupted", "{doc}");
    assert!(read(&out.join("calibration.csv")).lines().nth(1).is_some_and(|l| l.ends_with(",interrupted")));

    assert_eq!(calibrate(&file, &out), ExitCode::SUCCESS);
    let doc = json(&out.join("calibration.json"));
    assert_eq!((doc["status"].as_str(), doc["evaluations"].as_u64()), (Some("max_evaluations"), Some(1)));
    assert_eq!(doc["best"]["evaluation"], 0);
    let csv = read(&out.join("calibration.csv"));
    assert_eq!(csv.lines().count(), 2, "{csv}");
    assert!(csv.lines().nth(1).is_some_and(|l| l.starts_with("0,eval-000,2e-2,4.8e-1,") && l.ends_with(",completed")));
}

#[test]
fn a_calibration_stopped_by_an_io_error_says_failed_in_its_record() {
    // A file where the first evaluation's folder must go: its sweep cannot start (the same
    // path as a full disk). calibration.json must say why, not stay `running`.
    let dir = scratch("io-error");
    let file = tiny_file(&dir, 1);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("eval-000"), "in the way").unwrap();
    let (code, err) = binary(&["calibrate", &file.display().to_string(), "--out", &out.display().to_string()]);
    assert!(code.is_some_and(|c| c != 0), "exit {code:?}: {err}");
    assert!(err.contains("eval-000"), "{err}");
    let doc = json(&out.join("calibration.json"));
    assert_eq!(doc["status"], "failed", "{doc}");
    assert!(doc["failure"].as_str().is_some_and(|f| f.contains("eval-000")), "{doc}");
}

/// Runs the real binary; returns (exit code, stderr).
fn binary(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fvpm")).args(args).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn bad_calibration_input_exits_2_with_one_line_naming_file_and_key() {
    let dir = scratch("bad");
    let good = read(&tiny_file(&dir, 3));
    let csv_path = dir.join("tiny-twin-erosion.csv").display().to_string();
    // (name, calibration text, measured table text, file named, key named)
    let cases: Vec<(&str, String, &str, &str, &str)> = vec![
        ("unknown-key", format!("colour = \"red\"\n{good}"), TWIN, "calibration", "colour"),
        ("no-max", good.replace("max_evaluations = 3\n", ""), TWIN, "calibration", "max_evaluations"),
        (
            "zero-max",
            good.replace("max_evaluations = 3", "max_evaluations = 0"),
            TWIN,
            "calibration",
            "max_evaluations",
        ),
        ("bounds", good.replace("max = 0.05", "max = 0.001"), TWIN, "calibration", "material.johnson-cook.damage.d2"),
        ("start", good.replace("start = 0.48", "start = 2.5"), TWIN, "calibration", "material.johnson-cook.damage.d3"),
        (
            "angle",
            good.replace("\"material.johnson-cook.damage.d3\"", "\"erodent.angle_deg\""),
            TWIN,
            "calibration",
            "erodent.angle_deg",
        ),
        (
            "unknown-material-key",
            good.replace("\"material.johnson-cook.damage.d3\"", "\"material.johnson-cook.damage.dd3\""),
            TWIN,
            "calibration",
            "material.johnson-cook.damage.dd3",
        ),
        (
            "material-range-at-min",
            good.replace(
                "key = \"material.johnson-cook.damage.d3\"\nmin = 0.0\nmax = 2.0\nstart = 0.48",
                "key = \"material.johnson-cook.n\"\nmin = -0.5\nmax = 1.0\nstart = 0.34",
            ),
            TWIN,
            "calibration",
            "material.johnson-cook.n",
        ),
        ("residual", good.replace("residual = \"log\"", "residual = \"squared\""), TWIN, "calibration", "residual"),
        ("missing-csv", good.replace("tiny-twin-erosion.csv", "nothing-here.csv"), TWIN, "nothing-here.csv", "file"),
        ("csv-column", good.clone(), "angle_deg,rate\n30,1\n", "csv", "line 1, rate"),
        ("csv-angle", good.clone(), "angle_deg,erosion_rate_mg_per_g\n30,1\n120,2\n", "csv", "line 3, angle_deg"),
        ("csv-rate", good.clone(), "angle_deg,erosion_rate_mg_per_g\n30,-1\n", "csv", "line 2, erosion_rate_mg_per_g"),
        ("csv-empty", good.clone(), "# nothing\n", "csv", "header"),
    ];
    for (name, text, table, file, key) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, &text).unwrap();
        std::fs::write(dir.join("tiny-twin-erosion.csv"), table).unwrap();
        let p = path.display().to_string();
        let out = dir.join(format!("{name}-out"));
        let (code, stderr) = binary(&["calibrate", &p, "--out", &out.display().to_string()]);
        assert_eq!(code, Some(2), "{name}: exit {code:?}: {stderr}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{name}: {stderr}");
        let named = match file {
            "calibration" => p.clone(),
            "csv" => csv_path.clone(),
            other => dir.join(other).display().to_string(),
        };
        assert!(lines[0].starts_with(&format!("{named}: ")), "{name}: {:?} does not start with {named}", lines[0]);
        assert!(lines[0].contains(key), "{name}: {:?} does not name {key}", lines[0]);
        assert!(!out.exists(), "{name}: {} was created", out.display());
    }
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn shipped_calibration_files_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases").join("calibration");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let c = fvpm::case::calibration::load_calibration(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(!c.parameters.is_empty() && !c.measured.is_empty(), "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 2, "expected the tiny and the study calibration in {}", dir.display());
    let study = fvpm::case::calibration::load_calibration(&dir.join("study-jc-damage.toml")).unwrap();
    assert_eq!(study.measured.iter().map(|m| m.angle_deg).collect::<Vec<_>>(), [15.0, 30.0, 45.0, 60.0, 90.0]);
    assert_eq!(study.start(), [0.27, 0.48]);
}
