//! Jobs the command line runs: they validate, compute, and write their outputs atomically.

use crate::bed::Bed;
use crate::engine::{DepositParams, ShapeVisitor, TapParams, TapStats, deposit, dispatch, tap};
use crate::error::{Error, Result};
use crate::grain::Grain;
use crate::observables::{WINDOW_MARGIN, measure};
use crate::render::{RenderOptions, svg};
use crate::shape::ShapeSpec;
use crate::snapshot::{Snapshot, ensure_dir, write_atomic};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

struct DepositJob<'a> {
    params: &'a DepositParams,
}

impl ShapeVisitor for DepositJob<'_> {
    type Output = Result<Snapshot>;
    fn visit<G: Grain>(self, spec: &ShapeSpec, kind: G::Kind) -> Result<Snapshot> {
        let mut bed = deposit::<G>(spec, kind, self.params)?;
        let obs = measure(&mut bed, WINDOW_MARGIN);
        Ok(Snapshot::from_bed(&bed, self.params, obs))
    }
}

/// Builds a sequential deposit in memory.
pub fn deposit_snapshot(spec: &ShapeSpec, params: &DepositParams) -> Result<Snapshot> {
    params.validate()?;
    dispatch(spec, DepositJob { params })
}

/// `archtap deposit`: builds the initial packing and writes `out/snapshot.json` and
/// `out/snapshot.svg`. Returns the one-line summary.
pub fn run_deposit(spec: &ShapeSpec, params: &DepositParams, out: &Path) -> Result<String> {
    params.validate()?;
    ensure_dir(out)?;
    let t = Instant::now();
    let snap = deposit_snapshot(spec, params)?;
    let secs = t.elapsed().as_secs_f64();
    write_atomic(&out.join("snapshot.json"), snap.to_json().as_bytes())?;
    write_atomic(
        &out.join("snapshot.svg"),
        svg(&snap, &RenderOptions::default()).as_bytes(),
    )?;
    Ok(summary_line("deposit", &snap, secs))
}

/// One line: shape, grains, width, phi, z and time.
pub fn summary_line(what: &str, snap: &Snapshot, secs: f64) -> String {
    let base = snap.grains.iter().filter(|g| g.fixed).count();
    let o = &snap.observables;
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    format!(
        "{what}: {} grains of {} ({base} in the base), width {:.3}, phi {} (bulk {}), z {}, {:.2} s",
        snap.grains.len(),
        snap.shape,
        snap.die.width,
        f(o.phi),
        f(o.phi_bulk),
        f(o.z),
        secs
    )
}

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
        "{tap},{amplitude},{},{},{},{},{},{},{},{},{}",
        fmt_opt(obs.phi),
        fmt_opt(obs.phi_bulk),
        fmt_opt(obs.z),
        fmt_opt(obs.mean_supports),
        s.lifts,
        s.shake_accepted,
        s.shake_tried,
        s.sweeps,
        s.moves
    )
}

/// A tap run: where it starts, how it taps, where it writes.
#[derive(Clone, Debug)]
pub struct TapRun {
    /// The shape (ignored when starting from a snapshot, which names its own).
    pub spec: ShapeSpec,
    /// Deposit parameters of the starting bed (from the snapshot when given).
    pub deposit: DepositParams,
    /// Tapping parameters.
    pub tap: TapParams,
    /// Number of taps (>= 1).
    pub taps: u64,
    /// Start from this snapshot instead of a fresh sequential deposit.
    pub from: Option<PathBuf>,
    /// Output directory.
    pub out: PathBuf,
    /// Show a progress bar on a terminal.
    pub progress: bool,
}

impl TapRun {
    /// Checks every parameter before anything runs.
    pub fn validate(&self) -> Result<()> {
        self.tap.validate()?;
        if self.taps == 0 {
            return Err(Error::param("--taps", self.taps, "an integer >= 1"));
        }
        if self.from.is_none() {
            self.deposit.validate()?;
        }
        Ok(())
    }
}

struct TapJob<'a> {
    run: &'a TapRun,
    start: Option<Snapshot>,
}

fn progress_bar(total: u64, show: bool) -> indicatif::ProgressBar {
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

impl ShapeVisitor for TapJob<'_> {
    type Output = Result<Snapshot>;
    fn visit<G: Grain>(self, spec: &ShapeSpec, kind: G::Kind) -> Result<Snapshot> {
        let run = self.run;
        let (mut bed, params, done): (Bed<G>, DepositParams, u64) = match &self.start {
            Some(s) => (
                s.to_bed::<G>(kind, run.from.as_deref().unwrap_or(Path::new("")))?,
                s.params.clone(),
                s.taps,
            ),
            None => (
                deposit::<G>(spec, kind, &run.deposit)?,
                run.deposit.clone(),
                0,
            ),
        };
        let path = run.out.join("series.csv");
        let io = |e: std::io::Error| Error::Io {
            what: "cannot write",
            path: path.clone(),
            source: e,
        };
        let mut series = std::io::BufWriter::new(std::fs::File::create(&path).map_err(io)?);
        writeln!(series, "{}", SERIES_COLUMNS.join(",")).map_err(io)?;
        series.flush().map_err(io)?;
        let pb = progress_bar(run.taps, run.progress);
        let mut obs = measure(&mut bed, WINDOW_MARGIN);
        for k in done + 1..=done + run.taps {
            let stats = tap(&mut bed, &run.tap, params.seed, k)?;
            obs = measure(&mut bed, WINDOW_MARGIN);
            writeln!(series, "{}", series_row(k, run.tap.amplitude, &obs, &stats)).map_err(io)?;
            series.flush().map_err(io)?;
            pb.inc(1);
        }
        pb.finish_and_clear();
        let mut snap = Snapshot::from_bed(&bed, &params, obs);
        snap.taps = done + run.taps;
        Ok(snap)
    }
}

/// `archtap tap`: taps a bed `taps` times and writes `series.csv` (one row per tap,
/// flushed as it goes), `final.json` and `final.svg`. Returns the summary line.
pub fn run_tap(run: &TapRun) -> Result<String> {
    run.validate()?;
    let start = match &run.from {
        Some(p) => Some(Snapshot::read(p)?),
        None => None,
    };
    ensure_dir(&run.out)?;
    let spec = match &start {
        Some(s) => s.shape_spec()?,
        None => run.spec.clone(),
    };
    let t = Instant::now();
    let snap = dispatch(&spec, TapJob { run, start })?;
    let secs = t.elapsed().as_secs_f64();
    write_atomic(&run.out.join("final.json"), snap.to_json().as_bytes())?;
    write_atomic(
        &run.out.join("final.svg"),
        svg(&snap, &RenderOptions::default()).as_bytes(),
    )?;
    Ok(format!(
        "{} taps at A = {}: {}",
        run.taps,
        run.tap.amplitude,
        summary_line("tap", &snap, secs)
    ))
}
