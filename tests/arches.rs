//! Arches on hand-built configurations and on tapped beds.

mod common;

use archtap::arches::{
    ArchBins, ArchGeometry, arch_shapes, find_arches, grain_supports, mutual_graph, support_graph,
};
use archtap::bed::{Owner, Step};
use archtap::engine::{DepositParams, TapParams, deposit, tap};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::ShapeSpec;
use common::*;
use std::f64::consts::PI;

#[test]
fn two_disks_leaning_on_each_other_over_a_gap_form_one_arch() {
    // Base disks at x = 1 and 3.4 leave a gap; two disks at equal height touch each other
    // side to side and each rests on one base disk.
    let h = 0.5 + 0.51f64.sqrt();
    let grains = vec![
        disk(0.5, 1.0, 0.5),
        disk(0.5, 3.4, 0.5),
        disk(0.5, 1.7, h),
        disk(0.5, 2.7, h),
    ];
    let mut bed = bed_of(ShapeSpec::disk(), (), 4.4, grains, 2);
    assert_eq!(bed.step(2, None).unwrap(), Step::Rest);
    assert_eq!(bed.step(3, None).unwrap(), Step::Rest);
    assert_eq!(bed.supports(2), &[Owner::Grain(0), Owner::Grain(3)]);
    assert_eq!(bed.supports(3), &[Owner::Grain(2), Owner::Grain(1)]);
    let set = find_arches(&grain_supports(&bed));
    assert_eq!(set.arches, vec![vec![2, 3]]);
    assert_eq!(set.pairs, vec![(2, 3)]);
}

