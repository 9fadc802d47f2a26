fn main() -> std::process::ExitCode {
    fvpm::cli::main_with_args(std::env::args_os())
}
