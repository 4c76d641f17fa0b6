use super::files::{
    CHECKPOINT_SCHEMA, Checkpoint, check_checkpoint, check_finished, io_err, is_complete,
    read_spec, series_taps, truncate_series,
};
use super::spec::RunSpec;
use crate::arches::{ArchBins, ArchGeometry};
use crate::bed::Bed;
use crate::engine::tap::{Workspace, tap_in};
use crate::engine::{ShapeVisitor, deposit, dispatch};
use crate::error::{Error, Result};
use crate::geom::Pose;
use crate::grain::Grain;
use crate::lock::RunLock;
use crate::names;
use crate::observables::{Observables, WINDOW_MARGIN, measure};
use crate::output::{SERIES_COLUMNS, SegmentSummary, Series, Summary, series_row};
use crate::shape::ShapeSpec;
use crate::snapshot::{Snapshot, ensure_dir, write_atomic};
use crate::stats::SteadyStats;

use std::collections::{BTreeMap, VecDeque};
use std::path::Path;

/// Raises every mobile grain far above the pile, keeping their order of height, then
/// deposits them one at a time, lowest first (the paper's sequential limiting case).
pub fn sequential_limit<G: Grain>(bed: &mut Bed<G>) -> Result<()> {
    let mut order: Vec<usize> = (0..bed.len()).filter(|&i| !bed.is_fixed(i)).collect();
    bed.sort_by_visit(&mut order);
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

/// Appends `v` to the window `w` of the last `last` configurations.
fn keep_last<T>(w: &mut VecDeque<T>, last: usize, v: T) {
    if w.len() == last {
        w.pop_front();
    }
    w.push_back(v);
}

/// A fresh run's bed (from the start snapshot, or the deposit of `spec`), its deposit
/// parameters and its taps so far, with a new series file holding the header.
fn start_bed<G: Grain>(
    start: Option<&Snapshot>,
    spec: &RunSpec,
    spec_shape: &ShapeSpec,
    kind: G::Kind,
    series_path: &Path,
) -> Result<(Bed<G>, crate::engine::DepositParams, u64)> {
    let begun = match start {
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
        series_path,
        format!("{}\n", SERIES_COLUMNS.join(",")).as_bytes(),
    )?;
    Ok(begun)
}

struct Runner<'a> {
    spec: &'a RunSpec,
    out: &'a Path,
    resume: Option<Checkpoint>,
    start: Option<Snapshot>,
    progress: bool,
    /// The run directory's lock, refreshed after each tap for other hosts to see.
    lock: &'a RunLock,
}

struct Outcome {
    snapshot: Snapshot,
    windows: Vec<VecDeque<BTreeMap<usize, usize>>>,
    geometry: Vec<VecDeque<ArchBins>>,
}

/// Where a run's taps begin: its bed, deposit parameters, taps before the run (a start
/// snapshot's), taps of the run already done (a checkpoint's), and its windows of arch
/// sizes and arch geometry.
struct Begun<G: Grain> {
    bed: Bed<G>,
    params: crate::engine::DepositParams,
    base_taps: u64,
    done: u64,
    windows: Vec<VecDeque<BTreeMap<usize, usize>>>,
    geometry: Vec<VecDeque<ArchBins>>,
}

