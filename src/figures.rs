//! The paper's figures (and ours) from finished runs: SVG with plotters, each with its data
//! as CSV beside it, and `README.md` with the table of the paper's findings.

use crate::error::{Error, Result};
use crate::output::{Series, Summary};
use crate::plot::{
    Line, Marker, PALETTE, PlotSpec, SeriesSpec, compose, print_size, scale_bar, svg, with_extra,
};
use crate::render::{RenderOptions, svg as bed_svg};
use crate::run::{RunSpec, read_spec};
use crate::snapshot::{Snapshot, ensure_dir, write_atomic};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A finished run found on disk.
#[derive(Clone, Debug)]
pub struct Finished {
    /// Its directory.
    pub dir: PathBuf,
    /// Its specification.
    pub spec: RunSpec,
    /// Its summary.
    pub summary: Summary,
}

/// A run directory below the root that [`collect`] left out, and why.
#[derive(Clone, Debug)]
pub struct Skipped {
    /// Its directory.
    pub dir: PathBuf,
    /// Why: in progress (and who writes it), unfinished, or unreadable.
    pub why: String,
}

/// Every finished run below `root` (directories holding run.json and summary.json), and the
/// run directories left out: runs in progress (another process holds their lock), unfinished
/// runs and runs whose files do not read.
pub fn collect(root: &Path) -> (Vec<Finished>, Vec<Skipped>) {
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        if d.join("run.json").exists() {
            match read_finished(&d) {
                Ok(f) => out.push(f),
                Err(why) => skipped.push(Skipped {
                    dir: d.clone(),
                    why,
                }),
            }
        }
        if let Ok(rd) = std::fs::read_dir(&d) {
            let mut subs: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_dir())
                .collect();
            subs.sort();
            stack.extend(subs.into_iter().rev());
        }
    }
    out.sort_by(|a, b| a.dir.cmp(&b.dir));
    skipped.sort_by(|a, b| a.dir.cmp(&b.dir));
    (out, skipped)
}

