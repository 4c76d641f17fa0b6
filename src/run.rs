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

use crate::bed::Bed;
use crate::engine::tap::TapModel;
use crate::engine::{DepositParams, ShapeVisitor, TapParams, deposit, dispatch, tap};
use crate::error::{Error, Result};
use crate::geom::Pose;
use crate::grain::Grain;
use crate::lock::RunLock;
use crate::observables::{MAX_WALL_MARGIN, Observables, WALL_MARGIN, WINDOW_MARGIN, measure};
use crate::output::{SERIES_COLUMNS, SegmentSummary, Series, Summary, series_row};
use crate::render::{RenderOptions, svg};
use crate::shape::ShapeSpec;
use crate::snapshot::{Snapshot, ensure_dir, write_atomic};
use crate::stats::SteadyStats;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};

/// One stretch of a schedule: `taps` taps at `amplitude`, or (`amplitude: None`) `taps`
/// repetitions of the sequential limit (all mobile grains raised far above the pile in order
/// of height, then deposited one at a time, lowest first).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Tap amplitude A > 1, or `None` for the sequential limit.
    pub amplitude: Option<f64>,
    /// Taps in this segment (>= 1).
    pub taps: u64,
}

impl Segment {
    /// The constant protocol: `taps` taps at `a`.
    pub fn constant(a: f64, taps: u64) -> Vec<Segment> {
        vec![Segment {
            amplitude: Some(a),
            taps,
        }]
    }

    /// A quench: `t1` taps at `a1`, then `t2` at `a2`.
    pub fn quench(a1: f64, t1: u64, a2: f64, t2: u64) -> Vec<Segment> {
        vec![
            Segment {
                amplitude: Some(a1),
                taps: t1,
            },
            Segment {
                amplitude: Some(a2),
                taps: t2,
            },
        ]
    }

    /// [`Segment::anneal`], refusing a step that is not positive or a top amplitude below
    /// the first (the error names the flag).
    pub fn anneal_checked(from: f64, to: f64, step: f64, taps: u64) -> Result<Vec<Segment>> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::param("--step", step, "a number > 0"));
        }
        if to.is_nan() || to < from {
            return Err(Error::param(
                "--to-amplitude",
                to,
                "a number >= --from-amplitude",
            ));
        }
        Ok(Segment::anneal(from, to, step, taps))
    }

    /// Annealing: `taps` taps at each amplitude of [`anneal_amplitudes`].
    pub fn anneal(from: f64, to: f64, step: f64, taps: u64) -> Vec<Segment> {
        anneal_amplitudes(from, to, step)
            .into_iter()
            .map(|a| Segment {
                amplitude: Some(a),
                taps,
            })
            .collect()
    }

    /// The sequential limit, repeated `taps` times.
    pub fn seqlimit(taps: u64) -> Vec<Segment> {
        vec![Segment {
            amplitude: None,
            taps,
        }]
    }
}

/// Everything a run needs (written to `run.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Protocol name (`constant`, `anneal`, `quench`, `seqlimit`), for people and figures.
    pub protocol: String,
    /// Shape as given to `--shape` (ignored when `from` is set).
    pub shape: String,
    /// Parameters of the starting sequential deposit.
    pub deposit: DepositParams,
    /// PMDM step (diameters).
    pub delta: f64,
    /// PMDM sweep cap (0: automatic).
    pub max_sweeps: u64,
    /// PMDM step noise (0: the model's plain PMDM); see [`TapParams::step_noise`].
    #[serde(default)]
    pub step_noise: f64,
    /// Deposition engine; see [`crate::engine::tap::Engine`].
    #[serde(default)]
    pub engine: crate::engine::tap::Engine,
    /// The tap's sources of randomness (PMDM order, horizontal noise, wall gap); see
    /// [`TapModel`]. Absent from older `run.json` files, which were run under the paper's
    /// protocol as written ([`TapModel::as_written`]).
    #[serde(default = "TapModel::as_written")]
    pub model: TapModel,
    /// Distance (diameters) kept clear of each wall by the inner window of `phi_inner`
    /// (default [`WALL_MARGIN`]).
    #[serde(default = "default_wall_margin")]
    pub window_margin: f64,
    /// The taps, in order.
    pub schedule: Vec<Segment>,
    /// Start from this snapshot instead of a fresh deposit.
    pub from: Option<PathBuf>,
    /// Final taps of each segment averaged in the summary.
    pub last: usize,
    /// Taps (counted from 1 within this run) after which a snapshot is written.
    pub snapshot_at: Vec<u64>,
    /// Checkpoint every this many taps (0: never).
    pub checkpoint_every: u64,
}

