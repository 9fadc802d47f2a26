//! Every shipped case and sweep file parses, validates and passes `fvpm check`.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => {
            rd.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect()
        }
        Err(e) => panic!("cannot list {}: {e}", dir.display()),
    };
    files.sort();
    files
}

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("cases")
}

#[test]
fn every_case_file_validates() {
    let cases = files_in(&cases_dir());
    assert!(cases.len() >= 2, "too few case files: {cases:?}");
    for path in &cases {
        if let Err(e) = fvpm::case::load_case(path) {
            panic!("{e}");
        }
    }
    let sweeps = files_in(&cases_dir().join("sweeps"));
    for name in ["angle-curve.toml", "friction.toml", "damage-sets.toml", "velocity.toml"] {
        assert!(sweeps.iter().any(|p| p.ends_with(name)), "missing sweep {name}");
    }
    for path in &sweeps {
        match fvpm::case::sweep::load_sweep(path) {
            Ok(s) => assert!(!s.cases.is_empty(), "{}: no cases", path.display()),
            Err(e) => panic!("{e}"),
        }
    }
}

#[test]
fn shipped_sweeps_expand_to_the_study() {
    let load = |name: &str| match fvpm::case::sweep::load_sweep(&cases_dir().join("sweeps").join(name)) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let angle = load("angle-curve.toml");
    assert_eq!(angle.cases.len(), 15);
    assert_eq!(angle.cases[0].name, "target.model=linear-hardening,erodent.angle_deg=15");
    // The study's model curves are frictionless and its erodent translates.
    assert!(angle.cases.iter().all(|c| c.case.erodent.friction == 0.0 && !c.case.erodent.rotation));
    // Fig. 6: μ ∈ {0, 0.25, 0.5, 1.0} for C-S and J-C at five angles.
    let friction = load("friction.toml");
    assert_eq!(friction.cases.len(), 40);
    let mut mus: Vec<f64> = friction.cases.iter().map(|c| c.case.erodent.friction).collect();
    mus.dedup();
    mus.sort_by(f64::total_cmp);
    mus.dedup();
    assert_eq!(mus, [0.0, 0.25, 0.5, 1.0]);
    let sets = load("damage-sets.toml");
    assert_eq!(sets.cases.len(), 20);
    // Set C (index 3) at 90°: D2 = 0.20, D3 = 1.5.
    let c = &sets.cases[19].case;
    let damage = c.material.get("johnson-cook").and_then(|t| t.get("damage"));
    assert_eq!(damage.and_then(|d| d.get("d2")).and_then(toml::Value::as_float), Some(0.20));
    assert_eq!(damage.and_then(|d| d.get("d3")).and_then(toml::Value::as_float), Some(1.5));
    assert_eq!(c.erodent.angle_deg, 90.0);
    assert!(load("velocity.toml").cases.iter().all(|c| c.case.erodent.angle_deg == 45.0));
}

#[test]
fn every_case_file_passes_fvpm_check() {
    for path in files_in(&cases_dir()) {
        let p = path.to_string_lossy().into_owned();
        assert_eq!(fvpm::cli::main_with_args(["fvpm", "check", p.as_str()]), ExitCode::SUCCESS, "{p}");
    }
}

#[test]
fn check_prints_a_resolved_case_that_re_reads_to_the_same_case() {
    let path = cases_dir().join("quickstart.toml");
    let out = match Command::new(env!("CARGO_BIN_EXE_fvpm")).arg("check").arg(&path).output() {
        Ok(out) => out,
        Err(e) => panic!("cannot run fvpm: {e}"),
    };
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stderr.is_empty(), "check wrote to stderr: {}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    for needle in ["finest_spacing = 1e-5", "youngs_modulus = 4.1e11", "kappa", "[steady]", "# particles: ~"] {
        assert!(stdout.contains(needle), "check output lacks {needle:?}:\n{stdout}");
    }
    let reread = fvpm::case::parse_case_str(&stdout, "stdout");
    let original = fvpm::case::load_case(&path);
    assert_eq!(reread, original);
}

