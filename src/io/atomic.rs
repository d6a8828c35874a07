//! Atomic file writing: every file is written into a temporary file beside
//! its target and renamed over it only when complete, so that a reader
//! (a controller loading a table, a build script) never sees half a file,
//! and a failed or interrupted run leaves the previous file as it was.
//!
//! Temporary files are named `.spider-kit-*.tmp` (or another suffix where
//! a library picks the format by the extension, e.g. `.png`) and are
//! removed when an [`AtomicFile`] is dropped without [`AtomicFile::commit`].
//! The finished file is readable by everyone (0644 on Unix).

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Whether a committed file is flushed to the disk before it is renamed
/// into place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// `fsync` before the rename: the file survives a power cut once
    /// committed (exported tables, which go onto robots, and reports).
    Synced,
    /// Rename only: cheaper for large outputs that are easy to make again
    /// (batch results, command streams).
    Unsynced,
}

/// A file being written beside its target.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: tempfile::NamedTempFile,
    target: PathBuf,
}

/// The folder a file is written into (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

impl AtomicFile {
    /// A temporary `.spider-kit-*.tmp` beside `target`.
    pub fn create(target: &Path) -> io::Result<AtomicFile> {
        Self::create_with_suffix(target, ".tmp")
    }

    /// A temporary `.spider-kit-*SUFFIX` beside `target`, for writers that
    /// choose the format by the file's extension.
    pub fn create_with_suffix(target: &Path, suffix: &str) -> io::Result<AtomicFile> {
        let tmp = tempfile::Builder::new()
            .prefix(".spider-kit-")
            .suffix(suffix)
            .tempfile_in(folder_of(target))?;
        Ok(AtomicFile {
            tmp,
            target: target.to_path_buf(),
        })
    }

    /// The temporary file's path, for code that writes by path.
    pub fn temp_path(&self) -> &Path {
        self.tmp.path()
    }

    /// The file it will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Makes the file readable by all, flushes it to disk if `durability`
    /// asks, and renames it over the target.
    pub fn commit(self, durability: Durability) -> io::Result<()> {
        readable_by_all(self.tmp.as_file())?;
        if durability == Durability::Synced {
            self.tmp.as_file().sync_all()?;
        }
        self.tmp.persist(&self.target).map_err(|e| e.error)?;
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.tmp.write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.tmp.write_all(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.tmp.flush()
    }
}

/// Writes `bytes` to `path` atomically and durably: a temporary file in the
/// same folder, flushed to disk, then renamed over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit(Durability::Synced)
}

/// Temporary files are created private (0600); an output is meant to be
/// read by other users and tools, so give it the usual 0644.
fn readable_by_all(file: &File) -> io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        file.set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    #[cfg(not(unix))]
    let _ = file;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names of the files in `dir`, sorted.
    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn the_target_changes_only_at_commit_and_a_dropped_file_leaves_no_trace() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("table.bin");
        std::fs::write(&target, b"old").unwrap();
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"new contents").unwrap();
        // Before the commit the reader still sees the old file, and the new
        // bytes sit in a hidden temporary file beside it.
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        let tmp = f.temp_path().to_path_buf();
        assert!(
            tmp.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(".spider-kit-")
        );
        assert_eq!(std::fs::read(&tmp).unwrap(), b"new contents");
        f.commit(Durability::Synced).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
        assert_eq!(listing(dir.path()), ["table.bin"]);
        let mut g = AtomicFile::create(&target).unwrap();
        g.write_all(b"abandoned").unwrap();
        drop(g);
        assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
        assert_eq!(listing(dir.path()), ["table.bin"]);
    }

    #[cfg(unix)]
    #[test]
    fn committed_files_are_readable_by_all() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("x.csv");
        write_atomic(&target, b"a,b\n").unwrap();
        let mode = std::fs::metadata(&target).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o644);
    }
}
