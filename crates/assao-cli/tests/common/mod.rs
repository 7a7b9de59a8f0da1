//! Running the `assao` binary from the repository root, shared by the CLI tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `assao` as [`assao`] runs it, but under `timeout 60`: for inputs that could make a read
/// wait for ever (a FIFO), so that such a bug fails the test instead of hanging it.
pub fn assao_within_a_minute(args: &[&str]) -> Output {
    Command::new("timeout")
        .arg("60")
        .arg(env!("CARGO_BIN_EXE_assao"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("run assao under timeout")
}

/// The largest peak resident set of the children waited for so far, in bytes: one figure for
/// the whole test process, so a test binary that measures it runs one test that does.
#[cfg(target_os = "linux")]
pub fn children_peak() -> u64 {
    use nix::sys::resource::{getrusage, UsageWho};
    let kib = getrusage(UsageWho::RUSAGE_CHILDREN).unwrap().max_rss();
    u64::try_from(kib).unwrap() * 1024
}

/// Makes a FIFO at `path` (coreutils' `mkfifo`).
pub fn mkfifo(path: &Path) {
    let made = Command::new("mkfifo").arg(path).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo {}", path.display());
}

pub fn assao(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_assao"))
        .current_dir(repo())
        .args(args)
        .output()
        .expect("run assao")
}

/// Stdout followed by stderr.
pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The output of a run that must succeed.
pub fn ok(out: &Output) -> String {
    let t = text(out);
    assert!(out.status.success(), "{t}");
    t
}

/// A run that must fail with `needle` in its output, and no panic.
pub fn fails(out: &Output, needle: &str) {
    let t = text(out);
    assert!(!out.status.success(), "expected a failure: {t}");
    assert!(t.contains(needle), "expected `{needle}` in: {t}");
    assert!(!t.contains("panicked"), "no panic on user input: {t}");
}
