//! `fvpm correlations` on the command line: a table for given conditions, and bad constants
//! files or arguments give exit code 2 with the one-line `file: key: reason` message.

use std::path::PathBuf;
use std::process::{Command, ExitCode};

fn temp_file(name: &str, content: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fvpm-correlations-cli-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot create {}: {e}", dir.display());
    }
    let path = dir.join(name);
    if let Err(e) = std::fs::write(&path, content) {
        panic!("cannot write {}: {e}", path.display());
    }
    path
}

fn in_process(args: &[&str]) -> ExitCode {
    fvpm::cli::main_with_args(args.iter().copied())
}

fn binary(args: &[&str]) -> (Option<i32>, String, String) {
    match Command::new(env!("CARGO_BIN_EXE_fvpm")).args(args).output() {
        Ok(out) => (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        ),
        Err(e) => panic!("cannot run fvpm: {e}"),
    }
}

const DEFAULT: &str = fvpm::correlations::DEFAULT_CONSTANTS_TOML;

/// (name, constants file text, key the message must name).
fn broken() -> Vec<(&'static str, String, &'static str)> {
    vec![
        ("negative-k", DEFAULT.replace("k = 2.0 ", "k = -2.0 "), "finnie.k"),
        ("unknown-key", DEFAULT.replace("psi = 2.0", "psi = 2.0\nspeed = 1.0"), "finnie.speed"),
        ("missing-key", DEFAULT.replace("cutting_wear_factor = 4.0e10", ""), "bitter.cutting_wear_factor"),
        (
            "wrong-type",
            DEFAULT.replace("fatigue_exponent = 0.5", "fatigue_exponent = \"half\""),
            "dong.fatigue_exponent",
        ),
        (
            "exponent-above-1",
            DEFAULT.replace("cutting_exponent = 0.8", "cutting_exponent = 1.5"),
            "dong.cutting_exponent",
        ),
        ("poisson-half", DEFAULT.replacen("poisson_ratio = 0.31", "poisson_ratio = 0.5", 1), "target.poisson_ratio"),
        ("syntax", format!("{DEFAULT}\n[finnie\n"), "line "),
    ]
}

#[test]
fn bad_constants_file_exits_2_naming_file_and_key() {
    for (name, text, key) in broken() {
        let path = temp_file(&format!("{name}.toml"), &text);
        let p = path.to_string_lossy().into_owned();
        let args = ["fvpm", "correlations", "--velocity", "55", "--angle-deg", "30", "--constants", p.as_str()];
        assert_eq!(in_process(&args), ExitCode::from(2), "{name}: in-process exit code, expected 2");
        match fvpm::correlations::load_constants(&path) {
            Ok(_) => panic!("{name}: accepted"),
            Err(e) => {
                let line = e.to_string();
                assert!(line.starts_with(&format!("{p}: {key}")), "{name}: {line:?} should start with {p}: {key}");
                assert!(!line.contains('\n'), "{name}: multi-line {line:?}");
            }
        }
        let (code, stdout, stderr) = binary(&args[1..]);
        assert_eq!(code, Some(2), "{name}: binary exit code {code:?}, expected 2; stderr {stderr}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{name}: expected one stderr line, got {lines:?}");
        assert!(lines[0].starts_with(&format!("{p}: {key}")), "{name}: {:?}", lines[0]);
        assert!(stdout.is_empty(), "{name}: stdout {stdout:?}");
    }
}

#[test]
fn missing_constants_file_exits_2() {
    let args = ["fvpm", "correlations", "--velocity", "55", "--angle-deg", "30", "--constants", "/nonexistent/c.toml"];
    assert_eq!(in_process(&args), ExitCode::from(2));
}

#[test]
fn bad_conditions_exit_2() {
    for (args, flag) in [
        (vec!["correlations", "--velocity", "0", "--angle-deg", "30"], "--velocity"),
        (vec!["correlations", "--velocity", "55", "--angle-deg", "95"], "--angle-deg"),
        (vec!["correlations", "--velocity", "55", "--angle-deg", "30", "--diameter", "-1"], "--diameter"),
    ] {
        let (code, _, stderr) = binary(&args);
        assert_eq!(code, Some(2), "{args:?}: exit {code:?}");
        assert!(stderr.starts_with(&format!("command line: {flag}: ")), "{args:?}: {stderr}");
    }
}

#[test]
fn conditions_print_a_table_of_every_model_in_mg_per_g() {
    let (code, stdout, stderr) = binary(&["correlations", "--velocity", "55", "--angle-deg", "30"]);
    assert_eq!(code, Some(0), "exit {code:?}: {stderr}");
    for model in ["finnie", "bitter", "semi_empirical", "dong"] {
        let line = stdout.lines().find(|l| {
            l.split_whitespace().collect::<Vec<_>>().first() == Some(&model) && l.split_whitespace().count() == 2
        });
        let value = line.and_then(|l| l.split_whitespace().last()).and_then(|v| v.parse::<f64>().ok());
        match value {
            Some(v) => assert!(v > 0.0 && v < 10.0, "{model}: {v} mg/g out of the plausible range"),
            None => panic!("no numeric line for {model} in:\n{stdout}"),
        }
    }
    // The printed Finnie value is the library's, in mg/g.
    let c = match fvpm::correlations::Constants::builtin() {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    let e = fvpm::correlations::finnie::erosion(55.0, 30f64.to_radians(), c.target.density, &c.finnie);
    let shown = format!("{:.4}", fvpm::correlations::kg_per_kg_to_mg_per_g(e));
    assert!(
        stdout.lines().any(|l| l.starts_with("finnie ") && l.ends_with(&shown)),
        "expected finnie {shown} in:\n{stdout}"
    );
}
