//! The files a run writes, as types: the columns and rows of `series.csv`, `summary.json`
//! (a contract: scripts and `figures` read them), and the progress bar of long runs.

use crate::engine::TapStats;
use crate::error::{Error, Result};
use std::io::IsTerminal;
use std::path::Path;

/// Columns of `series.csv`, in order (a contract: scripts read them by name).
pub const SERIES_COLUMNS: &[&str] = &[
    "tap",
    "amplitude",
    "phi",
    "phi_bulk",
    "z",
    "mean_supports",
    "lifts",
    "shake_accepted",
    "shake_tried",
    "sweeps",
    "moves",
    "arches",
    "arch_fraction",
    "mean_arch_size",
    "max_arch_size",
    "phi_inner",
    "noise_accepted",
    "mean_arch_span",
    "mean_arch_height",
    "grains_per_span",
];

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// One row of `series.csv`.
pub fn series_row(
    tap: u64,
    amplitude: f64,
    obs: &crate::observables::Observables,
    s: &TapStats,
) -> String {
    format!(
        "{tap},{amplitude},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        fmt_opt(obs.phi),
        fmt_opt(obs.phi_bulk),
        fmt_opt(obs.z),
        fmt_opt(obs.mean_supports),
        s.lifts,
        s.shake_accepted,
        s.shake_tried,
        s.sweeps,
        s.moves,
        obs.arches,
        obs.arch_fraction,
        fmt_opt(obs.mean_arch_size),
        obs.max_arch_size,
        fmt_opt(obs.phi_inner),
        s.noise_accepted,
        fmt_opt(obs.mean_arch_span),
        fmt_opt(obs.mean_arch_height),
        fmt_opt(obs.grains_per_span)
    )
}

/// The steady-state summary of a tap run (`summary.json`, schema `archtap.summary.v1`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    /// Always `"archtap.summary.v1"`.
    pub schema: String,
    /// Shape name.
    pub shape: String,
    /// The shape's family (`"disk"`, `"regular"`, `"outline"`); absent from summaries written
    /// before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape_kind: Option<crate::shape::Family>,
    /// Number of sides (an outline's vertices), `None` for disks.
    pub sides: Option<u32>,
    /// Tap amplitude of the run's last segment (`None`: the sequential limit).
    pub amplitude: Option<f64>,
    /// Rows of the series.
    pub taps: usize,
    /// Final taps averaged.
    pub last: usize,
    /// Steady-state statistics of every numeric column of the series.
    pub columns: std::collections::BTreeMap<String, crate::stats::SteadyStats>,
    /// Mean number of arches of each size per configuration over the same taps.
    pub n_s: std::collections::BTreeMap<usize, f64>,
    /// Standard error of each `n_s` value, from the spread of the counts over the
    /// configurations and their integrated autocorrelation time (absent from summaries
    /// written before it was kept).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub n_s_err: std::collections::BTreeMap<usize, f64>,
    /// Protocol of the run (`constant`, `anneal`, `quench`, `seqlimit`).
    #[serde(default)]
    pub protocol: String,
    /// Per segment of the schedule: its steady statistics and n(s).
    #[serde(default)]
    pub segments: Vec<SegmentSummary>,
    /// Distributions of arch span, height and grains per unit span over the same taps
    /// (absent from summaries written before they were kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arch_geometry: Option<crate::arches::ArchGeometry>,
    /// The tap model the run used (absent from older summaries: the paper's as written).
    #[serde(default = "crate::engine::tap::TapModel::as_written")]
    pub model: crate::engine::tap::TapModel,
}

impl Summary {
    /// `0.7926 +- 0.0004` for a column's steady mean, or `0.8017 frozen (1 configuration in
    /// 1000 taps)` where the window does not fluctuate; `n/a` without the column.
    pub fn mean_text(&self, column: &str) -> String {
        match self.columns.get(column) {
            None => "n/a".into(),
            Some(c) if c.frozen => format!(
                "{:.4} frozen ({} configuration{} in {} taps)",
                c.mean,
                c.distinct,
                if c.distinct == 1 { "" } else { "s" },
                c.n
            ),
            Some(c) => format!("{:.4} +- {:.4}", c.mean, c.se),
        }
    }
}

/// A parsed `series.csv`: column names and the values of each row (`NaN` for empty cells).
pub struct Series {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, one value per column.
    pub rows: Vec<Vec<f64>>,
}

