//! The figures over the number of sides n: every observable against 1/n for each A (disks at
//! 1/n = 0, where the polygons tend), φ against A for each n, and a short account of what
//! changes.

use super::data::closest;
use super::data::{CurveKey, Point, Val, check_pools, curves};
use super::findings::{fmt, trend};
use super::paper::{base_plot, bed_panel, marker_of, plural, series_of};
use super::{Finished, Out, Written};
use crate::error::Result;
use crate::plot::{Line, Marker, compose, legend_strip, sequential, svg, with_extra};
use crate::shape::ShapeClass;
use crate::snapshot::ensure_dir;
use crate::stats::fit_line;
use std::fmt::Write as _;
use std::path::Path;

/// The number of sides as an order (disks: infinite), to sort curves by.
fn order_of(sides: Option<u32>) -> f64 {
    sides.map_or(f64::INFINITY, f64::from)
}

/// The figures' x: 1/n (disks: 0). A polygon's observables tend to the disks' as 1/n^2
/// (`tests/sides.rs`), so on this axis they approach the disks' point flat.
fn inverse_order(sides: Option<u32>) -> f64 {
    sides.map_or(0.0, |n| 1.0 / f64::from(n))
}

/// True for the shapes the figures over n draw: disks and regular polygons (an outline's
/// number of vertices is no order of a regular polygon).
fn in_order(class: ShapeClass) -> bool {
    matches!(class, ShapeClass::Disk | ShapeClass::Regular(_))
}

/// True when the runs hold constant-amplitude curves for at least three regular polygon
/// orders.
pub fn has_sides(runs: &[Finished]) -> bool {
    let orders: std::collections::BTreeSet<ShapeClass> = curves(runs)
        .keys()
        .filter(|k| k.2 == 50)
        .map(|k| k.1)
        .collect();
    orders
        .iter()
        .filter(|o| matches!(o, ShapeClass::Regular(_)))
        .count()
        >= 3
}

