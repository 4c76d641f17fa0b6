//! The names of the files archtap writes into a run directory (and a deposit's output
//! directory), in one place: scripts and other tools rely on them (`docs/run-directories.md`).

/// A run's specification; `--resume DIR` needs nothing else.
pub const RUN: &str = "run.json";
/// One row per tap, flushed as it goes.
pub const SERIES: &str = "series.csv";
/// The state a resume starts from, while the run goes on; removed when it completes.
pub const CHECKPOINT: &str = "checkpoint.json";
/// The bed after the last tap, when the run completes.
pub const FINAL: &str = "final.json";
/// [`FINAL`] drawn.
pub const FINAL_SVG: &str = "final.svg";
/// The steady-state statistics, when the run completes.
pub const SUMMARY: &str = "summary.json";
/// The snapshots taken at the taps asked for, one file each, in this directory.
pub const SNAPSHOTS: &str = "snapshots";
/// What `archtap deposit` writes.
pub const SNAPSHOT: &str = "snapshot.json";
/// [`SNAPSHOT`] drawn.
pub const SNAPSHOT_SVG: &str = "snapshot.svg";
/// The writer's lock (`crate::lock`).
pub const LOCK: &str = ".archtap.lock";

/// The file name, in [`SNAPSHOTS`], of the snapshot after tap `t`.
pub fn tap_snapshot(t: u64) -> String {
    format!("tap-{t:06}.json")
}
