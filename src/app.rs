//! Jobs the command line runs: they validate, compute, and write their outputs atomically.

use crate::engine::{DepositParams, ShapeVisitor, TapStats, deposit, dispatch};
use crate::error::{Error, Result};
use crate::grain::Grain;
use crate::observables::{WINDOW_MARGIN, measure};
use crate::render::{RenderOptions, svg};
use crate::shape::ShapeSpec;
use crate::snapshot::{Snapshot, ensure_dir, write_atomic};
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

struct DepositJob<'a> {
    params: &'a DepositParams,
}

impl ShapeVisitor for DepositJob<'_> {
    type Output = Result<Snapshot>;
    fn visit<G: Grain>(self, spec: &ShapeSpec, kind: G::Kind) -> Result<Snapshot> {
        let mut bed = deposit::<G>(spec, kind, self.params)?;
        let obs = measure(&mut bed, WINDOW_MARGIN, crate::observables::WALL_MARGIN);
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
    let t = Instant::now();
    // Deposit before making the directory: a deposit refused (too few grains for the base)
    // leaves nothing behind.
    let snap = deposit_snapshot(spec, params)?;
    let secs = t.elapsed().as_secs_f64();
    ensure_dir(out)?;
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
    "arches",
    "arch_fraction",
    "mean_arch_size",
    "max_arch_size",
    "phi_inner",
    "noise_accepted",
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
        "{tap},{amplitude},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
        s.noise_accepted
    )
}

/// The steady-state summary of a tap run (`summary.json`, schema `archtap.summary.v1`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    /// Always `"archtap.summary.v1"`.
    pub schema: String,
    /// Shape name.
    pub shape: String,
    /// Number of sides, `None` for disks.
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
    /// written before 0.1 kept it).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub n_s_err: std::collections::BTreeMap<usize, f64>,
    /// Protocol of the run (`constant`, `anneal`, `quench`, `seqlimit`).
    #[serde(default)]
    pub protocol: String,
    /// Per segment of the schedule: its steady statistics and n(s).
    #[serde(default)]
    pub segments: Vec<crate::run::SegmentSummary>,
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

/// `archtap tap` and every protocol: runs (or, with `resume`, continues) a run directory and
/// returns the one-line summary.
pub fn run_protocol(
    spec: Option<&crate::run::RunSpec>,
    dir: &Path,
    resume: bool,
    progress: bool,
) -> Result<String> {
    let t = Instant::now();
    let summary = match (spec, resume) {
        (Some(s), false) => crate::run::run(s, dir, progress)?,
        _ => crate::run::resume(dir, progress)?,
    };
    let secs = t.elapsed().as_secs_f64();
    let snap = Snapshot::read(&dir.join("final.json"))?;
    Ok(format!(
        "{} run, {} taps: {}; phi {} over the last {} taps",
        if summary.protocol.is_empty() {
            "tap"
        } else {
            &summary.protocol
        },
        summary.taps,
        summary_line("final", &snap, secs),
        summary.mean_text("phi"),
        summary.last.min(summary.taps)
    ))
}

/// `archtap stats`: the steady-state table of a series, one line per column.
pub fn stats_table(series: &Series, last: usize) -> String {
    let mut s = format!(
        "{:<16} {:>14} {:>12} {:>12} {:>9} {:>6}  {}\n",
        "column", "mean", "se", "se_batch", "tau_int", "n", "steady"
    );
    let all = series.steady_stats(last);
    if let Some(j) = all.get("phi").or_else(|| all.get("phi_bulk")) {
        s.insert_str(
            0,
            &format!(
                "configurations: {} distinct in the last {} taps{}\n",
                j.distinct,
                j.n,
                if j.frozen {
                    " -- FROZEN: the bed does not fluctuate, the errors below are no statistical error"
                } else {
                    ""
                }
            ),
        );
    }
    for (name, st) in all {
        let frozen = st.frozen;
        s.push_str(&format!(
            "{:<16} {:>14.6} {:>12} {:>12} {:>9.2} {:>6}  {}\n",
            name,
            st.mean,
            if frozen {
                "frozen".to_string()
            } else {
                format!("{:.3e}", st.se)
            },
            match st.se_batch {
                _ if frozen => "frozen".into(),
                None => "-".into(),
                Some(v) => format!("{v:.3e}"),
            },
            st.tau_int,
            st.n,
            if st.steady {
                "yes".to_string()
            } else {
                format!("NO: {}", st.warning.unwrap_or_default())
            }
        ));
    }
    s
}

struct Analyze<'a> {
    snap: &'a Snapshot,
    path: &'a Path,
}

impl ShapeVisitor for Analyze<'_> {
    type Output = Result<crate::observables::Observables>;
    fn visit<G: Grain>(
        self,
        _: &ShapeSpec,
        kind: G::Kind,
    ) -> Result<crate::observables::Observables> {
        let mut bed = self.snap.to_bed::<G>(kind, self.path)?;
        Ok(measure(
            &mut bed,
            WINDOW_MARGIN,
            crate::observables::WALL_MARGIN,
        ))
    }
}

/// `archtap analyze`: every observable recomputed from a snapshot's geometry and supports.
pub fn analyze(path: &Path) -> Result<(Snapshot, crate::observables::Observables)> {
    let snap = Snapshot::read(path)?;
    let obs = dispatch(&snap.shape_spec()?, Analyze { snap: &snap, path })?;
    Ok((snap, obs))
}

