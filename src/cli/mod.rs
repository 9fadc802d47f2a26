//! Command-line interface (in progress).
use std::ffi::OsString;
/// Entry point of the binary.
pub fn main_with_args<I: IntoIterator<Item = OsString>>(_args: I) -> std::process::ExitCode {
    std::process::ExitCode::from(1)
}
