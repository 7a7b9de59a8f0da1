//! Output files: every file the CLI writes goes through the compiler's atomic writer
//! ([`assao_compiler::files`]), so a failed or interrupted write never leaves a half-written
//! file under the asked name; [`remove_temporaries_on_interrupt`] makes Ctrl-C and SIGTERM
//! remove the temporaries in flight (bundle directories too).

use anyhow::{Context as _, Result};
use assao_compiler::files;
use std::path::Path;

/// Makes Ctrl-C and SIGTERM remove the temporaries being written
/// ([`files::abandon_writes`]), then exit with status 130 (the shell's code for an
/// interrupted command).
pub fn remove_temporaries_on_interrupt() -> Result<()> {
    ctrlc::set_handler(|| {
        files::abandon_writes();
        eprintln!("interrupted; no output was left half-written");
        std::process::exit(130);
    })
    .context("installing the Ctrl-C handler")
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    Ok(files::write_file(path, bytes)?)
}

/// Checks that `path` can be written as an output, before the command's work.
pub fn check(path: &Path) -> Result<()> {
    Ok(files::check_output(path)?)
}

/// Checks, before any work, that `dir` (an option's value, `option`) can be an output
/// directory.
pub fn check_dir(option: &str, dir: &Path) -> Result<()> {
    Ok(files::check_output_dir(option, dir)?)
}
