//! Jobs the command line runs: they validate, compute, and write their outputs atomically.

use crate::engine::{DepositParams, ShapeVisitor, deposit, dispatch};
use crate::error::{Error, Result};
use crate::grain::Grain;
use crate::names;
use crate::observables::{WINDOW_MARGIN, measure};
use crate::output::Series;
use crate::render::{RenderOptions, arch_drawings, svg};
use crate::shape::ShapeSpec;
use crate::snapshot::{Snapshot, ensure_dir, write_atomic};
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
///
/// A directory that holds a run (`run.json`) is refused, and one that holds a snapshot
/// unless `force` (input errors naming `--out`): a deposit never replaces data silently.
pub fn run_deposit(
    spec: &ShapeSpec,
    params: &DepositParams,
    out: &Path,
    force: bool,
) -> Result<String> {
    params.validate()?;
    if out.join(names::RUN).exists() {
        return Err(Error::param(
            "out",
            out.display(),
            "a directory holding no run (this one holds a run: deposit elsewhere)",
        ));
    }
    if !force && out.join(names::SNAPSHOT).exists() {
        return Err(Error::param(
            "out",
            out.display(),
            "a directory holding no snapshot (this one holds one: 'force' replaces it)",
        ));
    }
    let t = Instant::now();
    // Deposit before making the directory: a deposit refused (too few grains for the base)
    // leaves nothing behind.
    let snap = deposit_snapshot(spec, params)?;
    let secs = t.elapsed().as_secs_f64();
    ensure_dir(out)?;
    write_atomic(&out.join(names::SNAPSHOT), snap.to_json().as_bytes())?;
    write_atomic(
        &out.join(names::SNAPSHOT_SVG),
        crate::render::page(&snap).as_bytes(),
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

/// `archtap tap` and every protocol: runs (or, with `resume`, continues) a run directory and
/// returns the one-line summary.
pub fn run_protocol(
    spec: Option<&crate::run::RunSpec>,
    dir: &Path,
    resume: bool,
    progress: bool,
) -> Result<String> {
    let t = Instant::now();
    let (summary, snap) = match (spec, resume) {
        (Some(s), false) => crate::run::run_keeping(s, dir, progress).map(|(m, f)| (m, Some(f)))?,
        _ => crate::run::resume_keeping(dir, progress)?,
    };
    let secs = t.elapsed().as_secs_f64();
    let snap = match snap {
        Some(s) => s,
        None => Snapshot::read(&dir.join(names::FINAL))?,
    };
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
    s.push_str(&format!(
        "mean_arch_span   {}\nmean_arch_height {}\ngrains_per_span  {}\n",
        f(o.mean_arch_span),
        f(o.mean_arch_height),
        f(o.grains_per_span)
    ));
    if let Some(g) =
        crate::arches::ArchGeometry::over([crate::arches::ArchBins::of(&o.arch_shapes)].iter())
    {
        for (name, d) in [
            ("span_hist", &g.span),
            ("height_hist", &g.height),
            ("density_hist", &g.grains_per_span),
        ] {
            let counts: Vec<String> = d.counts.iter().map(|c| format!("{c}")).collect();
            s.push_str(&format!(
                "{name:<16} bins of {}: {}\n",
                d.bin,
                counts.join(" ")
            ));
        }
    }
    s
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
            "crop",
            format!("{x0},{y0},{x1},{y1}"),
            "x0,y0,x1,y1 with x1 > x0 and y1 > y0",
        ));
    }
    // A rectangle that meets no grain would draw an empty picture.
    if let Some((x0, y0, x1, y1)) = crop
        && !snap.grains.iter().any(|g| {
            g.x + g.radius >= x0
                && g.x - g.radius <= x1
                && g.y + g.radius >= y0
                && g.y - g.radius <= y1
        })
    {
        let (lo, hi) = snap
            .grains
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), g| {
                (lo.min(g.y - g.radius), hi.max(g.y + g.radius))
            });
        return Err(Error::param(
            "crop",
            format!("{x0},{y0},{x1},{y1}"),
            format!(
                "a rectangle meeting the bed, which spans x in [0, {:.3}] and y in [{lo:.3}, {hi:.3}] (diameters)",
                snap.die.width
            ),
        ));
    }
    let opt = RenderOptions {
        scale_bar: true,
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
        "Lattice=\"{w} 0.0 0.0 0.0 {top} 0.0 0.0 0.0 1.0\" Properties=species:S:1:pos:R:3:shape:S:1:angle:R:1:orientation:R:4:radius:R:1:sides:I:1:fixed:I:1:arch:I:1 pbc=\"F F F\" shape={shape} shape_kind={kind} taps={}\n",
        snap.taps,
        w = snap.die.width,
        kind = snap.class().family().name(),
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
        return Err(Error::param("format", format, "xyz"));
    }
    let snap = Snapshot::read(path)?;
    write_atomic(out, to_extxyz(&snap).as_bytes())
}

/// Where `archtap figures` takes its runs from.
pub enum FigureSource {
    /// The finished runs below a directory (`--from`).
    Finished(std::path::PathBuf),
    /// A campaign, run (resuming what exists) into `runs` (default `runs/NAME`); `what` is
    /// how the command named it (`--preset quick`, `--campaign FILE`).
    Campaign {
        /// The campaign.
        campaign: crate::campaign::Campaign,
        /// How the command line named it.
        what: String,
        /// Where its runs go.
        runs: Option<std::path::PathBuf>,
    },
}

