//! Running the `assao` binary from the repository root, shared by the CLI tests.
#![allow(dead_code)]

pub mod chromium;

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

/// Decodes standard base64 (RFC 4648; padding optional), as pages write it.
pub fn base64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let digits: Vec<u8> = text
        .bytes()
        .filter(|&c| c != b'=')
        .map(|c| value(c).expect("base64"))
        .collect();
    digits
        .chunks(4)
        .flat_map(|q| {
            let n = q
                .iter()
                .enumerate()
                .fold(0u32, |n, (i, &d)| n | (d as u32) << (18 - 6 * i));
            let bytes = n.to_be_bytes();
            bytes[1..q.len()].to_vec()
        })
        .collect()
}
