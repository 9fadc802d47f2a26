//! The sweep figure scripts (`postprocess/plot_angle_curve.py`, `plot_friction.py`,
//! `plot_damage_sets.py`, `plot_velocity.py`) on synthetic `sweep.csv` tables written with the
//! runner's own header and quoting (`fvpm::run::sweep_runner`).
//!
//! Each script must write a non-empty PNG and a CSV of the plotted numbers beside it, leave out
//! cases that are not completed, and `plot_velocity.py` must recover known power-law exponents
//! (erosion = c·vⁿ·(1 + noise)) within the interval it reports.
//!
//! The interpreter is `FVPM_PYTHON` (default `.venv/bin/python` at the crate root, with
//! matplotlib and numpy). Without it the tests fail and say how to create it; set
//! `FVPM_SKIP_PYTHON=1` to skip them deliberately.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

use fvpm::run::sweep_runner::{csv_field, sweep_csv_header, RESULT_COLUMNS};

fn python() -> Option<PathBuf> {
    if std::env::var("FVPM_SKIP_PYTHON").as_deref() == Ok("1") {
        eprintln!("postprocess_figures: skipped because FVPM_SKIP_PYTHON=1");
        return None;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let py = std::env::var_os("FVPM_PYTHON").map(PathBuf::from).unwrap_or_else(|| root.join(".venv/bin/python"));
    assert!(
        py.exists(),
        "Python interpreter {} not found. Create it with\n  python3 -m venv {} && {}/bin/pip install matplotlib numpy\n\
         or point FVPM_PYTHON at an interpreter with matplotlib and numpy;\n\
         set FVPM_SKIP_PYTHON=1 to skip this test deliberately.",
        py.display(),
        root.join(".venv").display(),
        root.join(".venv").display(),
    );
    Some(py)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fvpm-figures-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One synthetic case: axis values (as written in the CSV) and result fields.
struct Row {
    values: Vec<String>,
    rate: f64,
    ci: f64,
    work: f64,
    stress: f64,
    strain: f64,
    status: &'static str,
}

impl Row {
    fn completed(values: Vec<String>, rate: f64, x: f64) -> Self {
        Row {
            values,
            rate,
            ci: 0.1 * rate,
            work: 2e8 + 1e6 * x,
            stress: 1.5e9 + 1e6 * x,
            strain: 0.18 + 0.001 * x,
            status: "completed",
        }
    }
}

/// A `sweep.csv` text with the runner's header for `keys` (case names as the runner makes them).
fn sweep_csv(keys: &[&str], rows: &[Row]) -> String {
    let keys: Vec<String> = keys.iter().map(|s| (*s).to_owned()).collect();
    let mut s = sweep_csv_header(&keys).iter().map(|h| csv_field(h)).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in rows {
        let name = keys.iter().zip(&r.values).map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(",");
        let mut f = vec![csv_field(&name)];
        f.extend(r.values.iter().map(|v| csv_field(v)));
        if r.status == "completed" {
            f.extend([
                format!("{:e}", r.rate),
                format!("{:e}", r.ci),
                "true".into(),
                "20".into(),
                "200".into(),
                format!("{:e}", r.work),
                format!("{:e}", r.stress),
                format!("{:e}", r.strain),
            ]);
        } else {
            f.extend(std::iter::repeat_n(String::new(), RESULT_COLUMNS.len() - 1));
        }
        f.push(r.status.to_owned());
        s.push_str(&f.join(","));
        s.push('\n');
    }
    s
}

/// Minimal CSV reader (quoted fields with doubled quotes); returns header and rows.
fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut records = Vec::new();
    let (mut field, mut record, mut quoted) = (String::new(), Vec::new(), false);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => record.push(std::mem::take(&mut field)),
            (false, '\r') => {}
            (false, '\n') => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
            }
            (false, c) => field.push(c),
        }
    }
    if !field.is_empty() || !record.is_empty() {
        record.push(field);
        records.push(record);
    }
    let header = records.remove(0);
    (header, records)
}

