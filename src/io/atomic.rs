//! Atomic file writing: every file is written into a temporary file beside
//! its target and renamed over it only when complete, so that a reader
//! (a controller loading a table, a build script) never sees half a file,
//! and a failed or interrupted run leaves the previous file as it was.
//!
//! - Temporary files are named `.spider-kit-PID-*.tmp` (or another suffix
//!   where a library picks the format by the extension, e.g. `.png`). They
//!   are removed when an [`AtomicFile`] is dropped without
//!   [`AtomicFile::commit`], by [`remove_live_temps`] (the command line calls
//!   it on Ctrl-C and SIGTERM), and, if a process was killed outright, by
//!   the next spider-kit process that writes into the same folder (the PID
//!   in the name tells whether their writer is still running).
//! - A target that exists and is not a regular file (a character device
//!   such as `/dev/null`, a FIFO, a socket) is written **in place**: it is
//!   never replaced by a regular file. A folder is an error.
//! - The finished file is readable by everyone (0644 on Unix).

use std::collections::BTreeSet;
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, SystemTime};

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

/// The name every temporary file of spider-kit starts with.
pub const TEMP_PREFIX: &str = ".spider-kit-";

/// Temporary files of live writers in this process (for the signal
/// handler), and the folders already cleaned of stale ones.
static LIVE: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());
static CLEANED: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

/// A file being written beside its target (or into it, for a special file).
#[derive(Debug)]
pub struct AtomicFile {
    /// `None` only once renamed into place.
    inner: Option<Inner>,
    target: PathBuf,
}

#[derive(Debug)]
enum Inner {
    /// A temporary file in the target's folder.
    Temp(tempfile::NamedTempFile),
    /// The target itself: a device, FIFO or socket, written in place.
    InPlace(File),
}

/// The folder a file is written into (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl AtomicFile {
    /// A temporary `.spider-kit-PID-*.tmp` beside `target`.
    pub fn create(target: &Path) -> io::Result<AtomicFile> {
        Self::create_with_suffix(target, ".tmp")
    }

    /// A temporary `.spider-kit-PID-*SUFFIX` beside `target`, for writers
    /// that choose the format by the file's extension. A `target` that
    /// exists and is not a regular file is opened in place instead.
    pub fn create_with_suffix(target: &Path, suffix: &str) -> io::Result<AtomicFile> {
        if let Ok(meta) = std::fs::metadata(target) {
            if meta.is_dir() {
                return Err(io::Error::new(
                    io::ErrorKind::IsADirectory,
                    "it is a folder, not a file",
                ));
            }
            if !meta.is_file() {
                let file = OpenOptions::new().write(true).open(target)?;
                return Ok(AtomicFile {
                    inner: Some(Inner::InPlace(file)),
                    target: target.to_path_buf(),
                });
            }
        }
        let dir = folder_of(target);
        remove_stale_temps_once(dir);
        let tmp = tempfile::Builder::new()
            .prefix(&format!("{TEMP_PREFIX}{}-", std::process::id()))
            .suffix(suffix)
            .tempfile_in(dir)?;
        lock(&LIVE).insert(tmp.path().to_path_buf());
        Ok(AtomicFile {
            inner: Some(Inner::Temp(tmp)),
            target: target.to_path_buf(),
        })
    }

    /// The path to write to, for code that writes by path: the temporary
    /// file, or the target itself when it is written in place.
    pub fn temp_path(&self) -> &Path {
        match &self.inner {
            Some(Inner::Temp(t)) => t.path(),
            _ => &self.target,
        }
    }

    /// True when the target is a special file written in place.
    pub fn is_in_place(&self) -> bool {
        matches!(self.inner, Some(Inner::InPlace(_)))
    }

    /// The file being written.
    fn file(&mut self) -> io::Result<&mut dyn Write> {
        match &mut self.inner {
            Some(Inner::Temp(t)) => Ok(t),
            Some(Inner::InPlace(f)) => Ok(f),
            None => Err(io::Error::other("the file was already renamed into place")),
        }
    }

    /// The file it will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Makes the file readable by all, flushes it to disk if `durability`
    /// asks, and renames it over the target (for a special file: flushes
    /// it).
    pub fn commit(self, durability: Durability) -> io::Result<()> {
        self.prepare(durability)?.rename()
    }

    /// The first half of [`Self::commit`]: everything but the rename, so
    /// that a set of files can be made complete on disk first and renamed
    /// into place together.
    pub fn prepare(mut self, durability: Durability) -> io::Result<Prepared> {
        match &mut self.inner {
            Some(Inner::Temp(t)) => {
                t.flush()?;
                readable_by_all(t.as_file())?;
                if durability == Durability::Synced {
                    t.as_file().sync_all()?;
                }
            }
            Some(Inner::InPlace(f)) => f.flush()?,
            None => {}
        }
        Ok(Prepared { file: self })
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // The temporary file itself is removed by its own drop.
        if let Some(Inner::Temp(t)) = &self.inner {
            lock(&LIVE).remove(t.path());
        }
    }
}

