//! Replacing a bundle directory atomically: a complete sibling directory exchanged with the
//! previous one in one step where the OS can, else renamed into place with the previous one
//! put back on failure.

use super::process_runs;
use crate::Error;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Puts the finished `tmp` in place as `dir`. Where `dir` exists (`old` is given), the two are
/// exchanged in one step where the OS and file system can (`exchange`; `tmp` then holds the
/// previous bundle, for the caller to remove), so that `dir` names a complete bundle at every
/// moment, even if the process is killed. Otherwise the previous bundle is renamed to `old`
/// first and removed after; if the final rename fails it is put back rather than leave
/// nothing under `dir`. `exchange` is [`exchange`] and `rename` `std::fs::rename`
/// (parameters so that a test can make them fail).
pub(crate) fn swap_into_place(
    tmp: &Path,
    dir: &Path,
    old: Option<&Path>,
    exchange: impl Fn(&Path, &Path) -> std::io::Result<()>,
    rename: impl Fn(&Path, &Path) -> std::io::Result<()>,
) -> Result<(), Error> {
    let Some(old) = old else {
        return rename(tmp, dir).map_err(|e| Error::io(dir, e));
    };
    // Any failure (not supported here, or a real error) falls back to the two renames, which
    // report a real error themselves.
    if exchange(tmp, dir).is_ok() {
        return Ok(());
    }
    rename(dir, old).map_err(|e| Error::io(dir, e))?;
    if let Err(e) = rename(tmp, dir) {
        let _ = rename(old, dir);
        return Err(Error::io(dir, e));
    }
    std::fs::remove_dir_all(old).map_err(|e| Error::io(old, e))
}

/// Exchanges two directories in one step: Linux's `renameat2` with `RENAME_EXCHANGE`.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub(crate) fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use nix::fcntl::{renameat2, RenameFlags, AT_FDCWD};
    renameat2(AT_FDCWD, a, AT_FDCWD, b, RenameFlags::RENAME_EXCHANGE).map_err(Into::into)
}

/// Where the OS has no exchange of two paths: always an error, so the renames are used.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub(crate) fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::ErrorKind::Unsupported.into())
}

/// The temporary directories of the bundle writes in progress. A write holds the lock from
/// choosing its temporary to the end of its swap, so [`abandon_writes`] never finds a bundle
/// half swapped.
pub(crate) static WRITES: Writes = Writes(Mutex::new(Vec::new()));

pub(crate) struct Writes(Mutex<Vec<PathBuf>>);

impl Writes {
    pub(crate) fn lock(&self) -> MutexGuard<'_, Vec<PathBuf>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits for a write in progress to finish, removes what is left of the temporaries and
    /// keeps the lock, so that no write starts after it.
    pub(super) fn abandon(&self) {
        let mut writes = self.lock();
        for tmp in writes.drain(..) {
            let _ = std::fs::remove_dir_all(tmp);
        }
        std::mem::forget(writes);
    }
}

/// The tags of [`Bundle::write`]'s sibling directories, `.NAME.TAG-PID`: the bundle being
/// written, and the previous bundle while it is swapped out.
pub(crate) const TMP_TAG: &str = "assao-tmp";
pub(crate) const OLD_TAG: &str = "assao-old";

/// Removes the sibling directories a killed write of bundle `name` left in `parent`: those
/// whose process no longer runs. (Where that cannot be told, on systems without `/proc`,
/// they are kept.)
pub(crate) fn remove_stale_siblings(parent: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(rest) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&format!(".{name}.")))
        else {
            continue;
        };
        let pid = [TMP_TAG, OLD_TAG].iter().find_map(|tag| {
            rest.strip_prefix(tag)?
                .strip_prefix('-')?
                .parse::<u32>()
                .ok()
        });
        if pid.is_some_and(|pid| !process_runs(pid)) {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// A directory holding one file `name` with `text`.
    fn dir_with(path: &Path, text: &str) {
        std::fs::create_dir_all(path).unwrap();
        std::fs::write(path.join("name"), text).unwrap();
    }

    fn text_of(path: &Path) -> String {
        std::fs::read_to_string(path.join("name")).unwrap()
    }

    /// `tmp` holding a new bundle and `dir` a previous one under `root`, and the `old` path.
    fn new_and_previous(root: &Path) -> (PathBuf, PathBuf, PathBuf) {
        let [tmp, dir, old] = ["tmp", "bundle", "old"].map(|n| root.join(n));
        dir_with(&tmp, "new");
        dir_with(&dir, "previous");
        (tmp, dir, old)
    }

    #[test]
    fn a_failed_final_rename_puts_the_previous_bundle_back() {
        let root = tempfile::tempdir().unwrap();
        let (tmp, dir, old) = new_and_previous(root.path());
        // The second rename (tmp -> dir) fails; the others are real.
        let calls = Cell::new(0);
        let rename = |from: &Path, to: &Path| {
            calls.set(calls.get() + 1);
            if calls.get() == 2 {
                return Err(std::io::Error::other("injected failure"));
            }
            std::fs::rename(from, to)
        };
        let e = swap_into_place(&tmp, &dir, Some(&old), unsupported, rename).unwrap_err();
        assert!(e.to_string().contains("injected failure"), "{e}");
        assert_eq!(calls.get(), 3);
        assert_eq!(text_of(&dir), "previous");
        assert!(!old.exists());
        assert_eq!(text_of(&tmp), "new", "the caller removes the temporary");

        // Without a failure the new bundle replaces the previous one, which is removed.
        swap_into_place(&tmp, &dir, Some(&old), unsupported, |f, t| {
            std::fs::rename(f, t)
        })
        .unwrap();
        assert_eq!(text_of(&dir), "new");
        assert!(!old.exists() && !tmp.exists());
    }

    /// An exchange that is never available (the fallback path).
    fn unsupported(_: &Path, _: &Path) -> std::io::Result<()> {
        Err(std::io::ErrorKind::Unsupported.into())
    }

    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[test]
    fn replacing_a_bundle_exchanges_the_two_directories_in_one_step() {
        let root = tempfile::tempdir().unwrap();
        let (tmp, dir, old) = new_and_previous(root.path());
        // No rename is made: the exchange alone swaps them.
        let no_rename = |_: &Path, _: &Path| -> std::io::Result<()> { panic!("renamed") };
        swap_into_place(&tmp, &dir, Some(&old), exchange, no_rename).unwrap();
        assert_eq!(text_of(&dir), "new");
        assert_eq!(
            text_of(&tmp),
            "previous",
            "the caller removes the previous bundle"
        );
        assert!(!old.exists());
    }

    #[test]
    fn abandoning_writes_waits_for_the_write_in_progress_and_removes_its_temporary() {
        let root = tempfile::tempdir().unwrap();
        let tmp = root.path().join(".b.assao-tmp-1");
        dir_with(&tmp, "half");
        let writes = Writes(Mutex::new(Vec::new()));
        let abandoned = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|scope| {
            let mut guard = writes.lock();
            guard.push(tmp.clone());
            scope.spawn(|| {
                writes.abandon();
                abandoned.store(true, std::sync::atomic::Ordering::SeqCst);
            });
            // The handler waits while the write holds the lock.
            std::thread::sleep(std::time::Duration::from_millis(50));
            assert!(!abandoned.load(std::sync::atomic::Ordering::SeqCst));
            assert!(tmp.exists());
            drop(guard);
        });
        assert!(abandoned.load(std::sync::atomic::Ordering::SeqCst));
        assert!(!tmp.exists());
        // The lock stays taken: no write starts after an abandon.
        assert!(writes.0.try_lock().is_err());
    }
}
