//! Output files: each is written under a hidden temporary name beside it and renamed into
//! place, so a failed or interrupted write never leaves a half-written file under the asked
//! name, and a failed write removes its temporary file.

use anyhow::{bail, Context as _, Result};
use std::path::{Path, PathBuf};

/// Writes `path` through `write`, which gets the temporary path to fill. The name is checked
/// (a final file name, not an existing directory) before anything is created.
pub fn write_with(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let temp = temporary(path)?;
    let result = write(&temp).and_then(|()| {
        std::fs::rename(&temp, path).with_context(|| format!("writing {}", path.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result
}

/// Writes `bytes` to `path` as [`write_with`] does.
pub fn write_bytes(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    write_with(path, |temp| {
        std::fs::write(temp, bytes).with_context(|| format!("writing {}", path.display()))
    })
}

/// The temporary sibling of `path` (its parent directory created).
fn temporary(path: &Path) -> Result<PathBuf> {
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
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir.join(temporary_name(&name.to_string_lossy())))
}

/// The most bytes a file name may have on the common file systems (ext4, XFS, APFS, NTFS).
const NAME_MAX: usize = 255;

/// `.NAME.partial`; a name too long for that to fit keeps its first bytes and adds a hash of
/// the whole name, so two long names with a common start still get different temporaries.
fn temporary_name(name: &str) -> String {
    let short = format!(".{name}.partial");
    if short.len() <= NAME_MAX {
        return short;
    }
    use std::hash::{Hash as _, Hasher as _};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    name.hash(&mut hasher);
    let tail = format!("~{:016x}.partial", hasher.finish());
    let mut keep = NAME_MAX - 1 - tail.len();
    while !name.is_char_boundary(keep) {
        keep -= 1;
    }
    format!(".{}{tail}", &name[..keep])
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
