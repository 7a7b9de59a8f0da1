//! Running the `assao` binary from the repository root, shared by the CLI tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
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
