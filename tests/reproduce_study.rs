//! `scripts/reproduce-study --only models` on a tiny stand-in study (`cases/tests/study/`: two
//! models x two angles, one impact of a few-hundred-particle block each).
//!
//! - a study left half done (the first two cases only, as a stopped session leaves it, via
//!   `fvpm sweep --first 2`) is continued by the script: the two finished cases are skipped, the
//!   other two run, and all four end `completed` in `sweep.csv`;
//! - running the script again runs nothing (every case skipped) and leaves the summaries
//!   untouched;
//! - the figures (`study/figures/*.png`, real PNG files) and the comparison page are written,
//!   the page listing every run.
//!
//! Needs the Python of the postprocess scripts (`FVPM_PYTHON`, default `.venv/bin/python` with
//! matplotlib and numpy, as `scripts/install-deps` makes it); `FVPM_SKIP_PYTHON=1` skips it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn python() -> Option<PathBuf> {
    if std::env::var("FVPM_SKIP_PYTHON").as_deref() == Ok("1") {
        eprintln!("reproduce_study: skipped because FVPM_SKIP_PYTHON=1");
        return None;
    }
    let py = std::env::var_os("FVPM_PYTHON").map(PathBuf::from).unwrap_or_else(|| root().join(".venv/bin/python"));
    assert!(
        py.exists(),
        "Python interpreter {} not found: run scripts/install-deps, or point FVPM_PYTHON at one with matplotlib \
         and numpy; set FVPM_SKIP_PYTHON=1 to skip this test deliberately",
        py.display()
    );
    Some(py)
}

/// Runs the script on the tiny study into `dir`; returns its stderr.
fn reproduce(dir: &Path, py: &Path) -> String {
    let out = Command::new(root().join("scripts/reproduce-study"))
        .args(["--only", "models", "--cases-dir", "cases/tests/study", "--out"])
        .arg(dir.join("study"))
        .arg("--page")
        .arg(dir.join("study.md"))
        .env("FVPM_BIN", env!("CARGO_BIN_EXE_fvpm"))
        .env("FVPM_PYTHON", py)
        .env("FVPM_SKIP_MPI", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "reproduce-study failed ({}):\n{err}", out.status);
    err
}

fn statuses(csv: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(csv).unwrap();
    text.lines().skip(1).map(|l| l.rsplit(',').next().unwrap().to_owned()).collect()
}

#[test]
fn a_stopped_study_is_continued_skipping_finished_cases_and_writes_its_figures_and_page() {
    let Some(py) = python() else { return };
    let dir = std::env::temp_dir().join(format!("fvpm-reproduce-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sweep_dir = dir.join("study/models");

    // Half a study: the first two cases only; the other two stay pending.
    let out = Command::new(env!("CARGO_BIN_EXE_fvpm"))
        .current_dir(root())
        .args(["sweep", "cases/tests/study/models.toml", "--first", "2", "--threads", "1", "--out"])
        .arg(&sweep_dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(statuses(&sweep_dir.join("sweep.csv")), ["completed", "completed", "pending", "pending"]);
    let first_summary = sweep_dir.join("erodent.angle_deg=90,target.model=johnson-cook/summary.json");
    let written = std::fs::metadata(&first_summary).unwrap().modified().unwrap();

    let err = reproduce(&dir, &py);
    assert!(err.contains("2 skipped as completed, 2 to run"), "{err}");
    assert_eq!(statuses(&sweep_dir.join("sweep.csv")), ["completed"; 4]);
    assert_eq!(std::fs::metadata(&first_summary).unwrap().modified().unwrap(), written);

    let err = reproduce(&dir, &py);
    assert!(err.contains("4 skipped as completed, 0 to run"), "{err}");

    for png in ["fig2-5-models.png", "fig2-5-models_failure.png"] {
        let bytes = std::fs::read(dir.join("study/figures").join(png)).unwrap();
        assert!(bytes.len() > 1000 && bytes.starts_with(b"\x89PNG"), "{png}: not a PNG of some size");
    }
    let page = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(
        page.contains("## The study's five results") && page.contains("(study/figures/fig2-5-models.png)"),
        "{page}"
    );
    let rows = page.lines().filter(|l| l.starts_with("| models | `erodent.angle_deg=")).count();
    assert_eq!(rows, 4, "{page}");
    let _ = std::fs::remove_dir_all(&dir);
}
