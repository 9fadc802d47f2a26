//! The Python post-processing (`postprocess/`) reads what the Rust writers produce.
//!
//! Writes a small transient `fields.vtkhdf` (3 steps, shrinking point count) with
//! `VtkHdfWriter`, plus a consistent `impacts.csv`/`summary.json`, then runs, with the
//! interpreter named by `FVPM_PYTHON` (default `.venv/bin/python` at the crate root):
//! a VTK-side check of every step through `fvpm_post.open_fields`, `render_crater.py` and
//! `plot_erosion.py`, and checks the PNGs. Without that interpreter the test fails and says how
//! to create it; set `FVPM_SKIP_PYTHON=1` to skip it deliberately.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fvpm::io::summary::{write_impacts_csv, write_summary, ImpactRecord, RunStatus, Summary};
use fvpm::io::vtkhdf::VtkHdfWriter;
use fvpm::math::Vec3;
use fvpm::particles::Particles;
use fvpm::run::steady::{detect_steady, kg_per_kg_to_mg_per_g, SteadyParams};
use std::path::{Path, PathBuf};
use std::process::Command;

fn python() -> Option<PathBuf> {
    if std::env::var("FVPM_SKIP_PYTHON").as_deref() == Ok("1") {
        eprintln!("postprocess_python: skipped because FVPM_SKIP_PYTHON=1");
        return None;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let py = std::env::var_os("FVPM_PYTHON").map(PathBuf::from).unwrap_or_else(|| root.join(".venv/bin/python"));
    assert!(
        py.exists(),
        "Python interpreter {} not found. Create it with\n  python3 -m venv {} && {}/bin/pip install -r {}\n\
         or point FVPM_PYTHON at an interpreter with pyvista, h5py, matplotlib and numpy;\n\
         set FVPM_SKIP_PYTHON=1 to skip this test deliberately.",
        py.display(),
        root.join(".venv").display(),
        root.join(".venv").display(),
        root.join("postprocess/requirements.txt").display()
    );
    Some(py)
}

/// A 6×6×4 block on z ≤ 0; `crater` removes the particles within that radius of the top centre.
fn target(crater: f64) -> Particles {
    let dx = 1e-4;
    let mut p = Particles::default();
    let mut id = 0;
    for k in 0..4 {
        for j in 0..6 {
            for i in 0..6 {
                let x = Vec3::new((i as f64 - 2.5) * dx, (j as f64 - 2.5) * dx, -(k as f64) * dx);
                let r = (x - Vec3::new(0.0, 0.0, 0.0)).norm();
                if r >= crater {
                    p.push(id, 0, x, dx, 1.4 * dx);
                    let n = p.len() - 1;
                    p.plastic[n].damage = (1.0 - r / 6e-4).clamp(0.0, 1.0);
                    p.plastic[n].eqps = 0.1 * p.plastic[n].damage;
                    p.velocity[n] = Vec3::new(0.0, 0.0, -r);
                }
                id += 1;
            }
        }
    }
    p
}

fn impacts(n: usize) -> Vec<ImpactRecord> {
    let (dm, slope, k) = (4.2e-6, 2.0e-3, 5usize);
    let mut out = Vec::new();
    let (mut ce, mut ct) = (0.0, 0.0);
    for i in 0..n {
        let wiggle = 1e-11 * ((i * 7919 % 13) as f64 - 6.0);
        let m_t = if i < k { 0.0 } else { slope * dm + wiggle };
        ce += dm;
        ct += m_t;
        let failed = i >= k;
        out.push(ImpactRecord {
            index: i,
            point_m: [1e-5 * i as f64, 0.0, 0.0],
            v_in_m_per_s: [70.7, 0.0, -70.7],
            v_out_m_per_s: [40.0, 0.0, 20.0],
            contact_time_s: 2e-7,
            max_normal_force_n: 150.0,
            max_penetration_m: 3e-6,
            eroded_mass_kg: m_t,
            spin_out_rad_per_s: [0.0, 1e3, 0.0],
            restitution: 0.45,
            failed_particles: if failed { 2 } else { 0 },
            mean_plastic_work_density_at_failure_j_per_m3: failed.then_some(8e8),
            mean_ultimate_stress_pa: failed.then_some(1.3e9),
            mean_failure_plastic_strain: failed.then_some(0.35),
            cumulative_erodent_mass_kg: ce,
            cumulative_eroded_mass_kg: ct,
            max_penalty_overlap_m: 0.0,
            ..Default::default()
        });
    }
    out
}

fn run(py: &Path, args: &[&str]) {
    let out = Command::new(py)
        .args(args)
        .env("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", py.display()));
    assert!(
        out.status.success(),
        "{} {:?} failed ({}):\nstdout:\n{}\nstderr:\n{}",
        py.display(),
        args,
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn check_png(path: &Path, min_bytes: u64) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{} is not a PNG", path.display());
    assert!(bytes.len() as u64 >= min_bytes, "{}: {} bytes, expected ≥ {min_bytes}", path.display(), bytes.len());
}

#[test]
fn python_postprocessing_reads_rust_output() {
    let Some(py) = python() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("postprocess");
    std::fs::create_dir_all(&dir).unwrap();

    // Fields: 3 steps, the crater grows so the point count shrinks.
    let fields = dir.join("fields.vtkhdf");
    let mut w = VtkHdfWriter::create(&fields).unwrap();
    let steps: Vec<Particles> = [0.0, 1.5e-4, 2.5e-4].iter().map(|c| target(*c)).collect();
    for (k, p) in steps.iter().enumerate() {
        w.write_step(k as f64 * 1e-6, p).unwrap();
    }
    let counts: Vec<String> = steps.iter().map(|p| p.len().to_string()).collect();
    let last_ids: Vec<String> = steps[2].id.iter().map(|i| i.to_string()).collect();

    // Summary + impacts, with the steady fit the run would compute.
    let imp = impacts(20);
    let x: Vec<f64> = imp.iter().map(|r| r.cumulative_erodent_mass_kg).collect();
    let y: Vec<f64> = imp.iter().map(|r| r.cumulative_eroded_mass_kg).collect();
    let est = detect_steady(&x, &y, &SteadyParams::default());
    assert!(est.steady, "the synthetic curve is steady: {est:?}");
    let last = imp.last().cloned().unwrap();
    let summary = Summary {
        status: RunStatus::Completed,
        failure_reason: None,
        case: "cases/test.toml".into(),
        material: "Ti-6Al-4V".into(),
        model: "johnson-cook".into(),
        n_particles: steps[0].len(),
        n_impacts: imp.len(),
        initial_target_mass_kg: 1e-4,
        target_mass_kg: 1e-4 - last.cumulative_eroded_mass_kg,
        erodent_mass_kg: last.cumulative_erodent_mass_kg,
        eroded_mass_kg: last.cumulative_eroded_mass_kg,
        lost_domain_mass_kg: 0.0,
        erosion_rate_mg_per_g: kg_per_kg_to_mg_per_g(est.rate),
        erosion_rate_ci95_mg_per_g: kg_per_kg_to_mg_per_g(est.ci95),
        steady: est.steady,
        steady_from_impact: est.from_index,
        mean_plastic_work_density_at_failure_j_per_m3: Some(8e8),
        mean_ultimate_stress_pa: Some(1.3e9),
        mean_failure_plastic_strain: Some(0.35),
        mean_stress_at_failure_pa: Some(1.2e9),
        mean_triaxiality_at_failure: Some(0.9),
        timed_out_impacts: 0,
        failures_at_strain_floor: 0,
        crater_depth_m: 0.0,
        lip_height_m: 0.0,
        crater_volume_m3: 0.0,
        steps: 1000,
        wall_time_s: 1.0,
        particle_steps_per_s: 1e5,
        threads: 1,
        ale_diffusion_j: 0.0,
        impacts: imp.clone(),
    };
    write_summary(&dir, &summary).unwrap();
    write_impacts_csv(&dir, &imp).unwrap();

    // VTK reads every step with the right size, times and arrays.
    let check = format!(
        r#"
import sys; sys.path.insert(0, {pp:?})
import numpy as np
from fvpm_post import open_fields, read_summary, read_impacts
f = open_fields({fields:?})
assert f.n_steps == 3, f.n_steps
assert np.allclose(f.times, [0.0, 1e-6, 2e-6]), f.times
counts = [{counts}]
for i in range(3):
    m = f.step(i)
    assert m.n_points == counts[i], (i, m.n_points, counts[i])
    assert m.n_cells == counts[i], ("one vertex cell per particle", i, m.n_cells)
    for name in ["velocity", "pressure", "von_mises_stress", "equivalent_plastic_strain", "damage",
                 "plastic_work_density", "refinement_level", "particle_id", "density", "volume",
                 "peak_von_mises_stress", "deviatoric_stress"]:
        assert name in m.point_data, (i, name, list(m.point_data.keys()))
    assert m["velocity"].shape == (counts[i], 3)
    assert m["deviatoric_stress"].shape == (counts[i], 6)
last = f.step(-1)
assert list(last["particle_id"]) == [{ids}], "ids of the last step"
r = np.linalg.norm(last.points, axis=1)
assert r.min() >= 2.5e-4 * (1 - 1e-12), ("crater particles removed in the last step", r.min())
assert np.allclose(np.asarray(last["velocity"])[:, 2], -r), "point arrays line up with points"
s = read_summary({dir:?}); imp = read_impacts({dir:?})
assert s["status"] == "completed" and s["steady"] is True
assert len(imp["index"]) == 20 and np.isnan(imp["mean_ultimate_stress_Pa"][0])
assert imp["cumulative_eroded_mass_kg"][-1] == s["eroded_mass_kg"], "CSV and JSON agree exactly"
print("ok", f)
"#,
        pp = root.join("postprocess").display().to_string(),
        fields = fields.display().to_string(),
        dir = dir.display().to_string(),
        counts = counts.join(", "),
        ids = last_ids.join(", "),
    );
    run(&py, &["-c", &check]);

    let crater = dir.join("crater.png");
    let script = root.join("postprocess/render_crater.py");
    run(
        &py,
        &[
            script.to_str().unwrap(),
            fields.to_str().unwrap(),
            crater.to_str().unwrap(),
            "--array",
            "damage",
            "--step",
            "-1",
        ],
    );
    check_png(&crater, 10_000);
    let crater0 = dir.join("crater0.png");
    run(
        &py,
        &[
            script.to_str().unwrap(),
            fields.to_str().unwrap(),
            crater0.to_str().unwrap(),
            "--array",
            "equivalent_plastic_strain",
            "--step",
            "1",
            "--size",
            "400x300",
            "--section",
        ],
    );
    check_png(&crater0, 2_000);

    let erosion = dir.join("erosion.png");
    let script = root.join("postprocess/plot_erosion.py");
    run(&py, &[script.to_str().unwrap(), dir.to_str().unwrap(), erosion.to_str().unwrap()]);
    check_png(&erosion, 10_000);

    if std::env::var_os("FVPM_KEEP_TEST_OUTPUT").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    } else {
        eprintln!("postprocess_python: output kept in {}", dir.display());
    }
}

