//! The paper's figures, one function each. Each draws what the runs allow and skips
//! itself otherwise; each writes its SVG with its data as CSV (through [`Out::put`]).

use super::data::{Curves, DISK, MAIN_DISPERSION, Point, Val, closest, col, combine};
use super::dispersion_label;
use super::findings::frozen_label;
use super::{Finished, Out};
use crate::error::Result;
use crate::names;
use crate::output::Series;
use crate::plot::{
    Line, Marker, PALETTE, Placed, PlotSpec, SeriesSpec, compose, scale_bar, svg, with_extra,
};
use crate::render::{RenderOptions, svg as bed_svg};
use crate::shape::ShapeClass;
use crate::snapshot::Snapshot;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// True for the paper's dispersion (a curve key's third field).
fn is_main(d: i64) -> bool {
    d == MAIN_DISPERSION
}

pub(super) fn marker_of(class: ShapeClass) -> Marker {
    class.sides().map_or(Marker::Circle, Marker::Polygon)
}

pub(super) fn plural(shape: &str) -> String {
    if let Some(n) = shape.strip_prefix("polygon:") {
        format!("{n}-gons")
    } else {
        format!("{shape}s")
    }
}

pub(super) fn base_plot(x: &str, y: &str) -> PlotSpec {
    PlotSpec {
        title: String::new(),
        x_label: x.into(),
        y_label: y.into(),
        log_y: false,
        series: Vec::new(),
        size: (480, 360),
        annotations: Vec::new(),
        x_infinity: None,
        y_nonnegative: false,
    }
}

pub(super) fn series_of(
    label: String,
    pts: Vec<(f64, f64, f64)>,
    marker: Marker,
    filled: bool,
    line: Line,
    k: usize,
) -> SeriesSpec {
    SeriesSpec {
        label,
        points: pts,
        marker,
        filled,
        line,
        color: PALETTE[k % PALETTE.len()],
    }
}

/// Fig. 1: φ against tap number for several A (pentagons).
pub(super) fn fig1(o: &mut Out, pent: &[Point]) -> Result<()> {
    // Fig. 1: phi against tap number for several A (pentagons).
    if !pent.is_empty() {
        let mut p = base_plot("tap", "φ");
        let mut csv = String::from("amplitude,tap,phi\n");
        for (k, pt) in pent.iter().enumerate() {
            let series = Series::read(&pt.dirs[0].join(names::SERIES))?;
            let ci = series.columns.iter().position(|c| c == "phi").unwrap_or(2);
            let pts: Vec<(f64, f64, f64)> =
                series.rows.iter().map(|r| (r[0], r[ci], 0.0)).collect();
            for &(t, v, _) in &pts {
                let _ = writeln!(csv, "{},{},{}", pt.a, t, v);
            }
            let s = series_of(
                format!("A = {}", pt.a),
                pts,
                Marker::None,
                true,
                Line::Solid,
                k,
            );
            p.series.push(s);
        }
        o.put(
            "fig1_phi_vs_taps",
            "φ against tap number for several A (pentagons)",
            &svg(&p),
            &csv,
        )?;
    }

    Ok(())
}

