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
    /// The rule the verdict applies, as the table states it beside the verdict.
    rule: fn() -> String,
    rests_on: for<'a, 'b> fn(&'a Data<'b>) -> Named<'a>,
}

/// The paper's ten findings, in the paper's order.
const FINDINGS: [Finding; 10] = [
    Finding {
        key: "plateau",
        judge: plateau,
        rule: || {
            format!(
                "reproduced when every seed's averaged window at every A is steady: not frozen, Geweke z within ±{}, and the MSER-5 truncation point at or before the window's first tap",
                crate::stats::GEWEKE_Z
            )
        },
        rests_on: |d| vec![("pentagons", &d.pent)],
    },
    Finding {
        key: "pentagon_phi_rises",
        judge: pentagon_phi_rises,
        rule: || {
            "reproduced with at least 3 A when no step between neighbouring A falls by more than 2 combined σ, φ at the last A exceeds φ at the first by more than 2 combined σ, and, when a sequential-limit run exists, φ at the last A is not above the limit by more than 2 (σ + σ_limit)".into()
        },
        rests_on: |d| vec![("pentagons", &d.pent)],
    },
    Finding {
        key: "disk_phi_minimum",
        judge: disk_phi_minimum,
        rule: || {
            "reproduced with at least 3 A when the lowest φ is at neither end and lies below φ at each end by more than 2 (σ_end + σ_min)".into()
        },
        rests_on: |d| vec![("disks", &d.disks)],
    },
    Finding {
        key: "disks_denser",
        judge: disks_denser,
        rule: || {
            "reproduced when the disks' φ is above the pentagons' at every A both shapes ran (central values)".into()
        },
        rests_on: |d| vec![("disks", &d.disks), ("pentagons", &d.pent)],
    },
    Finding {
        key: "pentagons_fewer_arches",
        judge: pentagons_fewer_arches,
        rule: || {
            "reproduced when the pentagons' arches summed over the A both shapes ran are fewer than the disks', and the pentagons' ⟨z⟩ is below the disks' at each of those A (central values)".into()
        },
        rests_on: |d| vec![("disks", &d.disks), ("pentagons", &d.pent)],
    },
    Finding {
        key: "pentagon_long_arches",
        judge: pentagon_long_arches,
        rule: || {
            format!(
                "reproduced when, at each shape's A closest to 1.2, the largest pentagon arch seen has at least {LONG_ARCH} grains (half the paper's ~20: the largest seen grows with the bed and the taps averaged) and more than the largest disk arch, which has fewer than {DISK_ARCH_LIMIT}"
            )
        },
        rests_on: |d| vec![("disks", &d.disks), ("pentagons", &d.pent)],
    },
    Finding {
        key: "arches_fall",
        judge: arches_fall,
        rule: || {
            "reproduced with at least 3 A for each shape when no step of the pentagons' arches between neighbouring A rises by more than 2 combined σ, their arches at the last A are below those at the first by more than 2 combined σ, and the disks' arches peak at the A of their lowest φ".into()
        },
        rests_on: |d| vec![("disks", &d.disks), ("pentagons", &d.pent)],
    },
    Finding {
        key: "anneal_retraces",
        judge: anneal_retraces,
        rule: || {
            format!(
                "reproduced when at most {}% of the anneal's points (those at an A the constant-A curve of their shape has; pentagons against pentagons, any other shape against the disks) deviate from that curve by more than {ANNEAL_SIGMAS} combined σ",
                (ANNEAL_OUTLIERS * 100.0).round()
            )
        },
        rests_on: |d| vec![("pentagons", &d.pent)],
    },
    Finding {
        key: "quench",
        judge: quench,
        rule: || {
            "reproduced when, in the first quench run found, the mean φ over the averaged window (the run's last taps) after the drop is below that before it, and the mean number of arches above (central values)".into()
        },
        rests_on: |_| vec![],
    },
    Finding {
        key: "wide_disks",
        judge: wide_disks,
        rule: || {
            "reproduced with at least 3 A at each dispersion when the dispersion-0.5 disks' lowest φ is at neither end, and its depth below the lower of the two ends is smaller than the dispersion-0.05 disks' depth".into()
        },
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

/// The table of the paper's ten findings: each finding, what our data shows, the rule its
/// verdict applies, and the verdict (markdown cells).
pub fn findings(runs: &[Finished]) -> Vec<(String, String, String, &'static str)> {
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
            (title, shown, (f.rule)(), verdict(ok))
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
        .filter(|r| r.summary.protocol == "seqlimit" && r.class == PENTAGON)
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

/// Finding 6's least largest pentagon arch, grains.
const LONG_ARCH: usize = 10;
/// Finding 6's bound on the largest disk arch, grains ("under 10").
const DISK_ARCH_LIMIT: usize = 10;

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
        (Some(p), Some(d)) => Some(p.1 >= LONG_ARCH && p.1 > d.1 && d.1 < DISK_ARCH_LIMIT),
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

/// Finding 8's deviation, in combined standard errors, beyond which an anneal point is an
/// outlier.
const ANNEAL_SIGMAS: f64 = 3.0;
/// Finding 8's largest fraction of outliers.
const ANNEAL_OUTLIERS: f64 = 0.1;

/// Finding 8's rule on the anneal's deviations (A, deviation in σ) from the constant-A curve.
fn anneal_rule(devs: &[(f64, f64)]) -> bool {
    let outliers = devs.iter().filter(|d| d.1.abs() > ANNEAL_SIGMAS).count();
    (outliers as f64) <= ANNEAL_OUTLIERS * devs.len() as f64 + 1e-9
}

/// Finding 8: annealing retraces the constant-A curve.
fn anneal_retraces(d: &Data) -> Judged {
    let runs = d.runs;
    let pent = &d.pent;
    let disks = &d.disks;
    let mut devs = Vec::new();
    for r in runs.iter().filter(|r| r.summary.protocol == "anneal") {
        let cpts = if r.class == PENTAGON { &pent } else { &disks };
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
    let ok8 = (!devs.is_empty()).then(|| anneal_rule(&devs));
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

#[cfg(test)]
mod rule_tests {
    //! Each finding's rule, on data built just on each side of its threshold.
    use super::*;
    use std::collections::BTreeMap;

    fn v(v: f64, e: f64) -> Val {
        Val { v, e }
    }

    fn pt(a: f64, phi: Val) -> Point {
        Point {
            a,
            phi,
            steady: true,
            ..Default::default()
        }
    }

    fn judge(f: fn(&Data) -> Judged, pent: Vec<Point>, disks: Vec<Point>) -> Option<bool> {
        judge5(f, pent, disks, Vec::new())
    }

    fn judge5(
        f: fn(&Data) -> Judged,
        pent: Vec<Point>,
        disks: Vec<Point>,
        disks5: Vec<Point>,
    ) -> Option<bool> {
        let d = Data {
            runs: &[],
            pent,
            disks,
            disks5,
        };
        f(&d).2
    }

    /// A curve of phi values at A = 1, 2, 3, ... with one error.
    fn curve_of(phis: &[f64], e: f64) -> Vec<Point> {
        phis.iter()
            .enumerate()
            .map(|(k, &p)| pt(1.0 + k as f64, v(p, e)))
            .collect()
    }

    #[test]
    fn every_rule_is_stated() {
        for f in &FINDINGS {
            let rule = (f.rule)();
            assert!(rule.starts_with("reproduced "), "{}: {rule}", f.key);
        }
        assert!((FINDINGS[0].rule)().contains("z within ±3"));
        for f in &FINDINGS {
            assert!(
                !(f.rule)().contains('|'),
                "a pipe would split the table's cell: {}",
                f.key
            );
        }
        assert!(
            (FINDINGS[7].rule)().contains("10%") && (FINDINGS[7].rule)().contains("3 combined σ")
        );
    }

    #[test]
    fn finding_1_needs_every_window_steady() {
        let mut c = curve_of(&[0.7, 0.71, 0.72], 0.001);
        assert_eq!(judge(plateau, c.clone(), vec![]), Some(true));
        c[1].steady = false;
        assert_eq!(judge(plateau, c, vec![]), Some(false));
        assert_eq!(judge(plateau, vec![], vec![]), None);
    }

    #[test]
    fn finding_2_counts_steps_beyond_two_errors() {
        // e = 0.001 per point: two combined errors are 0.00283.
        let ok = curve_of(&[0.700, 0.7025, 0.710], 0.001);
        assert_eq!(judge(pentagon_phi_rises, ok, vec![]), Some(true));
        // A fall of 0.0027 between neighbours is within two errors: still a rise.
        let dip = curve_of(&[0.700, 0.7127, 0.710], 0.001);
        assert_eq!(judge(pentagon_phi_rises, dip, vec![]), Some(true));
        // A fall of 0.0030 is not.
        let fall = curve_of(&[0.700, 0.7130, 0.710], 0.001);
        assert_eq!(judge(pentagon_phi_rises, fall, vec![]), Some(false));
        // Flat within errors from the first A to the last: no rise.
        let flat = curve_of(&[0.700, 0.701, 0.7027], 0.001);
        assert_eq!(judge(pentagon_phi_rises, flat, vec![]), Some(false));
        assert_eq!(
            judge(pentagon_phi_rises, curve_of(&[0.7, 0.8], 0.001), vec![]),
            None
        );
    }

    #[test]
    fn finding_3_needs_an_inner_minimum_below_both_ends() {
        // 2 (e_end + e_min) = 0.004.
        let ok = curve_of(&[0.80, 0.795, 0.7991], 0.001);
        assert_eq!(judge(disk_phi_minimum, vec![], ok), Some(true));
        let shallow = curve_of(&[0.80, 0.795, 0.7989], 0.001);
        assert_eq!(judge(disk_phi_minimum, vec![], shallow), Some(false));
        let at_end = curve_of(&[0.80, 0.79, 0.78], 0.001);
        assert_eq!(judge(disk_phi_minimum, vec![], at_end), Some(false));
    }

    #[test]
    fn finding_4_compares_central_values_at_every_a() {
        let pent = curve_of(&[0.70, 0.71], 0.01);
        assert_eq!(
            judge(disks_denser, pent.clone(), curve_of(&[0.7001, 0.72], 0.01)),
            Some(true)
        );
        assert_eq!(
            judge(disks_denser, pent, curve_of(&[0.6999, 0.72], 0.01)),
            Some(false)
        );
    }

    #[test]
    fn finding_5_sums_the_arches_and_compares_z_at_every_a() {
        let with = |arches: f64, z: f64| {
            let mut p = pt(1.0, v(0.7, 0.001));
            p.arches = v(arches, 0.1);
            p.z = v(z, 0.01);
            p
        };
        let disks = vec![with(30.0, 3.6)];
        assert_eq!(
            judge(pentagons_fewer_arches, vec![with(29.9, 3.5)], disks.clone()),
            Some(true)
        );
        assert_eq!(
            judge(pentagons_fewer_arches, vec![with(30.1, 3.5)], disks.clone()),
            Some(false)
        );
        assert_eq!(
            judge(pentagons_fewer_arches, vec![with(20.0, 3.61)], disks),
            Some(false)
        );
    }

    #[test]
    fn finding_6_needs_long_pentagon_arches_and_short_disk_ones() {
        let largest = |s: usize| {
            let mut p = pt(1.2, v(0.7, 0.001));
            p.n_s = BTreeMap::from([(2, 10.0), (s, 0.01)]);
            p
        };
        let ok =
            |p: usize, d: usize| judge(pentagon_long_arches, vec![largest(p)], vec![largest(d)]);
        assert_eq!(ok(LONG_ARCH, 9), Some(true));
        assert_eq!(
            ok(LONG_ARCH - 1, 5),
            Some(false),
            "below half the paper's ~20"
        );
        assert_eq!(
            ok(LONG_ARCH, DISK_ARCH_LIMIT),
            Some(false),
            "disk arches reach 10"
        );
        assert_eq!(ok(12, 9), Some(true));
    }

    #[test]
    fn finding_7_needs_falling_pentagon_arches_and_the_disks_peak_at_their_least_phi() {
        let with = |a: f64, arches: f64, phi: f64| {
            let mut p = pt(a, v(phi, 0.001));
            p.arches = v(arches, 0.5);
            p
        };
        let disks = vec![
            with(1.0, 20.0, 0.80),
            with(2.0, 25.0, 0.79),
            with(3.0, 22.0, 0.795),
        ];
        // 2 combined errors: 1.41 arches.
        let pent = |mid: f64| {
            vec![
                with(1.0, 30.0, 0.7),
                with(2.0, mid, 0.7),
                with(3.0, 20.0, 0.7),
            ]
        };
        assert_eq!(judge(arches_fall, pent(31.4), disks.clone()), Some(true));
        assert_eq!(judge(arches_fall, pent(31.5), disks.clone()), Some(false));
        let mut off = disks.clone();
        off[2].arches = v(26.0, 0.5);
        assert_eq!(
            judge(arches_fall, pent(25.0), off),
            Some(false),
            "disk peak elsewhere"
        );
    }

    #[test]
    fn finding_8_allows_a_tenth_of_the_points_beyond_three_sigma() {
        let devs = |outliers: usize, n: usize| -> Vec<(f64, f64)> {
            (0..n)
                .map(|k| (1.0, if k < outliers { 3.01 } else { 2.99 }))
                .collect()
        };
        assert!(anneal_rule(&devs(1, 10)));
        assert!(!anneal_rule(&devs(2, 10)));
        assert!(anneal_rule(&devs(0, 10)), "2.99 sigma is not an outlier");
        assert!(!anneal_rule(&devs(1, 9)));
    }

    #[test]
    fn finding_10_needs_an_inner_minimum_shallower_than_the_narrow_disks() {
        let narrow = curve_of(&[0.80, 0.79, 0.80], 0.001);
        let ok = judge5(
            wide_disks,
            vec![],
            narrow.clone(),
            curve_of(&[0.82, 0.8101, 0.82], 0.001),
        );
        assert_eq!(ok, Some(true));
        let deeper = judge5(
            wide_disks,
            vec![],
            narrow.clone(),
            curve_of(&[0.82, 0.8099, 0.82], 0.001),
        );
        assert_eq!(deeper, Some(false));
        let monotonic = judge5(
            wide_disks,
            vec![],
            narrow,
            curve_of(&[0.82, 0.815, 0.81], 0.001),
        );
        assert_eq!(monotonic, Some(false));
    }
}
