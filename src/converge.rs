//! Speed against error: steady observables at a ladder of PMDM steps delta, the time each
//! costs, and an estimate of the delta -> 0 limit (`archtap converge`).

use crate::engine::tap::PmdmOrder;
use crate::error::{Error, Result};
use crate::plot::{Line, Marker, PALETTE, PlotSpec, SeriesSpec, svg};
use crate::run::{RunSpec, Segment};
use crate::snapshot::{ensure_dir, write_atomic};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The ladder of steps (diameters).
pub const DELTAS: [f64; 7] = [0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001];

/// Taps run at `delta` when `taps` are run at delta >= 0.01: the small steps run
/// `taps sqrt(delta / 0.01)` (a tap's cost grows about as 1 / sqrt(delta) with the fast
/// engine, whose free falls cost nothing), at least 4.
pub fn taps_for(delta: f64, taps: u64) -> u64 {
    let f = if delta >= 0.01 {
        1.0
    } else {
        (delta / 0.01).sqrt()
    };
    ((taps as f64 * f).round() as u64).max(4)
}

/// One rung of the ladder.
#[derive(Clone, Debug)]
pub struct Rung {
    /// Step.
    pub delta: f64,
    /// Taps run.
    pub taps: u64,
    /// (mean, standard error) of phi, arches and z over the last half of the taps.
    pub phi: (f64, f64),
    /// Arches per configuration.
    pub arches: (f64, f64),
    /// Mean contact number.
    pub z: (f64, f64),
    /// Wall time per tap (milliseconds, this machine, one core).
    pub ms_per_tap: f64,
}

/// The delta -> 0 limit of phi: a weighted straight-line fit phi = phi0 + c delta through the
/// three smallest steps. Returns (phi0, its standard error).
pub fn limit(rungs: &[Rung]) -> (f64, f64) {
    let mut r: Vec<&Rung> = rungs.iter().collect();
    r.sort_by(|a, b| a.delta.total_cmp(&b.delta));
    let r = &r[..r.len().min(3)];
    if r.len() < 2 {
        return r.first().map_or((f64::NAN, f64::NAN), |x| x.phi);
    }
    let w: Vec<f64> = r.iter().map(|x| 1.0 / x.phi.1.max(1e-9).powi(2)).collect();
    let sw: f64 = w.iter().sum();
    let sx: f64 = r.iter().zip(&w).map(|(x, w)| w * x.delta).sum();
    let sy: f64 = r.iter().zip(&w).map(|(x, w)| w * x.phi.0).sum();
    let sxx: f64 = r.iter().zip(&w).map(|(x, w)| w * x.delta * x.delta).sum();
    let sxy: f64 = r.iter().zip(&w).map(|(x, w)| w * x.delta * x.phi.0).sum();
    let det = sw * sxx - sx * sx;
    if det.abs() < 1e-300 {
        return r[0].phi;
    }
    let a = (sxx * sy - sx * sxy) / det;
    (a, (sxx / det).sqrt())
}

/// Largest number of seeds per step.
pub const MAX_SEEDS: u64 = 1000;

/// Runs the ladder for `base` (its schedule's amplitude and taps) into `out/d<delta>/` (with
/// several seeds, `out/d<delta>-seed<k>/`), one run at a time so that the timings are
/// honest. With `seeds` >= 2 each step's values are the mean over the seeds and their errors
/// the seed-to-seed standard errors. Returns the rungs.
pub fn ladder(base: &RunSpec, deltas: &[f64], seeds: u64, out: &Path) -> Result<Vec<Rung>> {
    if !(1..=MAX_SEEDS).contains(&seeds) {
        return Err(Error::param(
            "seeds",
            seeds,
            format!("an integer in [1, {MAX_SEEDS}]"),
        ));
    }
    let a = base
        .schedule
        .first()
        .and_then(|s| s.amplitude)
        .ok_or_else(|| Error::param("amplitude", "none", "a number > 1"))?;
    let taps = base.total_taps();
    for &d in deltas {
        let mut s = base.clone();
        s.delta = d;
        s.validate()?;
    }
    // Only once every step is known good: bad input leaves nothing behind.
    ensure_dir(out)?;
    let mut rungs = Vec::new();
    for &d in deltas {
        let t = taps_for(d, taps);
        let mut runs = Vec::new();
        for k in 0..seeds {
            let mut s = base.clone();
            s.delta = d;
            s.deposit.seed = base.deposit.seed.wrapping_add(k);
            s.schedule = vec![Segment {
                amplitude: Some(a),
                taps: t,
            }];
            s.last = (t as usize / 2).max(2);
            s.validate()?;
            let dir = if seeds == 1 {
                out.join(format!("d{d:.3}"))
            } else {
                out.join(format!("d{d:.3}-seed{}", s.deposit.seed))
            };
            let clock = Instant::now();
            let sum = crate::run::run(&s, &dir, false)?;
            let ms = clock.elapsed().as_secs_f64() * 1e3 / t as f64;
            let get = |n: &str| {
                sum.columns
                    .get(n)
                    .map_or((f64::NAN, f64::NAN), |c| (c.mean, c.se))
            };
            runs.push(Rung {
                delta: d,
                taps: t,
                phi: get("phi"),
                arches: get("arches"),
                z: get("z"),
                ms_per_tap: ms,
            });
        }
        rungs.push(combine(&runs));
    }
    Ok(rungs)
}

