//! Writing a bundle to disk atomically, and checking one on disk against a build.

use super::{Bundle, FORMAT, MANIFEST, MODULES_DIR};
use crate::files::{
    exchange, follow_links, remove_stale_siblings, swap_into_place, OLD_TAG, TMP_TAG, WRITES,
};
use crate::Error;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

impl Bundle {
    /// Writes the bundle to `dir` atomically: into a sibling temporary directory, then renamed
    /// into place. An existing `dir` is replaced only if it is a bundle (or empty).
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        // A symbolic link is written through: the bundle replaces the one it points to and the
        // link stays, as a file output's link does.
        let dir = &follow_links(dir).map_err(|e| Error::Bundle {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        let name = dir
            .file_name()
            .ok_or_else(|| Error::Bundle {
                path: dir.display().to_string(),
                message: "the output path needs a final directory name".into(),
            })?
            .to_string_lossy()
            .into_owned();
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        };
        let replacing = dir.exists();
        if replacing && !is_bundle(dir)? {
            return Err(Error::Bundle {
                path: dir.display().to_string(),
                message: format!(
                    "exists and is not an ASSAO bundle (no {MANIFEST} with format \"{FORMAT}\"); refusing to overwrite it"
                ),
            });
        }
        std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
        // From here to the end of the swap, a Ctrl-C handler's `abandon_writes` waits.
        let mut writes = WRITES.lock();
        remove_stale_siblings(&parent, &name);
        let tmp = parent.join(format!(".{name}.{TMP_TAG}-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
        }
        writes.push(tmp.clone());
        let result = self.write_into(&tmp).and_then(|()| {
            let old =
                replacing.then(|| parent.join(format!(".{name}.{OLD_TAG}-{}", std::process::id())));
            swap_into_place(&tmp, dir, old.as_deref(), exchange, |from, to| {
                std::fs::rename(from, to)
            })
        });
        // After an exchange `tmp` holds the previous bundle; after a failure, the unfinished one.
        if tmp.exists() {
            let removed = std::fs::remove_dir_all(&tmp).map_err(|e| Error::io(&tmp, e));
            if result.is_ok() {
                removed?;
            }
        }
        writes.retain(|p| *p != tmp);
        result
    }

    fn write_into(&self, dir: &Path) -> Result<(), Error> {
        std::fs::create_dir_all(dir.join(MODULES_DIR)).map_err(|e| Error::io(dir, e))?;
        // The manifest goes last: a directory with a manifest is complete.
        for (path, bytes) in self.files.iter().filter(|(p, _)| *p != MANIFEST) {
            let full = dir.join(path);
            std::fs::write(&full, bytes).map_err(|e| Error::io(&full, e))?;
        }
        let full = dir.join(MANIFEST);
        std::fs::write(&full, &self.files[MANIFEST]).map_err(|e| Error::io(&full, e))
    }

    /// Compares with a bundle on disk: the differences (missing, extra or changed files), empty
    /// when `dir` is up to date.
    pub fn check(&self, dir: &Path) -> Result<Vec<String>, Error> {
        if !dir.exists() {
            return Ok(vec![format!("{} does not exist", dir.display())]);
        }
        // Something else there is an error, not a difference: a build would refuse it too.
        if !is_bundle(dir)? {
            return Err(Error::Bundle {
                path: dir.display().to_string(),
                message: format!(
                    "is not an ASSAO bundle (no {MANIFEST} with format \"{FORMAT}\"), so there is nothing to check"
                ),
            });
        }
        let mut on_disk = BTreeSet::new();
        for sub in [dir.to_owned(), dir.join(MODULES_DIR)] {
            if !sub.is_dir() {
                continue;
            }
            for entry in std::fs::read_dir(&sub).map_err(|e| Error::io(&sub, e))? {
                let entry = entry.map_err(|e| Error::io(&sub, e))?;
                if entry.path().is_file() {
                    let rel = entry
                        .path()
                        .strip_prefix(dir)
                        .map(|p| p.to_string_lossy().replace('\\', "/"));
                    on_disk.insert(rel.unwrap_or_default());
                }
            }
        }
        let mut diffs = Vec::new();
        for (path, bytes) in &self.files {
            if !on_disk.contains(path) {
                diffs.push(format!("missing: {path}"));
                continue;
            }
            let full = dir.join(path);
            let current = std::fs::read(&full).map_err(|e| Error::io(&full, e))?;
            if &current != bytes {
                diffs.push(format!("changed: {path}"));
            }
        }
        for path in on_disk {
            if !self.files.contains_key(&path) {
                diffs.push(format!("extra: {path}"));
            }
        }
        Ok(diffs)
    }
}

/// Whether `dir` holds a bundle manifest (or is empty, which is safe to replace).
fn is_bundle(dir: &Path) -> Result<bool, Error> {
    if !dir.is_dir() {
        return Ok(false);
    }
    let mut entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    if entries.next().is_none() {
        return Ok(true);
    }
    let manifest = dir.join(MANIFEST);
    Ok(std::fs::read_to_string(manifest)
        .map(|t| t.contains(&format!("format: \"{FORMAT}\"")))
        .unwrap_or(false))
}
