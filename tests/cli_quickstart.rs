//! The built-in quickstart through the real binary: contract files, summary fields, the
//! VTKHDF output in pyvista, and bitwise determinism across thread counts.
use std::path::{Path, PathBuf};
use std::process::Command;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fvpm-quickstart-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs the built-in quickstart (optionally only its first `impacts`); returns its stdout.
fn run_quickstart(dir: &Path, threads: usize) -> String {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fvpm"));
    cmd.args(["run", "--out"]).arg(dir).args(["--threads", &threads.to_string()]);
    let out = cmd.output().expect("run fvpm");
    assert!(out.status.success(), "fvpm run (quickstart) failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

const SUMMARY_FIELDS: &[&str] = &[
    "status",
    "case",
    "material",
    "model",
    "n_particles",
    "n_impacts",
    "initial_target_mass_kg",
    "target_mass_kg",
    "erodent_mass_kg",
    "eroded_mass_kg",
    "erosion_rate_mg_per_g",
    "erosion_rate_ci95_mg_per_g",
    "steady",
    "steady_from_impact",
    "mean_plastic_work_density_at_failure_J_per_m3",
    "mean_ultimate_stress_Pa",
    "mean_failure_plastic_strain",
    "steps",
    "wall_time_s",
    "particle_steps_per_s",
    "threads",
    "impacts",
];
const IMPACT_FIELDS: &[&str] = &[
    "index",
    "point_m",
    "v_in_m_per_s",
    "v_out_m_per_s",
    "contact_time_s",
    "max_normal_force_N",
    "max_penetration_m",
    "eroded_mass_kg",
];

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn quickstart_erodes_says_so_and_writes_every_contract_file_and_field() {
    let a = out_dir("t2");
    let stdout = run_quickstart(&a, 2);
    // The result block: what the run found and where its files are.
    for line in ["erosion rate", "eroded mass", "removed particles", "wall time", "output", "scripts/report"] {
        assert!(stdout.contains(line), "result block lacks {line:?}:\n{stdout}");
    }
    assert!(stdout.contains(&a.display().to_string()), "result block must name the output folder:\n{stdout}");
    for f in
        ["case.toml", "summary.json", "impacts.csv", "failures.csv", "fields.vtkhdf", "fields.xdmf", "checkpoint.h5"]
    {
        assert!(a.join(f).is_file(), "missing {f}");
    }
    let text = std::fs::read_to_string(a.join("summary.json")).expect("summary");
    let s: serde_json::Value = serde_json::from_str(&text).expect("json");
    for k in SUMMARY_FIELDS {
        assert!(s.get(*k).is_some(), "summary.json lacks {k}");
    }
    assert_eq!(s["status"], "completed");
    assert_eq!(s["model"], "johnson-cook");
    assert_eq!(s["n_impacts"], 8);
    // The quickstart erodes (its brittle stand-in damage set, cases/quickstart.toml).
    let removed: u64 = s["impacts"].as_array().unwrap().iter().map(|i| i["failed_particles"].as_u64().unwrap()).sum();
    assert!(s["eroded_mass_kg"].as_f64().unwrap() > 0.0 && removed >= 5, "quickstart eroded {removed} particles");
    // Removing surface particles leaves a crater at least half a spacing (10 µm) deep.
    let depth = s["crater_depth_m"].as_f64().unwrap();
    assert!(depth > 5e-6 && s["crater_volume_m3"].as_f64().unwrap() > 0.0, "crater depth {depth:e}");
    assert!(stdout.contains("crater        depth"), "{stdout}");
    let imp = &s["impacts"][0];
    for k in IMPACT_FIELDS {
        assert!(imp.get(*k).is_some(), "impacts[0] lacks {k}");
    }
    assert!(imp["contact_time_s"].as_f64().unwrap() > 0.0, "the sphere must touch the target");
    assert!(imp["v_out_m_per_s"][2].as_f64().unwrap() > 0.0, "the sphere must rebound");
    let m0 = s["initial_target_mass_kg"].as_f64().unwrap();
    let m = s["target_mass_kg"].as_f64().unwrap() + s["eroded_mass_kg"].as_f64().unwrap();
    assert!((m - m0).abs() <= 1e-12 * m0, "mass book: remaining + eroded = {m:e}, initial {m0:e}");
    // The resolved case re-reads as a valid case.
    let st = Command::new(env!("CARGO_BIN_EXE_fvpm")).arg("check").arg(a.join("case.toml")).output().expect("check");
    assert!(st.status.success(), "fvpm check of the written case.toml failed: {}", String::from_utf8_lossy(&st.stderr));
    // Thread determinism of whole runs is tests/reliability_runs.rs's
    // runs_are_bitwise_identical_run_to_run_and_across_thread_counts (one test per level).
    // pyvista opens fields.vtkhdf with the named arrays and its time steps.
    if std::env::var("FVPM_SKIP_PYTHON").as_deref() == Ok("1") {
        eprintln!("FVPM_SKIP_PYTHON=1: pyvista check skipped");
        return;
    }
    let py = std::env::var("FVPM_PYTHON")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/.venv/bin/python").into());
    assert!(
        Path::new(&py).exists(),
        "no Python at {py}: run scripts/install-deps (or set FVPM_PYTHON / FVPM_SKIP_PYTHON=1)"
    );
    let script = r#"
import sys
sys.path.insert(0, sys.argv[2])
from fvpm_post import open_fields
f = open_fields(sys.argv[1])
assert len(f) >= 2, len(f)
m = f.step(len(f) - 1)
for name in ["velocity", "pressure", "von_mises_stress", "equivalent_plastic_strain", "damage",
             "plastic_work_density", "refinement_level", "particle_id"]:
    assert name in m.point_data, name
assert m.n_points > 0 and m.n_cells == m.n_points
print("ok", len(f), m.n_points)
"#;
    let out = Command::new(&py)
        .arg("-c")
        .arg(script)
        .arg(a.join("fields.vtkhdf"))
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/postprocess"))
        .env("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
        .output()
        .expect("python");
    assert!(out.status.success(), "pyvista could not read fields.vtkhdf: {}", String::from_utf8_lossy(&out.stderr));
    let _ = std::fs::remove_dir_all(&a);
}