fn default_wall_margin() -> f64 {
    WALL_MARGIN
}

/// The largest number of taps one run may hold.
pub const MAX_TAPS: u64 = 100_000_000;

impl RunSpec {
    /// Constant tapping of a fresh deposit of `shape` with `deposit`'s parameters under
    /// `model`: `taps` taps at amplitude `a`, with the defaults of the command line (delta
    /// 0.01, automatic sweep cap, no step noise, the fast engine, the inner window 3 from the
    /// walls, no snapshots, no checkpoints) and the default window of averaged taps.
    pub fn constant(
        shape: &str,
        deposit: DepositParams,
        model: TapModel,
        a: f64,
        taps: u64,
    ) -> Self {
        let schedule = Segment::constant(a, taps);
        RunSpec {
            protocol: "constant".into(),
            shape: shape.into(),
            deposit,
            delta: crate::engine::tap::DEFAULT_DELTA,
            max_sweeps: 0,
            step_noise: 0.0,
            engine: crate::engine::tap::Engine::Fast,
            model,
            window_margin: WALL_MARGIN,
            last: default_last(&schedule),
            schedule,
            from: None,
            snapshot_at: Vec::new(),
            checkpoint_every: 0,
        }
    }

    /// Total taps of the schedule.
    pub fn total_taps(&self) -> u64 {
        self.schedule.iter().map(|s| s.taps).sum()
    }

    /// Checks every parameter before anything runs.
    pub fn validate(&self) -> Result<()> {
        if self.schedule.is_empty() {
            return Err(Error::param("schedule", "empty", "at least one segment"));
        }
        for s in &self.schedule {
            if let Some(a) = s.amplitude {
                self.tap_params(a).validate()?;
            }
            if s.taps == 0 || s.taps > MAX_TAPS {
                return Err(Error::param(
                    "--taps",
                    s.taps,
                    format!("an integer in [1, {MAX_TAPS}]"),
                ));
            }
        }
        self.tap_params(1.5).validate()?;
        if !(self.window_margin.is_finite()
            && (0.0..=MAX_WALL_MARGIN).contains(&self.window_margin))
        {
            return Err(Error::param(
                "--window-margin",
                self.window_margin,
                format!("a number in [0, {MAX_WALL_MARGIN}], less than half the die's width"),
            ));
        }
        if self.last == 0 {
            return Err(Error::param("--last", self.last, "an integer >= 1"));
        }
        let total = self.total_taps();
        if let Some(&bad) = self.snapshot_at.iter().find(|&&t| t == 0 || t > total) {
            return Err(Error::param(
                "--snapshot-at",
                bad,
                format!("taps in [1, {total}]"),
            ));
        }
        if self.from.is_none() {
            self.deposit.validate()?;
            ShapeSpec::lookup(&self.shape)?;
        }
        Ok(())
    }

    /// The parameters of a tap at amplitude `a` under this run's PMDM and tap model.
    pub fn tap_params(&self, a: f64) -> TapParams {
        TapParams {
            amplitude: a,
            delta: self.delta,
            max_sweeps: self.max_sweeps,
            step_noise: self.step_noise,
            engine: self.engine,
            model: self.model,
        }
    }

    /// The segment holding tap `t` (from 1) and its index.
    fn segment_of(&self, t: u64) -> (usize, &Segment) {
        let mut end = 0;
        for (k, s) in self.schedule.iter().enumerate() {
            end += s.taps;
            if t <= end {
                return (k, s);
            }
        }
        let k = self.schedule.len() - 1;
        (k, &self.schedule[k])
    }
}