/// A complete file waiting to be renamed into place; dropped, it is
/// removed.
#[derive(Debug)]
pub struct Prepared {
    file: AtomicFile,
}

impl Prepared {
    /// Renames the file over its target.
    pub fn rename(mut self) -> io::Result<()> {
        match self.file.inner.take() {
            Some(Inner::Temp(t)) => {
                lock(&LIVE).remove(t.path());
                t.persist(&self.file.target).map_err(|e| e.error)?;
                Ok(())
            }
            Some(Inner::InPlace(_)) | None => Ok(()),
        }
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file()?.write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.file()?.write_all(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file()?.flush()
    }
}

/// Writes `bytes` to `path` atomically and durably: a temporary file in the
/// same folder, flushed to disk, then renamed over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit(Durability::Synced)
}

/// Removes every temporary file this process is writing: for a signal
/// handler, before the process exits.
pub fn remove_live_temps() {
    let live = std::mem::take(&mut *lock(&LIVE));
    for path in live {
        let _ = std::fs::remove_file(path);
    }
}

/// A temporary file without a PID in its name (an older spider-kit) is
/// stale after this long.
const UNNAMED_STALE_AFTER: Duration = Duration::from_secs(3600);

/// Removes, once per process and folder, the temporary files of
/// spider-kit processes that are gone (killed before they could clean up).
fn remove_stale_temps_once(dir: &Path) {
    let key = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    if !lock(&CLEANED).insert(key) {
        return;
    }
    remove_stale_temps(dir);
}