/// Runs `postprocess/<script> csv out.png`; checks the PNG and returns the parsed CSV beside it.
fn run_script(py: &Path, script: &str, csv_text: &str, dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let csv = dir.join("sweep.csv");
    std::fs::write(&csv, csv_text).unwrap();
    let png = dir.join("fig.png");
    let out = Command::new(py)
        .arg(root.join("postprocess").join(script))
        .arg(&csv)
        .arg(&png)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", py.display()));
    assert!(
        out.status.success(),
        "{script} failed: {}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    check_png(&png);
    let text = std::fs::read_to_string(dir.join("fig.csv")).unwrap();
    parse_csv(&text)
}

fn check_png(png: &Path) {
    let bytes = std::fs::read(png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{} is not a PNG", png.display());
    assert!(bytes.len() > 10_000, "{} suspiciously small ({} bytes)", png.display(), bytes.len());
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|e| panic!("{s:?}: {e}"))
}

const ANGLES: [i32; 5] = [15, 30, 45, 60, 90];

fn angle_factor(a: i32) -> f64 {
    let r = f64::from(a).to_radians();
    (2.0 * r).sin() + 0.3
}

/// A row that is not completed: the scripts must leave it out.
fn pending(values: Vec<String>) -> Row {
    Row { values, rate: 0.0, ci: 0.0, work: 0.0, stress: 0.0, strain: 0.0, status: "failed" }
}

#[test]
fn angle_curve_plots_every_model_and_the_failure_figure() {
    let Some(py) = python() else { return };
    let dir = scratch("angle");
    let mut rows = Vec::new();
    for (m, scale) in [("linear-hardening", 10.0), ("cowper-symonds", 1.2), ("johnson-cook", 1.0)] {
        for a in ANGLES {
            rows.push(Row::completed(vec![m.into(), a.to_string()], scale * angle_factor(a), f64::from(a)));
        }
    }
    rows.push(pending(vec!["johnson-cook".into(), "75".into()]));
    let (h, r) =
        run_script(&py, "plot_angle_curve.py", &sweep_csv(&["target.model", "erodent.angle_deg"], &rows), &dir);
    assert_eq!(r.len(), 15, "{r:?}");
    let (s, a, e) = (col(&h, "series"), col(&h, "angle_deg"), col(&h, "erosion_rate_mg_per_g"));
    let lh: Vec<&Vec<String>> = r.iter().filter(|x| x[s] == "L-H").collect();
    assert_eq!(lh.len(), 5);
    assert_eq!(num(&lh[2][a]), 45.0);
    assert!((num(&lh[2][e]) - 10.0 * angle_factor(45)).abs() < 1e-9);
    assert!(r.iter().all(|x| num(&x[a]) != 75.0), "a failed case was plotted");

    check_png(&dir.join("fig_failure.png"));
    let text = std::fs::read_to_string(dir.join("fig_failure.csv")).unwrap();
    let (fh, fr) = parse_csv(&text);
    assert_eq!(fr.len(), 15);
    let w = col(&fh, "mean_plastic_work_density_at_failure_J_per_m3");
    assert!((num(&fr[0][w]) - (2e8 + 15e6)).abs() < 1.0, "{:?}", fr[0]);
    col(&fh, "mean_ultimate_stress_Pa");
    col(&fh, "mean_failure_plastic_strain");
}

#[test]
fn friction_plots_one_panel_per_model_and_curve_per_mu() {
    let Some(py) = python() else { return };
    let dir = scratch("friction");
    let mut rows = Vec::new();
    for m in ["cowper-symonds", "johnson-cook"] {
        for mu in ["0.0", "0.5", "1.0"] {
            for a in ANGLES {
                let rate = (0.2 + num(mu)) * angle_factor(a);
                rows.push(Row::completed(vec![m.into(), mu.into(), a.to_string()], rate, f64::from(a)));
            }
        }
    }
    let keys = ["target.model", "erodent.friction", "erodent.angle_deg"];
    let (h, r) = run_script(&py, "plot_friction.py", &sweep_csv(&keys, &rows), &dir);
    assert_eq!(r.len(), 30);
    let (p, f) = (col(&h, "panel"), col(&h, "friction"));
    assert_eq!(r.iter().filter(|x| x[p] == "J-C" && num(&x[f]) == 1.0).count(), 5);
}

#[test]
fn damage_sets_are_named_as_in_the_study() {
    let Some(py) = python() else { return };
    let dir = scratch("damage");
    let mut rows = Vec::new();
    for (d2, d3) in [("0.27", "0.48"), ("0.27", "0.96"), ("0.27", "1.2"), ("0.2", "1.5")] {
        for a in ANGLES {
            let mut row = Row::completed(vec![d2.into(), d3.into(), a.to_string()], num(d3) * angle_factor(a), 0.0);
            row.strain = 0.18 + 0.1 * num(d3) * f64::from(a) / 90.0;
            rows.push(row);
        }
    }
    let keys = ["material.johnson-cook.damage.d2", "material.johnson-cook.damage.d3", "erodent.angle_deg"];
    let (h, r) = run_script(&py, "plot_damage_sets.py", &sweep_csv(&keys, &rows), &dir);
    assert_eq!(r.len(), 20);
    let s = col(&h, "series");
    for set in ["set original", "set A", "set B", "set C"] {
        assert_eq!(r.iter().filter(|x| x[s].starts_with(set)).count(), 5, "{set}: {r:?}");
    }
    let ef = col(&h, "mean_failure_plastic_strain");
    let b90 = r.iter().find(|x| x[s].starts_with("set B") && x[col(&h, "angle_deg")] == "90.0").unwrap();
    assert!((num(&b90[ef]) - 0.30).abs() < 1e-9, "{b90:?}");
}

#[test]
fn velocity_fit_recovers_known_exponents_within_its_interval() {
    let Some(py) = python() else { return };
    let dir = scratch("velocity");
    let speeds: [f64; 5] = [30.0, 40.0, 55.0, 70.0, 85.0];
    // Fixed "noise" (a few per cent), different for each set.
    let noise = [[0.03, -0.02, 0.04, -0.05, 0.01], [-0.04, 0.02, 0.0, 0.03, -0.02], [0.02, 0.05, -0.03, -0.01, 0.02]];
    let sets: [(&str, &str, f64, f64); 3] =
        [("0.27", "0.48", 2.35, 1.0e-3), ("0.27", "1.2", 2.0, 5.0e-3), ("0.2", "1.5", 3.1, 2.0e-5)];
    let mut rows = Vec::new();
    for ((d2, d3, n, c), eps) in sets.iter().zip(&noise) {
        for (v, e) in speeds.iter().zip(eps) {
            let rate = c * v.powf(*n) * (1.0 + e);
            rows.push(Row::completed(vec![(*d2).into(), (*d3).into(), format!("{v:?}")], rate, 0.0));
        }
    }
    rows.push(pending(vec!["0.27".into(), "0.48".into(), "100.0".into()]));
    let keys = ["material.johnson-cook.damage.d2", "material.johnson-cook.damage.d3", "erodent.velocity"];
    let (h, r) = run_script(&py, "plot_velocity.py", &sweep_csv(&keys, &rows), &dir);
    assert_eq!(r.len(), 15, "{r:?}");
    let (s, ex, ci, np) = (col(&h, "series"), col(&h, "exponent"), col(&h, "exponent_ci"), col(&h, "n_points"));
    for ((d2, d3, n, _), label) in sets.iter().zip(["set original", "set B", "set C"]) {
        let rows_of: Vec<&Vec<String>> = r.iter().filter(|x| x[s].starts_with(label)).collect();
        assert_eq!(rows_of.len(), 5, "{label} ({d2}, {d3}): {r:?}");
        let (fit, half) = (num(&rows_of[0][ex]), num(&rows_of[0][ci]));
        assert_eq!(num(&rows_of[0][np]), 5.0);
        assert!(half > 0.0 && half < 0.5, "{label}: interval ±{half} is not a useful interval");
        assert!((fit - n).abs() <= half, "{label}: fitted {fit} ± {half}, true {n}");
        assert!((fit - n).abs() < 0.2, "{label}: fitted {fit}, true {n}");
    }
}

/// `postprocess/report.py SWEEP_DIR` on a synthetic sweep (3 models × 5 angles, one case
/// failed, one not steady): the rate figure plots the completed cases against the numeric
/// axis (angle) with the rates given, the erosion figure and `index.md` exist, and the index
/// lists every case with its status.
#[test]
fn the_sweep_report_plots_the_rates_against_the_numeric_axis_and_lists_every_case() {
    let Some(py) = python() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("sweep-report");
    let mut rows = Vec::new();
    let models = ["linear-hardening", "cowper-symonds", "johnson-cook"];
    for (m, model) in models.iter().enumerate() {
        for a in [15, 30, 45, 60, 90] {
            rows.push(Row::completed(vec![(*model).into(), a.to_string()], 1.0 + m as f64 + 0.01 * f64::from(a), 0.0));
        }
    }
    rows[14] = pending(vec!["johnson-cook".into(), "90".into()]);
    let keys = ["target.model", "erodent.angle_deg"];
    let mut text = sweep_csv(&keys, &rows);
    // One case not steady: its rate is still plotted (hollow), its `steady` column false.
    text = text.replacen(",true,", ",false,", 1);
    std::fs::write(dir.join("sweep.csv"), &text).unwrap();
    let out = Command::new(py).arg(root.join("postprocess/report.py")).arg(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rep = dir.join("report");
    for png in ["rates.png", "erosion.png"] {
        let len = std::fs::metadata(rep.join(png)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 10_000, "{png}: {len} bytes");
    }
    let (h, r) = parse_csv(&std::fs::read_to_string(rep.join("rates.csv")).unwrap());
    assert_eq!(r.len(), 14, "the completed cases only: {r:?}");
    let (x, y, st) = (col(&h, "erodent.angle_deg"), col(&h, "erosion_rate_mg_per_g"), col(&h, "steady"));
    for (m, model) in ["L-H", "C-S", "J-C"].iter().enumerate() {
        for row in r.iter().filter(|row| row[0].contains(model)) {
            let want = 1.0 + m as f64 + 0.01 * num(&row[x]);
            assert!((num(&row[y]) - want).abs() < 1e-12, "{model}: {row:?}");
        }
    }
    assert_eq!(r.iter().filter(|row| row[st] == "False").count(), 1, "one case not steady: {r:?}");
    let index = std::fs::read_to_string(rep.join("index.md")).unwrap();
    assert!(index.contains("15 cases, 14 completed"), "{index}");
    assert!(index.contains("| target.model=johnson-cook,erodent.angle_deg=90 | failed |"), "{index}");
    assert!(index.contains("](rates.png)") && index.contains("](erosion.png)"), "{index}");
}
