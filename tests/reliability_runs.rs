//! Reliability of `fvpm run` with the real binary: bad output folders and checkpoints (beyond
//! tests/cli_bad_input.rs), a run that blows up, bitwise determinism (run to run, 1 vs 2
//! threads), and durability under SIGKILL / SIGTERM with `--resume`.
//!
//! Cases are the tiny ones in cases/tests/ (a few hundred particles, ~0.3 s per impact).

use fvpm::io::checkpoint::read_checkpoint;
use fvpm::io::summary::{read_impacts_csv, read_summary, RunStatus};
use hdf5::types::{FloatSize, IntSize, TypeDescriptor};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

const TINY2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/tests/tiny-2impacts.toml");
const TINY4: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/tests/tiny-4impacts.toml");
const BLOW_UP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/tests/blow-up.toml");
const CRATER_LIP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/tests/crater-lip-90deg.toml");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fvpm-reliability-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot create {}: {e}", dir.display());
    }
    dir
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// Runs the binary to the end: (exit code, stderr).
fn fvpm(args: &[&str]) -> (Option<i32>, String) {
    match Command::new(env!("CARGO_BIN_EXE_fvpm")).args(args).stdin(Stdio::null()).output() {
        Ok(out) => (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned()),
        Err(e) => panic!("cannot run fvpm: {e}"),
    }
}