/// The figures over polygon orders: every observable against 1/n for each A (disks at 0),
/// and φ against A for each n. Returns what was written.
pub fn render_sides(runs: &[Finished], out: &Path) -> Result<Vec<Written>> {
    check_pools(runs)?;
    ensure_dir(out)?;
    let cv = curves(runs);
    let by_n: Vec<(&CurveKey, &Vec<Point>)> = {
        let mut v: Vec<_> = cv
            .iter()
            .filter(|(k, _)| k.2 == 50 && in_order(k.1))
            .collect();
        v.sort_by(|a, b| order_of(a.0.1.sides()).total_cmp(&order_of(b.0.1.sides())));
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
    let csv = observables_csv(&by_n);
    o.put("sides_observables_vs_n", "φ, ⟨z⟩, number of arches, fraction of grains in arches, mean and largest arch size, mean arch span and height against 1/n (n the number of sides), one curve per A (disks at 1/n = 0); error bars: the runs' own errors or, with two seeds, their spread where larger", &observables_figure(&by_n, &amps), &csv)?;
    let (plot, csv2) = phi_vs_a(&by_n);
    o.put(
        "sides_phi_vs_A",
        "steady φ against A for each number of sides",
        &plot,
        &csv2,
    )?;
    if let Some((plot, csv)) = n_s_by_order(&by_n) {
        o.put(
            "sides_arch_size_distribution",
            &format!(
                "n(s) at A = {} for {}",
                fmt_a(&by_n),
                drawn(&by_n, &N_S_ORDERS)
            ),
            &plot,
            &csv,
        )?;
    }
    if let Some((plot, csv)) = snapshots(&by_n)? {
        o.put(
            "sides_snapshots",
            &format!(
                "part of the bed after the last tap at A = {} for {}, arches as segments",
                fmt_a(&by_n),
                drawn(&by_n, &SNAPSHOT_ORDERS)
            ),
            &plot,
            &csv,
        )?;
    }
    Ok(o.written)
}

/// How an observable is read from a point.
type Get = fn(&Point) -> Val;

/// The study's observables: label (plots and the account), CSV name, and getter.
fn observables() -> [(&'static str, &'static str, Get); 9] {
    [
        ("φ", "phi", |p| p.phi),
        ("⟨z⟩", "z", |p| p.z),
        ("arches per configuration", "arches", |p| p.arches),
        ("fraction of grains in arches", "arch_fraction", |p| {
            p.arch_fraction
        }),
        ("mean arch size", "mean_arch_size", |p| p.mean_arch_size),
        ("largest arch size", "max_arch_size", |p| p.max_arch_size),
        ("mean arch span (diameters)", "arch_span", |p| p.arch_span),
        ("mean arch height (diameters)", "arch_height", |p| {
            p.arch_height
        }),
        ("grains per diameter of span", "grains_per_span", |p| {
            p.grains_per_span
        }),
    ]
}

/// The amplitude the n(s) and snapshot figures show: the one closest to 1.2, the paper's
/// lowest.
const LOW_A: f64 = 1.2;

/// The orders the n(s) figure shows (disks as `None`).
const N_S_ORDERS: [Option<u32>; 6] = [Some(3), Some(4), Some(5), Some(8), Some(24), None];

/// The orders the snapshot figure shows (disks as `None`).
const SNAPSHOT_ORDERS: [Option<u32>; 4] = [Some(3), Some(5), Some(12), None];

/// The orders of `wanted` the runs hold, in words: `n = 3, 5, 12 and disks`.
fn drawn(by_n: &ByN, wanted: &[Option<u32>]) -> String {
    let have: Vec<Option<u32>> = wanted
        .iter()
        .copied()
        .filter(|w| by_n.iter().any(|(k, _)| k.1.sides() == *w))
        .collect();
    let ns: Vec<String> = have.iter().flatten().map(|n| n.to_string()).collect();
    match (ns.is_empty(), have.contains(&None)) {
        (true, true) => "disks".into(),
        (true, false) => "none of the orders".into(),
        (false, true) => format!("n = {} and disks", ns.join(", ")),
        (false, false) => format!("n = {}", ns.join(", ")),
    }
}

/// The amplitude closest to [`LOW_A`] among the curves, as printed.
fn fmt_a(by_n: &ByN) -> String {
    by_n.iter()
        .filter_map(|(_, pts)| closest(pts, LOW_A).map(|p| p.a))
        .min_by(|a, b| (a - LOW_A).abs().total_cmp(&(b - LOW_A).abs()))
        .map_or("n/a".into(), |a| a.to_string())
}

/// `sides_arch_size_distribution`: n(s) at the amplitude closest to 1.2 for the orders of
/// [`N_S_ORDERS`] that were run, on one log panel; `None` when none was.
fn n_s_by_order(by_n: &ByN) -> Option<(String, String)> {
    let mut p = base_plot("s (grains in the arch)", "n(s) per configuration");
    p.log_y = true;
    let mut csv = String::from("sides,shape,amplitude,s,n_s,n_s_err\n");
    for (k, want) in N_S_ORDERS.iter().enumerate() {
        let Some(((shape, class, _), pts)) = by_n.iter().find(|(key, _)| key.1.sides() == *want)
        else {
            continue;
        };
        let Some(q) = closest(pts, LOW_A) else {
            continue;
        };
        let mut pts_s = Vec::new();
        for (&s_, &n) in &q.n_s {
            let e = q.n_s_err.get(&s_).copied();
            let _ = writeln!(
                csv,
                "{},{shape},{},{s_},{n},{}",
                class.sides().map_or(String::new(), |n| n.to_string()),
                q.a,
                e.map_or(String::new(), |e| e.to_string())
            );
            pts_s.push((s_ as f64, n, e.unwrap_or(0.0)));
        }
        let label = format!("{}, A = {}", plural(shape), q.a);
        p.series.push(series_of(
            label,
            pts_s,
            marker_of(*class),
            true,
            Line::Solid,
            k,
        ));
    }
    (!p.series.is_empty()).then(|| (svg(&p), csv))
}

/// `sides_snapshots`: the lower left of the bed after the last tap at the amplitude closest to
/// 1.2 for the orders of [`SNAPSHOT_ORDERS`] that were run, two panels per row, arches as
/// segments; `None` when none was.
fn snapshots(by_n: &ByN) -> Result<Option<(String, String)>> {
    let mut parts = Vec::new();
    let mut labels = Vec::new();
    let mut bars = String::new();
    let mut csv = String::from("panel,amplitude,id,x,y,angle,radius,fixed,arch\n");
    for want in SNAPSHOT_ORDERS {
        let Some(((shape, _, _), pts)) = by_n.iter().find(|(key, _)| key.1.sides() == want) else {
            continue;
        };
        let Some(q) = closest(pts, LOW_A) else {
            continue;
        };
        let k = parts.len();
        let (x, y) = ((k % 2) as f64 * 330.0, (k / 2) as f64 * 280.0);
        let panel = ["a", "b", "c", "d"][k];
        let (drawing, bar) = bed_panel(q, (x, y + 24.0), panel, &mut csv)?;
        parts.push(drawing);
        bars.push_str(&bar);
        labels.push((
            x + 4.0,
            y + 18.0,
            format!("({panel}) {}, A = {}", plural(shape), q.a),
        ));
    }
    if parts.is_empty() {
        return Ok(None);
    }
    let rows = parts.len().div_ceil(2) as u32;
    Ok(Some((
        with_extra(&compose((660, 280 * rows), &parts, &labels), &bars),
        csv,
    )))
}

/// The curves of one figure, by number of sides (disks last).
type ByN<'a> = [(&'a CurveKey, &'a Vec<Point>)];

/// The data of `sides_observables_vs_n`: one row per shape and amplitude.
fn observables_csv(by_n: &ByN) -> String {
    let mut csv = String::from(
        "sides,shape,amplitude,phi,phi_err,arches,arches_err,z,z_err,arch_fraction,arch_fraction_err,mean_arch_size,mean_arch_size_err,max_arch_size,max_arch_size_err,seeds,phi_seed_err,arch_span,arch_span_err,arch_height,arch_height_err,grains_per_span,grains_per_span_err\n",
    );
    for ((shape, class, _), pts) in by_n {
        let sides = class.sides();
        for p in pts.iter() {
            let _ = writeln!(
                csv,
                "{},{shape},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
                p.max_arch_size.e,
                p.seed_cells(),
                p.arch_span.v,
                p.arch_span.e,
                p.arch_height.v,
                p.arch_height.e,
                p.grains_per_span.v,
                p.grains_per_span.e,
            );
        }
    }
    csv
}

/// `sides_observables_vs_n`: eight panels, two per row, without legends of their own, and
/// one legend for all of them in a strip below (the curves are the amplitudes, alike in
/// every panel).
fn observables_figure(by_n: &ByN, amps: &[f64]) -> String {
    let (pw, ph) = (480.0, 340.0);
    let mut parts = Vec::new();
    let mut legend = base_plot("", "");
    // Grains per span is in the CSV and the account; eight panels keep the page even.
    for (k, (label, _, get)) in observables().iter().take(8).enumerate() {
        let mut p = base_plot("1/n (n sides; disks at 0)", label);
        p.size = (pw as u32, ph as u32);
        for (j, &a) in amps.iter().enumerate() {
            let pts: Vec<(f64, f64, f64)> = by_n
                .iter()
                .filter_map(|((_, class, _), pts)| {
                    let sides = class.sides();
                    pts.iter()
                        .find(|q| (q.a - a).abs() < 1e-9)
                        .map(|q| (inverse_order(sides), get(q).v, get(q).e))
                })
                .collect();
            let mut line = series_of(
                format!("A = {a}"),
                pts,
                Marker::Circle,
                true,
                Line::Solid,
                j,
            );
            if k == 0 {
                legend.series.push(line.clone());
            }
            line.label.clear();
            p.series.push(line);
        }
        // Two columns, so that the page-wide figure keeps its text at 8 pt or more.
        parts.push(((k % 2) as f64 * pw, (k / 2) as f64 * ph, pw, ph, svg(&p)));
    }
    let rows = parts.len().div_ceil(2) as f64;
    let (strip, legend_svg) = legend_strip(&legend, 2.0 * pw, rows * ph);
    with_extra(
        &compose((2 * pw as u32, (rows * ph + strip) as u32), &parts, &[]),
        &legend_svg,
    )
}

/// `sides_phi_vs_A`: the plot and its data.
fn phi_vs_a(by_n: &ByN) -> (String, String) {
    let mut p = base_plot("A", "φ");
    let mut csv2 = String::from("sides,shape,amplitude,phi,phi_err,seeds,phi_seed_err\n");
    for (k, ((shape, class, _), pts)) in by_n.iter().enumerate() {
        let sides = class.sides();
        for q in pts.iter() {
            let _ = writeln!(
                csv2,
                "{},{shape},{},{},{},{}",
                sides.map_or(String::new(), |n| n.to_string()),
                q.a,
                q.phi.v,
                q.phi.e,
                q.seed_cells()
            );
        }
        let label = sides.map_or("disks".to_string(), |n| format!("n = {n}"));
        let mut line = series_of(
            label,
            pts.iter().map(|q| (q.a, q.phi.v, q.phi.e)).collect(),
            marker_of(*class),
            true,
            Line::Solid,
            k,
        );
        // A sequential map over the polygons in order of n, the disks black: neighbouring
        // orders get neighbouring colours and no two curves share one.
        let polygons = by_n.iter().filter(|c| c.0.1.sides().is_some()).count();
        line.color = match sides {
            Some(_) => sequential(k as f64 / (polygons.max(2) - 1) as f64),
            None => (0, 0, 0),
        };
        p.series.push(line);
    }
    p.size = (480, 480);
    (svg(&p), csv2)
}

/// The short account of what changes with n (markdown), computed from the data.
pub fn sides_account(runs: &[Finished]) -> String {
    let cv = curves(runs);
    let mut by_n: Vec<(Option<u32>, Vec<Point>)> = cv
        .iter()
        .filter(|(k, _)| k.2 == 50 && in_order(k.1))
        .map(|(k, v)| (k.1.sides(), v.clone()))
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
    if !disks.is_empty() {
        s.push_str(&approach(&by_n, &disks, &amps));
    }
    s
}

/// The smallest order the fits against 1/n use: triangles to pentagons are far from the
/// disks' limit and would bend the line.
pub const FIT_FROM: u32 = 6;

/// A difference `d` with error `e` in standard errors, printed as `+2.3σ`.
fn sigmas(d: f64, e: f64) -> String {
    if e > 0.0 {
        format!("{:+.1}σ", d / e)
    } else if d == 0.0 {
        "equal".into()
    } else {
        format!("{d:+.4}, no error")
    }
}

/// The account of each observable from triangles to disks at each A: the change, the steps
/// of n that go against it, the orders within errors of the disks, and two fits against 1/n
/// over the orders from [`FIT_FROM`]: a line (its slope and its value at 1/n = 0 against the
/// disks'), and the power law of the difference from the disks, |y(n) - y(disks)| ∝ n^(-p)
/// over the orders whose difference exceeds two errors.
fn approach(by_n: &[(Option<u32>, Vec<Point>)], disks: &[Point], amps: &[f64]) -> String {
    let mut s = String::from(
        "\n### Each observable from triangles to disks\n\nComputed by `archtap figures` from the table's runs. A change or a difference counts when it exceeds two combined standard errors (σ). *Against the trend*: steps from one order to the next that go against the change from triangles to disks. *Line*: weighted least squares of the observable against 1/n over n ≥ ",
    );
    let _ = write!(
        s,
        "{FIT_FROM} (disks left out), errors scaled up by √(χ²/dof) where the scatter exceeds them; its slope, and its value at 1/n = 0 less the disks' in σ (near 0: the line extrapolates to the disks). *p*: the exponent of |y(n) − y(disks)| ∝ n^(−p) over the orders from n = {FIT_FROM} whose difference exceeds 2σ (at least three).\n\n"
    );
    s.push_str("| observable | A | n = 3 | disks | triangles to disks | against the trend | within 2σ of the disks | line: slope | line at 1/n = 0 − disks | p |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let polys: Vec<(u32, &Vec<Point>)> = by_n
        .iter()
        .filter_map(|(n, pts)| n.map(|n| (n, pts)))
        .collect();
    for (label, _, get) in observables() {
        for &a in amps {
            let Some(d) = disks.iter().find(|p| (p.a - a).abs() < 1e-9).map(get) else {
                continue;
            };
            let series: Vec<(u32, Val)> = polys
                .iter()
                .filter_map(|(n, pts)| {
                    pts.iter()
                        .find(|p| (p.a - a).abs() < 1e-9)
                        .map(|p| (*n, get(p)))
                })
                .filter(|(_, v)| v.v.is_finite())
                .collect();
            if series.is_empty() || !d.v.is_finite() {
                continue;
            }
            let _ = write!(s, "| {label} | {a} | ");
            s.push_str(&approach_row(&series, d));
            s.push('\n');
        }
    }
    s
}

/// One row of [`approach`] for one observable at one A: `series` by order, `d` the disks'.
fn approach_row(series: &[(u32, Val)], d: Val) -> String {
    let comb = |x: Val, y: Val| (x.e.powi(2) + y.e.powi(2)).sqrt();
    let (n0, first) = series[0];
    let change = d.v - first.v;
    let dir = if change.abs() > 2.0 * comb(first, d) {
        change.signum()
    } else {
        0.0
    };
    let mut cells = vec![
        if n0 == 3 {
            fmt(first)
        } else {
            format!("{} (n = {n0})", fmt(first))
        },
        fmt(d),
        match dir {
            x if x > 0.0 => format!("rises ({})", sigmas(change, comb(first, d))),
            x if x < 0.0 => format!("falls ({})", sigmas(change, comb(first, d))),
            _ => "within errors".into(),
        },
    ];
    // Steps against the trend, disks as the last order.
    let mut chain: Vec<(String, Val)> = series.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    chain.push(("disks".into(), d));
    let against: Vec<String> = chain
        .windows(2)
        .filter_map(|w| {
            let step = w[1].1.v - w[0].1.v;
            let e = comb(w[0].1, w[1].1);
            let opposed = if dir == 0.0 {
                step.abs() > 2.0 * e
            } else {
                step * dir < 0.0 && step.abs() > 2.0 * e
            };
            opposed.then(|| format!("{} → {} ({})", w[0].0, w[1].0, sigmas(step, e)))
        })
        .collect();
    cells.push(match (against.is_empty(), dir == 0.0) {
        (true, _) => "none".into(),
        // No change from triangles to disks: the significant steps themselves.
        (false, true) => format!("no trend; steps beyond 2σ: {}", against.join(", ")),
        (false, false) => against.join(", "),
    });
    // Orders within errors of the disks; "from n on" when all larger orders are too.
    let close: Vec<bool> = series
        .iter()
        .map(|(_, v)| (v.v - d.v).abs() <= 2.0 * comb(*v, d))
        .collect();
    cells.push(match close.iter().rposition(|c| !c) {
        None => "all".into(),
        Some(k) if k + 1 == series.len() => {
            let some: Vec<String> = series
                .iter()
                .zip(&close)
                .filter(|(_, c)| **c)
                .map(|((n, _), _)| n.to_string())
                .collect();
            if some.is_empty() {
                "none".into()
            } else {
                format!("only {}", some.join(", "))
            }
        }
        Some(k) => format!("from n = {}", series[k + 1].0),
    });
    let tail: Vec<&(u32, Val)> = series.iter().filter(|(n, _)| *n >= FIT_FROM).collect();
    let line = fit_line(
        &tail
            .iter()
            .map(|(n, v)| (1.0 / f64::from(*n), v.v, v.e))
            .collect::<Vec<_>>(),
    );
    match line {
        Some(f) => {
            cells.push(fmt(Val {
                v: f.slope,
                e: f.slope_err,
            }));
            cells.push(sigmas(
                f.intercept - d.v,
                (f.intercept_err.powi(2) + d.e.powi(2)).sqrt(),
            ));
        }
        None => cells.extend(["n/a".to_string(), "n/a".to_string()]),
    }
    let far: Vec<(f64, f64, f64)> = tail
        .iter()
        .filter(|(_, v)| (v.v - d.v).abs() > 2.0 * comb(*v, d))
        .map(|(n, v)| {
            let diff = (v.v - d.v).abs();
            (f64::from(*n).ln(), diff.ln(), comb(*v, d) / diff)
        })
        .collect();
    cells.push(match (far.len() >= 3).then(|| fit_line(&far)).flatten() {
        Some(f) => fmt(Val {
            v: -f.slope,
            e: f.slope_err,
        }),
        None => "n/a".into(),
    });
    cells.join(" | ") + " |"
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(v: f64, e: f64) -> Val {
        Val { v, e }
    }

    #[test]
    fn the_account_finds_the_trend_its_exceptions_and_the_line_to_the_disks() {
        // y(n) = 1 - 2/n exactly, with one order (12) pushed up against the trend; disks at 1.
        let orders = [3u32, 4, 5, 6, 8, 10, 12, 16, 24, 64];
        let series: Vec<(u32, Val)> = orders
            .iter()
            .map(|&n| {
                let y = 1.0 - 2.0 / f64::from(n);
                (n, v(if n == 12 { y + 0.2 } else { y }, 0.001))
            })
            .collect();
        let row = approach_row(&series, v(1.0, 0.001));
        let cells: Vec<&str> = row.trim_end_matches(" |").split(" | ").collect();
        assert_eq!(cells.len(), 8, "{row}");
        assert!(cells[2].starts_with("rises"), "{row}");
        // The bump at 12 rises too much, then 12 -> 16 falls: the one step against the rise.
        assert!(cells[3].starts_with("12 → 16 ("), "{row}");
        assert!(!cells[3].contains(','), "one exception only: {row}");
        // No polygon is within two errors of the disks.
        assert_eq!(cells[4], "none", "{row}");
        // The outlier drags the weighted line off; without it the slope is -2 and the line
        // meets the disks.
        let clean: Vec<(u32, Val)> = series
            .iter()
            .map(|&(n, x)| {
                (
                    n,
                    if n == 12 {
                        v(1.0 - 2.0 / 12.0, 0.001)
                    } else {
                        x
                    },
                )
            })
            .collect();
        let row = approach_row(&clean, v(1.0, 0.001));
        let cells: Vec<&str> = row.trim_end_matches(" |").split(" | ").collect();
        assert_eq!(cells[3], "none", "{row}");
        assert!(cells[5].starts_with("-2.0"), "{row}");
        assert_eq!(cells[6], "+0.0σ", "{row}");
        // |y - y_disks| = 2/n: the exponent is 1.
        assert!(cells[7].starts_with("1.0"), "{row}");
    }

    #[test]
    fn orders_close_to_the_disks_are_named_from_where_they_stay_close() {
        let series = vec![
            (3, v(0.5, 0.01)),
            (6, v(0.9, 0.01)),
            (12, v(0.99, 0.01)),
            (24, v(1.0, 0.01)),
        ];
        let row = approach_row(&series, v(1.0, 0.01));
        assert!(row.contains("| from n = 12 |"), "{row}");
        // A flat observable: within errors everywhere, no trend, no exponent.
        let flat = vec![(3, v(1.0, 0.01)), (6, v(1.005, 0.01)), (8, v(0.995, 0.01))];
        let row = approach_row(&flat, v(1.0, 0.01));
        assert!(row.contains("within errors | none | all |"), "{row}");
        assert!(row.ends_with("| n/a |"), "{row}");
    }
}