/// The state saved in `checkpoint.json`.
#[derive(Serialize, Deserialize)]
struct Checkpoint {
    schema: String,
    /// The specification the run had when the checkpoint was written (absent from
    /// checkpoints written before it was kept): a resume refuses an edited `run.json`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    spec: Option<RunSpec>,
    taps_done: u64,
    snapshot: Snapshot,
    windows: Vec<VecDeque<BTreeMap<usize, usize>>>,
}

const CHECKPOINT_SCHEMA: &str = "archtap.checkpoint.v1";

/// Raises every mobile grain far above the pile, keeping their order of height, then
/// deposits them one at a time, lowest first (the paper's sequential limiting case).
pub fn sequential_limit<G: Grain>(bed: &mut Bed<G>) -> Result<()> {
    let mut order: Vec<usize> = (0..bed.len()).filter(|&i| !bed.is_fixed(i)).collect();
    order.sort_by(|&a, &b| {
        bed.grain(a)
            .pose()
            .y
            .total_cmp(&bed.grain(b).pose().y)
            .then(a.cmp(&b))
    });
    let top = bed.top();
    let step = 2.0 * bed.grains().iter().map(|g| g.radius()).fold(0.0, f64::max) + 0.5;
    for (k, &i) in order.iter().enumerate() {
        let p = bed.grain(i).pose();
        bed.set_pose(i, Pose::new(p.x, top + step * (k + 1) as f64, p.angle));
    }
    for &i in &order {
        bed.settle(i)?;
    }
    Ok(())
}

struct Runner<'a> {
    spec: &'a RunSpec,
    out: &'a Path,
    resume: Option<Checkpoint>,
    start: Option<Snapshot>,
    progress: bool,
}

struct Outcome {
    snapshot: Snapshot,
    windows: Vec<VecDeque<BTreeMap<usize, usize>>>,
}

fn io_err<'a>(what: &'static str, path: &'a Path) -> impl Fn(std::io::Error) -> Error + 'a {
    move |e| Error::Io {
        what,
        path: path.to_path_buf(),
        source: e,
    }
}

