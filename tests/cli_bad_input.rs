//! Bad input never panics: every broken case gives exit code 2 and exactly one stderr line
//! `file: key: reason` that starts with the file and names the key.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// (name, case file content, expected key in the message).
const BROKEN: &[(&str, &str, &str)] = &[
    ("syntax", "[target\nlevels = 3\n", "line 1, column"),
    ("duplicate-key", "[erodent]\nvelocity = 1.0\nvelocity = 2.0\n", "line 3, column"),
    ("unknown-top-level", "[wind]\nspeed = 3.0\n", "wind"),
    ("unknown-nested", "[erodent]\nvelocty = 55.0\n", "erodent.velocty"),
    ("wrong-type-string", "[erodent]\nvelocity = \"fast\"\n", "erodent.velocity"),
    ("wrong-type-float-for-int", "[target]\nlevels = 2.5\n", "target.levels"),
    ("section-as-value", "target = 3\n", "target"),
    ("unknown-model", "[target]\nmodel = \"mooney-rivlin\"\n", "target.model"),
    ("negative-velocity", "[erodent]\nvelocity = -55\n", "erodent.velocity"),
    ("zero-velocity", "[erodent]\nvelocity = 0.0\n", "erodent.velocity"),
    ("zero-diameter", "[erodent]\ndiameter = 0.0\n", "erodent.diameter"),
    ("negative-density", "[erodent]\ndensity = -3100.0\n", "erodent.density"),
    ("zero-spacing", "[target]\nfinest_spacing = 0.0\n", "target.finest_spacing"),
    ("angle-zero", "[erodent]\nangle_deg = 0\n", "erodent.angle_deg"),
    ("angle-95", "[erodent]\nangle_deg = 95\n", "erodent.angle_deg"),
    ("angle-nan", "[erodent]\nangle_deg = nan\n", "erodent.angle_deg"),
    ("velocity-inf", "[erodent]\nvelocity = inf\n", "erodent.velocity"),
    ("poisson-half", "[erodent]\npoisson_ratio = 0.5\n", "erodent.poisson_ratio"),
    ("youngs-zero", "[erodent]\nyoungs_modulus = 0.0\n", "erodent.youngs_modulus"),
    ("youngs-negative", "[erodent]\nyoungs_modulus = -4.1e11\n", "erodent.youngs_modulus"),
    ("levels-zero", "[target]\nlevels = 0\n", "target.levels"),
    ("levels-negative", "[target]\nlevels = -1\n", "target.levels"),
    ("friction-negative", "[erodent]\nfriction = -0.1\n", "erodent.friction"),
    ("kappa-small", "[target]\nkappa = 0.5\n", "target.kappa"),
    ("block-too-small", "[target]\nfine_width = 5.0e-5\n", "target.fine_width"),
    ("block-too-shallow", "[target]\nfine_depth = 1.0e-5\n", "target.fine_depth"),
    ("impacts-zero", "[erodent]\nimpacts = 0\n", "erodent.impacts"),
    ("cfl-two", "[numerics]\ncfl = 2.0\n", "numerics.cfl"),
    ("relaxation-step-below-one", "[numerics]\nrelaxation_step_factor = 0.5\n", "numerics.relaxation_step_factor"),
    ("penalty-below-one", "[numerics]\npenalty_factor = 0.5\n", "numerics.penalty_factor"),
    ("ale-shift-too-large", "[numerics]\nale_shift = 0.9\n", "numerics.ale_shift"),
    ("ale-distortion-zero", "[numerics]\nale_distortion = 0.0\n", "numerics.ale_distortion"),
    ("material-with-slash", "[target]\nmaterial = \"../secret/ti\"\n", "target.material"),
    ("bare-words", "velocity 55\n", "line 1, column"),
];

fn temp_case(name: &str, content: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fvpm-cli-bad-input-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot create {}: {e}", dir.display());
    }
    let path = dir.join(format!("{name}.toml"));
    if let Err(e) = std::fs::write(&path, content) {
        panic!("cannot write {}: {e}", path.display());
    }
    path
}

fn in_process(args: &[&str]) -> ExitCode {
    fvpm::cli::main_with_args(args.iter().copied())
}