impl Runner<'_> {
    /// The run resumed from its checkpoint `resume` (the series cut back to the taps it
    /// holds), or begun afresh with a new series file.
    fn begin<G: Grain>(
        &self,
        resume: Option<Checkpoint>,
        spec_shape: &ShapeSpec,
        kind: G::Kind,
        series_path: &Path,
    ) -> Result<Begun<G>> {
        let spec = self.spec;
        let segments = spec.schedule.len();
        let mut begun = match resume {
            Some(cp) => {
                let bed = cp
                    .snapshot
                    .to_bed::<G>(kind, &self.out.join(names::CHECKPOINT))?;
                truncate_series(series_path, cp.taps_done)?;
                Begun {
                    bed,
                    params: cp.snapshot.params.clone(),
                    base_taps: cp.snapshot.taps - cp.taps_done,
                    done: cp.taps_done,
                    windows: cp.windows,
                    geometry: cp.geometry,
                }
            }
            None => {
                let (bed, params, base_taps) =
                    start_bed::<G>(self.start.as_ref(), spec, spec_shape, kind, series_path)?;
                Begun {
                    bed,
                    params,
                    base_taps,
                    done: 0,
                    windows: Vec::new(),
                    geometry: Vec::new(),
                }
            }
        };
        begun.windows.resize(segments, VecDeque::new());
        begun.geometry.resize(segments, VecDeque::new());
        Ok(begun)
    }

    /// After tap `t` of the run: its snapshot when asked for, and the checkpoint every
    /// `checkpoint_every` taps before the last (`snap`: the bed's snapshot now).
    fn save_after(
        &self,
        t: u64,
        snap: impl Fn() -> Snapshot,
        windows: &[VecDeque<BTreeMap<usize, usize>>],
        geometry: &[VecDeque<ArchBins>],
    ) -> Result<()> {
        let spec = self.spec;
        if spec.snapshot_at.contains(&t) {
            write_atomic(
                &self.out.join(names::SNAPSHOTS).join(names::tap_snapshot(t)),
                snap().to_json().as_bytes(),
            )?;
        }
        if spec.checkpoint_every > 0
            && t.is_multiple_of(spec.checkpoint_every)
            && t < spec.total_taps()
        {
            let cp = Checkpoint {
                schema: CHECKPOINT_SCHEMA.into(),
                spec: Some(spec.clone()),
                taps_done: t,
                snapshot: snap(),
                windows: windows.to_vec(),
                geometry: geometry.to_vec(),
            };
            let text = serde_json::to_string(&cp).expect("checkpoints serialise");
            write_atomic(&self.out.join(names::CHECKPOINT), text.as_bytes())?;
        }
        Ok(())
    }
}

impl ShapeVisitor for Runner<'_> {
    type Output = Result<Outcome>;
    fn visit<G: Grain>(mut self, spec_shape: &ShapeSpec, kind: G::Kind) -> Result<Outcome> {
        let spec = self.spec;
        let out = self.out;
        let series_path = out.join(names::SERIES);
        let resume = self.resume.take();
        let Begun {
            mut bed,
            params,
            base_taps,
            done,
            mut windows,
            mut geometry,
        } = self.begin::<G>(resume, spec_shape, kind, &series_path)?;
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
            ensure_dir(&out.join(names::SNAPSHOTS))?;
        }
        // The fast engine's buffers, kept from one tap to the next.
        let mut ws = Workspace::new();
        for t in done + 1..=total {
            let (k, seg) = spec.segment_of(t);
            let number = base_taps + t;
            let stats = match seg.amplitude {
                Some(a) => tap_in(
                    &mut bed,
                    &spec.tap_params(a),
                    spec.tap_seed.unwrap_or(params.seed),
                    number,
                    &mut ws,
                )?,
                None => {
                    sequential_limit(&mut bed)?;
                    Default::default()
                }
            };
            obs = measure(&mut bed, WINDOW_MARGIN, spec.window_margin);
            keep_last(&mut windows[k], spec.last, obs.arch_sizes.clone());
            keep_last(&mut geometry[k], spec.last, ArchBins::of(&obs.arch_shapes));
            let amp = seg.amplitude.unwrap_or(f64::INFINITY);
            // One whole row per write, so that a kill leaves at most one partial last line.
            let row = format!("{}\n", series_row(number, amp, &obs, &stats));
            crate::fault::write_all(&mut series, names::SERIES, row.as_bytes())
                .map_err(write_err)?;
            let snap_now = || {
                let mut s = Snapshot::from_bed(&bed, &params, obs.clone());
                s.taps = number;
                s
            };
            self.save_after(t, snap_now, &windows, &geometry)?;
            pb.inc(1);
            self.lock.heartbeat();
        }
        pb.finish_and_clear();
        let mut snapshot = Snapshot::from_bed(&bed, &params, obs);
        snapshot.taps = base_taps + total;
        Ok(Outcome {
            snapshot,
            windows,
            geometry,
        })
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
    run_keeping(spec, out, progress).map(|(summary, _)| summary)
}