/// Keeps the header and the first `rows` complete rows of a series file (a killed run may
/// have left a partial last line, or rows past its last checkpoint).
fn truncate_series(path: &Path, rows: u64) -> Result<()> {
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

impl ShapeVisitor for Runner<'_> {
    type Output = Result<Outcome>;
    fn visit<G: Grain>(self, spec_shape: &ShapeSpec, kind: G::Kind) -> Result<Outcome> {
        let spec = self.spec;
        let out = self.out;
        let series_path = out.join("series.csv");
        let (mut bed, params, base_taps, done, mut windows) = match self.resume {
            Some(cp) => {
                let bed = cp
                    .snapshot
                    .to_bed::<G>(kind, &out.join("checkpoint.json"))?;
                truncate_series(&series_path, cp.taps_done)?;
                let base = cp.snapshot.taps - cp.taps_done;
                (
                    bed,
                    cp.snapshot.params.clone(),
                    base,
                    cp.taps_done,
                    cp.windows,
                )
            }
            None => {
                let (bed, params, base) = match &self.start {
                    Some(s) => (
                        s.to_bed::<G>(kind, spec.from.as_deref().unwrap_or(Path::new("")))?,
                        s.params.clone(),
                        s.taps,
                    ),
                    None => (
                        deposit::<G>(spec_shape, kind, &spec.deposit)?,
                        spec.deposit.clone(),
                        0,
                    ),
                };
                write_atomic(
                    &series_path,
                    format!("{}\n", SERIES_COLUMNS.join(",")).as_bytes(),
                )?;
                (
                    bed,
                    params,
                    base,
                    0,
                    vec![VecDeque::new(); spec.schedule.len()],
                )
            }
        };
        windows.resize(spec.schedule.len(), VecDeque::new());
        let write_err = |e| Error::Write {
            path: series_path.clone(),
            source: e,
        };
        let mut series = std::fs::OpenOptions::new()
            .append(true)
            .open(&series_path)
            .map_err(write_err)?;
        let total = spec.total_taps();
        let pb = crate::output::progress_bar(total, self.progress);
        pb.set_position(done);
        let mut obs: Observables = measure(&mut bed, WINDOW_MARGIN, spec.window_margin);
        if !spec.snapshot_at.is_empty() {
            ensure_dir(&out.join("snapshots"))?;
        }
        for t in done + 1..=total {
            let (k, seg) = spec.segment_of(t);
            let number = base_taps + t;
            let stats = match seg.amplitude {
                Some(a) => tap(&mut bed, &spec.tap_params(a), params.seed, number)?,
                None => {
                    sequential_limit(&mut bed)?;
                    Default::default()
                }
            };
            obs = measure(&mut bed, WINDOW_MARGIN, spec.window_margin);
            let w = &mut windows[k];
            if w.len() == spec.last {
                w.pop_front();
            }
            w.push_back(obs.arch_sizes.clone());
            let amp = seg.amplitude.unwrap_or(f64::INFINITY);
            // One whole row per write, so that a kill leaves at most one partial last line.
            let row = format!("{}\n", series_row(number, amp, &obs, &stats));
            crate::fault::write_all(&mut series, "series.csv", row.as_bytes())
                .map_err(write_err)?;
            let snap_now = || {
                let mut s = Snapshot::from_bed(&bed, &params, obs.clone());
                s.taps = number;
                s
            };
            if spec.snapshot_at.contains(&t) {
                let s = snap_now();
                write_atomic(
                    &out.join("snapshots").join(format!("tap-{t:06}.json")),
                    s.to_json().as_bytes(),
                )?;
            }
            if spec.checkpoint_every > 0 && t % spec.checkpoint_every == 0 && t < total {
                let cp = Checkpoint {
                    schema: CHECKPOINT_SCHEMA.into(),
                    spec: Some(spec.clone()),
                    taps_done: t,
                    snapshot: snap_now(),
                    windows: windows.clone(),
                };
                let text = serde_json::to_string(&cp).expect("checkpoints serialise");
                write_atomic(&out.join("checkpoint.json"), text.as_bytes())?;
            }
            pb.inc(1);
        }
        pb.finish_and_clear();
        let mut snapshot = Snapshot::from_bed(&bed, &params, obs);
        snapshot.taps = base_taps + total;
        Ok(Outcome { snapshot, windows })
    }
}

/// Standard error of the mean count of arches of each size over the configurations `w`:
/// per size, the counts' series (0 where a configuration has none) through
/// [`crate::stats::se_iat`], which widens the naive error by the integrated autocorrelation
/// time. A frozen window gets 0 (its errors are no statistical errors; the summary says
/// frozen).
pub fn histogram_errors(w: &VecDeque<BTreeMap<usize, usize>>) -> BTreeMap<usize, f64> {
    let sizes: std::collections::BTreeSet<usize> =
        w.iter().flat_map(|h| h.keys()).copied().collect();
    sizes
        .into_iter()
        .map(|s| {
            let x: Vec<f64> = w
                .iter()
                .map(|h| h.get(&s).copied().unwrap_or(0) as f64)
                .collect();
            (s, crate::stats::se_iat(&x))
        })
        .collect()
}

fn mean_histogram(w: &VecDeque<BTreeMap<usize, usize>>) -> BTreeMap<usize, f64> {
    let n = w.len().max(1) as f64;
    let mut out = BTreeMap::new();
    for h in w {
        for (&s, &c) in h {
            *out.entry(s).or_insert(0.0) += c as f64 / n;
        }
    }
    out
}