/// Runs the real binary; returns (exit code, stdout, stderr).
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

fn assert_one_line_error(what: &str, path: &str, key: &str, code: Option<i32>, stdout: &str, stderr: &str) {
    assert_eq!(code, Some(2), "{what}: exit code {code:?}, expected 2; stderr: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{what}: expected exactly one stderr line, got {lines:?}");
    assert!(lines[0].starts_with(&format!("{path}: ")), "{what}: {:?} does not start with {path:?}", lines[0]);
    assert!(lines[0].contains(key), "{what}: {:?} does not name {key:?}", lines[0]);
    assert!(stdout.is_empty(), "{what}: stdout should stay empty, got {stdout:?}");
}

#[test]
fn broken_cases_exit_2_in_process_and_name_the_key() {
    assert!(BROKEN.len() >= 20);
    for (name, content, key) in BROKEN {
        let path = temp_case(name, content);
        let p = path.to_string_lossy().into_owned();
        assert_eq!(in_process(&["fvpm", "check", &p]), ExitCode::from(2), "{name}: check");
        assert_eq!(in_process(&["fvpm", "run", &p]), ExitCode::from(2), "{name}: run");
        // The in-process message is the same value the binary prints.
        match fvpm::case::load_case(&path) {
            Ok(c) => panic!("{name}: accepted: {c:?}"),
            Err(e) => {
                let line = e.to_string();
                assert!(line.starts_with(&format!("{p}: ")) && line.contains(key), "{name}: {line}");
                assert!(!line.contains('\n'), "{name}: multi-line message {line:?}");
            }
        }
    }
}

#[test]
fn broken_cases_exit_2_from_the_binary_with_one_stderr_line() {
    for (name, content, key) in BROKEN {
        let path = temp_case(&format!("bin-{name}"), content);
        let p = path.to_string_lossy().into_owned();
        let (code, stdout, stderr) = binary(&["check", &p]);
        assert_one_line_error(name, &p, key, code, &stdout, &stderr);
    }
    // `run` rejects input before any work, with the same message.
    let path = temp_case("bin-run-negative-velocity", "[erodent]\nvelocity = -55\n");
    let p = path.to_string_lossy().into_owned();
    let (code, stdout, stderr) =
        binary(&["run", &p, "--out", &std::env::temp_dir().join("fvpm-never").to_string_lossy()]);
    assert_one_line_error("run", &p, "erodent.velocity", code, &stdout, &stderr);
    assert_eq!(stderr.trim_end(), format!("{p}: erodent.velocity: must be > 0, got -55"));
}

#[test]
fn missing_case_file_exits_2() {
    let p = std::env::temp_dir().join(format!("fvpm-no-such-case-{}.toml", std::process::id()));
    let p = p.to_string_lossy().into_owned();
    assert_eq!(in_process(&["fvpm", "check", &p]), ExitCode::from(2));
    let (code, stdout, stderr) = binary(&["check", &p]);
    assert_one_line_error("missing file", &p, "file", code, &stdout, &stderr);
}

#[test]
fn broken_sweeps_exit_2_naming_the_axis_key() {
    let base = temp_case("sweep-base", "[erodent]\nimpacts = 2\n");
    let sweeps = [
        ("sweep-bad-angle", "[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [30, 95]\n", "erodent.angle_deg"),
        ("sweep-bad-path", "[[axis]]\nkey = \"erodent.speed\"\nvalues = [30]\n", "erodent.speed"),
        ("sweep-unknown-key", "[[axis]]\nkey = \"erodent.velocity\"\nvalues = [30]\nstep = 2\n", "axis"),
    ];
    let base_name = base.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    for (name, axes, key) in sweeps {
        let path = temp_case(name, &format!("base = \"{base_name}\"\n{axes}"));
        let p = path.to_string_lossy().into_owned();
        assert_eq!(in_process(&["fvpm", "sweep", &p]), ExitCode::from(2), "{name}");
        let (code, stdout, stderr) = binary(&["sweep", &p]);
        assert_one_line_error(name, &p, key, code, &stdout, &stderr);
    }
}

