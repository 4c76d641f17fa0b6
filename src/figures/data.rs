//! Finished runs as curves: steady values against A, one curve per shape and dispersion,
//! seeds pooled only when their specifications differ in nothing else.

use super::Finished;
use crate::error::{Error, Result};
use crate::output::Summary;
use crate::shape::ShapeClass;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The paper's polygon, the regular pentagon (a curve key's second field).
pub const PENTAGON: ShapeClass = ShapeClass::Regular(5);
/// Disks.
pub const DISK: ShapeClass = ShapeClass::Disk;
/// The paper's dispersion, 0.05, in thousandths (a curve key's third field).
pub const MAIN_DISPERSION: i64 = 50;
/// The wide dispersion of the paper's Fig. 6, 0.5, in thousandths.
pub const WIDE_DISPERSION: i64 = 500;

/// The curve of the shape of class `class` at dispersion `disp` (thousandths), or none.
pub fn curve(cv: &Curves, class: ShapeClass, disp: i64) -> Vec<Point> {
    cv.iter()
        .find(|(k, _)| k.1 == class && k.2 == disp)
        .map(|(_, v)| v.clone())
        .unwrap_or_default()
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
pub(super) fn combine(vals: &[Val]) -> Val {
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
    /// Mean horizontal span of an arch, diameters (`mean_arch_span`; NaN for runs whose
    /// series predate it).
    pub arch_span: Val,
    /// Mean vertical extent of an arch's member centres, diameters (`mean_arch_height`).
    pub arch_height: Val,
    /// Mean number of an arch's grains per diameter of its span (`grains_per_span`).
    pub grains_per_span: Val,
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
    /// Seed-to-seed standard error of phi (`None` with one seed).
    pub phi_seed_err: Option<f64>,
}

impl Point {
    /// The `seeds` and `phi_seed_err` cells of a figure's CSV row: the number of runs pooled
    /// as seeds, and phi's seed-to-seed standard error (empty with one seed).
    pub fn seed_cells(&self) -> String {
        format!(
            "{},{}",
            self.dirs.len(),
            self.phi_seed_err.map_or(String::new(), |e| e.to_string())
        )
    }
}

pub(super) fn col(s: &Summary, name: &str) -> Val {
    s.columns.get(name).map_or(
        Val {
            v: f64::NAN,
            e: 0.0,
        },
        |c| Val { v: c.mean, e: c.se },
    )
}

/// Key of a curve: shape name, shape class (family and sides), dispersion in thousandths.
pub type CurveKey = (String, ShapeClass, i64);

/// Constant-amplitude curves by [`CurveKey`].
pub type Curves = BTreeMap<CurveKey, Vec<Point>>;

/// The runs one point of a curve pools as seeds: shape name, shape class, dispersion in
/// thousandths, amplitude in millionths.
pub(super) type PoolKey = (String, ShapeClass, i64, i64);

pub(super) fn pool_key(r: &Finished) -> PoolKey {
    (
        r.summary.shape.clone(),
        r.class,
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
        // What does not change a run's results is not compared: the seed (that is the
        // pooling), checkpoints, snapshots, and the engine (both give the same results).
        let mut spec = r.spec.clone();
        spec.deposit.seed = 0;
        spec.checkpoint_every = 0;
        spec.snapshot_at.clear();
        spec.engine = crate::engine::tap::Engine::Fast;
        let v = serde_json::to_value(&spec).expect("specs serialise");
        match first.get(&key) {
            None => {
                first.insert(key, (r, v));
            }
            Some((other, w)) if *w != v => {
                let field = differing_field(w, &v, "");
                return Err(Error::param(
                    "from",
                    format!(
                        "{} and {} (runs of one shape and amplitude that differ in {field})",
                        other.dir.display(),
                        r.dir.display()
                    ),
                    "runs whose specifications differ only in the seed, which figures pools as seeds (put different experiments under different 'from' directories)",
                ));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// The first field (a dotted path) where two JSON values differ, with both values.
pub(super) fn differing_field(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> String {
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
    for ((shape, class, disp, _), rs) in groups {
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
        out.entry((shape, class, disp)).or_default().push(Point {
            a: rs[0].summary.amplitude.unwrap_or(f64::NAN),
            phi: get("phi"),
            z: get("z"),
            arches: get("arches"),
            arch_fraction: get("arch_fraction"),
            mean_arch_size: get("mean_arch_size"),
            max_arch_size: get("max_arch_size"),
            arch_span: get("mean_arch_span"),
            arch_height: get("mean_arch_height"),
            grains_per_span: get("grains_per_span"),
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
            phi_seed_err: (rs.len() >= 2).then(|| {
                let v: Vec<f64> = rs.iter().map(|r| col(&r.summary, "phi").v).collect();
                crate::stats::mean_over_seeds(&v).1
            }),
        });
    }
    for v in out.values_mut() {
        v.sort_by(|a, b| a.a.total_cmp(&b.a));
    }
    out
}

pub(super) fn closest(points: &[Point], a: f64) -> Option<&Point> {
    points
        .iter()
        .min_by(|p, q| (p.a - a).abs().total_cmp(&(q.a - a).abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_s_pentagons_are_the_regular_ones_whatever_else_has_five_vertices() {
        let pt = |a: f64| Point {
            a,
            ..Default::default()
        };
        let mut cv: Curves = BTreeMap::new();
        // "irregular-pentagon" sorts first; keyed by sides alone, it stood for the pentagons.
        cv.insert(
            (
                "irregular-pentagon".into(),
                ShapeClass::Outline(5),
                MAIN_DISPERSION,
            ),
            vec![pt(1.0)],
        );
        cv.insert(
            ("pentagon".into(), ShapeClass::Regular(5), MAIN_DISPERSION),
            vec![pt(2.0)],
        );
        cv.insert(("disk".into(), DISK, MAIN_DISPERSION), vec![pt(3.0)]);
        assert_eq!(curve(&cv, PENTAGON, MAIN_DISPERSION)[0].a, 2.0);
        assert_eq!(
            curve(&cv, ShapeClass::Outline(5), MAIN_DISPERSION)[0].a,
            1.0
        );
        assert_eq!(curve(&cv, DISK, MAIN_DISPERSION)[0].a, 3.0);
        assert!(curve(&cv, DISK, WIDE_DISPERSION).is_empty());
    }

    #[test]
    fn a_point_writes_its_seeds_and_their_spread() {
        let one = Point {
            dirs: vec!["a".into()],
            ..Default::default()
        };
        assert_eq!(one.seed_cells(), "1,");
        let two = Point {
            dirs: vec!["a".into(), "b".into()],
            phi_seed_err: Some(crate::stats::mean_over_seeds(&[0.5, 0.75]).1),
            ..Default::default()
        };
        assert_eq!(two.seed_cells(), "2,0.125");
    }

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
