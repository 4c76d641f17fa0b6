//! The figures over the number of sides n: every observable against 1/n for each A (disks at
//! 1/n = 0, where the polygons tend), φ against A for each n, and a short account of what
//! changes.

use super::data::{CurveKey, Point, Val, check_pools, curves};
use super::findings::{fmt, trend};
use super::paper::{base_plot, series_of};
use super::{Finished, Out, Written};
use crate::error::Result;
use crate::plot::{Line, Marker, PALETTE, compose, svg};
use crate::snapshot::ensure_dir;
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

/// True when the runs hold constant-amplitude curves for at least three polygon orders.
pub fn has_sides(runs: &[Finished]) -> bool {
    let orders: std::collections::BTreeSet<Option<u32>> = curves(runs)
        .keys()
        .filter(|k| k.2 == 50)
        .map(|k| k.1)
        .collect();
    orders.iter().filter(|o| o.is_some()).count() >= 3
}

/// The figures over polygon orders: every observable against 1/n for each A (disks at 0),
/// and φ against A for each n. Returns what was written.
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
    let (csv, panels) = (observables_csv(&by_n), observables_panels(&by_n, &amps));
    let rows = panels.len().div_ceil(2) as u32;
    o.put("sides_observables_vs_n", "φ, ⟨z⟩, number of arches, fraction of grains in arches, mean and largest arch size against 1/n (n the number of sides), one curve per A (disks at 1/n = 0)", &compose((960, 380 * rows), &panels, &[]), &csv)?;
    let (plot, csv2) = phi_vs_a(&by_n);
    o.put(
        "sides_phi_vs_A",
        "steady φ against A for each number of sides",
        &plot,
        &csv2,
    )?;
    Ok(o.written)
}

/// The curves of one figure, by number of sides (disks last).
type ByN<'a> = [(&'a CurveKey, &'a Vec<Point>)];

/// The data of `sides_observables_vs_n`: one row per shape and amplitude.
fn observables_csv(by_n: &ByN) -> String {
    let mut csv = String::from(
        "sides,shape,amplitude,phi,phi_err,arches,arches_err,z,z_err,arch_fraction,arch_fraction_err,mean_arch_size,mean_arch_size_err,max_arch_size,max_arch_size_err,seeds,phi_seed_err\n",
    );
    for ((shape, sides, _), pts) in by_n {
        for p in pts.iter() {
            let _ = writeln!(
                csv,
                "{},{shape},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
                p.seed_cells()
            );
        }
    }
    csv
}

/// The panels of `sides_observables_vs_n`, two per row: (x, y, width, height, svg).
fn observables_panels(by_n: &ByN, amps: &[f64]) -> Vec<(f64, f64, f64, f64, String)> {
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
        let mut p = base_plot("1/n (n sides; disks at 0)", label);
        p.size = (480, 380);
        for (j, &a) in amps.iter().enumerate() {
            let pts: Vec<(f64, f64, f64)> = by_n
                .iter()
                .filter_map(|((_, sides, _), pts)| {
                    pts.iter()
                        .find(|q| (q.a - a).abs() < 1e-9)
                        .map(|q| (inverse_order(*sides), get(q).v, get(q).e))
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
    parts
}

/// `sides_phi_vs_A`: the plot and its data.
fn phi_vs_a(by_n: &ByN) -> (String, String) {
    let mut p = base_plot("A", "φ");
    let mut csv2 = String::from("sides,shape,amplitude,phi,phi_err,seeds,phi_seed_err\n");
    for (k, ((shape, sides, _), pts)) in by_n.iter().enumerate() {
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
    (svg(&p), csv2)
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