/// Runs `spec` into `out` (a fresh run).
pub fn run(spec: &RunSpec, out: &Path, progress: bool) -> Result<Summary> {
    spec.validate()?;
    let start = match &spec.from {
        Some(p) => Some(Snapshot::read(p)?),
        None => None,
    };
    let created = !out.exists();
    ensure_dir(out)?;
    let lock = RunLock::acquire(out)?;
    // A run replaced with --force must not leave the old run's results beside the new
    // specification (they would make the new run look finished).
    for f in ["checkpoint.json", "final.json", "final.svg", "summary.json"] {
        let _ = std::fs::remove_file(out.join(f));
    }
    let _ = std::fs::remove_dir_all(out.join("snapshots"));
    crate::snapshot::remove_stale_temps(out);
    let text = serde_json::to_string_pretty(spec).expect("specs serialise");
    write_atomic(&out.join("run.json"), text.as_bytes())?;
    let result = execute(spec, out, None, start, progress);
    if let Err(e) = &result
        && e.is_input_error()
        && !series_taps(out).is_ok_and(|rows| !rows.is_empty())
    {
        // Refused before its first tap (a deposit the parameters do not allow): no run
        // is left behind, and no directory this call made.
        for f in ["run.json", "series.csv"] {
            let _ = std::fs::remove_file(out.join(f));
        }
        drop(lock);
        if created {
            let _ = std::fs::remove_file(out.join(crate::lock::LOCK_FILE));
            let _ = std::fs::remove_dir(out);
        }
    }
    result
}

/// Reads the specification of the run in `dir`.
pub fn read_spec(dir: &Path) -> Result<RunSpec> {
    let path = dir.join("run.json");
    let text = std::fs::read_to_string(&path).map_err(io_err("cannot read --resume run", &path))?;
    serde_json::from_str(&text).map_err(|e| Error::RunFile {
        what: "run specification",
        path: path.clone(),
        msg: e.to_string(),
    })
}

/// True when the run in `dir` has finished.
pub fn is_complete(dir: &Path) -> bool {
    dir.join("summary.json").exists()
        && dir.join("final.json").exists()
        && !dir.join("checkpoint.json").exists()
}

/// Continues the run in `dir` from its last checkpoint (from the start when it has none;
/// nothing when it is complete).
pub fn resume(dir: &Path, progress: bool) -> Result<Summary> {
    let spec = read_spec(dir)?;
    spec.validate()?;
    let _lock = RunLock::acquire(dir)?;
    // A killed run may have left a half-written temporary file.
    crate::snapshot::remove_stale_temps(dir);
    if is_complete(dir) {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path).map_err(io_err("cannot read", &path))?;
        let summary: Summary = serde_json::from_str(&text).map_err(|e| Error::RunFile {
            what: "summary",
            path,
            msg: e.to_string(),
        })?;
        check_finished(dir, &spec)?;
        return Ok(summary);
    }
    let cp_path = dir.join("checkpoint.json");
    let cp = match std::fs::read_to_string(&cp_path) {
        Ok(text) => {
            let cp: Checkpoint = serde_json::from_str(&text).map_err(|e| Error::RunFile {
                what: "checkpoint",
                path: cp_path.clone(),
                msg: e.to_string(),
            })?;
            if cp.schema != CHECKPOINT_SCHEMA {
                return Err(Error::RunFile {
                    what: "checkpoint",
                    path: cp_path,
                    msg: format!("schema is '{}', expected '{CHECKPOINT_SCHEMA}'", cp.schema),
                });
            }
            check_checkpoint(dir, &spec, &cp)?;
            Some(cp)
        }
        Err(_) => None,
    };
    let start = match (&cp, &spec.from) {
        (None, Some(p)) => Some(Snapshot::read(p)?),
        _ => None,
    };
    execute(&spec, dir, cp, start, progress)
}

/// The tap numbers of the complete rows of `dir/series.csv`, in file order.
fn series_taps(dir: &Path) -> Result<Vec<u64>> {
    let path = dir.join("series.csv");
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
        path: dir.join("series.csv"),
        msg: format!(
            "the run is marked finished, but it holds {} {}rows for the {total} taps of run.json (rerun it with --force)",
            rows.len(),
            if consecutive { "" } else { "non-consecutive " }
        ),
    })
}