fn read_finished(d: &Path) -> std::result::Result<Finished, String> {
    if let Some(holder) = crate::lock::holder(d) {
        return Err(format!("in progress, written by {holder}"));
    }
    if !crate::run::is_complete(d) {
        return Err("unfinished (archtap tap --resume DIR continues it)".into());
    }
    let spec = read_spec(d).map_err(|e| e.to_string())?;
    let path = d.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut summary =
        serde_json::from_str::<Summary>(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    crate::run::restat(&mut summary, &spec, d).map_err(|e| e.to_string())?;
    Ok(Finished {
        dir: d.to_path_buf(),
        spec,
        summary,
    })
}

/// A steady value with its error, combined over seeds.
#[derive(Clone, Copy, Debug, Default)]
pub struct Val {
    /// Mean.
    pub v: f64,
    /// Standard error.
    pub e: f64,
}

/// Mean over seeds. Its error is the larger of the runs' own errors propagated and, with two
/// seeds or more, the seed-to-seed standard error: each run's error (from its
/// autocorrelation) misses the variation from one bed to another, which can be larger.
fn combine(vals: &[Val]) -> Val {
    let n = vals.len().max(1) as f64;
    let (v, between) = crate::stats::mean_over_seeds(&vals.iter().map(|x| x.v).collect::<Vec<_>>());
    let own = vals.iter().map(|x| x.e * x.e).sum::<f64>().sqrt() / n;
    Val {
        v,
        e: own.max(between),
    }
}

/// Steady values of one constant-amplitude point.
#[derive(Clone, Debug, Default)]
pub struct Point {
    /// Amplitude.
    pub a: f64,
    /// Window packing fraction.
    pub phi: Val,
    /// Mean contact number.
    pub z: Val,
    /// Number of arches.
    pub arches: Val,
    /// Fraction of grains in arches.
    pub arch_fraction: Val,
    /// Mean arch size.
    pub mean_arch_size: Val,
    /// Largest arch size per configuration.
    pub max_arch_size: Val,
    /// Packing fraction in the window kept clear of the walls (`phi_inner`).
    pub phi_inner: Val,
    /// True when, with two seeds or more, phi's seed-to-seed spread exceeds three times
    /// the runs' own errors: each bed keeps its history (no common steady state).
    pub seeds_disagree: bool,
    /// n(s), averaged over seeds.
    pub n_s: BTreeMap<usize, f64>,
    /// Standard error of each n(s) value (runs' errors propagated; empty for runs whose
    /// summaries predate it).
    pub n_s_err: BTreeMap<usize, f64>,
    /// Whether every seed's phi window was steady.
    pub steady: bool,
    /// Latest tap (index) from which phi looked steady, over seeds.
    pub steady_from: usize,
    /// Largest standard deviation of phi over the averaged taps, over seeds.
    pub phi_std: f64,
    /// Runs (seeds) of the point whose averaged window is frozen ([`crate::stats::is_frozen`]).
    pub frozen_runs: usize,
    /// Fewest distinct configurations in a frozen run's window.
    pub configurations: usize,
    /// Runs behind the point.
    pub dirs: Vec<PathBuf>,
}

fn col(s: &Summary, name: &str) -> Val {
    s.columns.get(name).map_or(
        Val {
            v: f64::NAN,
            e: 0.0,
        },
        |c| Val { v: c.mean, e: c.se },
    )
}

/// Key of a curve: shape name, sides, dispersion in thousandths.
pub type CurveKey = (String, Option<u32>, i64);

/// Constant-amplitude curves by [`CurveKey`].
pub type Curves = BTreeMap<CurveKey, Vec<Point>>;

/// The runs one point of a curve pools as seeds: shape name, sides, dispersion in
/// thousandths, amplitude in millionths.
type PoolKey = (String, Option<u32>, i64, i64);

fn pool_key(r: &Finished) -> PoolKey {
    (
        r.summary.shape.clone(),
        r.summary.sides,
        (r.spec.deposit.dispersion * 1000.0).round() as i64,
        (r.summary.amplitude.unwrap_or(f64::NAN) * 1e6).round() as i64,
    )
}

/// Refuses to pool runs that are not seeds of one experiment: constant-amplitude runs of one
/// shape, dispersion and amplitude (which [`curves`] averages as seeds) must have the same
/// specification but for the seed. The error names two such runs and what differs.
pub fn check_pools(runs: &[Finished]) -> Result<()> {
    let mut first: BTreeMap<PoolKey, (&Finished, serde_json::Value)> = BTreeMap::new();
    for r in runs.iter().filter(|r| r.summary.protocol == "constant") {
        let key = pool_key(r);
        let mut spec = r.spec.clone();
        spec.deposit.seed = 0;
        let v = serde_json::to_value(&spec).expect("specs serialise");
        match first.get(&key) {
            None => {
                first.insert(key, (r, v));
            }
            Some((other, w)) if *w != v => {
                let field = differing_field(w, &v, "");
                return Err(Error::param(
                    "--from",
                    format!(
                        "{} and {} (runs of one shape and amplitude that differ in {field})",
                        other.dir.display(),
                        r.dir.display()
                    ),
                    "runs whose specifications differ only in the seed, which figures pools as seeds (put different experiments under different --from directories)",
                ));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// The first field (a dotted path) where two JSON values differ, with both values.
fn differing_field(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> String {
    use serde_json::Value;
    if let (Value::Object(x), Value::Object(y)) = (a, b) {
        for (k, va) in x {
            let vb = y.get(k).unwrap_or(&Value::Null);
            if va != vb {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                return differing_field(va, vb, &path);
            }
        }
    }
    format!("{at}: {a} vs {b}")
}

/// Groups the constant runs into curves of steady values against A, seeds pooled (see
/// [`check_pools`]).
pub fn curves(runs: &[Finished]) -> Curves {
    let mut groups: BTreeMap<PoolKey, Vec<&Finished>> = BTreeMap::new();
    for r in runs.iter().filter(|r| r.summary.protocol == "constant") {
        let key = pool_key(r);
        groups.entry(key).or_default().push(r);
    }
    let mut out: Curves = BTreeMap::new();
    for ((shape, sides, disp, _), rs) in groups {
        let get =
            |name: &str| combine(&rs.iter().map(|r| col(&r.summary, name)).collect::<Vec<_>>());
        let mut n_s = BTreeMap::new();
        let mut n_s_var = BTreeMap::new();
        let m = rs.len() as f64;
        for r in &rs {
            for (&k, &v) in &r.summary.n_s {
                *n_s.entry(k).or_insert(0.0) += v / m;
            }
            for (&k, &e) in &r.summary.n_s_err {
                *n_s_var.entry(k).or_insert(0.0) += e * e / (m * m);
            }
        }
        let n_s_err: BTreeMap<usize, f64> = n_s_var
            .into_iter()
            .map(|(k, v): (usize, f64)| (k, v.sqrt()))
            .collect();
        let phi_cols: Vec<_> = rs
            .iter()
            .filter_map(|r| r.summary.columns.get("phi"))
            .collect();
        out.entry((shape, sides, disp)).or_default().push(Point {
            a: rs[0].summary.amplitude.unwrap_or(f64::NAN),
            phi: get("phi"),
            z: get("z"),
            arches: get("arches"),
            arch_fraction: get("arch_fraction"),
            mean_arch_size: get("mean_arch_size"),
            max_arch_size: get("max_arch_size"),
            phi_inner: get("phi_inner"),
            seeds_disagree: {
                let v: Vec<Val> = rs.iter().map(|r| col(&r.summary, "phi")).collect();
                let own = v.iter().map(|x| x.e * x.e).sum::<f64>().sqrt() / v.len() as f64;
                let (_, between) =
                    crate::stats::mean_over_seeds(&v.iter().map(|x| x.v).collect::<Vec<_>>());
                v.len() >= 2 && between > 3.0 * own
            },
            n_s,
            n_s_err,
            steady: phi_cols.iter().all(|c| c.steady),
            steady_from: phi_cols
                .iter()
                .filter_map(|c| c.steady_from)
                .max()
                .unwrap_or(0),
            phi_std: phi_cols.iter().map(|c| c.std).fold(0.0, f64::max),
            frozen_runs: phi_cols.iter().filter(|c| c.frozen).count(),
            configurations: phi_cols
                .iter()
                .filter(|c| c.frozen)
                .map(|c| c.distinct)
                .min()
                .unwrap_or(0),
            dirs: rs.iter().map(|r| r.dir.clone()).collect(),
        });
    }
    for v in out.values_mut() {
        v.sort_by(|a, b| a.a.total_cmp(&b.a));
    }
    out
}

fn marker_of(sides: Option<u32>) -> Marker {
    sides.map_or(Marker::Circle, Marker::Polygon)
}

fn plural(shape: &str) -> String {
    if let Some(n) = shape.strip_prefix("polygon:") {
        format!("{n}-gons")
    } else {
        format!("{shape}s")
    }
}

fn base_plot(x: &str, y: &str) -> PlotSpec {
    PlotSpec {
        title: String::new(),
        x_label: x.into(),
        y_label: y.into(),
        log_y: false,
        series: Vec::new(),
        size: (480, 360),
        annotations: Vec::new(),
        x_infinity: None,
    }
}

fn series_of(
    label: String,
    pts: Vec<(f64, f64, f64)>,
    sides: Option<u32>,
    filled: bool,
    line: Line,
    k: usize,
) -> SeriesSpec {
    SeriesSpec {
        label,
        points: pts,
        marker: marker_of(sides),
        filled,
        line,
        color: PALETTE[k % PALETTE.len()],
    }
}

fn closest(points: &[Point], a: f64) -> Option<&Point> {
    points
        .iter()
        .min_by(|p, q| (p.a - a).abs().total_cmp(&(q.a - a).abs()))
}

/// What one figure wrote.
pub struct Written {
    /// File name of the SVG.
    pub svg: String,
    /// File name of its CSV.
    pub csv: String,
    /// One-line description.
    pub what: String,
}

struct Out<'a> {
    dir: &'a Path,
    written: Vec<Written>,
}

impl Out<'_> {
    fn put(&mut self, stem: &str, what: &str, svg_text: &str, csv: &str) -> Result<()> {
        write_atomic(
            &self.dir.join(format!("{stem}.svg")),
            print_size(svg_text).as_bytes(),
        )?;
        write_atomic(&self.dir.join(format!("{stem}.csv")), csv.as_bytes())?;
        self.written.push(Written {
            svg: format!("{stem}.svg"),
            csv: format!("{stem}.csv"),
            what: what.into(),
        });
        Ok(())
    }
}

fn dispersion_label(d: i64) -> String {
    format!("{}", d as f64 / 1000.0)
}

/// Renders every figure the runs allow into `out`; returns what was written.
pub fn render(runs: &[Finished], out: &Path) -> Result<Vec<Written>> {
    check_pools(runs)?;
    ensure_dir(out)?;
    // A rendering killed in the middle of a write leaves a temporary file.
    crate::snapshot::remove_stale_temps(out);
    let cv = curves(runs);
    let mut o = Out {
        dir: out,
        written: Vec::new(),
    };
    let main_disp = |d: i64| d == 50;
    let pent = cv
        .iter()
        .find(|(k, _)| k.1 == Some(5) && main_disp(k.2))
        .map(|(_, v)| v.clone())
        .unwrap_or_default();

    // Fig. 1: phi against tap number for several A (pentagons).
    if !pent.is_empty() {
        let mut p = base_plot("tap", "φ");
        let mut csv = String::from("amplitude,tap,phi\n");
        for (k, pt) in pent.iter().enumerate() {
            let series = Series::read(&pt.dirs[0].join("series.csv"))?;
            let ci = series.columns.iter().position(|c| c == "phi").unwrap_or(2);
            let pts: Vec<(f64, f64, f64)> =
                series.rows.iter().map(|r| (r[0], r[ci], 0.0)).collect();
            for &(t, v, _) in &pts {
                let _ = writeln!(csv, "{},{},{}", pt.a, t, v);
            }
            let mut s = series_of(format!("A = {}", pt.a), pts, None, true, Line::Solid, k);
            s.marker = Marker::None;
            p.series.push(s);
        }
        o.put(
            "fig1_phi_vs_taps",
            "φ against tap number for several A (pentagons)",
            &svg(&p),
            &csv,
        )?;
    }

    // Fig. 2: part of the bed after the last tap at A = 1.2 and 1.7, arches as segments.
    if let (Some(lo), Some(hi)) = (closest(&pent, 1.2), closest(&pent, 1.7)) {
        let mut parts = Vec::new();
        let mut bars = String::new();
        let mut csv = String::from("panel,amplitude,id,x,y,angle,radius,fixed,arch\n");
        for (k, pt) in [lo, hi].iter().enumerate() {
            let snap = Snapshot::read(&pt.dirs[0].join("final.json"))?;
            let w = snap.die.width.min(20.0);
            let y0 = snap.observables.base_top;
            let crop = (0.0, y0, w, y0 + 0.7 * w);
            let opt = RenderOptions {
                crop: Some(crop),
                arches: crate::render::arch_drawings(&snap),
                scale: Some(24.0),
            };
            parts.push((k as f64 * 330.0, 24.0, 320.0, 224.0, bed_svg(&snap, &opt)));
            // One mean diameter at the drawing's scale (the nested drawing keeps its aspect).
            let px = (320.0 / (crop.2 - crop.0)).min(224.0 / (crop.3 - crop.1));
            bars.push_str(&scale_bar(k as f64 * 330.0 + 8.0, 266.0, px, "1 diameter"));
            let mut arch_of = vec![-1i64; snap.grains.len()];
            for (a, ids) in snap.arches.iter().enumerate() {
                for &g in ids {
                    arch_of[g] = a as i64;
                }
            }
            for g in snap
                .grains
                .iter()
                .filter(|g| g.x <= w && g.y >= y0 && g.y <= y0 + 0.7 * w)
            {
                let _ = writeln!(
                    csv,
                    "{},{},{},{},{},{},{},{},{}",
                    ["a", "b"][k],
                    pt.a,
                    g.id,
                    g.x,
                    g.y,
                    g.angle,
                    g.radius,
                    g.fixed,
                    arch_of[g.id]
                );
            }
        }
        let labels = vec![
            (4.0, 18.0, format!("(a) A = {}", lo.a)),
            (334.0, 18.0, format!("(b) A = {}", hi.a)),
        ];
        o.put(
            "fig2_snapshots",
            "part of the pentagon bed after the last tap at A = 1.2 and 1.7, arches as segments",
            &with_extra(&compose((660, 280), &parts, &labels), &bars),
            &csv,
        )?;
    }

    // Fig. 3: steady phi against A, disks and pentagons, with the sequential limit.
    let mut fig3 = base_plot("A", "φ");
    let mut csv3 = String::from("shape,amplitude,phi,phi_err,frozen_runs\n");
    for (k, ((shape, sides, _), pts)) in cv.iter().filter(|(key, _)| main_disp(key.2)).enumerate() {
        for p in pts {
            let _ = writeln!(
                csv3,
                "{shape},{},{},{},{}",
                p.a, p.phi.v, p.phi.e, p.frozen_runs
            );
        }
        fig3.series.push(series_of(
            format!("{}{}", plural(shape), frozen_label(pts)),
            pts.iter().map(|p| (p.a, p.phi.v, p.phi.e)).collect(),
            *sides,
            true,
            Line::Solid,
            k,
        ));
    }
    let seq: Vec<&Finished> = runs
        .iter()
        .filter(|r| r.summary.protocol == "seqlimit")
        .collect();
    let mut seq_vals: BTreeMap<String, (Option<u32>, Vec<Val>)> = BTreeMap::new();
    for r in &seq {
        seq_vals
            .entry(r.summary.shape.clone())
            .or_insert((r.summary.sides, Vec::new()))
            .1
            .push(col(&r.summary, "phi"));
    }
    let (amin, amax) = cv
        .values()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.a), b.max(p.a))
        });
    for (shape, (sides, vals)) in &seq_vals {
        let v = combine(vals);
        let _ = writeln!(csv3, "{shape} (sequential limit),inf,{},{}", v.v, v.e);
        if amin.is_finite() {
            let mut s = series_of(
                format!("{} sequential limit", plural(shape)),
                vec![(amin, v.v, 0.0), (amax, v.v, 0.0)],
                *sides,
                false,
                Line::Dashed,
                1,
            );
            s.marker = Marker::None;
            fig3.series.push(s);
        }
    }
    if !fig3.series.is_empty() {
        o.put(
            "fig3_phi_vs_A",
            "steady φ against A for disks and pentagons; dashed: the sequential limit",
            &svg(&fig3),
            &csv3,
        )?;
    }

    // Fig. 4: n(s) at A = 1.2 (filled) and 3.0 (open), log scale.
    let mut fig4 = base_plot("s", "n(s)");
    fig4.log_y = true;
    let mut csv4 = String::from("shape,amplitude,s,n_s,n_s_err\n");
    for (k, ((shape, sides, _), pts)) in cv.iter().filter(|(key, _)| main_disp(key.2)).enumerate() {
        for (a, filled) in [(1.2, true), (3.0, false)] {
            if let Some(p) = closest(pts, a) {
                for (&s, &n) in &p.n_s {
                    let e = p.n_s_err.get(&s).map_or(String::new(), |e| e.to_string());
                    let _ = writeln!(csv4, "{shape},{},{s},{n},{e}", p.a);
                }
                let pts4 = p
                    .n_s
                    .iter()
                    .map(|(&s, &n)| (s as f64, n, p.n_s_err.get(&s).copied().unwrap_or(0.0)))
                    .collect();
                fig4.series.push(series_of(
                    format!("{}, A = {}", plural(shape), p.a),
                    pts4,
                    *sides,
                    filled,
                    Line::None,
                    k,
                ));
            }
        }
    }
    if !fig4.series.is_empty() {
        o.put(
            "fig4_arch_size_distribution",
            "n(s) for disks and pentagons at A = 1.2 (filled) and 3.0 (open)",
            &svg(&fig4),
            &csv4,
        )?;
    }

    // Fig. 5: a quench, with snapshots before and after as insets.
    if let Some(q) = runs.iter().find(|r| r.summary.protocol == "quench") {
        let series = Series::read(&q.dir.join("series.csv"))?;
        let ci = |n: &str| series.columns.iter().position(|c| c == n).unwrap_or(0);
        let (cp, ca, cam) = (ci("phi"), ci("arches"), ci("amplitude"));
        let mut csv = String::from("tap,amplitude,phi,arches\n");
        for r in &series.rows {
            let _ = writeln!(csv, "{},{},{},{}", r[0], r[cam], r[cp], r[ca]);
        }
        let mut p = base_plot("tap", "φ");
        let t1 = q.spec.schedule[0].taps as f64;
        let before: Vec<_> = series
            .rows
            .iter()
            .filter(|r| r[0] <= t1)
            .map(|r| (r[0], r[cp], 0.0))
            .collect();
        let after: Vec<_> = series
            .rows
            .iter()
            .filter(|r| r[0] >= t1)
            .map(|r| (r[0], r[cp], 0.0))
            .collect();
        let a1 = q.spec.schedule[0].amplitude.unwrap_or(0.0);
        let a2 = q.spec.schedule[1].amplitude.unwrap_or(0.0);
        let (lo, hi) = series
            .rows
            .iter()
            .map(|r| r[cp])
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let mut s1 = series_of(format!("A = {a1}"), before, None, true, Line::Solid, 0);
        s1.marker = Marker::None;
        let mut s2 = series_of(format!("A = {a2}"), after, None, true, Line::Solid, 1);
        s2.marker = Marker::None;
        // The quench: a dashed vertical line at its tap.
        let mut mark = series_of(
            format!("quench at tap {t1}"),
            vec![(t1, lo, 0.0), (t1, hi, 0.0)],
            None,
            true,
            Line::Dashed,
            6,
        );
        mark.marker = Marker::None;
        p.series = vec![s1, s2, mark];
        p.size = (480, 400);
        let main = svg(&p);
        // The beds before and after, below the trace (never over it), each with a scale bar.
        let mut parts = vec![(0.0, 0.0, 480.0, 400.0, main)];
        let mut labels = Vec::new();
        let mut bars = String::new();
        for (k, t) in q.spec.snapshot_at.iter().enumerate() {
            let path = q.dir.join("snapshots").join(format!("tap-{t:06}.json"));
            if let Ok(snap) = Snapshot::read(&path) {
                let w = snap.die.width.min(12.0);
                let y0 = snap.observables.base_top + 2.0;
                let crop = (0.0, y0, w, y0 + 0.6 * w);
                let opt = RenderOptions {
                    crop: Some(crop),
                    arches: crate::render::arch_drawings(&snap),
                    scale: Some(12.0),
                };
                let (x, y, pw, ph) = (8.0 + k as f64 * 240.0, 430.0, 224.0, 134.0);
                parts.push((x, y, pw, ph, bed_svg(&snap, &opt)));
                let a = if (*t as f64) <= t1 { a1 } else { a2 };
                labels.push((x, 422.0, format!("tap {t} (A = {a})")));
                let px = (pw / (crop.2 - crop.0)).min(ph / (crop.3 - crop.1));
                bars.push_str(&scale_bar(x, y + ph + 14.0, px, "1 diameter"));
            }
        }
        let doc = with_extra(&compose((480, 590), &parts, &labels), &bars);
        o.put("fig5_quench", "φ through a quench from A = 1.5 to 1.1 (dashed: the quench); below: the bed before and after, arches as segments", &doc, &csv)?;
    }

    // Fig. 6: disks with two dispersions.
    let mut fig6 = base_plot("A", "φ");
    let mut csv6 = String::from("dispersion,amplitude,phi,phi_err,frozen_runs\n");
    for (k, ((_, sides, disp), pts)) in cv.iter().filter(|(key, _)| key.1.is_none()).enumerate() {
        for p in pts {
            let _ = writeln!(
                csv6,
                "{},{},{},{},{}",
                dispersion_label(*disp),
                p.a,
                p.phi.v,
                p.phi.e,
                p.frozen_runs
            );
        }
        fig6.series.push(series_of(
            format!(
                "disks, dispersion {}{}",
                dispersion_label(*disp),
                frozen_label(pts)
            ),
            pts.iter().map(|p| (p.a, p.phi.v, p.phi.e)).collect(),
            *sides,
            k == 0,
            Line::Solid,
            k,
        ));
    }
    if fig6.series.len() >= 2 {
        o.put(
            "fig6_dispersion",
            "steady φ against A for disks with dispersion 0.05 and 0.5",
            &svg(&fig6),
            &csv6,
        )?;
    }

    // Fig. 7: annealing branches over the constant-A curve.
    let mut fig7 = base_plot("A", "φ");
    let mut csv7 = String::from("shape,branch,amplitude,phi,phi_err\n");
    let mut kk = 0;
    for r in runs.iter().filter(|r| r.summary.protocol == "anneal") {
        let segs = &r.summary.segments;
        let top = segs
            .iter()
            .filter_map(|s| s.amplitude)
            .fold(f64::NEG_INFINITY, f64::max);
        let peak = segs
            .iter()
            .position(|s| s.amplitude == Some(top))
            .unwrap_or(0);
        for (branch, range, filled) in
            [("up", 0..peak + 1, true), ("down", peak..segs.len(), false)]
        {
            let pts: Vec<(f64, f64, f64)> = segs[range]
                .iter()
                .filter_map(|s| {
                    s.columns
                        .get("phi")
                        .map(|c| (s.amplitude.unwrap_or(f64::NAN), c.mean, c.se))
                })
                .collect();
            for &(a, v, e) in &pts {
                let _ = writeln!(csv7, "{},{branch},{a},{v},{e}", r.summary.shape);
            }
            fig7.series.push(series_of(
                format!("{} anneal, {branch}", plural(&r.summary.shape)),
                pts,
                r.summary.sides,
                filled,
                Line::Dashed,
                kk,
            ));
        }
        if let Some((_, pts)) = cv
            .iter()
            .find(|(k, _)| k.1 == r.summary.sides && main_disp(k.2))
        {
            for p in pts {
                let _ = writeln!(
                    csv7,
                    "{},constant,{},{},{}",
                    r.summary.shape, p.a, p.phi.v, p.phi.e
                );
            }
            fig7.series.push(series_of(
                format!("{} constant A", plural(&r.summary.shape)),
                pts.iter().map(|p| (p.a, p.phi.v, p.phi.e)).collect(),
                r.summary.sides,
                true,
                Line::Solid,
                kk + 1,
            ));
        }
        kk += 2;
    }
    if !fig7.series.is_empty() {
        o.put(
            "fig7_anneal",
            "annealing up and down over the constant-A curve",
            &svg(&fig7),
            &csv7,
        )?;
    }

    // Fig. 8: <z> and the number of arches against A.
    let mut pz = base_plot("A", "⟨z⟩");
    let mut pa = base_plot("A", "arches per configuration");
    let mut csv8 = String::from("shape,amplitude,z,z_err,arches,arches_err\n");
    for (k, ((shape, sides, _), pts)) in cv.iter().filter(|(key, _)| main_disp(key.2)).enumerate() {
        for p in pts {
            let _ = writeln!(
                csv8,
                "{shape},{},{},{},{},{}",
                p.a, p.z.v, p.z.e, p.arches.v, p.arches.e
            );
        }
        pz.series.push(series_of(
            plural(shape),
            pts.iter().map(|p| (p.a, p.z.v, p.z.e)).collect(),
            *sides,
            true,
            Line::Solid,
            k,
        ));
        pa.series.push(series_of(
            plural(shape),
            pts.iter().map(|p| (p.a, p.arches.v, p.arches.e)).collect(),
            *sides,
            true,
            Line::Solid,
            k,
        ));
    }
    if !pz.series.is_empty() {
        let parts = vec![
            (0.0, 0.0, 480.0, 360.0, svg(&pz)),
            (480.0, 0.0, 480.0, 360.0, svg(&pa)),
        ];
        o.put(
            "fig8_z_and_arches_vs_A",
            "⟨z⟩ (left) and the number of arches (right) against A",
            &compose((960, 360), &parts, &[]),
            &csv8,
        )?;
    }
    if o.written.is_empty() {
        return Err(Error::param(
            "--from",
            format!("a directory of {} finished runs", runs.len()),
            "a directory holding finished runs a figure can be drawn from (constant-amplitude sweeps, protocols)",
        ));
    }
    Ok(o.written)
}