/// Fig. 2: part of the pentagon bed after the last tap at A = 1.2 and 1.7, arches as segments, with scale bars.
pub(super) fn fig2(o: &mut Out, pent: &[Point]) -> Result<()> {
    // Fig. 2: part of the bed after the last tap at A = 1.2 and 1.7, arches as segments.
    if let (Some(lo), Some(hi)) = (closest(pent, 1.2), closest(pent, 1.7)) {
        let mut parts = Vec::new();
        let mut bars = String::new();
        let mut csv = String::from("panel,amplitude,id,x,y,angle,radius,fixed,arch\n");
        for (k, pt) in [lo, hi].iter().enumerate() {
            let panel = ["a", "b"][k];
            let (drawing, bar) = bed_panel(pt, (k as f64 * 330.0, 24.0), panel, &mut csv)?;
            parts.push(drawing);
            bars.push_str(&bar);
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

    Ok(())
}

/// One panel of a snapshot figure: the lower left of the first seed's bed after the last
/// tap of `pt` (at most 20 diameters wide, 0.7 as tall), arches as segments, placed at
/// `at` (pixels) in a 320 x 224 box, with a one-diameter scale bar under it. Appends the
/// drawn grains to `csv` (columns panel, amplitude, id, x, y, angle, radius, fixed, arch).
/// Returns the placed drawing and the scale bar's SVG.
pub(super) fn bed_panel(
    pt: &Point,
    at: (f64, f64),
    panel: &str,
    csv: &mut String,
) -> Result<(Placed, String)> {
    let snap = Snapshot::read(&pt.dirs[0].join(names::FINAL))?;
    let w = snap.die.width.min(20.0);
    let y0 = snap.observables.base_top;
    let crop = (0.0, y0, w, y0 + 0.7 * w);
    let opt = RenderOptions {
        crop: Some(crop),
        arches: crate::render::arch_drawings(&snap),
        scale_bar: false,
        scale: Some(24.0),
    };
    let drawing = (at.0, at.1, 320.0, 224.0, bed_svg(&snap, &opt));
    // One mean diameter at the drawing's scale (the nested drawing keeps its aspect).
    let px = (320.0 / (crop.2 - crop.0)).min(224.0 / (crop.3 - crop.1));
    let bar = scale_bar(at.0 + 8.0, at.1 + 242.0, px, "1 diameter");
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
            "{panel},{},{},{},{},{},{},{},{}",
            pt.a, g.id, g.x, g.y, g.angle, g.radius, g.fixed, arch_of[g.id]
        );
    }
    Ok((drawing, bar))
}