/// `archtap figures`: runs the campaign if one is given (`jobs` at a time), then renders
/// every figure the finished runs allow into `out` (default `<runs>/figures`), with
/// `README.md`. Progress and the runs left out go to `log`. Returns the output directory and
/// what was written.
pub fn make_figures(
    source: FigureSource,
    out: Option<std::path::PathBuf>,
    jobs: usize,
    log: &mut dyn FnMut(String),
) -> Result<(std::path::PathBuf, Vec<crate::figures::Written>)> {
    let (root, command, out) = match source {
        FigureSource::Finished(dir) => {
            let out = out.unwrap_or_else(|| dir.join("figures"));
            let cmd = format!(
                "archtap figures --from {} --out {}",
                dir.display(),
                out.display()
            );
            (dir, cmd, out)
        }
        FigureSource::Campaign {
            campaign: c,
            what,
            runs,
        } => {
            let root = runs.unwrap_or_else(|| std::path::PathBuf::from("runs").join(&c.name));
            let out = out.unwrap_or_else(|| root.join("figures"));
            let specs: Vec<_> = c
                .runs
                .iter()
                .map(|r| (r.spec.clone(), root.join(&r.dir)))
                .collect();
            log(format!(
                "{} runs of campaign '{}' in {} ({jobs} at a time)",
                specs.len(),
                c.name,
                root.display()
            ));
            let t = Instant::now();
            crate::run::run_many(&specs, jobs, true)?;
            log(format!("runs done in {:.0} s", t.elapsed().as_secs_f64()));
            let cmd = format!("archtap figures {what} --out {}", out.display());
            (root, cmd, out)
        }
    };
    let (found, skipped) = crate::figures::collect(&root);
    for s in &skipped {
        log(format!("skipped {}: {}", s.dir.display(), s.why));
    }
    if found.is_empty() {
        return Err(Error::param(
            "from",
            root.display(),
            "a directory holding finished runs (run.json and summary.json)",
        ));
    }
    let mut written = crate::figures::render(&found, &out)?;
    if crate::figures::has_sides(&found) {
        written.extend(crate::figures::render_sides(&found, &out)?);
    }
    crate::figures::write_readme(&out, &written, &found, &command)?;
    Ok((out, written))
}

/// What `archtap lag` measures on: a snapshot's bed (`from`), or a fresh deposit of
/// `params` tapped `taps` times at `amplitude` under random picks at `delta` (seed of the
/// deposit's).
pub struct LagSource<'a> {
    /// Snapshot to start from, instead of a deposit.
    pub from: Option<&'a Path>,
    /// Deposit parameters (ignored with `from`).
    pub params: &'a DepositParams,
    /// Taps before the measurement (ignored with `from`).
    pub taps: u64,
    /// Their amplitude.
    pub amplitude: f64,
    /// Their step (diameters).
    pub delta: f64,
}

struct LagJob<'a> {
    source: &'a LagSource<'a>,
    expand: f64,
    deltas: &'a [f64],
    heights: &'a [f64],
    seed: u64,
}

impl ShapeVisitor for LagJob<'_> {
    type Output = Result<Vec<crate::lag::LagRow>>;
    fn visit<G: Grain>(self, spec: &ShapeSpec, kind: G::Kind) -> Self::Output {
        let src = self.source;
        let bed = match src.from {
            Some(path) => Snapshot::read(path)?.to_bed::<G>(kind, path)?,
            None => {
                let mut bed = deposit::<G>(spec, kind, src.params)?;
                let p = crate::engine::TapParams {
                    amplitude: src.amplitude,
                    delta: src.delta,
                    model: crate::engine::tap::TapModel {
                        pmdm_order: crate::engine::tap::PmdmOrder::Random,
                        x_noise: crate::engine::tap::XNoise::Wall,
                        ..Default::default()
                    },
                    ..Default::default()
                };
                p.validate()?;
                let mut ws = crate::engine::tap::Workspace::new();
                for t in 1..=src.taps {
                    crate::engine::tap::tap_in(&mut bed, &p, src.params.seed, t, &mut ws)?;
                }
                bed
            }
        };
        crate::lag::lag_law(&bed, self.expand, self.deltas, self.heights, self.seed)
    }
}

/// `archtap lag`: measures the lag law of random picks on `source` and writes
/// `out/lag.csv` and `out/lag.svg`. Returns the table (the CSV).
pub fn run_lag(
    spec: &ShapeSpec,
    source: &LagSource,
    expand: f64,
    deltas: &[f64],
    heights: &[f64],
    out: &Path,
) -> Result<String> {
    crate::lag::validate(expand, deltas, heights)?;
    let snap = match source.from {
        Some(path) => Some(Snapshot::read(path)?),
        None => {
            source.params.validate()?;
            None
        }
    };
    // The picks are keyed by the bed's deposit seed: the snapshot's, or --seed.
    let job = LagJob {
        source,
        expand,
        deltas,
        heights,
        seed: snap.as_ref().map_or(source.params.seed, |s| s.params.seed),
    };
    let rows = match &snap {
        Some(s) => dispatch(&s.shape_spec()?, job)?,
        None => dispatch(spec, job)?,
    };
    let table = crate::lag::csv(&rows);
    ensure_dir(out)?;
    write_atomic(&out.join("lag.csv"), table.as_bytes())?;
    write_atomic(&out.join("lag.svg"), crate::lag::plot(&rows).as_bytes())?;
    Ok(table)
}
