//! Arches on hand-built configurations and on tapped beds.

mod common;

use archtap::arches::{find_arches, grain_supports, mutual_graph, support_graph};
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