pub(super) fn fig3(o: &mut Out, runs: &[Finished], cv: &Curves) -> Result<()> {
    // Fig. 3: steady phi against A, disks and pentagons, with the sequential limit.
    let mut fig3 = base_plot("A", "φ");
    let mut csv3 = String::from("shape,amplitude,phi,phi_err,frozen_runs,seeds,phi_seed_err\n");
    for (k, ((shape, sides, _), pts)) in cv.iter().filter(|(key, _)| is_main(key.2)).enumerate() {
        for p in pts {
            let _ = writeln!(
                csv3,
                "{shape},{},{},{},{},{}",
                p.a,
                p.phi.v,
                p.phi.e,
                p.frozen_runs,
                p.seed_cells()
            );
        }
        fig3.series.push(series_of(
            format!("{}{}", plural(shape), frozen_label(pts)),
            pts.iter().map(|p| (p.a, p.phi.v, p.phi.e)).collect(),
            marker_of(*sides),
            true,
            Line::Solid,
            k,
        ));
    }
    let seq: Vec<&Finished> = runs
        .iter()
        .filter(|r| r.summary.protocol == "seqlimit")
        .collect();
    let mut seq_vals: BTreeMap<String, (ShapeClass, Vec<Val>)> = BTreeMap::new();
    for r in &seq {
        seq_vals
            .entry(r.summary.shape.clone())
            .or_insert((r.class, Vec::new()))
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
        let spread = if vals.len() >= 2 {
            crate::stats::mean_over_seeds(&vals.iter().map(|x| x.v).collect::<Vec<_>>())
                .1
                .to_string()
        } else {
            String::new()
        };
        // The sequential limit has no frozen verdict (each repetition is a new deposit).
        let _ = writeln!(
            csv3,
            "{shape} (sequential limit),inf,{},{},,{},{spread}",
            v.v,
            v.e,
            vals.len()
        );
        if amin.is_finite() {
            let mut s = series_of(
                format!("{} sequential limit", plural(shape)),
                vec![(amin, v.v, 0.0), (amax, v.v, 0.0)],
                marker_of(*sides),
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

    Ok(())
}

/// Fig. 4: n(s) at A = 1.2 (filled) and 3.0 (open), log scale, with error bars.
pub(super) fn fig4(o: &mut Out, cv: &Curves) -> Result<()> {
    // Fig. 4: n(s) at A = 1.2 (filled) and 3.0 (open), log scale.
    let mut fig4 = base_plot("s", "n(s)");
    fig4.log_y = true;
    let mut csv4 = String::from("shape,amplitude,s,n_s,n_s_err\n");
    for (k, ((shape, sides, _), pts)) in cv.iter().filter(|(key, _)| is_main(key.2)).enumerate() {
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
                    marker_of(*sides),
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

    Ok(())
}

/// Fig. 5: a quench (marked), with the beds before and after below the trace.
pub(super) fn fig5(o: &mut Out, runs: &[Finished]) -> Result<()> {
    // Fig. 5: a quench, with snapshots before and after as insets.
    if let Some(q) = runs.iter().find(|r| r.summary.protocol == "quench") {
        let series = Series::read(&q.dir.join(names::SERIES))?;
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
        let s1 = series_of(
            format!("A = {a1}"),
            before,
            Marker::None,
            true,
            Line::Solid,
            0,
        );
        let s2 = series_of(
            format!("A = {a2}"),
            after,
            Marker::None,
            true,
            Line::Solid,
            1,
        );
        // The quench: a dashed vertical line at its tap.
        let mark = series_of(
            format!("quench at tap {t1}"),
            vec![(t1, lo, 0.0), (t1, hi, 0.0)],
            Marker::None,
            true,
            Line::Dashed,
            6,
        );
        p.series = vec![s1, s2, mark];
        p.size = (480, 400);
        let main = svg(&p);
        // The beds before and after, below the trace (never over it), each with a scale bar.
        let mut parts = vec![(0.0, 0.0, 480.0, 400.0, main)];
        let mut labels = Vec::new();
        let mut bars = String::new();
        for (k, t) in q.spec.snapshot_at.iter().enumerate() {
            let path = q.dir.join(names::SNAPSHOTS).join(names::tap_snapshot(*t));
            if let Ok(snap) = Snapshot::read(&path) {
                let w = snap.die.width.min(12.0);
                let y0 = snap.observables.base_top + 2.0;
                let crop = (0.0, y0, w, y0 + 0.6 * w);
                let opt = RenderOptions {
                    crop: Some(crop),
                    arches: crate::render::arch_drawings(&snap),
                    scale_bar: false,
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

    Ok(())
}

/// Fig. 6: disks with two dispersions.
pub(super) fn fig6(o: &mut Out, cv: &Curves) -> Result<()> {
    // Fig. 6: disks with two dispersions.
    let mut fig6 = base_plot("A", "φ");
    let mut csv6 =
        String::from("dispersion,amplitude,phi,phi_err,frozen_runs,seeds,phi_seed_err\n");
    for (k, ((_, sides, disp), pts)) in cv.iter().filter(|(key, _)| key.1 == DISK).enumerate() {
        for p in pts {
            let _ = writeln!(
                csv6,
                "{},{},{},{},{},{}",
                dispersion_label(*disp),
                p.a,
                p.phi.v,
                p.phi.e,
                p.frozen_runs,
                p.seed_cells()
            );
        }
        fig6.series.push(series_of(
            format!(
                "disks, dispersion {}{}",
                dispersion_label(*disp),
                frozen_label(pts)
            ),
            pts.iter().map(|p| (p.a, p.phi.v, p.phi.e)).collect(),
            marker_of(*sides),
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

    Ok(())
}

/// Fig. 7: annealing branches over the constant-A curve.
pub(super) fn fig7(o: &mut Out, runs: &[Finished], cv: &Curves) -> Result<()> {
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
                marker_of(r.class),
                filled,
                Line::Dashed,
                kk,
            ));
        }
        if let Some((_, pts)) = cv.iter().find(|(k, _)| k.1 == r.class && is_main(k.2)) {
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
                marker_of(r.class),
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

    Ok(())
}

/// Fig. 8: ⟨z⟩ and the number of arches against A.
pub(super) fn fig8(o: &mut Out, cv: &Curves) -> Result<()> {
    // Fig. 8: <z> and the number of arches against A.
    let mut pz = base_plot("A", "⟨z⟩");
    let mut pa = base_plot("A", "arches per configuration");
    let mut csv8 = String::from("shape,amplitude,z,z_err,arches,arches_err,seeds,phi_seed_err\n");
    for (k, ((shape, sides, _), pts)) in cv.iter().filter(|(key, _)| is_main(key.2)).enumerate() {
        for p in pts {
            let _ = writeln!(
                csv8,
                "{shape},{},{},{},{},{},{}",
                p.a,
                p.z.v,
                p.z.e,
                p.arches.v,
                p.arches.e,
                p.seed_cells()
            );
        }
        pz.series.push(series_of(
            plural(shape),
            pts.iter().map(|p| (p.a, p.z.v, p.z.e)).collect(),
            marker_of(*sides),
            true,
            Line::Solid,
            k,
        ));
        pa.series.push(series_of(
            plural(shape),
            pts.iter().map(|p| (p.a, p.arches.v, p.arches.e)).collect(),
            marker_of(*sides),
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
    Ok(())
}