fn fmt(v: Val) -> String {
    if v.v.is_nan() {
        return "n/a".into();
    }
    let digits = if v.e > 0.0 {
        (-(v.e.log10().floor()) as i32 + 1).clamp(1, 6) as usize
    } else {
        4
    };
    format!("{:.*} ± {:.*}", digits, v.v, digits, v.e)
}

/// Counts the steps of a curve that go against `rising` by more than 2 combined errors, and
/// those that go with it by more than 2 errors.
fn trend(pts: &[(f64, Val)], rising: bool) -> (usize, usize) {
    let (mut against, mut with) = (0, 0);
    for w in pts.windows(2) {
        let d = w[1].1.v - w[0].1.v;
        let e = 2.0 * (w[0].1.e.powi(2) + w[1].1.e.powi(2)).sqrt();
        let d = if rising { d } else { -d };
        if d < -e {
            against += 1;
        } else if d > e {
            with += 1;
        }
    }
    (against, with)
}

/// A legend's note on a curve's frozen points: ` (frozen at k of n A)`, or nothing.
fn frozen_label(pts: &[Point]) -> String {
    let k = pts.iter().filter(|p| p.frozen_runs > 0).count();
    if k == 0 {
        String::new()
    } else {
        format!(" (frozen at {k} of {} A)", pts.len())
    }
}