fn spawn(args: &[&str]) -> Child {
    match Command::new(env!("CARGO_BIN_EXE_fvpm"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => panic!("cannot start fvpm: {e}"),
    }
}

fn read(p: &Path) -> String {
    match std::fs::read_to_string(p) {
        Ok(t) => t,
        Err(e) => panic!("cannot read {}: {e}", p.display()),
    }
}

fn assert_no_panic(what: &str, stderr: &str) {
    assert!(
        !stderr.contains("panicked") && !stderr.contains("stack backtrace") && !stderr.contains("RUST_BACKTRACE"),
        "{what}: stderr shows a panic: {stderr}"
    );
}

/// Exit 2, exactly one stderr line starting with `path: ` and containing `reason`.
fn assert_input_error(what: &str, (code, stderr): (Option<i32>, String), path: &str, reason: &str) {
    assert_no_panic(what, &stderr);
    assert_eq!(code, Some(2), "{what}: exit code {code:?}, expected 2; stderr: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{what}: expected exactly one stderr line, got {lines:?}");
    assert!(lines[0].starts_with(&format!("{path}: ")), "{what}: {:?} does not start with {path:?}", lines[0]);
    assert!(lines[0].contains(reason), "{what}: {:?} does not say {reason:?}", lines[0]);
}

/// A finished 1-impact run of the 2-impact case: a real checkpoint to break.
fn real_checkpoint(name: &str) -> PathBuf {
    let dir = scratch(name);
    let out = dir.join("out");
    let (code, err) = fvpm(&["run", TINY2, "--out", &s(&out), "--impacts", "1", "-q"]);
    assert_eq!(code, Some(0), "reference run failed: {err}");
    out
}

// ------------------------------------------------------------------------------- bad input

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn an_output_folder_that_cannot_be_created_exits_2() {
    let dir = scratch("out-under-file");
    let file = dir.join("plain-file");
    if let Err(e) = std::fs::write(&file, b"not a folder") {
        panic!("cannot write {}: {e}", file.display());
    }
    let out = file.join("out");
    let r = fvpm(&["run", TINY2, "--out", &s(&out)]);
    assert_input_error("--out under a file", r, &s(&out), "--out: cannot be written");
    // The regular file itself as the output folder.
    let r = fvpm(&["run", TINY2, "--out", &s(&file)]);
    assert_input_error("--out is a file", r, &s(&file), "--out: cannot be written");
    assert_eq!(read(&file), "not a folder", "the file given as --out was changed");
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn resume_without_a_checkpoint_exits_2() {
    let dir = scratch("resume-none");
    let ck = dir.join("checkpoint.h5");
    let r = fvpm(&["run", TINY2, "--out", &s(&dir), "--resume"]);
    assert_input_error("no checkpoint", r, &s(&ck), "--resume");
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn resume_from_a_corrupt_checkpoint_exits_2() {
    // Seeded random bytes, and the same behind a real HDF5 signature.
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut random = |n: usize| -> Vec<u8> {
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 24) as u8
            })
            .collect()
    };
    let dir = scratch("resume-random");
    let ck = dir.join("checkpoint.h5");
    for (what, bytes) in [
        ("random bytes", random(4096)),
        ("empty file", vec![]),
        ("HDF5 signature then random bytes", [b"\x89HDF\r\n\x1a\n".to_vec(), random(8192)].concat()),
    ] {
        if let Err(e) = std::fs::write(&ck, &bytes) {
            panic!("cannot write {}: {e}", ck.display());
        }
        let r = fvpm(&["run", TINY2, "--out", &s(&dir), "--resume"]);
        assert_input_error(what, r, &s(&ck), "--resume");
    }

    // A real checkpoint cut short at several lengths, and one with bytes flipped mid-file.
    let out = real_checkpoint("resume-truncated");
    let ck = out.join("checkpoint.h5");
    let full = match std::fs::read(&ck) {
        Ok(b) => b,
        Err(e) => panic!("cannot read {}: {e}", ck.display()),
    };
    assert!(full.len() > 10_000, "checkpoint unexpectedly small: {} bytes", full.len());
    for keep in [8, 100, 2048, full.len() / 2, full.len() - 1] {
        if let Err(e) = std::fs::write(&ck, &full[..keep]) {
            panic!("cannot write {}: {e}", ck.display());
        }
        let r = fvpm(&["run", TINY2, "--out", &s(&out), "--resume"]);
        assert_input_error(&format!("truncated to {keep} of {} bytes", full.len()), r, &s(&ck), "--resume");
    }
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn resume_from_a_foreign_hdf5_file_exits_2() {
    let dir = scratch("resume-foreign");
    let ck = dir.join("checkpoint.h5");
    {
        let f = match hdf5::File::create(&ck) {
            Ok(f) => f,
            Err(e) => panic!("cannot create {}: {e}", ck.display()),
        };
        let ds = f.new_dataset_builder().with_data(&[1.0f64, 2.0, 3.0]).create("temperature");
        assert!(ds.is_ok(), "cannot write a dataset: {:?}", ds.err());
    }
    let r = fvpm(&["run", TINY2, "--out", &s(&dir), "--resume"]);
    assert_input_error("foreign HDF5", r, &s(&ck), "not an fvpm checkpoint");

    // Right format attribute and version, but no particle datasets.
    let _ = std::fs::remove_file(&ck);
    {
        let f = match hdf5::File::create(&ck) {
            Ok(f) => f,
            Err(e) => panic!("cannot create {}: {e}", ck.display()),
        };
        let fmt: hdf5::types::VarLenUnicode = "fvpm-checkpoint".parse().unwrap_or_default();
        let a = f.new_attr::<hdf5::types::VarLenUnicode>().create("format").and_then(|a| a.write_scalar(&fmt));
        let v = f
            .new_attr::<i64>()
            .create("version")
            .and_then(|a| a.write_scalar(&fvpm::io::checkpoint::CHECKPOINT_VERSION));
        assert!(a.is_ok() && v.is_ok(), "cannot write attributes: {a:?} {v:?}");
    }
    let r = fvpm(&["run", TINY2, "--out", &s(&dir), "--resume"]);
    assert_input_error("fvpm format without datasets", r, &s(&ck), "dataset");
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn resume_with_a_checkpoint_of_another_case_exits_2() {
    let out = real_checkpoint("resume-other-case");
    let ck = out.join("checkpoint.h5");
    // A wider block: more particles than the checkpoint holds.
    let other = out.parent().map(|p| p.join("wider.toml")).unwrap_or_default();
    let text = read(Path::new(TINY2)).replace("fine_width = 1.6e-4", "fine_width = 2.0e-4");
    assert!(text.contains("fine_width = 2.0e-4"), "case edit did not apply");
    if let Err(e) = std::fs::write(&other, text) {
        panic!("cannot write {}: {e}", other.display());
    }
    let r = fvpm(&["run", &s(&other), "--out", &s(&out), "--resume"]);
    assert_input_error("wider case", r, &s(&ck), "checkpoint is from another case");
    // A narrower block: fewer particles.
    let text = read(Path::new(TINY2)).replace("fine_width = 1.6e-4", "fine_width = 1.2e-4");
    if let Err(e) = std::fs::write(&other, text) {
        panic!("cannot write {}: {e}", other.display());
    }
    let r = fvpm(&["run", &s(&other), "--out", &s(&out), "--resume"]);
    assert_input_error("narrower case", r, &s(&ck), "checkpoint is from another case");
    // The checkpoint is untouched and still resumes its own case.
    let r = fvpm(&["run", TINY2, "--out", &s(&out), "--resume", "-q"]);
    assert_eq!(r.0, Some(0), "own case does not resume: {}", r.1);
    let summary = read_summary(&out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((summary.status, summary.n_impacts), (RunStatus::Completed, 2));
}

// ------------------------------------------------------------------------------ failing run

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn a_sphere_aimed_beside_a_crater_lip_starts_clear_of_it_and_loses_energy() {
    // Before the sphere was placed clear of raised material, impact 5 of this case started 7 µm
    // inside a crater lip: F_max 10 kN in the first step, restitution 23, energy × 32.
    let dir = scratch("crater-lip");
    let out = dir.join("out");
    let (code, stderr) = fvpm(&["run", CRATER_LIP, "--out", &s(&out), "-q", "--threads", "2"]);
    assert_no_panic("crater-lip", &stderr);
    assert_eq!(code, Some(0), "crater-lip: exit code {code:?}; stderr: {stderr}");
    let summary = read_summary(&out).unwrap_or_else(|e| panic!("summary.json: {e}"));
    assert_eq!(summary.status, RunStatus::Completed);
    assert_eq!(summary.impacts.len(), 5);
    for r in &summary.impacts {
        let v_in: f64 = r.v_in_m_per_s.iter().map(|v| v * v).sum::<f64>().sqrt();
        let v_out: f64 = r.v_out_m_per_s.iter().map(|v| v * v).sum::<f64>().sqrt();
        // 55 m/s on Ti-6Al-4V: peak force ≈ 2–3 N (measured), the sphere leaves slower.
        assert!(r.max_normal_force_n < 10.0, "impact {}: F_max {} N", r.index + 1, r.max_normal_force_n);
        assert!(r.restitution > 0.0 && r.restitution < 1.0, "impact {}: e = {}", r.index + 1, r.restitution);
        assert!(v_out < v_in, "impact {}: |v_out| {v_out} ≥ |v_in| {v_in}", r.index + 1);
    }
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn a_run_that_blows_up_stops_cleanly_with_exit_1() {
    let dir = scratch("blow-up");
    let out = dir.join("out");
    let (code, stderr) = fvpm(&["run", BLOW_UP, "--out", &s(&out), "-q"]);
    assert_no_panic("blow-up", &stderr);
    assert_eq!(code, Some(1), "blow-up: exit code {code:?}, expected 1; stderr: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "blow-up: expected one stderr line, got {stderr:?}");
    let summary = read_summary(&out).unwrap_or_else(|e| panic!("summary.json after failure: {e}"));
    assert_eq!(summary.status, RunStatus::Failed, "status after blow-up");
    let reason = summary.failure_reason.clone().unwrap_or_default();
    assert!(
        reason.contains("particle ") && reason.contains("t = "),
        "failure_reason names no particle/time: {reason:?}"
    );
    assert!(stderr.contains(&reason), "stderr {stderr:?} does not carry the failure reason {reason:?}");
    let (particles, json) = read_checkpoint(&out.join("checkpoint.h5")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(particles.len(), summary.n_particles, "checkpoint vs summary particle count");
    assert!(json.contains("fvpm-run-state"), "checkpoint state JSON: {}", &json[..json.len().min(200)]);

    // Resuming reads the checkpoint and fails again (the escaped particle is still outside the
    // domain of the initial target), rather than panicking or silently completing.
    let (code, stderr) = fvpm(&["run", BLOW_UP, "--out", &s(&out), "--resume", "-q"]);
    assert_no_panic("resumed blow-up", &stderr);
    assert_eq!(code, Some(1), "resumed blow-up: exit code {code:?}, expected 1; stderr: {stderr}");
    let again = read_summary(&out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.status, RunStatus::Failed, "status after resumed blow-up");
    assert!(again.steps >= summary.steps, "resumed run went back in steps: {} < {}", again.steps, summary.steps);
}

// ------------------------------------------------------------------------------ determinism

/// Every dataset under `particles/` of a checkpoint as raw bits.
fn particle_bits(path: &Path) -> BTreeMap<String, Vec<u64>> {
    let f = hdf5::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let g = f.group("particles").unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let names = g.member_names().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(names.len() >= 14, "{}: only datasets {names:?}", path.display());
    let mut out = BTreeMap::new();
    for name in names {
        let ds = g.dataset(&name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let td = ds.dtype().and_then(|t| t.to_descriptor()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let err = |e: hdf5::Error| -> Vec<u64> { panic!("{}: {name}: {e}", path.display()) };
        let bits: Vec<u64> = match td {
            TypeDescriptor::Float(FloatSize::U8) => {
                ds.read_raw::<f64>().map(|v| v.iter().map(|x| x.to_bits()).collect()).unwrap_or_else(err)
            }
            TypeDescriptor::Unsigned(IntSize::U8) => ds.read_raw::<u64>().unwrap_or_else(err),
            TypeDescriptor::Unsigned(IntSize::U1) => {
                ds.read_raw::<u8>().map(|v| v.iter().map(|&x| u64::from(x)).collect()).unwrap_or_else(err)
            }
            other => panic!("{}: {name}: unexpected type {other:?}", path.display()),
        };
        out.insert(name, bits);
    }
    out
}

/// The checkpoint's state JSON without the wall time.
fn state_without_wall_time(path: &Path) -> serde_json::Value {
    let (_, json) = read_checkpoint(path).unwrap_or_else(|e| panic!("{e}"));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"));
    if let Some(o) = v.as_object_mut() {
        o.remove("wall_time_before");
    }
    v
}

/// summary.json without the fields that measure the machine.
fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&read(&dir.join("summary.json"))).unwrap_or_else(|e| panic!("{e}"));
    if let Some(o) = v.as_object_mut() {
        for k in ["wall_time_s", "particle_steps_per_s", "threads"] {
            assert!(o.remove(k).is_some(), "summary.json has no {k}");
        }
    }
    v
}

fn assert_same_results(what: &str, a: &Path, b: &Path, with_state: bool) {
    assert_eq!(read(&a.join("impacts.csv")), read(&b.join("impacts.csv")), "{what}: impacts.csv differs");
    let (pa, pb) = (particle_bits(&a.join("checkpoint.h5")), particle_bits(&b.join("checkpoint.h5")));
    assert_eq!(pa.keys().collect::<Vec<_>>(), pb.keys().collect::<Vec<_>>(), "{what}: dataset names");
    for (name, va) in &pa {
        let vb = &pb[name];
        assert_eq!(va.len(), vb.len(), "{what}: particles/{name} length");
        if let Some(i) = va.iter().zip(vb).position(|(x, y)| x != y) {
            panic!(
                "{what}: particles/{name} differs first at element {i}: {:e} vs {:e} (bits {:#x} vs {:#x})",
                f64::from_bits(va[i]),
                f64::from_bits(vb[i]),
                va[i],
                vb[i]
            );
        }
    }
    if with_state {
        let (sa, sb) =
            (state_without_wall_time(&a.join("checkpoint.h5")), state_without_wall_time(&b.join("checkpoint.h5")));
        assert!(sa == sb, "{what}: checkpoint state JSON differs");
        assert_eq!(summary_without_timing(a), summary_without_timing(b), "{what}: summary.json differs");
    }
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn runs_are_bitwise_identical_run_to_run_and_across_thread_counts() {
    let dir = scratch("determinism");
    let outs: Vec<PathBuf> = ["t2-a", "t2-b", "t1"].iter().map(|n| dir.join(n)).collect();
    for (out, threads) in outs.iter().zip(["2", "2", "1"]) {
        let (code, err) = fvpm(&["run", TINY2, "--out", &s(out), "--threads", threads, "-q"]);
        assert_eq!(code, Some(0), "run with {threads} threads: {err}");
        let summary = read_summary(out).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((summary.status, summary.n_impacts), (RunStatus::Completed, 2), "{}", out.display());
        assert_eq!(summary.threads.to_string(), threads, "threads recorded in summary.json");
    }
    assert_same_results("run to run (2 threads)", &outs[0], &outs[1], true);
    assert_same_results("1 vs 2 threads", &outs[2], &outs[0], true);
}

// ------------------------------------------------------------------------------ durability

fn mtime(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// Every output file present is readable, and impacts.csv is a prefix of the reference.
fn assert_outputs_readable(what: &str, out: &Path, reference_csv: &str) {
    if out.join("summary.json").exists() {
        let s = read_summary(out).unwrap_or_else(|e| panic!("{what}: summary.json unreadable: {e}"));
        assert_ne!(s.status, RunStatus::Failed, "{what}: status failed");
    }
    if out.join("impacts.csv").exists() {
        let rows = read_impacts_csv(out).unwrap_or_else(|e| panic!("{what}: impacts.csv unreadable: {e}"));
        let text = read(&out.join("impacts.csv"));
        assert!(
            reference_csv.starts_with(&text),
            "{what}: impacts.csv ({} rows) is not a prefix of the reference",
            rows.len()
        );
    }
    if out.join("checkpoint.h5").exists() {
        if let Err(e) = read_checkpoint(&out.join("checkpoint.h5")) {
            panic!("{what}: checkpoint.h5 unreadable: {e}");
        }
    }
}

/// Seeded xorshift in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn wait_with_timeout(child: &mut Child, what: &str, limit: Duration) -> Option<i32> {
    let t0 = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return status.code(),
            Ok(None) if t0.elapsed() < limit => std::thread::sleep(Duration::from_millis(5)),
            Ok(None) => {
                let _ = child.kill();
                panic!("{what}: still running after {limit:?}");
            }
            Err(e) => panic!("{what}: {e}"),
        }
    }
}

fn run_args(out: &str, resume: bool) -> Vec<&str> {
    let mut a = vec!["run", TINY4, "--out", out, "-q"];
    if resume {
        a.push("--resume");
    }
    a
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn sigkill_at_random_moments_then_resume_gives_the_uninterrupted_result() {
    let dir = scratch("kill");
    let reference = dir.join("reference");
    let t0 = Instant::now();
    let (code, err) = fvpm(&run_args(&s(&reference), false));
    let t_full = t0.elapsed().as_secs_f64();
    assert_eq!(code, Some(0), "reference run: {err}");
    let reference_csv = read(&reference.join("impacts.csv"));
    assert_eq!(reference_csv.lines().count(), 5, "reference impacts.csv: {reference_csv}");

    let out = dir.join("killed");
    let out_s = s(&out);
    let mut rng = Rng(0x5EED_0001);
    let (mut landed, mut after_checkpoint, mut attempts) = (0, 0, 0);
    // Random kill times, then kills right after a new checkpoint appears (the moment between
    // checkpoint.h5 and summary.json/impacts.csv being rewritten).
    while landed < 6 && attempts < 30 {
        attempts += 1;
        let resume = out.join("checkpoint.h5").exists();
        let mut child = spawn(&run_args(&out_s, resume));
        let by_checkpoint = landed >= 3;
        let killed_running = if by_checkpoint {
            let before = mtime(&out.join("checkpoint.h5"));
            let t = Instant::now();
            loop {
                if let Ok(Some(_)) = child.try_wait() {
                    break false;
                }
                let now = mtime(&out.join("checkpoint.h5"));
                if now.is_some() && now != before {
                    break child.kill().is_ok()
                        && child.try_wait().map(|s| s.is_none_or(|s| s.code().is_none())).unwrap_or(false);
                }
                if t.elapsed() > Duration::from_secs(60) {
                    let _ = child.kill();
                    panic!("no new checkpoint within 60 s");
                }
                std::thread::sleep(Duration::from_micros(200));
            }
        } else {
            let delay = t_full * (0.1 + 0.5 * rng.next());
            std::thread::sleep(Duration::from_secs_f64(delay));
            matches!(child.try_wait(), Ok(None)) && child.kill().is_ok()
        };
        let code = wait_with_timeout(&mut child, "killed run", Duration::from_secs(60));
        // The exit status decides whether the kill landed: a run can finish between the check
        // that it is running and the signal (a zombie takes SIGKILL without complaint), and then
        // it exits 0 like one that finished before the kill.
        if killed_running && code.is_none() {
            landed += 1;
            if by_checkpoint {
                after_checkpoint += 1;
            }
        } else {
            assert_eq!(code, Some(0), "a run that finished before its kill must succeed");
            // Finished: start over so that later kills still hit a running process.
            let _ = std::fs::remove_dir_all(&out);
        }
        assert_outputs_readable(&format!("after kill {attempts}"), &out, &reference_csv);
    }
    assert!(
        landed >= 4 && after_checkpoint >= 1,
        "only {landed} kills landed ({after_checkpoint} after a checkpoint) in {attempts} tries"
    );

    // Resume (or start, if no checkpoint was ever written) to the end.
    let resume = out.join("checkpoint.h5").exists();
    let (code, err) = fvpm(&run_args(&out_s, resume));
    assert_no_panic("final resume", &err);
    assert_eq!(code, Some(0), "final resume: {err}");
    let summary = read_summary(&out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((summary.status, summary.n_impacts), (RunStatus::Completed, 4));
    assert_same_results("killed and resumed vs uninterrupted", &out, &reference, false);
    let r = read_summary(&reference).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (summary.steps, summary.eroded_mass_kg.to_bits(), summary.target_mass_kg.to_bits()),
        (r.steps, r.eroded_mass_kg.to_bits(), r.target_mass_kg.to_bits()),
        "summary figures differ from the uninterrupted run"
    );
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn sigterm_stops_with_exit_0_a_running_status_and_a_checkpoint_that_resumes() {
    let dir = scratch("term");
    let reference = dir.join("reference");
    // Forty impacts of the tiny case (≈ 2 s): four finished within the 150 ms before the
    // signal on a fast machine.
    fn args(out: &str, resume: bool) -> Vec<&str> {
        let mut a = run_args(out, resume);
        a.extend(["--impacts", "40"]);
        a
    }
    let ref_s = s(&reference);
    let (code, err) = fvpm(&args(&ref_s, false));
    assert_eq!(code, Some(0), "reference run: {err}");
    let reference_csv = read(&reference.join("impacts.csv"));

    let out = dir.join("terminated");
    let out_s = s(&out);
    let mut child = spawn(&args(&out_s, false));
    // Signal handlers are installed once the output folder is set up (case.toml written).
    let t = Instant::now();
    while !out.join("case.toml").exists() {
        assert!(t.elapsed() < Duration::from_secs(30), "case.toml never appeared");
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(150));
    let pid = child.id().to_string();
    let sent = Command::new("kill").args(["-TERM", &pid]).status();
    assert!(sent.as_ref().is_ok_and(|s| s.success()), "kill -TERM {pid} failed: {sent:?}");
    let code = wait_with_timeout(&mut child, "terminated run", Duration::from_secs(60));
    let mut stderr = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = std::io::Read::read_to_string(&mut e, &mut stderr);
    }
    assert_no_panic("SIGTERM", &stderr);
    assert_eq!(code, Some(0), "SIGTERM: exit code {code:?}, expected 0; stderr: {stderr}");
    let summary = read_summary(&out).unwrap_or_else(|e| panic!("summary.json after SIGTERM: {e}"));
    assert_eq!(summary.status, RunStatus::Running, "status after SIGTERM");
    assert!(summary.n_impacts < 40, "the run finished before SIGTERM arrived ({} impacts)", summary.n_impacts);
    let (particles, _) = read_checkpoint(&out.join("checkpoint.h5")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(particles.len(), summary.n_particles);
    assert_outputs_readable("after SIGTERM", &out, &reference_csv);

    let (code, err) = fvpm(&args(&out_s, true));
    assert_eq!(code, Some(0), "resume after SIGTERM: {err}");
    let done = read_summary(&out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((done.status, done.n_impacts), (RunStatus::Completed, 40));
    // A stop inside an impact keeps the last impact-boundary checkpoint (the amortised geometry
    // is not in the checkpoint), so the resumed run redoes that impact and the whole result is
    // the reference's, bit for bit.
    let text = read(&out.join("impacts.csv"));
    assert_eq!(text, reference_csv, "impacts.csv after SIGTERM + resume differs from the uninterrupted run");
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn a_multirate_run_stopped_after_an_impact_and_resumed_equals_the_uninterrupted_run() {
    // Multi-rate stepping carries per-class accelerations and support reactions between
    // cycles; the checkpoint (written at cycle ends) must carry them for `--resume` to stay
    // bitwise. erosion-20 (two levels) with numerics.multirate = true, 3 impacts.
    let dir = scratch("multirate-resume");
    let base = read(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/tests/erosion-20.toml")));
    assert!(base.contains("[numerics]\n"), "erosion-20.toml has a [numerics] table");
    let case = dir.join("erosion-mr.toml");
    std::fs::write(&case, base.replace("[numerics]\n", "[numerics]\nmultirate = true\n")).expect("case");
    let (reference, resumed) = (dir.join("reference"), dir.join("resumed"));
    let (code, err) = fvpm(&["run", &s(&case), "--out", &s(&reference), "--impacts", "3", "--threads", "2", "-q"]);
    assert_eq!(code, Some(0), "reference: {err}");
    let (code, err) = fvpm(&["run", &s(&case), "--out", &s(&resumed), "--impacts", "1", "--threads", "1", "-q"]);
    assert_eq!(code, Some(0), "first impact: {err}");
    let args = ["run", &s(&case), "--out", &s(&resumed), "--impacts", "3", "--resume", "--threads", "2", "-q"];
    let (code, err) = fvpm(&args);
    assert_no_panic("resume", &err);
    assert_eq!(code, Some(0), "resume: {err}");
    let (_, json) = read_checkpoint(&resumed.join("checkpoint.h5")).unwrap_or_else(|e| panic!("{e}"));
    assert!(json.contains("class_acceleration"), "the checkpoint carries the class accelerations");
    assert_same_results("multi-rate, resumed vs uninterrupted", &resumed, &reference, false);
    let (a, b) = (read_summary(&resumed).expect("summary"), read_summary(&reference).expect("summary"));
    assert_eq!((a.n_impacts, a.steps, a.eroded_mass_kg.to_bits()), (b.n_impacts, b.steps, b.eroded_mass_kg.to_bits()));
}