/// Refuses a checkpoint that the run directory's other files contradict: a `run.json`
/// edited since, or a `series.csv` missing rows the checkpoint counts as done.
fn check_checkpoint(dir: &Path, spec: &RunSpec, cp: &Checkpoint) -> Result<()> {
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

fn execute(
    spec: &RunSpec,
    out: &Path,
    cp: Option<Checkpoint>,
    start: Option<Snapshot>,
    progress: bool,
) -> Result<Summary> {
    let shape = match (&cp, &start) {
        (Some(c), _) => c.snapshot.shape_spec()?,
        (None, Some(s)) => s.shape_spec()?,
        (None, None) => ShapeSpec::lookup(&spec.shape)?,
    };
    let outcome = dispatch(
        &shape,
        Runner {
            spec,
            out,
            resume: cp,
            start,
            progress,
        },
    )?;
    let snap = outcome.snapshot;
    let series = Series::read(&out.join("series.csv"))?;
    let segments: Vec<SegmentSummary> = segment_columns(spec, &series)
        .into_iter()
        .zip(&spec.schedule)
        .enumerate()
        .map(|(k, (columns, seg))| SegmentSummary {
            amplitude: seg.amplitude,
            taps: seg.taps,
            columns,
            n_s: mean_histogram(&outcome.windows[k]),
            n_s_err: histogram_errors(&outcome.windows[k]),
        })
        .collect();
    let last = segments.last().expect("a schedule has segments");
    let summary = Summary {
        schema: "archtap.summary.v1".into(),
        shape: snap.shape.clone(),
        sides: snap.sides,
        amplitude: last.amplitude,
        taps: series.rows.len(),
        last: spec.last,
        columns: last.columns.clone(),
        n_s: last.n_s.clone(),
        n_s_err: last.n_s_err.clone(),
        protocol: spec.protocol.clone(),
        segments,
        model: spec.model,
    };
    let text = serde_json::to_string_pretty(&summary).expect("summaries serialise");
    write_atomic(&out.join("final.json"), snap.to_json().as_bytes())?;
    write_atomic(
        &out.join("final.svg"),
        svg(&snap, &RenderOptions::default()).as_bytes(),
    )?;
    write_atomic(&out.join("summary.json"), text.as_bytes())?;
    let _ = std::fs::remove_file(out.join("checkpoint.json"));
    Ok(summary)
}

/// The steady statistics of every column over each segment's last taps.
fn segment_columns(spec: &RunSpec, series: &Series) -> Vec<BTreeMap<String, SteadyStats>> {
    let mut first = 0usize;
    let n = series.rows.len();
    spec.schedule
        .iter()
        .map(|seg| {
            let end = first + seg.taps as usize;
            let part = Series {
                columns: series.columns.clone(),
                rows: series.rows[first.min(n)..end.min(n)].to_vec(),
            };
            first = end;
            part.steady_stats(spec.last)
        })
        .collect()
}

/// Recomputes the statistics of a finished run's summary from its `series.csv` with this
/// version's statistics (a summary written by an older version may lack the freeze verdict);
/// n(s), which needs the configurations, is kept.
pub fn restat(summary: &mut Summary, spec: &RunSpec, dir: &Path) -> Result<()> {
    check_finished(dir, spec)?;
    let series = Series::read(&dir.join("series.csv"))?;
    let mut columns = segment_columns(spec, &series);
    if summary.segments.is_empty() {
        // A summary from before segments were kept: only the last segment's columns.
        summary.columns = columns.pop().unwrap_or_default();
        summary.model = spec.model;
        return Ok(());
    }
    if columns.len() != summary.segments.len() {
        return Err(Error::RunFile {
            what: "summary",
            path: dir.join("summary.json"),
            msg: format!(
                "{} segments, the run's schedule has {}",
                summary.segments.len(),
                columns.len()
            ),
        });
    }
    for (seg, c) in summary.segments.iter_mut().zip(columns) {
        seg.columns = c;
    }
    if let Some(last) = summary.segments.last() {
        summary.columns = last.columns.clone();
    }
    summary.model = spec.model;
    Ok(())
}

/// The longest window of averaged taps (the paper's: the last 1000 of 5000 taps).
pub const MAX_DEFAULT_LAST: u64 = 1000;

/// The default number of final taps averaged per segment when `--last` is not given: half
/// the taps of the shortest segment (a run's first half is left to its transient), at most
/// [`MAX_DEFAULT_LAST`], at least 1. 5000 taps average the last 1000, as the paper does; 100
/// taps average the last 50.
pub fn default_last(schedule: &[Segment]) -> usize {
    schedule
        .iter()
        .map(|s| s.taps)
        .min()
        .map_or(MAX_DEFAULT_LAST, |t| (t / 2).clamp(1, MAX_DEFAULT_LAST)) as usize
}

/// The amplitudes of the paper's annealing: `from` up to `to` in steps of `step`, then back
/// down (each rounded to 1e-9 so that 1.1 + 3 x 0.1 prints as 1.4).
pub fn anneal_amplitudes(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step + 1e-9).floor() as usize;
    let up: Vec<f64> = (0..=n)
        .map(|k| ((from + k as f64 * step) * 1e9).round() / 1e9)
        .collect();
    let mut all = up.clone();
    all.extend(up.iter().rev().skip(1));
    all
}

