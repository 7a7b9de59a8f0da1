//! Headless Chromium (the Debian package `chromium`), shared by the tests that open a page:
//! the web host's and `assao diff --html`'s. A missing browser fails the test; it never skips.

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What a Chromium run printed.
pub struct Run {
    pub stdout: String,
    pub log: String,
    pub status: std::process::ExitStatus,
}

/// The last 40 lines of `s`, for failure messages.
pub fn tail(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(40)..].join("\n")
}

/// Runs `chromium --headless=new --no-sandbox --no-first-run` with `args` on `url`, in a
/// profile of its own; kills it and fails the test past `deadline`.
pub fn run(args: &[&str], url: &str, deadline: Duration) -> Run {
    let profile = tempfile::tempdir().unwrap();
    let spawned = Command::new("chromium")
        .args(["--headless=new", "--no-sandbox", "--no-first-run"])
        .args(args)
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(url)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => panic!(
            "`chromium` is not installed: install the Debian package `chromium` \
             (apt-get install -y chromium); this test opens a page in a real browser and never skips"
        ),
        Err(e) => panic!("cannot start chromium: {e}"),
    };
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (stdout, log) = (stdout.join().unwrap(), stderr.join().unwrap());
    let Some(status) = status else {
        panic!(
            "chromium ran past {deadline:?} on {url}; its log:\n{}",
            tail(&log)
        );
    };
    eprintln!("chromium: {:.1} s", start.elapsed().as_secs_f64());
    Run {
        stdout,
        log,
        status,
    }
}
