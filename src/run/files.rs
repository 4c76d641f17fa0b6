use super::spec::RunSpec;
use crate::error::{Error, Result};
use crate::names;
use crate::output::SERIES_COLUMNS;
use crate::snapshot::{Snapshot, write_atomic};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};
use std::path::Path;

/// The state saved in `checkpoint.json`.
#[derive(Serialize, Deserialize)]
pub(super) struct Checkpoint {
    pub(super) schema: String,
    /// The specification the run had when the checkpoint was written (absent from
    /// checkpoints written before it was kept): a resume refuses an edited `run.json`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) spec: Option<RunSpec>,
    pub(super) taps_done: u64,
    pub(super) snapshot: Snapshot,
    pub(super) windows: Vec<VecDeque<BTreeMap<usize, usize>>>,
    /// The same configurations' arch geometry, binned (absent from checkpoints written
    /// before it was kept).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) geometry: Vec<VecDeque<crate::arches::ArchBins>>,
}

pub(super) const CHECKPOINT_SCHEMA: &str = "archtap.checkpoint.v1";

pub(super) fn io_err<'a>(
    what: &'static str,
    path: &'a Path,
) -> impl Fn(std::io::Error) -> Error + 'a {
    move |e| Error::Io {
        what,
        path: path.to_path_buf(),
        source: e,
    }
}

/// Keeps the header and the first `rows` complete rows of a series file (a killed run may
/// have left a partial last line, or rows past its last checkpoint).
pub(super) fn truncate_series(path: &Path, rows: u64) -> Result<()> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let header = SERIES_COLUMNS.join(",");
    // A series begun by an older version has fewer columns, a prefix of today's: its rows
    // are kept with the new columns empty, under today's header.
    let old_width = text
        .lines()
        .next()
        .filter(|h| *h != header && header.starts_with(&format!("{h},")))
        .map(|h| h.split(',').count());
    let pad = old_width.map_or(String::new(), |w| ",".repeat(SERIES_COLUMNS.len() - w));
    let mut kept = String::new();
    for (k, line) in text.split_inclusive('\n').enumerate() {
        if k as u64 > rows || !line.ends_with('\n') {
            break;
        }
        if k == 0 && old_width.is_some() {
            kept.push_str(&header);
            kept.push('\n');
        } else if k > 0 && !pad.is_empty() {
            kept.push_str(line.trim_end_matches('\n'));
            kept.push_str(&pad);
            kept.push('\n');
        } else {
            kept.push_str(line);
        }
    }
    if kept.is_empty() {
        kept = format!("{}\n", SERIES_COLUMNS.join(","));
    }
    write_atomic(path, kept.as_bytes())
}

/// Reads the specification of the run in `dir`.
pub fn read_spec(dir: &Path) -> Result<RunSpec> {
    let path = dir.join(names::RUN);
    let text = std::fs::read_to_string(&path).map_err(io_err("cannot read --resume run", &path))?;
    serde_json::from_str(&text).map_err(|e| Error::RunFile {
        what: "run specification",
        path: path.clone(),
        msg: e.to_string(),
    })
}

/// True when the run in `dir` has finished.
pub fn is_complete(dir: &Path) -> bool {
    dir.join(names::SUMMARY).exists()
        && dir.join(names::FINAL).exists()
        && !dir.join(names::CHECKPOINT).exists()
}

/// The tap numbers of the complete rows of `dir/series.csv`, in file order.
pub(super) fn series_taps(dir: &Path) -> Result<Vec<u64>> {
    let path = dir.join(names::SERIES);
    let text = std::fs::read_to_string(&path).map_err(io_err("cannot read", &path))?;
    let mut lines = text.split_inclusive('\n').filter(|l| l.ends_with('\n'));
    let header = lines.next().unwrap_or_default();
    if !header.starts_with("tap,") {
        return Err(Error::RunFile {
            what: "series",
            path,
            msg: "its first line is not the header of a series (tap,amplitude,...)".into(),
        });
    }
    lines
        .enumerate()
        .map(|(k, l)| {
            l.split(',')
                .next()
                .and_then(|t| t.trim().parse().ok())
                .ok_or_else(|| Error::RunFile {
                    what: "series",
                    path: path.clone(),
                    msg: format!("row {} has no tap number", k + 1),
                })
        })
        .collect()
}

/// Refuses a run marked finished whose `series.csv` does not hold one row per tap of its
/// specification, numbered consecutively (a truncated or edited series).
pub fn check_finished(dir: &Path, spec: &RunSpec) -> Result<()> {
    let rows = series_taps(dir)?;
    let total = spec.total_taps();
    let consecutive = rows.windows(2).all(|w| w[1] == w[0] + 1);
    if rows.len() as u64 == total && consecutive {
        return Ok(());
    }
    Err(Error::RunFile {
        what: "series",
        path: dir.join(names::SERIES),
        msg: format!(
            "the run is marked finished, but it holds {} {}rows for the {total} taps of run.json (rerun it with --force)",
            rows.len(),
            if consecutive { "" } else { "non-consecutive " }
        ),
    })
}

/// Refuses a checkpoint that the run directory's other files contradict: a `run.json`
/// edited since, or a `series.csv` missing rows the checkpoint counts as done.
pub(super) fn check_checkpoint(dir: &Path, spec: &RunSpec, cp: &Checkpoint) -> Result<()> {
    let bad = |msg: String| Error::Inconsistent {
        dir: dir.to_path_buf(),
        msg,
    };
    if let Some(old) = &cp.spec
        && old != spec
    {
        return Err(bad(format!(
            "run.json was changed after the checkpoint at tap {} was written (restore it, or rerun with --force)",
            cp.taps_done
        )));
    }
    if cp.taps_done >= spec.total_taps() {
        return Err(bad(format!(
            "the checkpoint is at tap {}, past the {} taps of run.json",
            cp.taps_done,
            spec.total_taps()
        )));
    }
    let base = cp.snapshot.taps.saturating_sub(cp.taps_done);
    let rows = series_taps(dir)?;
    let k = cp.taps_done as usize;
    let expected = (1..=cp.taps_done).map(|t| base + t);
    if rows.len() < k || !rows[..k].iter().copied().eq(expected) {
        let first_bad = rows
            .iter()
            .zip(1..=cp.taps_done)
            .position(|(&r, t)| r != base + t)
            .unwrap_or(rows.len().min(k));
        return Err(bad(format!(
            "the checkpoint is at tap {}, but series.csv holds {} complete rows and its row {} is not tap {} (rerun it with --force)",
            cp.taps_done,
            rows.len(),
            first_bad + 1,
            base + first_bad as u64 + 1
        )));
    }
    Ok(())
}