#[test]
fn the_two_leaning_disks_span_their_footings() {
    let h = 0.5 + 0.51f64.sqrt();
    let grains = vec![
        disk(0.5, 1.0, 0.5),
        disk(0.5, 3.4, 0.5),
        disk(0.5, 1.7, h),
        disk(0.5, 2.7, h),
    ];
    let mut bed = bed_of(ShapeSpec::disk(), (), 4.4, grains, 2);
    bed.settle(2).unwrap();
    bed.settle(3).unwrap();
    let shapes = arch_shapes(&bed, &find_arches(&grain_supports(&bed)));
    assert_eq!(shapes.len(), 1);
    // Footings at the midpoints of the centres of each leaning disk and its base disk.
    approx::assert_abs_diff_eq!(shapes[0].span, 3.05 - 1.35, epsilon = 1e-9);
    approx::assert_abs_diff_eq!(shapes[0].height, 0.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(shapes[0].density().unwrap(), 2.0 / 1.7, epsilon = 1e-8);
}

/// A hand-built arch of three unit disks: a rising and a falling link at `tilt` from the
/// horizontal, the outer two resting on base disks 0.7 out and sqrt(0.51) down.
fn three_disk_arch(tilt: f64) -> archtap::bed::Bed<Disk> {
    let (c, s) = (tilt.cos(), tilt.sin());
    let (dx, dy) = (0.7, 0.51f64.sqrt());
    let l = (2.0, 0.5 + dy);
    let m = (l.0 + c, l.1 + s);
    let r = (m.0 + c, m.1 - s);
    let grains = vec![
        disk(0.5, l.0 - dx, 0.5),
        disk(0.5, r.0 + dx, 0.5),
        disk(0.5, l.0, l.1),
        disk(0.5, m.0, m.1),
        disk(0.5, r.0, r.1),
    ];
    let mut bed = bed_of(ShapeSpec::disk(), (), r.0 + dx + 1.0, grains, 2);
    bed.set_supports(2, vec![Owner::Grain(0), Owner::Grain(3)]);
    bed.set_supports(3, vec![Owner::Grain(2), Owner::Grain(4)]);
    bed.set_supports(4, vec![Owner::Grain(3), Owner::Grain(1)]);
    bed
}

#[test]
fn a_hand_built_arch_of_three_disks_has_its_known_span_height_and_density() {
    for tilt in [0.0, 10f64.to_radians(), 25f64.to_radians()] {
        let mut bed = three_disk_arch(tilt);
        for i in 0..bed.len() {
            assert!(bed.min_gap(i) > -TOL, "tilt {tilt}: grain {i} overlaps");
        }
        let set = find_arches(&grain_supports(&bed));
        assert_eq!(set.arches, vec![vec![2, 3, 4]]);
        let shapes = arch_shapes(&bed, &set);
        // Footings halfway between each outer disk and its base disk: 0.35 outside each.
        let span = 2.0 * tilt.cos() + 0.7;
        approx::assert_abs_diff_eq!(shapes[0].span, span, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(shapes[0].height, tilt.sin(), epsilon = 1e-12);
        approx::assert_abs_diff_eq!(shapes[0].density().unwrap(), 3.0 / span, epsilon = 1e-8);
        assert_eq!(shapes[0].size, 3);
        // The same through measure(): its means are this one arch's values.
        let obs = archtap::observables::measure(&mut bed, 0.0, 0.0);
        approx::assert_abs_diff_eq!(obs.mean_arch_span.unwrap(), span, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(obs.mean_arch_height.unwrap(), tilt.sin(), epsilon = 1e-12);
    }
}

#[test]
fn a_hand_built_arch_of_five_pentagons_spans_the_die_between_its_walls() {
    // Pentagons turned so that a face is vertical on the right (vertices at -36 + 72 k
    // degrees): each one's leftmost vertex touches the previous one's right face, the first
    // touches the left wall, the last's face lies on the right wall.
    let r = 0.5;
    let c36 = (PI / 5.0).cos();
    let pitch = r + r * c36;
    let y = 2.0;
    let grains: Vec<Polygon> = (0..5)
        .map(|k| poly(5, r, r + pitch * k as f64, y, -PI / 5.0))
        .collect();
    let w = r + 4.0 * pitch + r * c36;
    let mut bed = bed_of(
        ShapeSpec::polygon(5).unwrap(),
        PolygonKind::new(5).unwrap(),
        w,
        grains,
        0,
    );
    for i in 0..5 {
        assert!(bed.min_gap(i) > -TOL, "grain {i} overlaps");
        let left = if i == 0 {
            Owner::Left
        } else {
            Owner::Grain(i - 1)
        };
        let right = if i == 4 {
            Owner::Right
        } else {
            Owner::Grain(i + 1)
        };
        bed.set_supports(i, vec![left, right]);
    }
    let set = find_arches(&grain_supports(&bed));
    assert_eq!(set.arches, vec![vec![0, 1, 2, 3, 4]]);
    let shapes = arch_shapes(&bed, &set);
    approx::assert_abs_diff_eq!(shapes[0].span, w, epsilon = 1e-9);
    approx::assert_abs_diff_eq!(shapes[0].height, 0.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(shapes[0].density().unwrap(), 5.0 / w, epsilon = 1e-8);
    // Binned: one arch in the span bin holding w, averaged over one configuration.
    let g = ArchGeometry::over([ArchBins::of(&shapes)].iter()).unwrap();
    let k = (w / g.span.bin).floor() as usize;
    assert_eq!(g.span.counts.len(), k + 1);
    assert_eq!(g.span.counts[k], 1.0);
    assert_eq!(g.span.counts.iter().sum::<f64>(), 1.0);
    assert_eq!(g.height.counts, vec![1.0]);
}

#[test]
fn a_polygon_on_a_face_spanning_its_centre_has_one_supporter_and_no_arch() {
    let r = 0.5;
    let inr = r * (PI / 5.0).cos();
    // A flat-topped pentagon, and a flat-bottomed one resting on it face to face.
    let grains = vec![
        poly(5, r, 2.0, inr, -PI / 10.0),
        poly(5, r, 2.05, 3.0 * inr, PI / 10.0),
    ];
    let mut bed = bed_of(
        ShapeSpec::polygon(5).unwrap(),
        PolygonKind::new(5).unwrap(),
        4.0,
        grains,
        1,
    );
    let p = bed.grain(1).pose();
    bed.set_pose(1, archtap::geom::Pose::new(p.x, p.y + 0.25 * TOL, p.angle));
    assert_eq!(bed.step(1, None).unwrap(), Step::Rest);
    assert_eq!(bed.supports(1), &[Owner::Grain(0)]);
    assert!(find_arches(&grain_supports(&bed)).arches.is_empty());
}

#[test]
fn a_grain_held_by_a_wall_and_a_neighbour_is_in_no_arch() {
    let grains = vec![disk(0.5, 1.3, 0.5), disk(0.5, 0.6, 3.0)];
    let mut bed = bed_of(ShapeSpec::disk(), (), 6.0, grains, 1);
    bed.settle(1).unwrap();
    let sup = bed.supports(1).to_vec();
    assert!(
        sup.contains(&Owner::Left) && sup.contains(&Owner::Grain(0)),
        "{sup:?}"
    );
    assert_eq!(grain_supports(&bed)[1], vec![0]);
    assert!(find_arches(&grain_supports(&bed)).arches.is_empty());
}

fn check_tapped<G: Grain>(mut bed: archtap::bed::Bed<G>, a: f64) -> usize {
    assert!(
        find_arches(&grain_supports(&bed)).arches.is_empty(),
        "a sequential deposit has no arches"
    );
    let p = TapParams {
        amplitude: a,
        delta: 0.05,
        ..Default::default()
    };
    let mut seen = 0;
    for k in 1..=15 {
        tap(&mut bed, &p, 2, k).unwrap();
        let sup = grain_supports(&bed);
        let s = support_graph(&sup);
        let m = mutual_graph(&s);
        for e in m.edge_indices() {
            let (x, y) = m.edge_endpoints(e).unwrap();
            assert!(
                s.contains_edge(x, y) && s.contains_edge(y, x),
                "mutual edges are two-way"
            );
        }
        let set = find_arches(&sup);
        for arch in &set.arches {
            assert!(arch.len() >= 2);
            for &g in arch {
                assert!(!bed.is_fixed(g), "base grain {g} in an arch");
            }
        }
        // Arches partition their grains.
        let mut all: Vec<usize> = set.arches.iter().flatten().copied().collect();
        let n = all.len();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), n);
        seen += set.arches.len();
    }
    seen
}

#[test]
fn tapped_beds_have_arches_that_are_mutual_and_never_hold_base_grains() {
    let p = DepositParams {
        grains: 250,
        width: 12.0,
        ..Default::default()
    };
    let d = check_tapped(deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap(), 1.5);
    let k5 = PolygonKind::new(5).unwrap();
    let q = check_tapped(
        deposit::<Polygon>(&ShapeSpec::polygon(5).unwrap(), k5, &p).unwrap(),
        1.2,
    );
    assert!(d > 0 && q > 0, "disks {d}, pentagons {q} arches in 15 taps");
}

#[test]
fn a_tapped_run_reports_arch_geometry_in_its_series_summary_and_snapshot() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    archtap_ok(&[
        "tap",
        "--shape",
        "pentagon",
        "--grains",
        "200",
        "--width",
        "10",
        "--taps",
        "6",
        "--last",
        "4",
        "--amplitude",
        "1.5",
        "--delta",
        "0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    let series =
        archtap::output::Series::read(&out.join("series.csv")).expect("the run wrote a series");
    let col = |name: &str| series.columns.iter().position(|c| c == name).unwrap();
    let (arches, span, height) = (
        col("arches"),
        col("mean_arch_span"),
        col("mean_arch_height"),
    );
    for r in &series.rows {
        assert!(r[arches] > 0.0, "a tapped pentagon bed has arches");
        // Two leaning grains stand at least about a diameter apart at their footings.
        assert!(r[span] > 0.8 && r[span] < 10.0, "span {}", r[span]);
        assert!(
            r[height] >= 0.0 && r[height] < r[span],
            "height {}",
            r[height]
        );
    }
    // The final snapshot's arches give the last row's means.
    let snap: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("final.json")).unwrap()).unwrap();
    let shapes = snap["observables"]["arch_shapes"].as_array().unwrap();
    assert_eq!(shapes.len() as f64, series.rows[5][arches]);
    let mean: f64 = shapes
        .iter()
        .map(|a| a["span"].as_f64().unwrap())
        .sum::<f64>()
        / shapes.len() as f64;
    approx::assert_relative_eq!(mean, series.rows[5][span], max_relative = 1e-12);
    // The summary's distributions count every arch of the averaged taps once per bin.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let mean_arches: f64 = series.rows[2..].iter().map(|r| r[arches]).sum::<f64>() / 4.0;
    for d in ["span", "height", "grains_per_span"] {
        let g = &summary["arch_geometry"][d];
        let total: f64 = g["counts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_f64().unwrap())
            .sum();
        approx::assert_relative_eq!(total, mean_arches, max_relative = 1e-12);
        assert!(g["bin"].as_f64().unwrap() > 0.0);
    }
    // analyze reports the same means.
    let text = archtap_ok(&["analyze", out.join("final.json").to_str().unwrap()]);
    let line = text
        .lines()
        .find(|l| l.starts_with("mean_arch_span"))
        .unwrap();
    let v: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    approx::assert_abs_diff_eq!(v, mean, epsilon = 1e-6);
}