/// Directory name of one amplitude's run inside a sweep (`A1.500`).
pub fn amplitude_dir(a: f64) -> String {
    format!("A{a:.3}")
}

/// Runs one constant-tapping run per amplitude into `out/A<a>/`, `jobs` at a time
/// (results do not depend on `jobs`). With `resume`, continues the runs found there.
pub fn sweep(
    base: &RunSpec,
    amplitudes: &[f64],
    out: &Path,
    jobs: usize,
    resume_existing: bool,
) -> Result<Vec<Summary>> {
    if amplitudes.is_empty() {
        return Err(Error::param(
            "--amplitudes",
            "empty",
            "a comma-separated list of numbers > 1",
        ));
    }
    let specs: Vec<(RunSpec, PathBuf)> = amplitudes
        .iter()
        .map(|&a| {
            let mut s = base.clone();
            s.protocol = "constant".into();
            let taps = s.total_taps();
            s.schedule = vec![Segment {
                amplitude: Some(a),
                taps,
            }];
            (s, out.join(amplitude_dir(a)))
        })
        .collect();
    for (s, _) in &specs {
        s.validate()?;
    }
    ensure_dir(out)?;
    run_many(&specs, jobs, resume_existing)
}

/// Continues every run of the sweep in `dir` (its `A*/run.json`), `jobs` at a time.
pub fn resume_sweep(dir: &Path, jobs: usize) -> Result<Vec<Summary>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io_err("cannot read --resume sweep", dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("run.json").exists())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(Error::param(
            "--resume",
            dir.display(),
            "a sweep's directory, holding one run per amplitude (A*/run.json); tap --resume continues a single run",
        ));
    }
    let specs = dirs
        .into_iter()
        .map(|d| Ok((read_spec(&d)?, d)))
        .collect::<Result<Vec<_>>>()?;
    run_many(&specs, jobs, true)
}

/// Runs independent runs `jobs` at a time, longest first (taps times grains); each resumes
/// when `resume_existing` and its directory holds a run with the same specification.
/// Results come in the order of `specs`, and each run's output is the same whatever `jobs`.
pub fn run_many(
    specs: &[(RunSpec, PathBuf)],
    jobs: usize,
    resume_existing: bool,
) -> Result<Vec<Summary>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| {
            Error::param(
                "--jobs",
                jobs,
                format!("a thread count this machine can start ({e})"),
            )
        })?;
    // Progress over runs on a terminal (each run's own bar would interleave).
    let pb = crate::output::progress_bar(specs.len() as u64, true);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} runs  elapsed {elapsed}  ETA {eta}",
    ) {
        pb.set_style(style);
    }
    // Longest runs first (taps times grains), so that one long run does not start last.
    let mut order: Vec<usize> = (0..specs.len()).collect();
    order.sort_by_key(|&k| {
        let s = &specs[k].0;
        std::cmp::Reverse(s.total_taps().saturating_mul(s.deposit.grains as u64))
    });
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<Result<Summary>>>> =
        specs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    pool.scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|_| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&idx) = order.get(k) else { break };
                    let (s, dir) = &specs[idx];
                    let r = if resume_existing && read_spec(dir).is_ok_and(|old| &old == s) {
                        resume(dir, false)
                    } else {
                        run(s, dir, false)
                    };
                    pb.inc(1);
                    *results[idx].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                }
            });
        }
    });
    let out = results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or_else(|| Err(Error::param("--jobs", jobs, "at least 1")))
        })
        .collect::<Result<Vec<_>>>();
    pb.finish_and_clear();
    out
}
