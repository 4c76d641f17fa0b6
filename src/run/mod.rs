//! Protocols as schedules of taps, run with checkpoints and resumable.
//!
//! A run directory holds:
//! - `run.json`: the run's specification ([`RunSpec`]); `--resume DIR` needs nothing else;
//! - `series.csv`: one row per tap (see [`crate::output::SERIES_COLUMNS`]), flushed as it goes;
//! - `snapshots/tap-NNNNNN.json`: snapshots at the taps asked for;
//! - `checkpoint.json` while running (every `checkpoint_every` taps, written atomically:
//!   the bed with its recorded supports, the tap count, which keys the random streams, and
//!   the arch histograms being averaged); removed when the run completes;
//! - `final.json`, `final.svg`, `summary.json` when it completes.
//!
//! A run killed at any moment and resumed ends with byte-identical files to an uninterrupted
//! one: every tap is a deterministic function of the bed and the tap's number.
//!
//! Files: `spec.rs` the specification and its schedules; `files.rs` the run directory's files
//! and the checks a resume makes of them; `runner.rs` a run from start or checkpoint to
//! summary; `sweep.rs` sweeps and many runs at once.

mod files;
mod runner;
mod spec;
mod sweep;

pub use files::{check_finished, is_complete, read_spec};
pub use runner::{
    histogram_errors, restat, resume, resume_keeping, run, run_keeping, sequential_limit,
};
pub use spec::{
    MAX_DEFAULT_LAST, MAX_TAPS, RunSpec, Segment, anneal_amplitudes, clamp_last, default_last,
};
pub use sweep::{amplitude_dir, resume_sweep, run_many, sweep};