/// One rung from runs of the same step with different seeds: means, and the seed-to-seed
/// standard error of each mean (a single run keeps its own errors).
pub fn combine(runs: &[Rung]) -> Rung {
    if runs.len() == 1 {
        return runs[0].clone();
    }
    let n = runs.len() as f64;
    let stat = |f: &dyn Fn(&Rung) -> f64| {
        crate::stats::mean_over_seeds(&runs.iter().map(f).collect::<Vec<_>>())
    };
    Rung {
        delta: runs[0].delta,
        taps: runs[0].taps,
        phi: stat(&|r| r.phi.0),
        arches: stat(&|r| r.arches.0),
        z: stat(&|r| r.z.0),
        ms_per_tap: runs.iter().map(|r| r.ms_per_tap).sum::<f64>() / n,
    }
}

/// One ladder: a shape under one PMDM order.
#[derive(Clone, Debug)]
pub struct Ladder {
    /// The shape's name.
    pub shape: String,
    /// Its shape's family and number of sides.
    pub class: crate::shape::ShapeClass,
    /// The PMDM order the ladder ran under.
    pub order: PmdmOrder,
    /// Its rungs, one per step.
    pub rungs: Vec<Rung>,
}

impl Ladder {
    /// The ladder's name in a figure: the shape, and the order when `orders` say several ran.
    fn label(&self, orders: usize) -> String {
        if orders > 1 {
            format!("{}, {} order", self.shape, order_name(self.order))
        } else {
            self.shape.clone()
        }
    }
}

/// `height` or `random`, as `--pmdm-order` names it.
pub fn order_name(o: PmdmOrder) -> &'static str {
    match o {
        PmdmOrder::Height => "height",
        PmdmOrder::Random => "random",
    }
}

/// The table (CSV) of a ladder with each step's error against the limit.
pub fn table(ladder: &Ladder) -> String {
    let (shape, rungs) = (&ladder.shape, &ladder.rungs);
    let (l, le) = limit(rungs);
    let mut s = String::new();
    for r in rungs {
        let _ = writeln!(
            s,
            "{shape},{},{},{},{},{},{},{},{},{:.3},{},{},{}",
            r.delta,
            r.taps,
            r.phi.0,
            r.phi.1,
            r.arches.0,
            r.arches.1,
            r.z.0,
            r.z.1,
            r.ms_per_tap,
            r.phi.0 - l,
            le,
            order_name(ladder.order)
        );
    }
    s
}

/// Header of [`table`].
pub const TABLE_HEADER: &str = "shape,delta,taps,phi,phi_err,arches,arches_err,z,z_err,ms_per_tap,phi_minus_limit,limit_err,pmdm_order";

/// Two panels: error against time per tap, one curve per ladder (log-log would hide zero
/// errors, so the y axis is |phi - phi0| with its error bar); and time per tap against the
/// step (log y), one curve per ladder.
pub fn figure(ladders: &[Ladder]) -> String {
    let orders = {
        let mut o: Vec<_> = ladders.iter().map(|l| order_name(l.order)).collect();
        o.sort_unstable();
        o.dedup();
        o.len()
    };
    let panel = |x_label: &str, y_label: &str, log_y: bool| PlotSpec {
        title: String::new(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        log_y,
        series: Vec::new(),
        size: (480, 360),
        annotations: Vec::new(),
        x_infinity: None,
        y_nonnegative: false,
    };
    let mut err = panel("ms per tap", "|φ(δ) − φ(δ→0)|", false);
    err.y_nonnegative = true;
    let mut cost = panel("δ (diameters)", "ms per tap", true);
    for (k, ladder) in ladders.iter().enumerate() {
        let rungs = &ladder.rungs;
        let (l, le) = limit(rungs);
        let pts = rungs
            .iter()
            .map(|r| {
                (
                    r.ms_per_tap,
                    (r.phi.0 - l).abs(),
                    (r.phi.1 * r.phi.1 + le * le).sqrt(),
                )
            })
            .collect::<Vec<(f64, f64, f64)>>();
        // Each point says which delta it is; with more than two curves only the ends of
        // each (the right panel gives the rest).
        let (lo, hi) = rungs.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
            (lo.min(r.delta), hi.max(r.delta))
        });
        for (r, pt) in rungs.iter().zip(&pts) {
            if ladders.len() <= 2 || r.delta == lo || r.delta == hi {
                err.annotations
                    .push((pt.0, pt.1, format!(" δ = {}", r.delta)));
            }
        }
        let series = |points: Vec<(f64, f64, f64)>| SeriesSpec {
            label: ladder.label(orders),
            points,
            marker: ladder.class.sides().map_or(Marker::Circle, Marker::Polygon),
            filled: ladder.order == PmdmOrder::Height,
            line: if ladder.order == PmdmOrder::Height {
                Line::Solid
            } else {
                Line::Dashed
            },
            color: PALETTE[k % PALETTE.len()],
        };
        err.series.push(series(pts));
        cost.series.push(series(
            rungs.iter().map(|r| (r.delta, r.ms_per_tap, 0.0)).collect(),
        ));
    }
    crate::plot::compose(
        (960, 360),
        &[
            (0.0, 0.0, 480.0, 360.0, svg(&err)),
            (480.0, 0.0, 480.0, 360.0, svg(&cost)),
        ],
        &[],
    )
}

