//! The paper's ten findings, each judged from the data, with what was measured where one is
//! not reproduced.

use super::Finished;
use super::data::{
    DISK, MAIN_DISPERSION, PENTAGON, Point, Val, WIDE_DISPERSION, closest, col, combine, curve,
    curves,
};

pub(super) fn fmt(v: Val) -> String {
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
pub(super) fn trend(pts: &[(f64, Val)], rising: bool) -> (usize, usize) {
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
pub(super) fn frozen_label(pts: &[Point]) -> String {
    let k = pts.iter().filter(|p| p.frozen_runs > 0).count();
    if k == 0 {
        String::new()
    } else {
        format!(" (frozen at {k} of {} A)", pts.len())
    }
}

/// The sign of the change of `f` from a curve's first point to its last when it exceeds two
/// combined standard errors, else 0.
pub(super) fn significant_change(pts: &[Point], f: fn(&Point) -> Val) -> i32 {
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

pub(super) fn verdict(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "reproduced",
        Some(false) => "**not reproduced**",
        None => "not measured",
    }
}

/// What a finding's judge returns: its statement, what our data shows, and the verdict
/// (`None`: not measured).
type Judged = (String, String, Option<bool>);

/// The curves and runs the findings are judged from.
struct Data<'a> {
    runs: &'a [Finished],
    pent: Vec<Point>,
    disks: Vec<Point>,
    disks5: Vec<Point>,
}

/// Curves with the names a report gives them.
type Named<'a> = Vec<(&'static str, &'a [Point])>;

/// One of the paper's findings: its key, its judge, and the curves its verdict rests on (whose
/// measured defects are reported where it is not reproduced).
struct Finding {
    key: &'static str,
    judge: fn(&Data) -> Judged,
    rests_on: for<'a, 'b> fn(&'a Data<'b>) -> Named<'a>,
}

/// The paper's ten findings, in the paper's order.
const FINDINGS: [Finding; 10] = [
    Finding {
        key: "plateau",
        judge: plateau,
        rests_on: |d| vec![("pentagons", &d.pent)],
    },
    Finding {
        key: "pentagon_phi_rises",
        judge: pentagon_phi_rises,
        rests_on: |d| vec![("pentagons", &d.pent)],
    },
    Finding {
        key: "disk_phi_minimum",
        judge: disk_phi_minimum,
        rests_on: |d| vec![("disks", &d.disks)],
    },
    Finding {
        key: "disks_denser",
        judge: disks_denser,
        rests_on: |d| vec![("disks", &d.disks), ("pentagons", &d.pent)],
    },
    Finding {
        key: "pentagons_fewer_arches",
        judge: pentagons_fewer_arches,
        rests_on: |d| vec![("disks", &d.disks), ("pentagons", &d.pent)],
    },
    Finding {
        key: "pentagon_long_arches",
        judge: pentagon_long_arches,
        rests_on: |d| vec![("disks", &d.disks), ("pentagons", &d.pent)],
    },
    Finding {
        key: "arches_fall",
        judge: arches_fall,
        rests_on: |d| vec![("disks", &d.disks), ("pentagons", &d.pent)],
    },
    Finding {
        key: "anneal_retraces",
        judge: anneal_retraces,
        rests_on: |d| vec![("pentagons", &d.pent)],
    },
    Finding {
        key: "quench",
        judge: quench,
        rests_on: |_| vec![],
    },
    Finding {
        key: "wide_disks",
        judge: wide_disks,
        rests_on: |d| vec![("disks", &d.disks), ("disks of dispersion 0.5", &d.disks5)],
    },
];

/// A curve's points as text; a frozen point's error is no statistical error, so it is
/// shown as frozen instead.
fn curve_text(pts: &[Point], f: fn(&Point) -> Val) -> String {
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
}

/// The table of the paper's ten findings with what our data shows (markdown rows).
pub fn findings(runs: &[Finished]) -> Vec<(String, String, &'static str)> {
    let cv = curves(runs);
    let d = Data {
        runs,
        pent: curve(&cv, PENTAGON, MAIN_DISPERSION),
        disks: curve(&cv, DISK, MAIN_DISPERSION),
        disks5: curve(&cv, DISK, WIDE_DISPERSION),
    };
    FINDINGS
        .iter()
        .map(|f| {
            let (title, mut shown, ok) = (f.judge)(&d);
            if ok == Some(false) {
                let mut why = diagnose(&(f.rests_on)(&d));
                if f.key == "pentagon_phi_rises" {
                    why.extend(inner_window_rise(&d));
                }
                if !why.is_empty() {
                    shown = format!("{shown}. **Measured:** {}", why.join("; "));
                }
            }
            (title, shown, verdict(ok))
        })
        .collect()
}

/// Finding 2's test again in the window kept clear of the walls (φ_inner), which tells wall
/// layers from the bulk.
fn inner_window_rise(d: &Data) -> Option<String> {
    let pent = &d.pent;
    (pent.len() >= 3).then(|| {
        let against = trend(
            &pent.iter().map(|p| (p.a, p.phi_inner)).collect::<Vec<_>>(),
            true,
        )
        .0;
        format!(
            "in the window kept {} from the walls (φ_inner) φ(A) is {}, steps against the rise by > 2σ: {against}, rise from the first A to the last beyond 2σ: {}",
            d.runs.first().map_or(crate::observables::WALL_MARGIN, |r| r.spec.window_margin),
            curve_text(pent, |p| p.phi_inner),
            if significant_change(pent, |p| p.phi_inner) > 0 { "yes" } else { "no" }
        )
    })
}

/// Finding 1: pentagons reach a plateau at every A.
fn plateau(d: &Data) -> Judged {
    let pent = &d.pent;
    let ok1 = (!pent.is_empty()).then(|| pent.iter().all(|p| p.steady));
    let steady_from: Vec<String> = pent
        .iter()
        .map(|p| format!("A {}: from tap {}", p.a, p.steady_from + 1))
        .collect();
    (
        "1. Pentagons reach a plateau of φ after a moderate number of taps at every A".into(),
        format!(
            "steady windows at every A: {}; MSER-5 steady from: {}",
            ok1.map_or("n/a", |b| if b { "yes" } else { "no" }),
            steady_from.join(", ")
        ),
        ok1,
    )
}

/// Finding 2: pentagon φ rises with A towards the sequential limit.
fn pentagon_phi_rises(d: &Data) -> Judged {
    let runs = d.runs;
    let pent = &d.pent;
    let seq: Vec<Val> = runs
        .iter()
        .filter(|r| r.summary.protocol == "seqlimit" && r.summary.sides == PENTAGON)
        .map(|r| col(&r.summary, "phi"))
        .collect();
    let seqv = (!seq.is_empty()).then(|| combine(&seq));
    let (against, _) = trend(&pent.iter().map(|p| (p.a, p.phi)).collect::<Vec<_>>(), true);
    // Monotonic rise: no step against it, and a rise from the first A to the last beyond
    // two combined errors (a flat curve does not rise).
    let rises = significant_change(pent, |p| p.phi) > 0;
    let ok2 = (pent.len() >= 3).then(|| {
        against == 0
            && rises
            && seqv.is_none_or(|s| {
                pent.last()
                    .is_some_and(|p| p.phi.v <= s.v + 2.0 * (s.e + p.phi.e))
            })
    });
    (
        "2. Steady φ of pentagons rises monotonically with A and approaches the sequential limit"
            .into(),
        format!(
            "φ(A) {}; steps against the rise by > 2σ: {against}; rise from the first A to the last beyond 2σ: {}; sequential limit {}",
            curve_text(pent, |p| p.phi),
            if rises { "yes" } else { "no" },
            seqv.map_or("n/a".into(), fmt)
        ),
        ok2,
    )
}

/// Finding 3: disk φ has a minimum at intermediate A.
fn disk_phi_minimum(d: &Data) -> Judged {
    let disks = &d.disks;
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
    (
        "3. Disks: φ is not monotonic in A, with a minimum at intermediate A".into(),
        format!("φ(A) {}; minimum at {dmin}", curve_text(disks, |p| p.phi)),
        ok3,
    )
}

/// Finding 4: disks pack denser at every A.
fn disks_denser(d: &Data) -> Judged {
    let pent = &d.pent;
    let disks = &d.disks;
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
    (
        "4. Disks pack denser than pentagons at every A".into(),
        format!("φ(disks) − φ(pentagons) at A {}", diffs.join("; ")),
        ok4,
    )
}

/// Finding 5: pentagons form fewer arches, with a lower ⟨z⟩.
fn pentagons_fewer_arches(d: &Data) -> Judged {
    let pent = &d.pent;
    let disks = &d.disks;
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
    (
        "5. Pentagons form about 40% fewer arches than disks, yet have a lower ⟨z⟩".into(),
        format!(
            "arches of pentagons over arches of disks, summed over A: {} (paper: about 0.6); ⟨z⟩ disks {} vs pentagons {} (mean over A)",
            if ratio.is_finite() {
                format!("{ratio:.2}")
            } else {
                "undefined, the disks formed no arch at any of these A".into()
            },
            fmt(mean_over(disks, |p| p.z)),
            fmt(mean_over(pent, |p| p.z))
        ),
        ok5,
    )
}

/// Finding 6: pentagon arches reach about 20 grains at A = 1.2.
fn pentagon_long_arches(d: &Data) -> Judged {
    let pent = &d.pent;
    let disks = &d.disks;
    let biggest = |pts: &[Point], a: f64| {
        closest(pts, a).map(|p| {
            (
                p.a,
                p.n_s.keys().next_back().copied().unwrap_or(0),
                p.max_arch_size,
            )
        })
    };
    let (bp, bd) = (biggest(pent, 1.2), biggest(disks, 1.2));
    let ok6 = match (bp, bd) {
        (Some(p), Some(d)) => Some(p.1 > d.1 && d.1 < 10),
        _ => None,
    };
    (
        "6. Pentagon arches reach ~20 grains at A = 1.2; disk arches stay under 10".into(),
        format!(
            "largest arch seen at A ≈ 1.2: pentagons {}, disks {} (mean largest per configuration: {} / {})",
            bp.map_or("n/a".into(), |x| x.1.to_string()),
            bd.map_or("n/a".into(), |x| x.1.to_string()),
            bp.map_or("n/a".into(), |x| fmt(x.2)),
            bd.map_or("n/a".into(), |x| fmt(x.2))
        ),
        ok6,
    )
}

/// Finding 7: pentagon arches fall with A; disk arches peak where φ is least.
fn arches_fall(d: &Data) -> Judged {
    let pent = &d.pent;
    let disks = &d.disks;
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
    let falls = significant_change(pent, |p| p.arches) < 0;
    let ok7 =
        (pent.len() >= 3 && disks.len() >= 3).then(|| pa_against == 0 && falls && dpeak == dmin_a);
    ("7. The number of pentagon arches falls monotonically with A; for disks it peaks where φ is least".into(), format!("pentagon arches {}; steps against the fall by > 2σ: {pa_against}; disk arches peak at A = {} and φ is least at A = {}", curve_text(pent, |p| p.arches), dpeak.map_or("n/a".into(), |a| a.to_string()), dmin_a.map_or("n/a".into(), |a| a.to_string())), ok7)
}

/// Finding 8: annealing retraces the constant-A curve.
fn anneal_retraces(d: &Data) -> Judged {
    let runs = d.runs;
    let pent = &d.pent;
    let disks = &d.disks;
    let mut devs = Vec::new();
    for r in runs.iter().filter(|r| r.summary.protocol == "anneal") {
        let cpts = if r.summary.sides == PENTAGON {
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
    (
        "8. Annealing up and down retraces the constant-A curve: no hysteresis".into(),
        format!(
            "anneal − constant, in combined standard errors, at A {}",
            dv.join("; ")
        ),
        ok8,
    )
}

/// Finding 9: a quench lowers φ while arches grow.
fn quench(d: &Data) -> Judged {
    let runs = d.runs;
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
    (
        "9. A sudden drop from A = 1.5 to 1.1 makes φ fall quickly while arches grow".into(),
        ok9.map_or("n/a".into(), |(_, p1, p2, a1, a2)| {
            format!("φ {p1:.4} → {p2:.4}; arches {a1:.1} → {a2:.1}")
        }),
        ok9.map(|x| x.0),
    )
}

/// Finding 10: wide disks stay non-monotonic, less markedly.
fn wide_disks(d: &Data) -> Judged {
    let disks = &d.disks;
    let disks5 = &d.disks5;
    let depth = |pts: &[Point]| -> Option<f64> {
        let m = pts.iter().map(|p| p.phi.v).fold(f64::INFINITY, f64::min);
        (pts.len() >= 3).then(|| pts[0].phi.v.min(pts[pts.len() - 1].phi.v) - m)
    };
    let (d05, d50) = (depth(disks), depth(disks5));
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
    (
        "10. Disks with 50% dispersion are still non-monotonic, less markedly".into(),
        format!(
            "depth of the φ minimum below the lower end: dispersion 0.05 {}, 0.5 {}; φ(A) at 0.5: {}",
            d05.map_or("n/a".into(), |d| format!("{d:.4}")),
            d50.map_or("n/a".into(), |d| format!("{d:.4}")),
            curve_text(disks5, |p| p.phi)
        ),
        ok10,
    )
}

/// The measured defects of the curves a finding rests on: frozen points (no ensemble),
/// windows that are not steady, seeds that disagree beyond their errors.
pub(super) fn diagnose(curves: &[(&str, &[Point])]) -> Vec<String> {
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
