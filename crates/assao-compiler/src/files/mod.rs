//! File I/O shared by the bundle writer and the CLI: readers that refuse what is not a
//! regular file and name a bad byte's line and column, writes through symbolic links, and
//! atomic replacement: of a file (`file.rs`: a hidden sibling temporary renamed into place)
//! and of a bundle directory (`dir.rs`: a sibling directory exchanged or renamed into place).
//! Temporaries carry the writer's process id; the next write removes those of processes that
//! no longer run, and [`abandon_writes`] (an interrupt handler's) the ones in flight.

use std::path::{Path, PathBuf};

mod dir;
mod file;

pub(crate) use dir::{exchange, remove_stale_siblings, swap_into_place, OLD_TAG, TMP_TAG, WRITES};
pub use file::{check_output, check_output_dir, write_file, write_file_with};

/// A user's text file (preset, manifest, table), refusing what is not a regular file: a
/// device such as `/dev/zero` or a FIFO would be read without end.
/// A leading byte-order mark is dropped; text that is not UTF-8 is an error naming the line
/// and column of the first bad byte.
pub fn read_text_file(path: &Path) -> std::io::Result<String> {
    let bytes = read_file(path)?;
    let mut text = String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = good.iter().filter(|b| **b == b'\n').count() + 1;
        let start = good.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
        // Columns count characters, as the RON errors' do.
        let column = String::from_utf8_lossy(&good[start..]).chars().count() + 1;
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text: line {line}, column {column} (byte {})",
                good.len()
            ),
        )
    })?;
    if text.starts_with(assao_model::locate::BOM) {
        text.drain(..assao_model::locate::BOM.len_utf8());
    }
    Ok(text)
}

/// [`read_text_file`] for bytes (a bundle's module files).
pub fn read_file(path: &Path) -> std::io::Result<Vec<u8>> {
    regular_file(path)?;
    std::fs::read(path)
}

/// An error unless `path` is a regular file (after links): a FIFO would block its reader
/// for ever, a device such as `/dev/zero` would be read without end.
pub fn regular_file(path: &Path) -> std::io::Result<()> {
    if std::fs::metadata(path)?.is_file() {
        return Ok(());
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        "not a regular file",
    ))
}

/// Where a write to `path` goes: `path`, or the end of the chain of symbolic links there
/// (which need not exist yet), so that a link is written through and stays. Bundles and the
/// CLI's file outputs both write through it.
pub fn follow_links(path: &Path) -> std::io::Result<PathBuf> {
    let mut target = path.to_owned();
    // As far as the OS follows a chain (40 links on Linux).
    for _ in 0..40 {
        match std::fs::symlink_metadata(&target) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let link = std::fs::read_link(&target)?;
                target = target.parent().unwrap_or(Path::new("")).join(link);
            }
            _ => return Ok(target),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// Whether process `pid` runs (true where that cannot be told): whether what it left may
/// still be in use.
pub fn process_runs(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// For a Ctrl-C or SIGTERM handler that exits next: removes the temporary files being
/// written, waits for a bundle write in progress to finish (a bundle's files are in memory by
/// then, so that takes milliseconds), removes its temporary directory and blocks any later
/// bundle write, so that the process leaves neither a half-written output nor a temporary.
pub fn abandon_writes() {
    file::remove_in_flight(|_| true);
    dir::WRITES.abandon();
}
