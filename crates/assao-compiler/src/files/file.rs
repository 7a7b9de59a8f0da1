//! Writing a file atomically: under a hidden temporary name beside it, renamed into place, so
//! a failed or interrupted write never leaves a half-written file under the asked name. A
//! failed write removes its temporary; so does [`super::abandon_writes`] for the writes in
//! flight.

use super::{follow_links, process_runs};
use sha2::{Digest, Sha256};
use std::io::{Error, ErrorKind};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporaries being written now (by any thread).
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes the temporaries being written that `which` selects.
pub(super) fn remove_in_flight(which: impl Fn(&Path) -> bool) {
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

/// An I/O error whose message starts with the user's path.
fn at(path: &Path, kind: ErrorKind, message: impl std::fmt::Display) -> Error {
    Error::new(kind, format!("{}: {message}", path.display()))
}

/// Writes `path` through `write`, which gets the temporary path to fill; the caller's error
/// type only needs to take an I/O error. The name is checked (a final file name, not an
/// existing directory, FIFO or device) before anything is created.
pub fn write_file_with<E: From<Error>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let target = destination(path)?;
    let temp = InFlight::new(temporary(&target)?);
    let temp = &temp.0;
    let result = write(temp).and_then(|()| {
        std::fs::rename(temp, &target)
            .map_err(|e| E::from(at(path, e.kind(), format_args!("writing: {e}"))))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(temp);
    }
    result
}

/// Writes `bytes` to `path` as [`write_file_with`] does.
pub fn write_file(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), Error> {
    write_file_with(path, |temp| {
        std::fs::write(temp, bytes).map_err(|e| at(path, e.kind(), format_args!("writing: {e}")))
    })
}

/// Where the bytes for `path` go: `path`, or the file a symbolic link at `path` points to (the
/// link is kept, as a plain write would keep it). An existing FIFO, device or socket is
/// refused: renaming over it would replace it, and writing into it is not writing a file.
fn destination(path: &Path) -> Result<PathBuf, Error> {
    let target = follow_links(path).map_err(|e| at(path, e.kind(), e))?;
    if let Ok(meta) = std::fs::metadata(&target) {
        if !meta.is_file() && !meta.is_dir() {
            return Err(at(
                path,
                ErrorKind::InvalidInput,
                "is not a regular file (a FIFO, device or socket); give the name of a file to write",
            ));
        }
    }
    Ok(target)
}

/// Checks that `path` can be written as an output (a file name, not a directory, FIFO or
/// device, under directories that exist or can be made), so that a command refuses a bad
/// output before its work rather than after.
pub fn check_output(path: &Path) -> Result<(), Error> {
    check_target(&destination(path)?).map(drop)
}

/// Checks, before any work, that `dir` (the value of the option `option`) can be an output
/// directory: a directory, or a path whose nearest existing ancestor is one.
pub fn check_output_dir(option: &str, dir: &Path) -> Result<(), Error> {
    let message = match file_in_the_way(dir) {
        None => return Ok(()),
        Some(d) if d == dir => {
            "is a file, not a directory (give a directory to write into)".to_owned()
        }
        Some(d) => format!("{} is a file, not a directory", d.display()),
    };
    Err(Error::new(
        ErrorKind::InvalidInput,
        format!("{option} {}: {message}", dir.display()),
    ))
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

/// [`check_output`] of a destination; its file name and the directory it goes in.
fn check_target(path: &Path) -> Result<(&std::ffi::OsStr, &Path), Error> {
    let name = path
        .file_name()
        .ok_or_else(|| at(path, ErrorKind::InvalidInput, "not a file name"))?;
    if path.is_dir() {
        return Err(at(
            path,
            ErrorKind::InvalidInput,
            "is a directory; give the name of a file to write",
        ));
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if let Some(d) = file_in_the_way(dir) {
        return Err(at(
            path,
            ErrorKind::InvalidInput,
            format_args!("{} is a file, not a directory", d.display()),
        ));
    }
    Ok((name, dir))
}

/// The temporary sibling of `path` (its parent directory created).
fn temporary(path: &Path) -> Result<PathBuf, Error> {
    let (name, dir) = check_target(path)?;
    std::fs::create_dir_all(dir).map_err(|e| at(dir, e.kind(), format_args!("creating: {e}")))?;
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

/// `.NAME`, or for a long name `.PREFIX~HASH` (the first 8 bytes of the name's SHA-256): what
/// [`temporary_name`] puts before the pid.
fn temporary_stem(name: &str) -> String {
    // Room for `.` + a pid of up to 10 digits + `.partial`.
    const SUFFIX: usize = 1 + 10 + ".partial".len();
    let short = format!(".{name}");
    if short.len() + SUFFIX <= NAME_MAX {
        return short;
    }
    let hash = Sha256::digest(name.as_bytes());
    let tail = format!("~{}", crate::bundle::hex(&hash[..8]));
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
        if pid.is_some_and(|pid| !process_runs(pid)) {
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
        let e = write_file(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        let unnamed = tmp.path().join("x").join("..");
        let e = write_file(&unnamed, b"x").unwrap_err().to_string();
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
        write_file(&path, b"whole").unwrap();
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
            write_file(&path, b"long").unwrap();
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
        write_file(&chain, b"new").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"new");
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert!(std::fs::symlink_metadata(&chain).unwrap().is_symlink());
        // A dangling link makes its target.
        let dangling = tmp.path().join("dangling.md");
        std::os::unix::fs::symlink("real/b.md", &dangling).unwrap();
        write_file(&dangling, b"b").unwrap();
        assert_eq!(std::fs::read(tmp.path().join("real/b.md")).unwrap(), b"b");
        let fifo = tmp.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.is_ok_and(|s| s.success()), "mkfifo (coreutils)");
        let e = write_file(&fifo, b"x").unwrap_err().to_string();
        assert!(e.contains("is not a regular file"), "{e}");
        assert!(!std::fs::symlink_metadata(&fifo).unwrap().is_file());
        let loop_a = tmp.path().join("loop");
        std::os::unix::fs::symlink("loop", &loop_a).unwrap();
        let e = write_file(&loop_a, b"x").unwrap_err().to_string();
        assert!(e.contains("too many levels"), "{e}");
    }

    #[test]
    fn an_interrupt_removes_the_temporaries_being_written() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("a.png");
        write_file_with(&path, |temp| {
            std::fs::write(temp, b"half")?;
            assert!(IN_FLIGHT.lock().unwrap().iter().any(|p| p == temp));
            // What the handler does before it exits (to this test's files only: the other
            // tests write at the same time).
            remove_in_flight(|p| p.starts_with(tmp.path()));
            assert!(!temp.exists());
            Err(Error::other("interrupted"))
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
        let e = write_file_with(&path, |temp| {
            std::fs::write(temp, b"half")?;
            Err(Error::other("the writer failed"))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "the writer failed");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
        write_file(&path, b"whole").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"whole");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }
}