/// [`run`], also returning the final bed (what `final.json` holds), so that a caller that
/// reports on it need not read the file back.
pub fn run_keeping(spec: &RunSpec, out: &Path, progress: bool) -> Result<(Summary, Snapshot)> {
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
    for f in [
        names::CHECKPOINT,
        names::FINAL,
        names::FINAL_SVG,
        names::SUMMARY,
    ] {
        let _ = std::fs::remove_file(out.join(f));
    }
    let _ = std::fs::remove_dir_all(out.join(names::SNAPSHOTS));
    crate::snapshot::remove_stale_temps(out);
    let text = serde_json::to_string_pretty(spec).expect("specs serialise");
    write_atomic(&out.join(names::RUN), text.as_bytes())?;
    let result = execute(spec, out, None, start, progress, &lock);
    if let Err(e) = &result
        && e.is_input_error()
        && !series_taps(out).is_ok_and(|rows| !rows.is_empty())
    {
        // Refused before its first tap (a deposit the parameters do not allow): no run
        // is left behind, and no directory this call made.
        for f in [names::RUN, names::SERIES] {
            let _ = std::fs::remove_file(out.join(f));
        }
        drop(lock);
        if created {
            let _ = std::fs::remove_dir(out);
        }
    }
    result
}

/// Continues the run in `dir` from its last checkpoint (from the start when it has none;
/// nothing when it is complete).
pub fn resume(dir: &Path, progress: bool) -> Result<Summary> {
    resume_keeping(dir, progress).map(|(summary, _)| summary)
}

/// [`resume`], also returning the final bed when this call made it (none for a run that
/// was complete already).
pub fn resume_keeping(dir: &Path, progress: bool) -> Result<(Summary, Option<Snapshot>)> {
    let spec = read_spec(dir)?;
    spec.validate()?;
    let _lock = RunLock::acquire(dir)?;
    // A killed run may have left a half-written temporary file.
    crate::snapshot::remove_stale_temps(dir);
    if is_complete(dir) {
        let path = dir.join(names::SUMMARY);
        let text = std::fs::read_to_string(&path).map_err(io_err("cannot read", &path))?;
        let summary: Summary = serde_json::from_str(&text).map_err(|e| Error::RunFile {
            what: "summary",
            path,
            msg: e.to_string(),
        })?;
        check_finished(dir, &spec)?;
        return Ok((summary, None));
    }
    let cp_path = dir.join(names::CHECKPOINT);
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
    execute(&spec, dir, cp, start, progress, &_lock).map(|(summary, snap)| (summary, Some(snap)))
}

fn execute(
    spec: &RunSpec,
    out: &Path,
    cp: Option<Checkpoint>,
    start: Option<Snapshot>,
    progress: bool,
    lock: &RunLock,
) -> Result<(Summary, Snapshot)> {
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
            lock,
        },
    )?;
    let snap = outcome.snapshot;
    let series = Series::read(&out.join(names::SERIES))?;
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
            // Only over the same configurations as n(s): a run resumed from a checkpoint
            // that did not keep them has fewer.
            arch_geometry: (outcome.geometry[k].len() == outcome.windows[k].len())
                .then(|| ArchGeometry::over(outcome.geometry[k].iter()))
                .flatten(),
        })
        .collect();
    let last = segments.last().expect("a schedule has segments");
    let summary = Summary {
        schema: "archtap.summary.v1".into(),
        shape: snap.shape.clone(),
        shape_kind: Some(snap.class().family()),
        sides: snap.sides,
        amplitude: last.amplitude,
        taps: series.rows.len(),
        last: spec.last,
        columns: last.columns.clone(),
        n_s: last.n_s.clone(),
        n_s_err: last.n_s_err.clone(),
        arch_geometry: last.arch_geometry.clone(),
        protocol: spec.protocol.clone(),
        segments,
        model: spec.model,
    };
    let text = serde_json::to_string_pretty(&summary).expect("summaries serialise");
    write_atomic(&out.join(names::FINAL), snap.to_json().as_bytes())?;
    write_atomic(
        &out.join(names::FINAL_SVG),
        crate::render::page(&snap).as_bytes(),
    )?;
    write_atomic(&out.join(names::SUMMARY), text.as_bytes())?;
    let _ = std::fs::remove_file(out.join(names::CHECKPOINT));
    Ok((summary, snap))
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
    let series = Series::read(&dir.join(names::SERIES))?;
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
            path: dir.join(names::SUMMARY),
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