/// The sign of the change of `f` from a curve's first point to its last when it exceeds two
/// combined standard errors, else 0.
fn significant_change(pts: &[Point], f: fn(&Point) -> Val) -> i32 {
    match (pts.first(), pts.last()) {
        (Some(a), Some(b)) if pts.len() >= 2 => {
            let (x, y) = (f(a), f(b));
            let d = y.v - x.v;
            if d.abs() > 2.0 * (x.e * x.e + y.e * y.e).sqrt() {
                d.signum() as i32
            } else {
                0
            }
        }
        _ => 0,
    }
}

fn verdict(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "reproduced",
        Some(false) => "**not reproduced**",
        None => "not measured",
    }
}

/// The table of the paper's ten findings with what our data shows (markdown rows).
pub fn findings(runs: &[Finished]) -> Vec<(String, String, &'static str)> {
    let cv = curves(runs);
    let find = |sides: Option<u32>, disp: i64| {
        cv.iter()
            .find(|(k, _)| k.1 == sides && k.2 == disp)
            .map(|(_, v)| v.clone())
            .unwrap_or_default()
    };
    let pent = find(Some(5), 50);
    let disks = find(None, 50);
    let disks5 = find(None, 500);
    let mut rows = Vec::new();
    // A frozen point's error is no statistical error: it is shown as frozen instead.
    let curve = |pts: &[Point], f: fn(&Point) -> Val| -> String {
        pts.iter()
            .map(|p| {
                let v = f(p);
                if p.frozen_runs > 0 && p.frozen_runs == p.dirs.len() {
                    format!("{}: {:.4} (frozen)", p.a, v.v)
                } else {
                    format!("{}: {}", p.a, fmt(v))
                }
            })
            .collect::<Vec<_>>()
            .join("; ")
    };

    // 1.
    let ok1 = (!pent.is_empty()).then(|| pent.iter().all(|p| p.steady));
    let steady_from: Vec<String> = pent
        .iter()
        .map(|p| format!("A {}: from tap {}", p.a, p.steady_from + 1))
        .collect();
    rows.push((
        "1. Pentagons reach a plateau of φ after a moderate number of taps at every A".into(),
        format!(
            "steady windows at every A: {}; MSER-5 steady from: {}",
            ok1.map_or("n/a", |b| if b { "yes" } else { "no" }),
            steady_from.join(", ")
        ),
        verdict(ok1),
    ));
    // 2.
    let seq: Vec<Val> = runs
        .iter()
        .filter(|r| r.summary.protocol == "seqlimit" && r.summary.sides == Some(5))
        .map(|r| col(&r.summary, "phi"))
        .collect();
    let seqv = (!seq.is_empty()).then(|| combine(&seq));
    let (against, _) = trend(&pent.iter().map(|p| (p.a, p.phi)).collect::<Vec<_>>(), true);
    // Monotonic rise: no step against it, and a rise from the first A to the last beyond
    // two combined errors (a flat curve does not rise).
    let rises = significant_change(&pent, |p| p.phi) > 0;
    let ok2 = (pent.len() >= 3).then(|| {
        against == 0
            && rises
            && seqv.is_none_or(|s| {
                pent.last()
                    .is_some_and(|p| p.phi.v <= s.v + 2.0 * (s.e + p.phi.e))
            })
    });
    rows.push((
        "2. Steady φ of pentagons rises monotonically with A and approaches the sequential limit"
            .into(),
        format!(
            "φ(A) {}; steps against the rise by > 2σ: {against}; rise from the first A to the last beyond 2σ: {}; sequential limit {}",
            curve(&pent, |p| p.phi),
            if rises { "yes" } else { "no" },
            seqv.map_or("n/a".into(), fmt)
        ),
        verdict(ok2),
    ));
    // 3.
    let ok3 = (disks.len() >= 3).then(|| {
        let (k, m) = disks
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.phi.v.total_cmp(&b.1.phi.v))
            .unwrap();
        let (f, l) = (&disks[0], &disks[disks.len() - 1]);
        k > 0
            && k < disks.len() - 1
            && f.phi.v - m.phi.v > 2.0 * (f.phi.e + m.phi.e)
            && l.phi.v - m.phi.v > 2.0 * (l.phi.e + m.phi.e)
    });
    let dmin = disks
        .iter()
        .min_by(|a, b| a.phi.v.total_cmp(&b.phi.v))
        .map_or("n/a".into(), |p| format!("A = {}", p.a));
    rows.push((
        "3. Disks: φ is not monotonic in A, with a minimum at intermediate A".into(),
        format!("φ(A) {}; minimum at {dmin}", curve(&disks, |p| p.phi)),
        verdict(ok3),
    ));
    // 4.
    let pairs: Vec<(f64, Val, Val)> = pent
        .iter()
        .filter_map(|p| {
            disks
                .iter()
                .find(|d| (d.a - p.a).abs() < 1e-9)
                .map(|d| (p.a, d.phi, p.phi))
        })
        .collect();
    let ok4 = (!pairs.is_empty()).then(|| pairs.iter().all(|(_, d, p)| d.v > p.v));
    let diffs: Vec<String> = pairs
        .iter()
        .map(|(a, d, p)| format!("{a}: {:+.4}", d.v - p.v))
        .collect();
    rows.push((
        "4. Disks pack denser than pentagons at every A".into(),
        format!("φ(disks) − φ(pentagons) at A {}", diffs.join("; ")),
        verdict(ok4),
    ));
    // 5.
    let mean_over =
        |pts: &[Point], f: fn(&Point) -> Val| combine(&pts.iter().map(f).collect::<Vec<_>>());
    let apts: Vec<(f64, Val, Val, Val, Val)> = pent
        .iter()
        .filter_map(|p| {
            disks
                .iter()
                .find(|d| (d.a - p.a).abs() < 1e-9)
                .map(|d| (p.a, d.arches, p.arches, d.z, p.z))
        })
        .collect();
    // The ratio of the sums over the amplitudes both shapes ran (what the text says), not a
    // mean of per-amplitude ratios, which one amplitude without disk arches would break.
    let disk_sum = apts.iter().map(|x| x.1.v).sum::<f64>();
    let ratio = if apts.is_empty() || disk_sum <= 0.0 {
        f64::NAN
    } else {
        apts.iter().map(|x| x.2.v).sum::<f64>() / disk_sum
    };
    let ok5 = (!apts.is_empty()).then(|| ratio < 1.0 && apts.iter().all(|x| x.4.v < x.3.v));
    rows.push(("5. Pentagons form about 40% fewer arches than disks, yet have a lower ⟨z⟩".into(), format!("arches of pentagons over arches of disks, summed over A: {} (paper: about 0.6); ⟨z⟩ disks {} vs pentagons {} (mean over A)", if ratio.is_finite() { format!("{ratio:.2}") } else { "undefined, the disks formed no arch at any of these A".into() }, fmt(mean_over(&disks, |p| p.z)), fmt(mean_over(&pent, |p| p.z))), verdict(ok5)));
    // 6.
    let biggest = |pts: &[Point], a: f64| {
        closest(pts, a).map(|p| {
            (
                p.a,
                p.n_s.keys().next_back().copied().unwrap_or(0),
                p.max_arch_size,
            )
        })
    };
    let (bp, bd) = (biggest(&pent, 1.2), biggest(&disks, 1.2));
    let ok6 = match (bp, bd) {
        (Some(p), Some(d)) => Some(p.1 > d.1 && d.1 < 10),
        _ => None,
    };
    rows.push(("6. Pentagon arches reach ~20 grains at A = 1.2; disk arches stay under 10".into(), format!("largest arch seen at A ≈ 1.2: pentagons {}, disks {} (mean largest per configuration: {} / {})", bp.map_or("n/a".into(), |x| x.1.to_string()), bd.map_or("n/a".into(), |x| x.1.to_string()), bp.map_or("n/a".into(), |x| fmt(x.2)), bd.map_or("n/a".into(), |x| fmt(x.2))), verdict(ok6)));
    // 7.
    let (pa_against, _) = trend(
        &pent.iter().map(|p| (p.a, p.arches)).collect::<Vec<_>>(),
        false,
    );
    let dpeak = disks
        .iter()
        .max_by(|a, b| a.arches.v.total_cmp(&b.arches.v))
        .map(|p| p.a);
    let dmin_a = disks
        .iter()
        .min_by(|a, b| a.phi.v.total_cmp(&b.phi.v))
        .map(|p| p.a);
    let falls = significant_change(&pent, |p| p.arches) < 0;
    let ok7 =
        (pent.len() >= 3 && disks.len() >= 3).then(|| pa_against == 0 && falls && dpeak == dmin_a);
    rows.push(("7. The number of pentagon arches falls monotonically with A; for disks it peaks where φ is least".into(), format!("pentagon arches {}; steps against the fall by > 2σ: {pa_against}; disk arches peak at A = {} and φ is least at A = {}", curve(&pent, |p| p.arches), dpeak.map_or("n/a".into(), |a| a.to_string()), dmin_a.map_or("n/a".into(), |a| a.to_string())), verdict(ok7)));
    // 8.
    let mut devs = Vec::new();
    for r in runs.iter().filter(|r| r.summary.protocol == "anneal") {
        let cpts = if r.summary.sides == Some(5) {
            &pent
        } else {
            &disks
        };
        for s in &r.summary.segments {
            if let (Some(a), Some(c)) = (s.amplitude, s.columns.get("phi"))
                && let Some(p) = cpts.iter().find(|p| (p.a - a).abs() < 1e-9)
            {
                devs.push((
                    a,
                    (c.mean - p.phi.v) / (c.se.powi(2) + p.phi.e.powi(2)).sqrt().max(1e-12),
                ));
            }
        }
    }
    let ok8 = (!devs.is_empty())
        .then(|| devs.iter().filter(|d| d.1.abs() > 3.0).count() * 10 <= devs.len());
    let dv: Vec<String> = devs.iter().map(|(a, z)| format!("{a}: {z:+.1}σ")).collect();
    rows.push((
        "8. Annealing up and down retraces the constant-A curve: no hysteresis".into(),
        format!(
            "anneal − constant, in combined standard errors, at A {}",
            dv.join("; ")
        ),
        verdict(ok8),
    ));
    // 9.
    let q = runs.iter().find(|r| r.summary.protocol == "quench");
    let ok9 = q.and_then(|q| {
        let s = &q.summary.segments;
        (s.len() == 2).then(|| {
            let (p1, p2) = (s[0].columns.get("phi")?.mean, s[1].columns.get("phi")?.mean);
            let (a1, a2) = (
                s[0].columns.get("arches")?.mean,
                s[1].columns.get("arches")?.mean,
            );
            Some((p2 < p1 && a2 > a1, p1, p2, a1, a2))
        })?
    });
    rows.push((
        "9. A sudden drop from A = 1.5 to 1.1 makes φ fall quickly while arches grow".into(),
        ok9.map_or("n/a".into(), |(_, p1, p2, a1, a2)| {
            format!("φ {p1:.4} → {p2:.4}; arches {a1:.1} → {a2:.1}")
        }),
        verdict(ok9.map(|x| x.0)),
    ));
    // 10.
    let depth = |pts: &[Point]| -> Option<f64> {
        let m = pts.iter().map(|p| p.phi.v).fold(f64::INFINITY, f64::min);
        (pts.len() >= 3).then(|| pts[0].phi.v.min(pts[pts.len() - 1].phi.v) - m)
    };
    let (d05, d50) = (depth(&disks), depth(&disks5));
    let ok10 = match (d05, d50, disks5.len() >= 3) {
        (Some(a), Some(b), true) => {
            let (k, _) = disks5
                .iter()
                .enumerate()
                .min_by(|x, y| x.1.phi.v.total_cmp(&y.1.phi.v))
                .unwrap();
            Some(k > 0 && k < disks5.len() - 1 && b < a)
        }
        _ => None,
    };
    rows.push(("10. Disks with 50% dispersion are still non-monotonic, less markedly".into(), format!("depth of the φ minimum below the lower end: dispersion 0.05 {}, 0.5 {}; φ(A) at 0.5: {}", d05.map_or("n/a".into(), |d| format!("{d:.4}")), d50.map_or("n/a".into(), |d| format!("{d:.4}")), curve(&disks5, |p| p.phi)), verdict(ok10)));
    // What the data shows where a finding is not reproduced: the measured defects of the
    // curves it rests on, and, for the φ trends, the same test in the inner window.
    let inner2 = (pent.len() >= 3).then(|| {
        trend(
            &pent.iter().map(|p| (p.a, p.phi_inner)).collect::<Vec<_>>(),
            true,
        )
        .0
    });
    let uses: [&[(&str, &[Point])]; 10] = [
        &[("pentagons", &pent)],
        &[("pentagons", &pent)],
        &[("disks", &disks)],
        &[("disks", &disks), ("pentagons", &pent)],
        &[("disks", &disks), ("pentagons", &pent)],
        &[("disks", &disks), ("pentagons", &pent)],
        &[("disks", &disks), ("pentagons", &pent)],
        &[("pentagons", &pent)],
        &[],
        &[("disks", &disks), ("disks of dispersion 0.5", &disks5)],
    ];
    for (k, row) in rows.iter_mut().enumerate() {
        if row.2 != verdict(Some(false)) {
            continue;
        }
        let mut why = diagnose(uses[k]);
        if k == 1
            && let Some(against) = inner2
        {
            why.push(format!(
                "in the window kept {} from the walls (φ_inner) φ(A) is {}, steps against the rise by > 2σ: {against}, rise from the first A to the last beyond 2σ: {}",
                runs.first().map_or(crate::observables::WALL_MARGIN, |r| r.spec.window_margin),
                curve(&pent, |p| p.phi_inner),
                if significant_change(&pent, |p| p.phi_inner) > 0 { "yes" } else { "no" }
            ));
        }
        if !why.is_empty() {
            row.1 = format!("{}. **Measured:** {}", row.1, why.join("; "));
        }
    }
    rows
}