/// Writes `converge.csv` and `converge.svg` in `out`.
pub fn write(out: &Path, ladders: &[Ladder]) -> Result<()> {
    let mut csv = format!("{TABLE_HEADER}\n");
    for l in ladders {
        csv.push_str(&table(l));
    }
    write_atomic(&out.join("converge.csv"), csv.as_bytes())?;
    write_atomic(
        &out.join("converge.svg"),
        crate::plot::print_size(&figure(ladders)).as_bytes(),
    )
}

/// `archtap converge`: a ladder of steps for each shape of `shapes` and each PMDM order of
/// `orders` (none given: `model`'s), each a fresh deposit with `deposit`'s parameters under
/// `model`, `taps` taps at amplitude `a`, into `out/<shape>/` (several orders:
/// `out/<shape>-<order>/`), then `out/converge.csv` and `out/converge.svg`. Each ladder's
/// table rows go to `emit` as they are done.
#[allow(clippy::too_many_arguments)]
pub fn run_ladders(
    shapes: &[String],
    deposit: &crate::engine::DepositParams,
    model: crate::engine::tap::TapModel,
    orders: &[PmdmOrder],
    a: f64,
    taps: u64,
    deltas: &[f64],
    seeds: u64,
    out: &Path,
    emit: &mut dyn FnMut(String),
) -> Result<()> {
    let orders = if orders.is_empty() {
        vec![model.pmdm_order]
    } else {
        orders.to_vec()
    };
    // Every shape looked up before the first ladder runs: a bad name fails at once.
    let specs = shapes
        .iter()
        .map(|s| crate::shape::ShapeSpec::lookup(s))
        .collect::<Result<Vec<_>>>()?;
    let mut ladders = Vec::new();
    for (shape, spec) in shapes.iter().zip(specs) {
        for &order in &orders {
            let m = crate::engine::tap::TapModel {
                pmdm_order: order,
                ..model
            };
            let base = RunSpec::constant(shape, deposit.clone(), m, a, taps);
            let mut dir = shape.replace([':', '/'], "_");
            if orders.len() > 1 {
                dir = format!("{dir}-{}", order_name(order));
            }
            let ladder = Ladder {
                shape: spec.name.clone(),
                class: spec.class(),
                order,
                rungs: self::ladder(&base, deltas, seeds, &out.join(dir))?,
            };
            emit(table(&ladder));
            ladders.push(ladder);
        }
    }
    write(out, &ladders)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rung(delta: f64, phi: f64) -> Rung {
        Rung {
            delta,
            taps: 10,
            phi: (phi, 0.001),
            arches: (0.0, 0.0),
            z: (0.0, 0.0),
            ms_per_tap: 1.0,
        }
    }

    #[test]
    fn the_limit_of_a_linear_ladder_is_its_intercept() {
        let r: Vec<Rung> = DELTAS.iter().map(|&d| rung(d, 0.8 - 0.5 * d)).collect();
        let (l, e) = limit(&r);
        assert!((l - 0.8).abs() < 1e-12, "{l}");
        assert!(e > 0.0 && e < 0.01);
        assert_eq!(taps_for(0.001, 100), 32);
        assert_eq!(taps_for(0.05, 100), 100);
    }

    #[test]
    fn seeds_combine_into_means_with_their_standard_error() {
        let r = combine(&[rung(0.01, 0.70), rung(0.01, 0.72), rung(0.01, 0.74)]);
        assert!((r.phi.0 - 0.72).abs() < 1e-12);
        // Sample standard deviation 0.02 over three seeds.
        assert!((r.phi.1 - 0.02 / 3f64.sqrt()).abs() < 1e-12, "{}", r.phi.1);
        assert_eq!(combine(&[rung(0.01, 0.7)]).phi, (0.7, 0.001));
    }
}
