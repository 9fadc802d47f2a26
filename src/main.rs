fn main() -> std::process::ExitCode {
    // HDF5 (≥ 1.10.7) locks every file it opens with flock(). fvpm owns its output folder and
    // commits each step itself (`io::vtkhdf`, `NSteps` last), so the lock protects nothing, and
    // it made runs fail with "unable to lock file": a reader (a postprocess script, ParaView)
    // holding fields.vtkhdf open while the run appends, or a child process that inherited the
    // descriptor (HDF5 opens without O_CLOEXEC). Set before any thread starts; a value the user
    // set is kept. The test harness gets the same from .cargo/config.toml.
    if std::env::var_os("HDF5_USE_FILE_LOCKING").is_none() {
        std::env::set_var("HDF5_USE_FILE_LOCKING", "FALSE");
    }
    fvpm::cli::main_with_args(std::env::args_os())
}