/// The measured defects of the curves a finding rests on: frozen points (no ensemble),
/// windows that are not steady, seeds that disagree beyond their errors.
fn diagnose(curves: &[(&str, &[Point])]) -> Vec<String> {
    let list = |pts: &[Point], f: fn(&Point) -> bool| -> Vec<String> {
        pts.iter()
            .filter(|p| f(p))
            .map(|p| p.a.to_string())
            .collect()
    };
    let mut out = Vec::new();
    for (name, pts) in curves {
        let frozen = list(pts, |p| p.frozen_runs > 0);
        if !frozen.is_empty() {
            out.push(format!(
                "{name} frozen at A = {} (a fixed point of the tap: no steady-state ensemble)",
                frozen.join(", ")
            ));
        }
        let drifting = list(pts, |p| !p.steady && p.frozen_runs == 0);
        if !drifting.is_empty() {
            out.push(format!(
                "{name}' averaged window not steady at A = {} (still drifting: longer runs needed)",
                drifting.join(", ")
            ));
        }
        let apart = list(pts, |p| p.seeds_disagree && p.frozen_runs == 0);
        if !apart.is_empty() {
            out.push(format!(
                "{name}' seeds disagree beyond their errors at A = {} (each bed keeps its history)",
                apart.join(", ")
            ));
        }
    }
    out
}