impl Series {
    /// Reads a series file.
    pub fn read(path: &Path) -> Result<Series> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            what: "cannot read series",
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::parse(&text, path)
    }

    /// Parses the text of a series file.
    pub fn parse(text: &str, path: &Path) -> Result<Series> {
        let bad = |line: usize, msg: String| Error::RunFile {
            what: "series",
            path: path.to_path_buf(),
            msg: format!("line {line}: {msg}"),
        };
        let mut lines = text.lines();
        let header = lines
            .next()
            .ok_or_else(|| bad(1, "empty file, expected a header".into()))?;
        let columns: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        if columns.first().map(String::as_str) != Some("tap") {
            return Err(bad(1, "the header must start with 'tap'".into()));
        }
        let mut rows = Vec::new();
        for (k, l) in lines.enumerate() {
            if l.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = l.split(',').collect();
            if cells.len() != columns.len() {
                return Err(bad(
                    k + 2,
                    format!("{} fields, expected {}", cells.len(), columns.len()),
                ));
            }
            let row = cells
                .iter()
                .map(|c| {
                    let c = c.trim();
                    if c.is_empty() {
                        Ok(f64::NAN)
                    } else {
                        c.parse::<f64>()
                            .map_err(|_| bad(k + 2, format!("'{c}' is not a number")))
                    }
                })
                .collect::<Result<Vec<f64>>>()?;
            rows.push(row);
        }
        Ok(Series { columns, rows })
    }

    /// The segments of constant amplitude, in order: (amplitude, first row, rows) from the
    /// `amplitude` column (`inf` for the sequential limit); one segment when the series has
    /// no such column.
    pub fn segments(&self) -> Vec<(f64, usize, usize)> {
        let Some(c) = self.columns.iter().position(|n| n == "amplitude") else {
            return vec![(f64::NAN, 0, self.rows.len())];
        };
        let mut out: Vec<(f64, usize, usize)> = Vec::new();
        for (k, r) in self.rows.iter().enumerate() {
            match out.last_mut() {
                Some(seg) if seg.0 == r[c] || (seg.0.is_nan() && r[c].is_nan()) => seg.2 += 1,
                _ => out.push((r[c], k, 1)),
            }
        }
        out
    }

    /// The rows of segment `k` (from 1) of [`Series::segments`] as a series of its own.
    pub fn segment(&self, k: usize) -> Option<Series> {
        let (_, first, n) = *self.segments().get(k.checked_sub(1)?)?;
        Some(Series {
            columns: self.columns.clone(),
            rows: self.rows[first..first + n].to_vec(),
        })
    }

    /// Steady-state statistics of every column but `tap`, over the last `last` rows.
    pub fn steady_stats(
        &self,
        last: usize,
    ) -> std::collections::BTreeMap<String, crate::stats::SteadyStats> {
        let values = |c: usize| -> Vec<f64> {
            self.rows
                .iter()
                .map(|r| r[c])
                .filter(|x| x.is_finite())
                .collect()
        };
        // A bed that returns to one configuration freezes every observable, and a
        // fluctuating one may hold constant columns: phi (or phi_bulk, for beds too shallow
        // for a window) judges the run for every column.
        let judge = ["phi", "phi_bulk"]
            .iter()
            .filter_map(|name| self.columns.iter().position(|c| c == name))
            .find_map(|c| Some((c, crate::stats::steady_stats(&values(c), last)?)));
        let verdict = judge.as_ref().map(|(_, j)| (j.frozen, j.distinct));
        let mut out = std::collections::BTreeMap::new();
        for (c, name) in self.columns.iter().enumerate().skip(1) {
            // The judging column's own statistics already carry its verdict.
            let s = match &judge {
                Some((jc, j)) if *jc == c => Some(j.clone()),
                _ => crate::stats::steady_stats_judged(&values(c), last, verdict),
            };
            if let Some(s) = s {
                out.insert(name.clone(), s);
            }
        }
        out
    }
}

/// A progress bar on standard error when it is a terminal and `show`; hidden otherwise.
pub fn progress_bar(total: u64, show: bool) -> indicatif::ProgressBar {
    if !(show && std::io::stderr().is_terminal()) {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(total);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} taps  {per_sec}  ETA {eta}")
    {
        pb.set_style(style);
    }
    pb
}

/// Steady statistics and n(s) of one segment of a finished run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SegmentSummary {
    /// Amplitude (`None`: sequential limit).
    pub amplitude: Option<f64>,
    /// Taps in the segment.
    pub taps: u64,
    /// Steady-state statistics of every column over the segment's last taps.
    pub columns: std::collections::BTreeMap<String, crate::stats::SteadyStats>,
    /// Mean number of arches of each size per configuration over the same taps.
    pub n_s: std::collections::BTreeMap<usize, f64>,
    /// Standard error of each `n_s` value (from the spread of the counts over the configurations and their autocorrelation time).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub n_s_err: std::collections::BTreeMap<usize, f64>,
    /// Distributions of arch span, height and grains per unit span over the same taps
    /// (absent where the run was resumed from a checkpoint written before they were kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arch_geometry: Option<crate::arches::ArchGeometry>,
}
