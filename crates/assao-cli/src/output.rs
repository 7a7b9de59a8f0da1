//! Output files: each is written under a hidden temporary name beside it and renamed into
//! place, so a failed or interrupted write never leaves a half-written file under the asked
//! name; a failed write removes its temporary file, and so does Ctrl-C or SIGTERM once
//! [`remove_temporaries_on_interrupt`] is installed (for bundle directories too).

use anyhow::{bail, Context as _, Result};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporaries being written now (by any thread).
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Makes Ctrl-C and SIGTERM remove the temporaries being written (files here, a bundle's
/// directory in [`assao_compiler::bundle::abandon_writes`]), then exit with status 130 (the
/// shell's code for an interrupted command).
pub fn remove_temporaries_on_interrupt() -> Result<()> {
    ctrlc::set_handler(|| {
        remove_in_flight(|_| true);
        assao_compiler::bundle::abandon_writes();
        eprintln!("interrupted; no output was left half-written");
        std::process::exit(130);
    })
    .context("installing the Ctrl-C handler")
}

/// Removes the temporaries being written that `which` selects.
fn remove_in_flight(which: impl Fn(&Path) -> bool) {
    let in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    for temp in in_flight.iter().filter(|p| which(p)) {
        let _ = std::fs::remove_file(temp);
    }
}

/// Registers a temporary in [`IN_FLIGHT`] for as long as it lives.
struct InFlight(PathBuf);

impl InFlight {
    fn new(temp: PathBuf) -> Self {
        let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
        in_flight.push(temp.clone());
        InFlight(temp)
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = in_flight.iter().position(|p| *p == self.0) {
            in_flight.swap_remove(i);
        }
    }
}

/// Writes `path` through `write`, which gets the temporary path to fill. The name is checked
/// (a final file name, not an existing directory) before anything is created.
pub fn write_with(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let target = destination(path)?;
    let temp = InFlight::new(temporary(&target)?);
    let temp = &temp.0;
    let result = write(temp).and_then(|()| {
        std::fs::rename(temp, &target).with_context(|| format!("writing {}", path.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(temp);
    }
    result
}

/// Writes `bytes` to `path` as [`write_with`] does.
pub fn write_bytes(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    write_with(path, |temp| {
        std::fs::write(temp, bytes).with_context(|| format!("writing {}", path.display()))
    })
}

/// Where the bytes for `path` go: `path`, or the file a symbolic link at `path` points to (the
/// link is kept, as a plain write would keep it). An existing FIFO, device or socket is
/// refused: renaming over it would replace it, and writing into it is not writing a file.
fn destination(path: &Path) -> Result<PathBuf> {
    let target = assao_compiler::bundle::follow_links(path)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if let Ok(meta) = std::fs::metadata(&target) {
        if !meta.is_file() && !meta.is_dir() {
            bail!(
                "{}: is not a regular file (a FIFO, device or socket); give the name of a file \
                 to write",
                path.display()
            );
        }
    }
    Ok(target)
}

/// Checks that `path` can be written as an output (a file name, not a directory, FIFO or
/// device, under directories that exist or can be made), so that a command refuses a bad
/// `--out` before its work rather than after.
pub fn check(path: &Path) -> Result<()> {
    check_target(&destination(path)?).map(drop)
}

/// Checks, before any work, that `dir` (an option's value, `option`) can be an output
/// directory: a directory, or a path whose nearest existing ancestor is one.
pub fn check_dir(option: &str, dir: &Path) -> Result<()> {
    match file_in_the_way(dir) {
        None => Ok(()),
        Some(d) if d == dir => bail!(
            "{option} {}: is a file, not a directory (give a directory to write into)",
            dir.display()
        ),
        Some(d) => bail!(
            "{option} {}: {} is a file, not a directory",
            dir.display(),
            d.display()
        ),
    }
}

/// The nearest existing one of `dir` and its ancestors when it is not a directory (so `dir`
/// cannot be made or written into); `None` when it is one.
fn file_in_the_way(dir: &Path) -> Option<&Path> {
    let mut up = Some(dir);
    while let Some(d) = up.filter(|d| !d.as_os_str().is_empty()) {
        match std::fs::metadata(d) {
            Ok(meta) if meta.is_dir() => return None,
            Ok(_) => return Some(d),
            Err(_) => up = d.parent(),
        }
    }
    None
}

/// [`check`] of a destination; its file name and the directory it goes in.
fn check_target(path: &Path) -> Result<(&std::ffi::OsStr, &Path)> {
    let name = path
        .file_name()
        .with_context(|| format!("{}: not a file name", path.display()))?;
    if path.is_dir() {
        bail!(
            "{}: is a directory; give the name of a file to write",
            path.display()
        );
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if let Some(d) = file_in_the_way(dir) {
        bail!(
            "{}: {} is a file, not a directory",
            path.display(),
            d.display()
        );
    }
    Ok((name, dir))
}

/// The temporary sibling of `path` (its parent directory created).
fn temporary(path: &Path) -> Result<PathBuf> {
    let (name, dir) = check_target(path)?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = name.to_string_lossy();
    remove_stale_temporaries(dir, &name);
    Ok(dir.join(temporary_name(&name)))
}

/// The most bytes a file name may have on the common file systems (ext4, XFS, APFS, NTFS).
const NAME_MAX: usize = 255;

/// `.NAME.PID.partial`: the process id keeps two processes writing the same output from
/// sharing (and mixing) one temporary. A name too long for that to fit keeps its first bytes
/// and adds a hash of the whole name, so two long names with a common start still differ.
fn temporary_name(name: &str) -> String {
    format!("{}.{}.partial", temporary_stem(name), std::process::id())
}

/// `.NAME`, or for a long name `.PREFIX~HASH`: what [`temporary_name`] puts before the pid.
fn temporary_stem(name: &str) -> String {
    // Room for `.` + a pid of up to 10 digits + `.partial`.
    const SUFFIX: usize = 1 + 10 + ".partial".len();
    let short = format!(".{name}");
    if short.len() + SUFFIX <= NAME_MAX {
        return short;
    }
    use std::hash::{Hash as _, Hasher as _};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    name.hash(&mut hasher);
    let tail = format!("~{:016x}", hasher.finish());
    let mut keep = NAME_MAX - SUFFIX - 1 - tail.len();
    while !name.is_char_boundary(keep) {
        keep -= 1;
    }
    format!(".{}{tail}", &name[..keep])
}

/// Removes the temporaries of `name` in `dir` that processes which no longer run left (a
/// write killed by SIGKILL, which no handler sees).
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let stem = format!("{}.", temporary_stem(name));
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let pid = file
            .to_str()
            .and_then(|f| f.strip_prefix(&stem))
            .and_then(|rest| rest.strip_suffix(".partial"))
            .and_then(|pid| pid.parse::<u32>().ok());
        if pid.is_some_and(|pid| !assao_compiler::bundle::process_runs(pid)) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_or_a_path_without_a_name_is_refused_before_anything_is_created() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("outdir");
        std::fs::create_dir(&dir).unwrap();
        let e = write_bytes(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        let unnamed = tmp.path().join("x").join("..");
        let e = write_bytes(&unnamed, b"x").unwrap_err().to_string();
        assert!(e.contains("not a file name"), "{e}");
        assert!(!tmp.path().join("x").exists());
        let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "only outdir/ is left: {left:?}");
    }

    #[test]
    fn temporaries_carry_the_pid_and_dead_processes_ones_are_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("ao.png");
        let own = format!(".ao.png.{}.partial", std::process::id());
        assert_eq!(temporary_name("ao.png"), own);
        // Left by a killed write (a pid above Linux's 2^22 limit cannot run), by a process
        // that runs (this one: pid 1 might not be visible), and another output's.
        let dead = tmp
            .path()
            .join(format!(".ao.png.{}.partial", 4_194_305 + 7));
        let other = tmp
            .path()
            .join(format!(".other.png.{}.partial", 4_194_305 + 7));
        let running = tmp.path().join(&own);
        for p in [&dead, &other, &running] {
            std::fs::write(p, "half").unwrap();
        }
        write_bytes(&path, b"whole").unwrap();
        assert!(
            !dead.exists(),
            "a dead process's temporary of this output stays"
        );
        assert!(other.exists(), "another output's temporary was removed");
        assert_eq!(std::fs::read(&path).unwrap(), b"whole");
        assert!(
            !running.exists(),
            "this process's own temporary was renamed into place"
        );
    }

    #[test]
    fn a_name_near_the_length_limit_still_gets_a_temporary() {
        let tmp = tempfile::tempdir().unwrap();
        for len in [246, 255] {
            // Two-byte characters, so the cut has to find a character boundary.
            let name = format!("{}.md", "é".repeat((len - 3) / 2));
            let path = tmp.path().join(&name);
            write_bytes(&path, b"long").unwrap();
            assert_eq!(std::fs::read(&path).unwrap(), b"long");
            let temp = temporary_name(&name);
            assert!(temp.len() <= NAME_MAX, "{}", temp.len());
        }
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 2);
        assert_ne!(
            temporary_name(&format!("{}a", "x".repeat(300))),
            temporary_name(&format!("{}b", "x".repeat(300)))
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_link_is_written_through_and_a_fifo_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::create_dir(tmp.path().join("real")).unwrap();
        let file = tmp.path().join("real").join("a.md");
        std::fs::write(&file, b"old").unwrap();
        let link = tmp.path().join("link.md");
        std::os::unix::fs::symlink("real/a.md", &link).unwrap();
        let chain = tmp.path().join("chain.md");
        std::os::unix::fs::symlink("link.md", &chain).unwrap();
        write_bytes(&chain, b"new").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"new");
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert!(std::fs::symlink_metadata(&chain).unwrap().is_symlink());
        // A dangling link makes its target.
        let dangling = tmp.path().join("dangling.md");
        std::os::unix::fs::symlink("real/b.md", &dangling).unwrap();
        write_bytes(&dangling, b"b").unwrap();
        assert_eq!(std::fs::read(tmp.path().join("real/b.md")).unwrap(), b"b");
        let fifo = tmp.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.is_ok_and(|s| s.success()), "mkfifo (coreutils)");
        let e = write_bytes(&fifo, b"x").unwrap_err().to_string();
        assert!(e.contains("is not a regular file"), "{e}");
        assert!(!std::fs::symlink_metadata(&fifo).unwrap().is_file());
        let loop_a = tmp.path().join("loop");
        std::os::unix::fs::symlink("loop", &loop_a).unwrap();
        let e = write_bytes(&loop_a, b"x").unwrap_err().to_string();
        assert!(e.contains("too many levels"), "{e}");
    }

    #[test]
    fn an_interrupt_removes_the_temporaries_being_written() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("a.png");
        write_with(&path, |temp| {
            std::fs::write(temp, b"half")?;
            assert!(IN_FLIGHT.lock().unwrap().iter().any(|p| p == temp));
            // What the handler does before it exits (to this test's files only: the other
            // tests write at the same time).
            remove_in_flight(|p| p.starts_with(tmp.path()));
            assert!(!temp.exists());
            bail!("interrupted")
        })
        .unwrap_err();
        assert!(!IN_FLIGHT
            .lock()
            .unwrap()
            .iter()
            .any(|p| p.starts_with(tmp.path())));
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_failed_write_leaves_neither_the_file_nor_its_temporary() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("a.md");
        let e = write_with(&path, |temp| {
            std::fs::write(temp, b"half")?;
            bail!("the writer failed")
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "the writer failed");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
        write_bytes(&path, b"whole").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"whole");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }
}
