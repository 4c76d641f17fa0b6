//! Fault injection for the fault-tolerance tests, and the write primitive that honours it.
//!
//! `ARCHTAP_FAULT=<name>@<n>` makes the process kill itself with `SIGKILL` half-way through
//! its `n`-th write (counted from 1) of a file called `<name>`: a `write_atomic` of
//! `final.json`, say, or one appended row of `series.csv` (whose header counts as its first
//! write). Nothing else reads the variable; without it every write is a plain `write_all`.
//! The tests use it to kill a run at exact points (while writing `final.json`, `summary.json`,
//! a checkpoint, a figure) and check what a resume or a rerun makes of the remains.

use std::io::Write;
use std::sync::Mutex;
use std::sync::OnceLock;

/// The environment variable that arms the fault.
pub const FAULT_VAR: &str = "ARCHTAP_FAULT";

struct Armed {
    name: String,
    at: u64,
    seen: Mutex<u64>,
}

fn armed() -> Option<&'static Armed> {
    static ARMED: OnceLock<Option<Armed>> = OnceLock::new();
    ARMED
        .get_or_init(|| {
            let v = std::env::var(FAULT_VAR).ok()?;
            let (name, at) = v.rsplit_once('@')?;
            Some(Armed {
                name: name.to_string(),
                at: at.parse().ok()?,
                seen: Mutex::new(0),
            })
        })
        .as_ref()
}

/// Writes all of `bytes` to `w`, a file called `name` (its final name, not a temporary's).
pub fn write_all(w: &mut impl Write, name: &str, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(a) = armed().filter(|a| a.name == name) {
        let mut seen = a.seen.lock().unwrap_or_else(|e| e.into_inner());
        *seen += 1;
        if *seen == a.at {
            w.write_all(&bytes[..bytes.len() / 2])?;
            w.flush()?;
            kill_self();
        }
    }
    w.write_all(bytes)
}

/// Ends this process with `SIGKILL`, as `kill -9` would: no destructor, no flush.
fn kill_self() -> ! {
    // SAFETY: kill(2) on our own process id has no memory-safety preconditions.
    unsafe {
        libc::kill(libc::getpid(), libc::SIGKILL);
    }
    std::process::abort()
}