#[test]
fn built_in_quickstart_is_the_shipped_file() {
    let shipped = std::fs::read_to_string(cases_dir().join("quickstart.toml")).unwrap_or_default();
    assert_eq!(fvpm::case::QUICKSTART, shipped);
}

/// The study's sweeps (`cases/study/*.toml`, run by `scripts/reproduce-study`): no case is run
/// twice across them (postprocess/study.py merges shared runs), every case stops at its first
/// steady verdict with its interval within ± 50 % or after its budget of 600 impacts, and the
/// first cases of each, as many as the script's first pass runs, are the issue's "first
/// complete set".
#[test]
fn the_study_files_run_no_case_twice_and_begin_with_the_first_complete_set() {
    let dir = cases_dir().join("study");
    let script =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/reproduce-study")).unwrap();
    let first_pass = script.lines().find(|l| l.contains("for s in models:")).expect("the script's first pass");
    let first: Vec<(String, usize)> = first_pass
        .split_whitespace()
        .filter_map(|w| w.split_once(':'))
        .filter_map(|(n, k)| Some((n.to_owned(), k.trim_end_matches(';').parse().ok()?)))
        .collect();
    let mut all = Vec::new();
    let mut first_cases = Vec::new();
    for name in ["models", "damage-sets", "damage-friction", "friction", "velocity", "velocity-friction", "resolution"]
    {
        let sweep = match fvpm::case::sweep::load_sweep(&dir.join(format!("{name}.toml"))) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let k = first.iter().find(|(n, _)| n == name).map_or(0, |(_, k)| *k);
        for (i, c) in sweep.cases.into_iter().enumerate() {
            let st = &c.case.steady;
            assert!(
                st.early_stop && st.early_stop_relative_ci == 0.5 && c.case.erodent.impacts == 600,
                "{name}/{}",
                c.name
            );
            if i < k {
                first_cases.push(c.case.clone());
            }
            all.push((format!("{name}/{}", c.name), c.case));
        }
    }
    assert_eq!(all.len(), 15 + 15 + 10 + 20 + 12 + 4 + 4);
    for (i, (a, ca)) in all.iter().enumerate() {
        for (b, cb) in &all[i + 1..] {
            assert!(ca != cb, "{a} and {b} are the same run");
        }
    }
    let d3 = |c: &fvpm::case::ResolvedCase| {
        c.material
            .get("johnson-cook")
            .and_then(|t| t.get("damage"))
            .and_then(|d| d.get("d3"))
            .and_then(toml::Value::as_float)
    };
    let has = |model: &str, angle: f64, mu: f64, v: f64, set: Option<f64>| {
        first_cases.iter().any(|c| {
            c.target.model == model
                && c.erodent.angle_deg == angle
                && c.erodent.friction == mu
                && c.erodent.velocity == v
                && d3(c) == set
        })
    };
    // The three models at 45° (μ = 0); J-C set B at all five angles; J-C μ = 0 vs 1.0 at 30°;
    // set B at three speeds.
    for m in ["linear-hardening", "cowper-symonds", "johnson-cook"] {
        assert!(has(m, 45.0, 0.0, 55.0, None), "{m} at 45°");
    }
    for a in [15.0, 30.0, 45.0, 60.0, 90.0] {
        assert!(has("johnson-cook", a, 0.0, 55.0, Some(1.2)), "set B at {a}°");
    }
    assert!(has("johnson-cook", 30.0, 0.0, 55.0, None) && has("johnson-cook", 30.0, 1.0, 55.0, None));
    for v in [55.0, 70.0, 85.0] {
        assert!(has("johnson-cook", 45.0, 0.0, v, Some(1.2)), "set B at {v} m/s");
    }
    assert_eq!(first_cases.len(), 12);
}