#[test]
fn usage_errors_exit_2_and_help_exits_0() {
    let (code, _, stderr) = binary(&["check"]);
    assert_eq!(code, Some(2), "{stderr}");
    let (code, _, stderr) = binary(&["run", "--impacts", "0"]);
    assert_eq!(code, Some(2), "{stderr}");
    let (code, stdout, _) = binary(&["--help"]);
    assert_eq!(code, Some(0));
    assert!(stdout.contains("check"), "{stdout}");
    let (code, stdout, _) = binary(&["--version"]);
    assert_eq!((code, stdout.trim()), (Some(0), concat!("fvpm ", env!("CARGO_PKG_VERSION"))));
}

#[test]
fn broken_case_paths_are_reported_as_given() {
    // A relative path is echoed as typed, not canonicalised.
    let path = temp_case("relative", "[erodent]\nfriction = -1.0\n");
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let out = Command::new(env!("CARGO_BIN_EXE_fvpm")).current_dir(&dir).args(["check", "relative.toml"]).output();
    match out {
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2));
            assert!(stderr.starts_with("relative.toml: erodent.friction: must be >= 0, got -1"), "{stderr}");
        }
        Err(e) => panic!("cannot run fvpm: {e}"),
    }
}

/// A target no machine can hold is an input error before anything is allocated: exit 2 from
/// `check` and `run` with one line naming the key that made it large (issue: `fvpm check`
/// passed such cases and printed wrapped-around particle counts, `fvpm run` aborted on a failed
/// allocation). With `FVPM_MEMORY_LIMIT_GIB` the limit is the user's, not the machine's.
#[test]
fn targets_too_large_for_the_machine_exit_2_from_check_and_run_naming_the_key() {
    let huge: &[(&str, &str, &str, Option<&str>)] = &[
        ("spacing-1e-20", "[target]\nfinest_spacing = 1.0e-20\n", "target.finest_spacing", None),
        ("width-1000-km", "[target]\nfine_width = 1.0e6\n", "target.fine_width", None),
        ("depth-1000-km", "[target]\nfine_depth = 1.0e6\n", "target.fine_depth", None),
        // 4.4e7 particles: indexable, but ≈ 500 GiB against a 1 GiB limit.
        ("over-the-memory-limit", "[target]\nfinest_spacing = 4.0e-7\n", "target.finest_spacing", Some("1")),
    ];
    for (name, content, key, limit) in huge {
        let path = temp_case(&format!("huge-{name}"), content);
        let p = path.to_string_lossy().into_owned();
        let out_dir = std::env::temp_dir().join(format!("fvpm-huge-{}-{name}", std::process::id()));
        for args in [vec!["check", p.as_str()], vec!["run", p.as_str(), "--out", &out_dir.to_string_lossy()]] {
            let mut cmd = Command::new(env!("CARGO_BIN_EXE_fvpm"));
            cmd.args(&args);
            match limit {
                Some(gib) => cmd.env("FVPM_MEMORY_LIMIT_GIB", gib),
                None => cmd.env_remove("FVPM_MEMORY_LIMIT_GIB"),
            };
            let out = cmd.output().expect("spawn fvpm");
            let (stdout, stderr) =
                (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned());
            assert_one_line_error(name, &p, key, out.status.code(), &stdout, &stderr);
            assert!(stderr.contains("particles"), "{name}: {stderr}");
        }
    }
}

/// A relaxation of half a second is accepted but warned about: the summary of `fvpm check`
/// says how many steps an impact would take and names the key.
#[test]
fn an_absurd_number_of_steps_per_impact_is_warned_about_naming_the_key() {
    let path = temp_case("absurd-relaxation", "[numerics]\nrelaxation_time = 0.5\n");
    let p = path.to_string_lossy().into_owned();
    let (code, stdout, _) = binary(&["check", &p]);
    assert_eq!(code, Some(0));
    let warning =
        stdout.lines().find(|l| l.starts_with("# warning:")).unwrap_or_else(|| panic!("no warning in\n{stdout}"));
    assert!(warning.contains("numerics.relaxation_time") && warning.contains("steps per impact"), "{warning}");
    let (_, quiet, _) = binary(&["check", &temp_case("sane", "").to_string_lossy()]);
    assert!(!quiet.contains("# warning:"), "{quiet}");
}