/// Writes `README.md` in `out`: every figure, the command that made it, and the findings.
pub fn write_readme(
    out: &Path,
    written: &[Written],
    runs: &[Finished],
    command: &str,
) -> Result<()> {
    let mut s = String::from("# Figures\n\n");
    let _ = writeln!(
        s,
        "Made by `{command}` from {} finished runs. Every figure is an SVG with its data as CSV beside it.\n",
        runs.len()
    );
    if let Some(r) = runs.first() {
        let d = &r.spec.deposit;
        let _ = writeln!(
            s,
            "Beds: {} grains, width {}, dispersion {} (unless stated), delta {}, last {} taps of each run averaged; errors are standard errors from the integrated autocorrelation time (with several seeds, at least the seed-to-seed standard error).\n",
            d.grains, d.width, d.dispersion, r.spec.delta, r.spec.last
        );
        let mut models: Vec<String> = runs.iter().map(|r| r.spec.model.label()).collect();
        models.sort();
        models.dedup();
        let _ = writeln!(
            s,
            "Tap model (PMDM order + horizontal noise, see the README's model section): {}.\n",
            models
                .iter()
                .map(|m| format!("`{m}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    s.push_str("| figure | data | what it shows |\n| --- | --- | --- |\n");
    for w in written {
        let _ = writeln!(
            s,
            "| [{}]({}) | [{}]({}) | {} |",
            w.svg, w.svg, w.csv, w.csv, w.what
        );
    }
    s.push_str("\n## The paper's findings and what our data shows\n\nVerdicts are computed from the data by `archtap figures` (trends count only steps larger than two combined standard errors).\n\n| finding | our data | verdict |\n| --- | --- | --- |\n");
    for (f, d, v) in findings(runs) {
        let _ = writeln!(s, "| {f} | {d} | {v} |");
    }
    let frozen: Vec<String> = curves(runs)
        .iter()
        .flat_map(|((shape, _, disp), pts)| {
            pts.iter().filter(|p| p.frozen_runs > 0).map(move |p| {
                format!(
                    "{} (dispersion {}) at A = {}: {} of {} runs frozen, {} distinct configuration{} in the window",
                    plural(shape),
                    dispersion_label(*disp),
                    p.a,
                    p.frozen_runs,
                    p.dirs.len(),
                    p.configurations,
                    if p.configurations == 1 { "" } else { "s" }
                )
            })
        })
        .collect();
    if !frozen.is_empty() {
        let _ = write!(
            s,
            "\n## Frozen configurations\n\nIn these runs φ did not fluctuate over the averaged taps (at most one distinct value, to {same:e}, per {per} taps): the bed returned to the same configuration tap after tap, a fixed point of the tap (or a short cycle). They have no steady-state ensemble, and their error bars are not a statistical uncertainty: with several seeds the error shown is the spread between beds, with one seed it is no error at all. Under the height-order PMDM an expanded bed falls back in lockstep: every free grain falls delta per sweep, so no two grains meet in flight and each lands back on its supporters; only the wall shake can change the structure, and shaken grains often roll back into their own pocket. Random step lengths (`--step-noise`) do not prevent it. Random picks (`--pmdm-order random`) and horizontal noise on every grain (`--x-noise all`) do: see the protocol study in `figures/protocols/`.\n\n{}\n",
            frozen
                .iter()
                .map(|f| format!("- {f}"))
                .collect::<Vec<_>>()
                .join("\n"),
            same = crate::stats::SAME_VALUE,
            per = crate::stats::FROZEN_TAPS_PER_VALUE,
        );
    }
    if has_sides(runs) {
        s.push('\n');
        s.push_str(&sides_account(runs));
    }
    // Point to figure sets kept in subdirectories (for example figures/sides/).
    let mut subs: Vec<String> = std::fs::read_dir(out)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter(|e| e.path().join("README.md").exists())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    subs.sort();
    if !subs.is_empty() {
        s.push_str("\n## More figure sets\n\n");
        for d in subs {
            let _ = writeln!(s, "- [{d}/]({d}/README.md)");
        }
    }
    write_atomic(&out.join("README.md"), s.as_bytes())
}

/// Position of disks on an axis of polygon orders (labelled ∞).
pub const DISK_N: f64 = 30.0;

fn order_of(sides: Option<u32>) -> f64 {
    sides.map_or(DISK_N, f64::from)
}

/// True when the runs hold constant-amplitude curves for at least three polygon orders.
pub fn has_sides(runs: &[Finished]) -> bool {
    let orders: std::collections::BTreeSet<Option<u32>> = curves(runs)
        .keys()
        .filter(|k| k.2 == 50)
        .map(|k| k.1)
        .collect();
    orders.iter().filter(|o| o.is_some()).count() >= 3
}

/// The figures over polygon orders: every observable against n for each A (disks at the
/// right end as n = ∞), and φ against A for each n. Returns what was written.
pub fn render_sides(runs: &[Finished], out: &Path) -> Result<Vec<Written>> {
    check_pools(runs)?;
    ensure_dir(out)?;
    let cv = curves(runs);
    let by_n: Vec<(&CurveKey, &Vec<Point>)> = {
        let mut v: Vec<_> = cv.iter().filter(|(k, _)| k.2 == 50).collect();
        v.sort_by(|a, b| order_of(a.0.1).total_cmp(&order_of(b.0.1)));
        v
    };
    let mut amps: Vec<f64> = by_n
        .iter()
        .flat_map(|(_, pts)| pts.iter().map(|p| p.a))
        .collect();
    amps.sort_by(f64::total_cmp);
    amps.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let mut o = Out {
        dir: out,
        written: Vec::new(),
    };
    let mut csv = String::from(
        "sides,shape,amplitude,phi,phi_err,arches,arches_err,z,z_err,arch_fraction,arch_fraction_err,mean_arch_size,mean_arch_size_err,max_arch_size,max_arch_size_err\n",
    );
    for ((shape, sides, _), pts) in &by_n {
        for p in pts.iter() {
            let _ = writeln!(
                csv,
                "{},{shape},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                sides.map_or(String::new(), |n| n.to_string()),
                p.a,
                p.phi.v,
                p.phi.e,
                p.arches.v,
                p.arches.e,
                p.z.v,
                p.z.e,
                p.arch_fraction.v,
                p.arch_fraction.e,
                p.mean_arch_size.v,
                p.mean_arch_size.e,
                p.max_arch_size.v,
                p.max_arch_size.e
            );
        }
    }
    type Get = fn(&Point) -> Val;
    let panels: [(&str, Get); 6] = [
        ("φ", |p| p.phi),
        ("⟨z⟩", |p| p.z),
        ("arches per configuration", |p| p.arches),
        ("fraction of grains in arches", |p| p.arch_fraction),
        ("mean arch size", |p| p.mean_arch_size),
        ("largest arch size", |p| p.max_arch_size),
    ];
    let mut parts = Vec::new();
    for (k, (label, get)) in panels.iter().enumerate() {
        let mut p = base_plot("n (sides; ∞: disks)", label);
        p.x_infinity = Some(DISK_N);
        p.size = (480, 380);
        for (j, &a) in amps.iter().enumerate() {
            let pts: Vec<(f64, f64, f64)> = by_n
                .iter()
                .filter_map(|((_, sides, _), pts)| {
                    pts.iter()
                        .find(|q| (q.a - a).abs() < 1e-9)
                        .map(|q| (order_of(*sides), get(q).v, get(q).e))
                })
                .collect();
            // Every panel carries its legend, so that all panels have one size.
            p.series.push(series_of(
                format!("A = {a}"),
                pts,
                Some(5),
                true,
                Line::Solid,
                j,
            ));
            p.series.last_mut().expect("just pushed").marker = Marker::Circle;
        }
        // Two columns, so that the page-wide figure keeps its text at 8 pt or more.
        parts.push((
            (k % 2) as f64 * 480.0,
            (k / 2) as f64 * 380.0,
            480.0,
            380.0,
            svg(&p),
        ));
    }
    let rows = panels.len().div_ceil(2) as u32;
    o.put("sides_observables_vs_n", "φ, ⟨z⟩, number of arches, fraction of grains in arches, mean and largest arch size against the number of sides n, one curve per A (disks at the right end, n = ∞)", &compose((960, 380 * rows), &parts, &[]), &csv)?;
    let mut p = base_plot("A", "φ");
    let mut csv2 = String::from("sides,shape,amplitude,phi,phi_err\n");
    for (k, ((shape, sides, _), pts)) in by_n.iter().enumerate() {
        for q in pts.iter() {
            let _ = writeln!(
                csv2,
                "{},{shape},{},{},{}",
                sides.map_or(String::new(), |n| n.to_string()),
                q.a,
                q.phi.v,
                q.phi.e
            );
        }
        let label = sides.map_or("disks".to_string(), |n| format!("n = {n}"));
        // Colour and fill together tell the curves apart: open markers once the palette's
        // colours are used up.
        p.series.push(series_of(
            label,
            pts.iter().map(|q| (q.a, q.phi.v, q.phi.e)).collect(),
            *sides,
            k < PALETTE.len(),
            Line::Solid,
            k,
        ));
    }
    p.size = (480, 480);
    o.put(
        "sides_phi_vs_A",
        "steady φ against A for each number of sides",
        &svg(&p),
        &csv2,
    )?;
    Ok(o.written)
}

/// The short account of what changes with n (markdown), computed from the data.
pub fn sides_account(runs: &[Finished]) -> String {
    let cv = curves(runs);
    let mut by_n: Vec<(Option<u32>, Vec<Point>)> = cv
        .iter()
        .filter(|(k, _)| k.2 == 50)
        .map(|(k, v)| (k.1, v.clone()))
        .collect();
    by_n.sort_by(|a, b| order_of(a.0).total_cmp(&order_of(b.0)));
    let mut s = String::from("## How the number of sides changes packing and arching\n\n");
    let disks = by_n
        .iter()
        .find(|x| x.0.is_none())
        .map(|x| x.1.clone())
        .unwrap_or_default();
    let mut amps: Vec<f64> = by_n.iter().flat_map(|x| x.1.iter().map(|p| p.a)).collect();
    amps.sort_by(f64::total_cmp);
    amps.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    s.push_str("| n | ");
    for a in &amps {
        let _ = write!(s, "φ at A = {a} | arches at A = {a} | ");
    }
    s.push_str("φ(A) monotonic? |\n|");
    for _ in 0..(2 * amps.len() + 2) {
        s.push_str(" --- |");
    }
    s.push('\n');
    for (n, pts) in &by_n {
        let _ = write!(s, "| {} | ", n.map_or("disk".into(), |n| n.to_string()));
        for a in &amps {
            match pts.iter().find(|p| (p.a - a).abs() < 1e-9) {
                Some(p) => {
                    let _ = write!(s, "{} | {} | ", fmt(p.phi), fmt(p.arches));
                }
                None => s.push_str("n/a | n/a | "),
            }
        }
        let series: Vec<(f64, Val)> = pts.iter().map(|p| (p.a, p.phi)).collect();
        let (down, up) = trend(&series, true);
        let mono = if down == 0 && up > 0 {
            "rises"
        } else if up == 0 && down > 0 {
            "falls"
        } else if up == 0 && down == 0 {
            "flat within errors"
        } else {
            "no (rises and falls)"
        };
        let _ = writeln!(s, "{mono} |");
    }
    // Where the polygons' phi meets the disks'.
    s.push('\n');
    for a in &amps {
        let Some(d) = disks.iter().find(|p| (p.a - a).abs() < 1e-9) else {
            continue;
        };
        let meet = by_n.iter().filter(|x| x.0.is_some()).find(|(_, pts)| {
            pts.iter()
                .find(|p| (p.a - a).abs() < 1e-9)
                .is_some_and(|p| {
                    (p.phi.v - d.phi.v).abs() <= 2.0 * (p.phi.e.powi(2) + d.phi.e.powi(2)).sqrt()
                })
        });
        let _ = writeln!(
            s,
            "- A = {a}: disks φ = {}; the smallest n whose φ is within two standard errors of the disks': {}.",
            fmt(d.phi),
            meet.map_or("none of those simulated".into(), |m| m
                .0
                .map_or("disk".into(), |n| n.to_string()))
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_combine_with_the_larger_of_their_errors_and_their_spread() {
        let v = |v, e| Val { v, e };
        // Three seeds far apart with tiny errors: the spread decides.
        let c = combine(&[v(0.70, 0.001), v(0.72, 0.001), v(0.74, 0.001)]);
        assert!((c.v - 0.72).abs() < 1e-12);
        assert!((c.e - 0.02 / 3f64.sqrt()).abs() < 1e-12, "{}", c.e);
        // Two seeds that agree: their own errors decide.
        let c = combine(&[v(0.7, 0.01), v(0.7, 0.01)]);
        assert!((c.e - 0.01 / 2f64.sqrt()).abs() < 1e-12, "{}", c.e);
        // One seed keeps its error.
        assert_eq!(combine(&[v(0.7, 0.003)]).e, 0.003);
    }
}

#[cfg(test)]
mod diagnose_tests {
    use super::*;

    #[test]
    fn a_finding_not_reproduced_names_frozen_drifting_and_disagreeing_points() {
        let pt = |a: f64, frozen: usize, steady: bool, apart: bool| Point {
            a,
            frozen_runs: frozen,
            steady,
            seeds_disagree: apart,
            ..Default::default()
        };
        let disks = vec![
            pt(1.1, 2, false, true),
            pt(1.5, 0, false, false),
            pt(2.0, 0, true, true),
            pt(3.0, 0, true, false),
        ];
        let why = diagnose(&[("disks", &disks)]);
        assert_eq!(why.len(), 3, "{why:?}");
        assert!(why[0].contains("frozen at A = 1.1 "), "{why:?}");
        assert!(why[1].contains("not steady at A = 1.5 "), "{why:?}");
        // A frozen point's seeds trivially disagree: it is named as frozen only.
        assert!(
            why[2].contains("disagree") && why[2].contains("A = 2 "),
            "{why:?}"
        );
        assert!(diagnose(&[("disks", &disks[3..])]).is_empty());
    }
}