/// A fresh (removed if present) scratch folder `fvpm-<name>-<pid>` in the temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fvpm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A real two-impact run of `cases/tests/tiny-2impacts.toml` through the binary into a fresh
/// scratch folder `fvpm-<name>-<pid>`; returns the folder.
fn tiny_run(name: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch(name);
    let out = Command::new(env!("CARGO_BIN_EXE_fvpm"))
        .current_dir(root)
        .args(["-q", "run", "cases/tests/tiny-2impacts.toml", "--threads", "1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    dir
}

/// `scripts/report RUN_DIR` (postprocess/report.py) on a real (tiny, two-impact) run through the binary: the
/// four figures are PNG images of some size and `index.md` links each of them; the run's
/// `fields.xdmf` opens in VTK's Xdmf2 reader with every step and the VTKHDF's values.
#[test]
fn the_run_report_writes_its_figures_and_index_and_the_xdmf_sidecar_reads_as_the_vtkhdf() {
    let Some(py) = python() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tiny_run("report");
    // Through `scripts/report`, the command the result block prints (it makes .venv if missing).
    let out = Command::new(root.join("scripts/report")).arg(&dir).output().unwrap();
    assert!(out.status.success(), "scripts/report: {}", String::from_utf8_lossy(&out.stderr));
    let index = std::fs::read_to_string(dir.join("report/index.md")).unwrap();
    for png in ["erosion.png", "impacts.png", "section.png", "surface.png"] {
        check_png(&dir.join("report").join(png), 10_000);
        assert!(index.contains(&format!("]({png})")), "index.md does not link {png}:\n{index}");
    }
    assert!(index.contains("crater: depth"), "{index}");

    // The XDMF sidecar through VTK's Xdmf2 reader (the reader of ParaView 5.9–5.11): every
    // step, and the last step's points and damage equal to the VTKHDF rows.
    let check = r#"
import sys, h5py, numpy as np
from vtkmodules.vtkIOXdmf2 import vtkXdmfReader
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as S
from vtkmodules.util.numpy_support import vtk_to_numpy
d = sys.argv[1]
r = vtkXdmfReader(); r.SetFileName(d + "/fields.xdmf"); r.UpdateInformation()
ts = r.GetOutputInformation(0).Get(S.TIME_STEPS())
with h5py.File(d + "/fields.vtkhdf", "r") as h:
    k = int(h["VTKHDF/Steps"].attrs["NSteps"]) - 1
    assert len(ts) == k + 1, (len(ts), k + 1)
    o, n = int(h["VTKHDF/Steps/PointOffsets"][k]), int(h["VTKHDF/NumberOfPoints"][k])
    r.UpdateTimeStep(ts[-1]); g = r.GetOutputDataObject(0)
    assert g.GetNumberOfPoints() == n, (g.GetNumberOfPoints(), n)
    assert np.array_equal(vtk_to_numpy(g.GetPoints().GetData()), h["VTKHDF/Points"][o:o + n])
    assert np.array_equal(vtk_to_numpy(g.GetPointData().GetArray("damage")), h["VTKHDF/PointData/damage"][o:o + n])
print("xdmf ok", len(ts))
"#;
    run(&py, &["-c", check, dir.to_str().unwrap()]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A reader holding `fields.vtkhdf` open (a postprocess script, ParaView) does not stop the
/// run that appends to it. HDF5 ≥ 1.10.7 flock()s the files it opens; with that lock the
/// run's next append failed with "unable to lock file, errno = 11" (measured: exit 1 with
/// `HDF5_USE_FILE_LOCKING=TRUE`), which `fvpm` now turns off in `main` unless the user sets it.
#[test]
fn a_reader_holding_the_fields_file_open_does_not_stop_the_run_appending_to_it() {
    let Some(py) = python() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("lock");
    let fvpm = |impacts: &str, resume: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_fvpm"));
        c.current_dir(root)
            .args(["-q", "run", "cases/tests/tiny-2impacts.toml", "--threads", "1", "--impacts", impacts, "--out"])
            .arg(&dir)
            // The binary's own default, not the test harness's (.cargo/config.toml).
            .env_remove("HDF5_USE_FILE_LOCKING");
        if resume {
            c.arg("--resume");
        }
        c.output().unwrap()
    };
    let first = fvpm("1", false);
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    // The reader locks the file (HDF5's default) and keeps it open while the run goes on.
    let fields = dir.join("fields.vtkhdf");
    let mut reader = Command::new(&py)
        .args([
            "-c",
            "import sys, time, h5py; f = h5py.File(sys.argv[1], 'r'); print('open', flush=True); time.sleep(8)",
        ])
        .arg(&fields)
        .env("HDF5_USE_FILE_LOCKING", "TRUE")
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(reader.stdout.take().unwrap()), &mut line).unwrap();
    assert_eq!(line.trim(), "open");
    let second = fvpm("2", true);
    let _ = reader.kill();
    let _ = reader.wait();
    assert!(
        second.status.success(),
        "the run failed while a reader held the file: {}",
        String::from_utf8_lossy(&second.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The pvpython of a ParaView install: `FVPM_PVPYTHON`, else `pvpython` on the PATH; `None`
/// (with a message) when there is none.
fn pvpython() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("FVPM_PVPYTHON") {
        return Some(PathBuf::from(p));
    }
    let found = std::env::var_os("PATH")
        .and_then(|paths| std::env::split_paths(&paths).map(|d| d.join("pvpython")).find(|p| p.is_file()));
    if found.is_none() {
        eprintln!(
            "skipped: no ParaView (pvpython not on PATH; Debian: apt-get install paraview python3-paraview xvfb, \
             or set FVPM_PVPYTHON)"
        );
    }
    found
}

/// ParaView opens the run's `fields.xdmf` sidecar (the file for ParaView 5.9–5.11, whose
/// readers cannot read PolyData VTKHDF) with its Xdmf2 reader: every frame, the last frame's
/// point count equal to the run's surviving particles and a damage array, and a screenshot of
/// it renders (under Xvfb when `xvfb-run` is there). Skipped with a message without ParaView.
#[test]
fn paraview_opens_the_xdmf_sidecar_and_renders_a_screenshot_of_the_last_frame() {
    let Some(pv) = pvpython() else { return };
    let dir = tiny_run("paraview");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let n = summary["n_particles"].as_u64().unwrap();
    let script = r#"
import sys
from paraview.simple import XDMFReader, GetActiveViewOrCreate, Show, ResetCamera, SaveScreenshot, ColorBy, Render
d = sys.argv[1]
r = XDMFReader(FileNames=[d + "/fields.xdmf"])
r.UpdatePipelineInformation()
ts = list(r.TimestepValues) if hasattr(r.TimestepValues, "__len__") else [r.TimestepValues]
r.UpdatePipeline(ts[-1])
info = r.GetDataInformation()
names = [r.PointData.GetArray(i).GetName() for i in range(r.PointData.GetNumberOfArrays())]
v = GetActiveViewOrCreate("RenderView")
v.ViewTime = ts[-1]
disp = Show(r, v)
disp.SetRepresentationType("Points")
disp.PointSize = 4
disp.RenderPointsAsSpheres = 1
ColorBy(disp, ("POINTS", "equivalent_plastic_strain"))
disp.SetScalarBarVisibility(v, True)
v.CameraFocalPoint = [0.0, 0.0, 0.0]
v.CameraPosition = [0.0, -1.0e-3, 6.0e-4]
v.CameraViewUp = [0.0, 0.0, 1.0]
ResetCamera(v)
Render(v)
SaveScreenshot(d + "/paraview.png", v, ImageResolution=[640, 480])
print("frames", len(ts), "points", info.GetNumberOfPoints(), "arrays", ",".join(names))
"#;
    let script_path = dir.join("paraview_check.py");
    std::fs::write(&script_path, script).unwrap();
    let xvfb = Path::new("/usr/bin/xvfb-run");
    let run_pv = || {
        let mut cmd = if xvfb.is_file() {
            let mut c = Command::new(xvfb);
            c.args(["-a", "-s", "-screen 0 1024x768x24"]).arg(&pv);
            c
        } else {
            Command::new(&pv)
        };
        cmd.arg(&script_path).arg(&dir).output().unwrap()
    };
    // A virtual X server that is not up yet when ParaView connects ("bad X server connection",
    // seen once in five runs on a loaded machine) is the display's fault, not the file's: retry.
    let mut res = run_pv();
    for _ in 0..2 {
        if res.status.success() || !String::from_utf8_lossy(&res.stderr).contains("bad X server connection") {
            break;
        }
        res = run_pv();
    }
    let stdout = String::from_utf8_lossy(&res.stdout);
    assert!(res.status.success(), "pvpython failed:\n{stdout}\n{}", String::from_utf8_lossy(&res.stderr));
    let line = stdout.lines().find(|l| l.starts_with("frames ")).unwrap_or_else(|| panic!("no result line:\n{stdout}"));
    let f: Vec<&str> = line.split_whitespace().collect();
    let frames: usize = f[1].parse().unwrap();
    assert!(frames >= 3, "{line}: the initial frame and one per impact");
    assert_eq!(f[3].parse::<u64>().unwrap(), n, "{line}: last frame's points vs the run's {n} particles");
    assert!(f[5].split(',').any(|a| a == "damage"), "{line}");
    check_png(&dir.join("paraview.png"), 5_000);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scripts/strip-geometry-history` on a real run's checkpoint: the particles and the state are
/// bitwise those of the original, the geometry history is gone, and `--resume` from the stripped
/// file continues (evaluating the geometry afresh, which it says).
#[test]
fn stripping_the_geometry_history_keeps_a_checkpoint_that_resumes() {
    let Some(py) = python() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tiny_run("strip-history");
    let ck = dir.join("checkpoint.h5");
    assert!(fvpm::io::checkpoint::read_checkpoint_geometry(&ck).unwrap().is_some(), "the run wrote no history");
    let (before, json_before) = fvpm::io::checkpoint::read_checkpoint(&ck).unwrap();
    let out =
        Command::new(root.join("scripts/strip-geometry-history")).env("FVPM_PYTHON", &py).arg(&ck).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (after, json_after) = fvpm::io::checkpoint::read_checkpoint(&ck).unwrap();
    assert_eq!(json_after, json_before);
    let bits = |p: &Particles| {
        p.position.iter().chain(&p.velocity).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect::<Vec<_>>()
    };
    assert_eq!(bits(&after), bits(&before));
    assert_eq!(after.volume, before.volume);
    assert!(fvpm::io::checkpoint::read_checkpoint_geometry(&ck).unwrap().is_none());
    let out = Command::new(env!("CARGO_BIN_EXE_fvpm"))
        .current_dir(root)
        .args(["run", "cases/tests/tiny-2impacts.toml", "--threads", "1", "--impacts", "3", "--resume", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("no geometry history"), "no warning about the missing history:\n{err}");
}

/// Result 3's verdict (postprocess/study.py): agree when every μ = 1 interval lies above its
/// μ = 0 interval, undecided when only the rates order so, disagree when they do not.
#[test]
fn the_friction_verdict_separates_agreement_overlap_and_disagreement() {
    let Some(py) = python() else { return };
    let code = "import sys; sys.path.insert(0, 'postprocess'); import study as s\n\
                assert s.friction_verdict([]) == 'not run yet'\n\
                assert s.friction_verdict([(0.1, 0.05, 1.0, 0.2)]) == 'agree'\n\
                assert s.friction_verdict([(0.14, 0.11, 1.24, 1.13)]).startswith('undecided')\n\
                assert s.friction_verdict([(0.1, 0.05, 1.0, 0.2), (0.14, 0.11, 1.24, 1.13)]).startswith('undecided')\n\
                assert s.friction_verdict([(1.0, 0.1, 0.5, 0.1)]) == 'disagree'\n\
                assert s.friction_verdict([(0.1, 0.05, 1.0, 0.2), (1.0, 0.1, 0.5, 0.1)]) == 'disagree'\n";
    let out =
        std::process::Command::new(py).current_dir(env!("CARGO_MANIFEST_DIR")).args(["-c", code]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The resolution check's difference (postprocess/study.py): Δ = r_s − r_d with the half-width
/// √(c_s² + c_d²) of two independent runs; the same rate when the interval holds 0.
#[test]
fn the_resolution_difference_combines_both_intervals_and_tests_zero() {
    let Some(py) = python() else { return };
    let code = "import sys, math; sys.path.insert(0, 'postprocess'); import study as s\n\
                d, c, v = s.resolution_difference((0.5, 0.3), (0.1, 0.4))\n\
                assert math.isclose(d, 0.4) and math.isclose(c, 0.5) and v.startswith('the same'), (d, c, v)\n\
                d, c, v = s.resolution_difference((1.0, 0.3), (0.1, 0.4))\n\
                assert math.isclose(d, 0.9) and v.startswith('more'), v\n\
                d, c, v = s.resolution_difference((0.1, 0.03), (1.0, 0.04))\n\
                assert math.isclose(d, -0.9) and math.isclose(c, 0.05) and v.startswith('less'), v\n";
    let out =
        std::process::Command::new(py).current_dir(env!("CARGO_MANIFEST_DIR")).args(["-c", code]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// postprocess/failure_stress.py on a hand-written failures.csv: η = p/σ_vm of the recorded
/// stress and of its plane-stress part (σ_zz = σ_xz = σ_yz = 0). Equibiaxial plane stress
/// gives −2/3 for both; adding σ_zz = T/2 gives −5/3, whose plane-stress part is again −2/3.
#[test]
fn failure_stress_separates_the_traction_on_the_surface_plane_from_the_plane_stress_triaxiality() {
    let Some(py) = python() else { return };
    let dir = scratch("failure-stress");
    std::fs::create_dir_all(&dir).unwrap();
    let header = fvpm::io::failures::FAILURES_COLUMNS.join(",");
    let t = 1.0e9;
    let row = |id: u32, szz: f64, frag: bool| {
        format!("0,{id},{frag},0,0,-2.65e-6,5.3e-6,1e-13,1e9,2e9,1e9,0.01,0,false,{t:e},{t:e},{szz:e},0,0,0,1,,1.4e-16")
    };
    let text = format!("{header}\n{}\n{}\n{}\n", row(1, 0.0, false), row(2, 0.5 * t, false), row(3, t, true));
    std::fs::write(dir.join("failures.csv"), text).unwrap();
    // --layers: a 4×4×2 block of 5 µm particles, σ = diag(T, T, T/2) in the top layer and
    // diag(T, T, 0) below it, in fields.vtkhdf (σ = s − pI, p = −tr σ / 3).
    let dx = 5e-6;
    let mut p = Particles::default();
    for k in 0..2 {
        for j in 0..4 {
            for i in 0..4 {
                let x = Vec3::new((i as f64 - 1.5) * dx, (j as f64 - 1.5) * dx, -(k as f64 + 0.5) * dx);
                p.push(p.len() as u64, 0, x, dx, 0.55 * dx);
                let n = p.len() - 1;
                let szz = if k == 0 { 0.5 * t } else { 0.0 };
                let pr = -(2.0 * t + szz) / 3.0;
                p.pressure[n] = pr;
                p.stress_dev[n] = fvpm::math::SymTensor3([t + pr, t + pr, szz + pr, 0.0, 0.0, 0.0]);
                p.plastic[n].eqps = 0.02;
            }
        }
    }
    let mut w = VtkHdfWriter::create(&dir.join("fields.vtkhdf")).unwrap();
    w.write_step(0.0, &p).unwrap();
    drop(w);
    let code = format!(
        "import sys, math; sys.path.insert(0, 'postprocess'); import failure_stress as f\n\
         from pathlib import Path\n\
         a = f.analyse(Path({:?}))\n\
         assert len(a['impact']) == 2, a  # the fragment is left out\n\
         assert all(abs(x - 0.5) < 1e-12 for x in a['depth_in_spacings'])\n\
         assert abs(a['triaxiality'][0] + 2/3) < 1e-12 and abs(a['plane_stress_triaxiality'][0] + 2/3) < 1e-12\n\
         assert abs(a['triaxiality'][1] + 5/3) < 1e-12 and abs(a['plane_stress_triaxiality'][1] + 2/3) < 1e-12\n\
         assert abs(a['sigma_zz_over_vm'][1] - 1.0) < 1e-12, a['sigma_zz_over_vm']\n\
         assert f.main([{:?}, '--layers']) == 0\n\
         # printed to 3 significant digits\n\
         rows = [r.split(' | ') for r in f.layers(Path({:?}) / 'fields.vtkhdf')[3:]]\n\
         assert [r[0] for r in rows] == ['1', '2'] and rows[0][1] == '16', rows\n\
         assert abs(float(rows[0][3]) - 1.0) < 1e-9 and abs(float(rows[0][5]) + 5/3) < 5e-3, rows\n\
         assert abs(float(rows[1][3])) < 1e-9 and abs(float(rows[1][5]) + 2/3) < 5e-3, rows\n",
        dir.display().to_string(),
        dir.display().to_string(),
        dir.display().to_string()
    );
    let out =
        std::process::Command::new(py).current_dir(env!("CARGO_MANIFEST_DIR")).args(["-c", &code]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// postprocess/damage_convergence.py on a hand-made run: a 6×6×3 block of 5 µm particles whose
/// damage is 0.4 everywhere (and 0 in the initial frame), one removed particle with D = 1.3 in
/// failures.csv. The integrals are the field times the material volume m/ρ, the largest damage
/// 0.4, and the ball averages lie between 0.4 and 1.3, above 0.4 only within ℓ of the removed
/// particle (which counts with its damage and volume).
#[test]
fn damage_convergence_integrates_and_averages_a_hand_made_damage_field() {
    let Some(py) = python() else { return };
    let dir = scratch("damage-convergence");
    std::fs::create_dir_all(&dir).unwrap();
    let dx: f64 = 5e-6;
    std::fs::write(dir.join("case.toml"), format!("[target]\nmaterial = \"ti-6al-4v\"\nfinest_spacing = {dx:e}\n"))
        .unwrap();
    let header = fvpm::io::failures::FAILURES_COLUMNS.join(",");
    let removed = format!(
        "0,999,false,0,0,{:e},{dx:e},1e-13,1e9,2e9,1e9,0.3,0,false,0,0,0,0,0,0,1.3,,{:e}",
        0.5 * dx,
        dx.powi(3)
    );
    std::fs::write(dir.join("failures.csv"), format!("{header}\n{removed}\n")).unwrap();
    let mut p = Particles::default();
    for k in 0..3 {
        for j in 0..6 {
            for i in 0..6 {
                let x = Vec3::new((i as f64 - 2.5) * dx, (j as f64 - 2.5) * dx, -(k as f64 + 0.5) * dx);
                p.push(p.len() as u64, 0, x, dx, 0.55 * dx);
                let n = p.len() - 1;
                p.mass[n] = 4430.0 * dx.powi(3);
                p.density[n] = 4430.0;
            }
        }
    }
    let mut w = VtkHdfWriter::create(&dir.join("fields.vtkhdf")).unwrap();
    w.write_step(0.0, &p).unwrap();
    for s in p.plastic.iter_mut() {
        s.damage = 0.4;
        s.eqps = 0.1;
    }
    w.write_step(1.0e-7, &p).unwrap();
    drop(w);
    let code = format!(
        "import sys; sys.path.insert(0, 'postprocess'); import damage_convergence as d\n\
         from pathlib import Path\n\
         r = d.analyse(Path({:?}), [1], [4.0, 30.0], 30.0)['rows'][1]\n\
         v = 108 * 125.0  # µm³\n\
         assert abs(r['dmax'] - 0.4) < 1e-12 and r['removed'] == 1, r\n\
         assert abs(r['dint'] - 0.4 * v) < 1e-6 * v and abs(r['eint'] - 0.1 * v) < 1e-6 * v, r\n\
         assert abs(r[4.0] - 0.4) < 1e-12, r  # ℓ = 4 µm < the 6.1 µm from the removed particle to the nearest centre\n\
         assert 0.4 < r[30.0] < 1.3, r\n",
        dir.display().to_string()
    );
    let out =
        std::process::Command::new(py).current_dir(env!("CARGO_MANIFEST_DIR")).args(["-c", &code]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