/// Removes the temporary files of spider-kit processes that are no longer
/// running from `dir`; returns how many. Never touches a file whose writer
/// may still be alive.
pub fn remove_stale_temps(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(TEMP_PREFIX)) else {
            continue;
        };
        let pid = rest
            .split_once('-')
            .and_then(|(p, _)| p.parse::<u32>().ok());
        let stale = match pid {
            Some(pid) => pid != std::process::id() && !process_alive(pid),
            None => entry
                .metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| SystemTime::now().duration_since(t).ok())
                .is_some_and(|age| age > UNNAMED_STALE_AFTER),
        };
        if stale
            && entry.file_type().is_ok_and(|t| t.is_file())
            && std::fs::remove_file(entry.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

/// Whether process `pid` is running (always true where that cannot be
/// known, so nothing of a live writer is removed).
fn process_alive(pid: u32) -> bool {
    #[cfg(target_os = "linux")]
    {
        Path::new("/proc").join(pid.to_string()).exists()
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = pid;
        true
    }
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

    /// [`remove_live_temps`] removes every temporary file of the process,
    /// so the tests that write files run one at a time (the library's other
    /// tests write none).
    fn serial() -> std::sync::MutexGuard<'static, ()> {
        static SERIAL: Mutex<()> = Mutex::new(());
        SERIAL.lock().unwrap_or_else(|e| e.into_inner())
    }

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
        let _serial = serial();
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("table.bin");
        std::fs::write(&target, b"old").unwrap();
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"new contents").unwrap();
        // Before the commit the reader still sees the old file, and the new
        // bytes sit in a hidden temporary file beside it, named with our PID.
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        let tmp = f.temp_path().to_path_buf();
        let name = tmp.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with(&format!(".spider-kit-{}-", std::process::id())),
            "{name}"
        );
        f.flush().unwrap();
        assert_eq!(std::fs::read(&tmp).unwrap(), b"new contents");
        assert!(lock(&LIVE).contains(&tmp));
        f.commit(Durability::Synced).unwrap();
        assert!(!lock(&LIVE).contains(&tmp));
        assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
        assert_eq!(listing(dir.path()), ["table.bin"]);
        let mut g = AtomicFile::create(&target).unwrap();
        g.write_all(b"abandoned").unwrap();
        drop(g);
        assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
        assert_eq!(listing(dir.path()), ["table.bin"]);
    }

    #[test]
    fn prepared_files_appear_only_when_renamed() {
        let _serial = serial();
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a");
        let mut f = AtomicFile::create(&a).unwrap();
        f.write_all(b"1").unwrap();
        let prepared = f.prepare(Durability::Synced).unwrap();
        assert!(!a.exists());
        prepared.rename().unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), b"1");
        let mut g = AtomicFile::create(&a).unwrap();
        g.write_all(b"2").unwrap();
        drop(g.prepare(Durability::Unsynced).unwrap());
        assert_eq!(std::fs::read(&a).unwrap(), b"1");
        assert_eq!(listing(dir.path()), ["a"]);
    }

    #[test]
    fn live_temps_are_removed_on_request_and_stale_ones_by_the_next_writer() {
        let _serial = serial();
        let dir = tempfile::tempdir().unwrap();
        let mut f = AtomicFile::create(&dir.path().join("x")).unwrap();
        f.write_all(b"half").unwrap();
        let tmp = f.temp_path().to_path_buf();
        remove_live_temps();
        assert!(!tmp.exists());
        // A temporary file of a process that no longer runs (PID beyond
        // Linux's pid_max), one of a live process (ours), and one without a
        // PID, fresh: only the first goes.
        let dead = dir.path().join(".spider-kit-4999999-abcdef.tmp");
        let ours = dir
            .path()
            .join(format!(".spider-kit-{}-zzzzzz.tmp", std::process::id()));
        let unnamed = dir.path().join(".spider-kit-abcdef.tmp");
        for p in [&dead, &ours, &unnamed] {
            std::fs::write(p, b"x").unwrap();
        }
        let removed = remove_stale_temps(dir.path());
        #[cfg(target_os = "linux")]
        {
            assert_eq!(removed, 1);
            assert!(!dead.exists());
        }
        #[cfg(not(target_os = "linux"))]
        assert_eq!(removed, 0);
        assert!(ours.exists() && unnamed.exists());
    }

    #[cfg(unix)]
    #[test]
    fn a_special_file_is_written_in_place_never_replaced() {
        let _serial = serial();
        use std::os::unix::fs::FileTypeExt;
        let mut f = AtomicFile::create(Path::new("/dev/null")).unwrap();
        assert!(f.is_in_place());
        f.write_all(b"discarded").unwrap();
        f.commit(Durability::Synced).unwrap();
        let meta = std::fs::metadata("/dev/null").unwrap();
        assert!(meta.file_type().is_char_device());
        let dir = tempfile::tempdir().unwrap();
        let err = AtomicFile::create(dir.path()).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::IsADirectory);
    }

    #[cfg(unix)]
    #[test]
    fn committed_files_are_readable_by_all() {
        let _serial = serial();
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("x.csv");
        write_atomic(&target, b"a,b\n").unwrap();
        let mode = std::fs::metadata(&target).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o644);
    }
}
