//! Every `fvpm` command of the README's "Running studies" block runs as written, from the
//! repository root, with the long ones reduced: `run` gets `--impacts 1` (the `[--impacts 20]`
//! placeholder is dropped), the study sweep is replaced by the tiny sweep of the same shape
//! (`cases/sweeps/tiny-model-angle.toml`), and `runs/` points to a temporary folder.
use std::process::Command;

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn readme_running_studies_commands_run_from_the_repository_root() {
    let root = env!("CARGO_MANIFEST_DIR");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).expect("README");
    let block = readme
        .split("## Running studies")
        .nth(1)
        .and_then(|s| s.split("```sh").nth(1))
        .and_then(|s| s.split("```").next())
        .expect("Running studies code block");
    let runs = std::env::temp_dir().join(format!("fvpm-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&runs);
    let mut ran = 0;
    for line in block.lines() {
        let cmd = line.split('#').next().unwrap_or("").trim();
        let Some(rest) = cmd.strip_prefix("fvpm ") else { continue };
        let mut args: Vec<String> =
            rest.split_whitespace().filter(|a| !a.starts_with('[') && !a.ends_with(']')).map(String::from).collect();
        for a in args.iter_mut() {
            if let Some(r) = a.strip_prefix("runs/") {
                *a = runs.join(r).display().to_string();
            }
            if a == "cases/sweeps/angle-curve.toml" {
                *a = "cases/sweeps/tiny-model-angle.toml".into();
            }
        }
        if args[0] == "run" {
            args.extend(["--impacts".into(), "1".into()]);
        }
        let out = Command::new(env!("CARGO_BIN_EXE_fvpm"))
            .current_dir(root)
            .arg("-q")
            .args(&args)
            .output()
            .expect("spawn fvpm");
        assert!(
            out.status.success(),
            "README command `fvpm {}` failed ({}): {}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        ran += 1;
    }
    assert!(ran >= 6, "expected the README's fvpm commands, found {ran}");
    let _ = std::fs::remove_dir_all(&runs);
}