/// The text report of `archtap analyze`.
pub fn analyze_report(snap: &Snapshot, o: &crate::observables::Observables) -> String {
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.6}"));
    let mobile = snap.grains.iter().filter(|g| !g.fixed).count();
    let mut s = String::new();
    s.push_str(&format!(
        "shape            {} ({} grains, {} mobile, W = {:.4})\n",
        snap.shape,
        snap.grains.len(),
        mobile,
        snap.die.width
    ));
    if let Some(w) = o.window {
        s.push_str(&format!(
            "window           x {:.3}..{:.3}, y {:.3}..{:.3} ({} grains)\n",
            w.x0, w.x1, w.y0, w.y1, o.window_grains
        ));
    }
    s.push_str(&format!(
        "phi              {}\nphi_bulk         {}\n",
        f(o.phi),
        f(o.phi_bulk)
    ));
    s.push_str(&format!(
        "z                {}\nmean_supports    {}\n",
        f(o.z),
        f(o.mean_supports)
    ));
    s.push_str(&format!(
        "free_surface     {:.6}\nbase_top         {:.6}\n",
        o.free_surface, o.base_top
    ));
    s.push_str(&format!(
        "arches           {}\narch_fraction    {:.6}\nmean_arch_size   {}\nmax_arch_size    {}\n",
        o.arches,
        o.arch_fraction,
        f(o.mean_arch_size),
        o.max_arch_size
    ));
    let hist: Vec<String> = o
        .arch_sizes
        .iter()
        .map(|(k, v)| format!("{k}:{v}"))
        .collect();
    s.push_str(&format!("arch_sizes       {}\n", hist.join(" ")));
    s
}

/// The arches of a snapshot, ready to draw: grains and mutually stable pairs.
pub fn arch_drawings(snap: &Snapshot) -> Vec<crate::render::ArchDrawing> {
    let set = crate::arches::find_arches(&snap.grain_supports());
    set.arches
        .iter()
        .map(|a| crate::render::ArchDrawing {
            grains: a.clone(),
            segments: set
                .pairs
                .iter()
                .filter(|p| a.binary_search(&p.0).is_ok())
                .copied()
                .collect(),
        })
        .collect()
}

/// `archtap render`: draws a snapshot (optionally its arches, optionally cropped) to `out`.
pub fn render_file(
    path: &Path,
    out: &Path,
    arches: bool,
    crop: Option<(f64, f64, f64, f64)>,
) -> Result<()> {
    let snap = Snapshot::read(path)?;
    if let Some((x0, y0, x1, y1)) = crop
        && !(x1 > x0 && y1 > y0 && [x0, y0, x1, y1].iter().all(|v| v.is_finite()))
    {
        return Err(Error::param(
            "--crop",
            format!("{x0},{y0},{x1},{y1}"),
            "x0,y0,x1,y1 with x1 > x0 and y1 > y0",
        ));
    }
    let opt = RenderOptions {
        crop,
        arches: if arches {
            arch_drawings(&snap)
        } else {
            Vec::new()
        },
        scale: None,
    };
    write_atomic(out, svg(&snap, &opt).as_bytes())
}

/// Extended XYZ text of a snapshot, as ASE (`ase.io.read(f, format="extxyz")`) and OVITO read
/// it. Every grain is one particle of species `X` (ASE's dummy element: extended XYZ species
/// must be element symbols), at its centre (z = 0), with per-particle properties `shape`
/// (the shape's name), `angle` (radians), `orientation` (the same rotation about z as a
/// quaternion x, y, z, w, OVITO's convention), `radius` (circumradius, diameters), `sides`
/// (0 for disks), `fixed` (0/1) and `arch` (arch id, -1 outside arches). The frame line
/// holds the die as `Lattice` (width by height of the bed's top), `pbc="F F F"`, the shape
/// and the tap count.
pub fn to_extxyz(snap: &Snapshot) -> String {
    let set = crate::arches::find_arches(&snap.grain_supports());
    let mut arch_of = vec![-1i64; snap.grains.len()];
    for (k, a) in set.arches.iter().enumerate() {
        for &g in a {
            arch_of[g] = k as i64;
        }
    }
    let top = snap
        .grains
        .iter()
        .map(|g| g.y + g.radius)
        .fold(0.0, f64::max);
    let shape = snap
        .shape
        .replace(|c: char| c.is_whitespace() || c == ':' || c == '"', "_");
    let mut s = format!("{}\n", snap.grains.len());
    s.push_str(&format!(
        "Lattice=\"{w} 0.0 0.0 0.0 {top} 0.0 0.0 0.0 1.0\" Properties=species:S:1:pos:R:3:shape:S:1:angle:R:1:orientation:R:4:radius:R:1:sides:I:1:fixed:I:1:arch:I:1 pbc=\"F F F\" shape={shape} taps={}\n",
        snap.taps,
        w = snap.die.width,
    ));
    for g in &snap.grains {
        let (sin, cos) = (g.angle / 2.0).sin_cos();
        s.push_str(&format!(
            "X {} {} 0.0 {shape} {} 0.0 0.0 {sin} {cos} {} {} {} {}\n",
            g.x,
            g.y,
            g.angle,
            g.radius,
            snap.sides.unwrap_or(0),
            u8::from(g.fixed),
            arch_of[g.id]
        ));
    }
    s
}

/// `archtap export`: writes a snapshot in another format (`xyz`: extended XYZ).
pub fn export_file(path: &Path, format: &str, out: &Path) -> Result<()> {
    if format != "xyz" {
        return Err(Error::param("--format", format, "xyz"));
    }
    let snap = Snapshot::read(path)?;
    write_atomic(out, to_extxyz(&snap).as_bytes())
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
