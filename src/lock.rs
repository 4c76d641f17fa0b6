//! One writer per run directory: an advisory lock on `<dir>/.archtap.lock`, held for the
//! life of the process that writes the run.
//!
//! The lock is the operating system's file lock (`flock` on Unix), so it is released when the
//! holder exits, however it exits (a `kill -9` included). The file holds a line naming its
//! holder (process id, host, start time, command line), which a refused writer quotes, and is
//! removed when the holder lets go of the lock (the run ends, or fails).
//!
//! A file system shared between hosts may not forward `flock` (NFS without its lock
//! service, Lustre without its `flock` mount option): there a lock taken on one host is
//! invisible on another. So a lock file that names *another* host is not taken over even
//! when the kernel's lock is free: only that host can tell whether its writer still runs.
//! A lock file naming this host whose kernel lock is free is stale (its writer died without
//! removing it), and is taken over.

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Name of the lock file inside a run directory.
pub const LOCK_FILE: &str = ".archtap.lock";

/// A held lock on a run directory; dropping it releases the lock.
#[derive(Debug)]
pub struct RunLock {
    _file: File,
    dir: PathBuf,
}

impl RunLock {
    /// Takes the lock of run directory `dir` (which must exist), or fails with
    /// [`Error::Locked`] naming the process that holds it.
    pub fn acquire(dir: &Path) -> Result<RunLock> {
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| Error::Write {
                path: path.clone(),
                source: e,
            })?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(Error::Locked {
                    dir: dir.to_path_buf(),
                    holder: read_holder(&mut file),
                });
            }
            Err(TryLockError::Error(e)) => {
                return Err(Error::Write { path, source: e });
            }
        }
        // The kernel's lock is ours; a holder line naming another host may still be a live
        // writer whose lock this host cannot see.
        let previous = read_holder(&mut file);
        if let Some(other) = holder_host(&previous).filter(|h| *h != host_name()) {
            return Err(Error::Locked {
                dir: dir.to_path_buf(),
                holder: format!(
                    "{previous} (on another host, whose lock this one cannot see: run the command on {other}, which takes the lock over if its writer is gone, or remove {} once no process there writes the run)",
                    path.display()
                ),
            });
        }
        // Another process may have removed the file between our open and our lock (its
        // holder ending): then the lock is on a file nobody else will open; start again.
        if !same_file(&file, &path) {
            drop(file);
            return RunLock::acquire(dir);
        }
        let line = holder_line();
        let written = file
            .set_len(0)
            .and_then(|()| file.seek(SeekFrom::Start(0)))
            .and_then(|_| file.write_all(line.as_bytes()));
        written.map_err(|e| Error::Write { path, source: e })?;
        Ok(RunLock {
            _file: file,
            dir: dir.to_path_buf(),
        })
    }

    /// The directory this lock guards.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for RunLock {
    /// Removes the lock file while the lock is still held (the file closes after this), so
    /// that a finished run leaves no line naming a dead process.
    fn drop(&mut self) {
        let path = self.dir.join(LOCK_FILE);
        if same_file(&self._file, &path) {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// True when `path` is still the file `file` has open (same device and inode on Unix).
fn same_file(file: &File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = file;
        path.exists()
    }
}

/// The host a holder line names (`process N on HOST since ...`), if it names one.
fn holder_host(line: &str) -> Option<&str> {
    let rest = line.strip_prefix("process ")?;
    let (_, rest) = rest.split_once(" on ")?;
    let (host, _) = rest.split_once(" since unix time ")?;
    Some(host)
}

/// This machine's host name, as holder lines give it.
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "unknown host".into())
}

/// Who holds the lock of `dir` when another process holds it (`None` when nobody does, or
/// when `dir` has no lock file).
pub fn holder(dir: &Path) -> Option<String> {
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .open(dir.join(LOCK_FILE))
        .ok()?;
    // A shared probe: it conflicts only with a writer's exclusive lock, and dropping the file
    // releases it at once.
    match file.try_lock_shared() {
        Ok(()) => None,
        Err(TryLockError::WouldBlock) => Some(read_holder(&mut file)),
        Err(TryLockError::Error(_)) => None,
    }
}

fn read_holder(file: &mut File) -> String {
    let mut text = String::new();
    let _ = file.seek(SeekFrom::Start(0));
    let _ = file.read_to_string(&mut text);
    let text = text.trim();
    if text.is_empty() {
        "another archtap process".into()
    } else {
        text.to_string()
    }
}

fn holder_line() -> String {
    let host = host_name();
    let since = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let args: Vec<String> = std::env::args().collect();
    format!(
        "process {} on {host} since unix time {since}: {}\n",
        std::process::id(),
        args.join(" ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_and_names_the_first() {
        let dir = tempfile::tempdir().unwrap();
        let first = RunLock::acquire(dir.path()).unwrap();
        assert_eq!(first.dir(), dir.path());
        let err = RunLock::acquire(dir.path()).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, Error::Locked { .. }), "{msg}");
        assert!(
            msg.contains(&format!("process {}", std::process::id())),
            "{msg}"
        );
        assert!(holder(dir.path()).is_some());
        drop(first);
        assert!(holder(dir.path()).is_none());
        assert!(
            !dir.path().join(LOCK_FILE).exists(),
            "the writer's end removes its lock file"
        );
        let again = RunLock::acquire(dir.path());
        assert!(again.is_ok());
    }

    #[test]
    fn a_lock_file_naming_another_host_is_refused_and_one_naming_this_host_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(LOCK_FILE);
        // A writer on a node whose lock this host cannot see (no kernel lock here).
        std::fs::write(
            &path,
            "process 4242 on node-17.cluster since unix time 1: archtap tap --resume run\n",
        )
        .unwrap();
        let err = RunLock::acquire(dir.path()).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, Error::Locked { .. }), "{msg}");
        assert!(
            msg.contains("node-17.cluster") && msg.contains("another host"),
            "{msg}"
        );
        assert!(path.exists(), "the other host's line is kept");
        // The same line naming this host: its writer is gone (the kernel lock is free).
        std::fs::write(
            &path,
            format!(
                "process 4242 on {} since unix time 1: archtap tap\n",
                host_name()
            ),
        )
        .unwrap();
        let lock = RunLock::acquire(dir.path()).unwrap();
        let line = std::fs::read_to_string(&path).unwrap();
        assert!(
            line.starts_with(&format!("process {} on ", std::process::id())),
            "{line}"
        );
        drop(lock);
        // Lines another tool wrote (or an empty file) name no host: taken over.
        std::fs::write(&path, "").unwrap();
        assert!(RunLock::acquire(dir.path()).is_ok());
        assert_eq!(
            holder_host("process 1 on h since unix time 2: x on y"),
            Some("h")
        );
        assert_eq!(holder_host("another archtap process"), None);
    }
}
