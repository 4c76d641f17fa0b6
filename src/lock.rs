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
//! when the kernel's lock is free, as long as it is fresh: a writer refreshes its file's
//! modification time at least every [`HEARTBEAT`] (after a tap), and a file left unrefreshed
//! for [`STALE_AFTER`] names a writer that is gone. A lock file naming this host whose kernel
//! lock is free is stale at once (the kernel releases a lock however its holder ends), and a
//! line naming the Slurm job this process runs in (`$SLURM_JOB_ID`, which a requeued job
//! keeps) is this job's own, left by its previous attempt.

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Name of the lock file inside a run directory.
pub const LOCK_FILE: &str = crate::names::LOCK;

/// A held lock on a run directory; dropping it releases the lock.
#[derive(Debug)]
pub struct RunLock {
    _file: File,
    dir: PathBuf,
    beat: std::cell::Cell<std::time::Instant>,
}

/// How often a writer refreshes its lock file's modification time ([`RunLock::heartbeat`]).
pub const HEARTBEAT: std::time::Duration = std::time::Duration::from_secs(60);

/// How long a lock file naming another host stays a live writer's without a refresh.
pub const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(15 * 60);

impl RunLock {
    /// Takes the lock of run directory `dir` (which must exist), or fails with
    /// [`Error::Locked`] naming the process that holds it.
    pub fn acquire(dir: &Path) -> Result<RunLock> {
        RunLock::acquire_attempt(dir, 0)
    }

    fn acquire_attempt(dir: &Path, attempt: u32) -> Result<RunLock> {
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
        // Another process may have removed the file between our open and our lock (its
        // holder ending): then the lock is on a file nobody else will open; start again.
        if !same_file(&file, &path) {
            drop(file);
            if attempt >= 3 {
                return Err(Error::Locked {
                    dir: dir.to_path_buf(),
                    holder: "writers that come and go faster than the lock can be taken".into(),
                });
            }
            return RunLock::acquire_attempt(dir, attempt + 1);
        }
        // The kernel's lock is ours; a fresh holder line naming another host may still be a
        // live writer whose lock this host cannot see.
        let previous = read_holder(&mut file);
        if let Some(why) = held_elsewhere(&file, &previous) {
            return Err(Error::Locked {
                dir: dir.to_path_buf(),
                holder: format!(
                    "{previous} ({why}: run the command there, which takes the lock over if its writer is gone, or remove {} once no process there writes the run)",
                    path.display()
                ),
            });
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
            beat: std::cell::Cell::new(std::time::Instant::now()),
        })
    }

    /// Refreshes the lock file's modification time when [`HEARTBEAT`] has passed since the
    /// last refresh, so that other hosts see the writer alive. Cheap to call after every tap.
    pub fn heartbeat(&self) {
        if self.beat.get().elapsed() >= HEARTBEAT {
            let _ = self._file.set_modified(std::time::SystemTime::now());
            self.beat.set(std::time::Instant::now());
        }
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
        Ok(()) => {
            let line = read_holder(&mut file);
            held_elsewhere(&file, &line).map(|why| format!("{line} ({why})"))
        }
        Err(TryLockError::WouldBlock) => Some(read_holder(&mut file)),
        Err(TryLockError::Error(_)) => None,
    }
}

/// Why the holder `line` of the open lock `file`, whose kernel lock is free here, may still
/// be a live writer: it names another host, was refreshed within [`STALE_AFTER`], and is not
/// this Slurm job's own. `None`: the line is stale (or names no host), and may be taken over.
fn held_elsewhere(file: &File, line: &str) -> Option<String> {
    held_elsewhere_in_job(file, line, std::env::var("SLURM_JOB_ID").ok().as_deref())
}

/// [`held_elsewhere`] for a process in Slurm job `job` (none outside Slurm).
fn held_elsewhere_in_job(file: &File, line: &str, job: Option<&str>) -> Option<String> {
    let other = holder_host(line)?;
    if other == host_name() {
        return None;
    }
    if let Some(job) = job
        && line.contains(&format!("(slurm job {job})"))
    {
        return None;
    }
    let age = file
        .metadata()
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.elapsed().ok())
        .unwrap_or_default();
    (age < STALE_AFTER).then(|| {
        format!(
            "on host {other}, refreshed {} s ago, whose lock this host cannot see",
            age.as_secs()
        )
    })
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
    let job = std::env::var("SLURM_JOB_ID").map_or(String::new(), |j| format!(" (slurm job {j})"));
    format!(
        "process {} on {host} since unix time {since}{job}: {}\n",
        std::process::id(),
        args.join(" ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sets `path`'s modification time `ago` in the past, as a writer that stopped
    /// refreshing it that long ago leaves it; returns the time set.
    fn backdate(path: &Path, ago: std::time::Duration) -> std::time::SystemTime {
        let old = std::time::SystemTime::now() - ago;
        File::options()
            .write(true)
            .open(path)
            .unwrap()
            .set_modified(old)
            .unwrap();
        old
    }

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
            msg.contains("node-17.cluster") && msg.contains("cannot see"),
            "{msg}"
        );
        assert!(path.exists(), "the other host's line is kept");
        assert!(holder(dir.path()).is_some_and(|h| h.contains("node-17.cluster")));
        // Left unrefreshed for longer than STALE_AFTER: its writer is gone.
        backdate(&path, STALE_AFTER + std::time::Duration::from_secs(5));
        assert!(holder(dir.path()).is_none());
        drop(RunLock::acquire(dir.path()).unwrap());
        // This Slurm job's own line, from an attempt before a requeue on another node.
        let line = "process 4242 on node-3 since unix time 1 (slurm job 99): x";
        std::fs::write(&path, format!("{line}\n")).unwrap();
        let f = File::open(&path).unwrap();
        assert!(held_elsewhere_in_job(&f, line, None).is_some());
        assert!(held_elsewhere_in_job(&f, line, Some("98")).is_some());
        assert!(held_elsewhere_in_job(&f, line, Some("99")).is_none());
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

    #[test]
    fn a_writer_refreshes_its_lock_file_for_other_hosts_to_see() {
        let dir = tempfile::tempdir().unwrap();
        let lock = RunLock::acquire(dir.path()).unwrap();
        let path = dir.path().join(LOCK_FILE);
        let old = backdate(&path, std::time::Duration::from_secs(3600));
        let mtime = || std::fs::metadata(&path).unwrap().modified().unwrap();
        lock.heartbeat();
        assert_eq!(
            mtime(),
            old,
            "within HEARTBEAT of the last refresh: left alone"
        );
        if let Some(then) = std::time::Instant::now().checked_sub(HEARTBEAT) {
            lock.beat.set(then);
            lock.heartbeat();
            assert!(mtime().elapsed().unwrap() < std::time::Duration::from_secs(60));
        }
    }
}
