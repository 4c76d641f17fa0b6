//! Tier 2/3: whole sequential deposits keep every geometric invariant; seeds reproduce.

mod common;

use archtap::app::deposit_snapshot;
use archtap::bed::{Bed, Owner};
use archtap::engine::{DepositParams, deposit};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::ShapeSpec;
use common::assert_resting_bed;

fn no_mutual_support<G: Grain>(bed: &Bed<G>) {
    for i in 0..bed.len() {
        for o in bed.supports(i) {
            if let Owner::Grain(j) = *o {
                assert!(
                    !bed.supports(j).contains(&Owner::Grain(i)),
                    "grains {i} and {j} support each other"
                );
                assert!(j < i, "sequential grain {i} rests on later grain {j}");
            }
        }
    }
}

fn check_polygon(n: u32, params: &DepositParams) {
    let spec = ShapeSpec::polygon(n).unwrap();
    let mut bed = deposit::<Polygon>(&spec, PolygonKind::new(n).unwrap(), params).unwrap();
    assert_eq!(bed.len(), params.grains);
    assert_resting_bed(&mut bed);
    no_mutual_support(&bed);
}

#[test]
fn thousand_grain_deposits_keep_every_invariant() {
    for seed in [1u64, 2, 3] {
        let p = DepositParams {
            seed,
            ..Default::default()
        };
        let mut bed = deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap();
        assert_resting_bed(&mut bed);
        no_mutual_support(&bed);
        check_polygon(5, &p);
        check_polygon(6, &p);
    }
}

#[test]
fn hard_deposits_tall_piles_high_dispersion_many_sides() {
    // A tall, narrow pile.
    check_polygon(
        5,
        &DepositParams {
            grains: 600,
            width: 4.0,
            ..Default::default()
        },
    );
    let mut tall = deposit::<Disk>(
        &ShapeSpec::disk(),
        (),
        &DepositParams {
            grains: 600,
            width: 3.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert_resting_bed(&mut tall);
    // High dispersion.
    let hd = DepositParams {
        grains: 500,
        width: 20.0,
        dispersion: 0.9,
        ..Default::default()
    };
    check_polygon(5, &hd);
    check_polygon(3, &hd);
    let mut d = deposit::<Disk>(&ShapeSpec::disk(), (), &hd).unwrap();
    assert_resting_bed(&mut d);
    // Triangles, squares, many sides.
    let small = DepositParams {
        grains: 300,
        width: 15.0,
        ..Default::default()
    };
    for n in [3u32, 4, 7, 12, 64] {
        check_polygon(n, &small);
    }
    // No base roughness and no dispersion: a crystal-like start is still valid.
    check_polygon(
        4,
        &DepositParams {
            grains: 300,
            width: 10.0,
            dispersion: 0.0,
            base_roughness: 0.0,
            ..Default::default()
        },
    );
}

#[test]
fn one_seed_gives_one_snapshot() {
    let spec = ShapeSpec::lookup("pentagon").unwrap();
    let p = DepositParams {
        grains: 300,
        width: 15.0,
        ..Default::default()
    };
    let a = deposit_snapshot(&spec, &p).unwrap().to_json();
    let b = deposit_snapshot(&spec, &p).unwrap().to_json();
    assert_eq!(a, b);
    let c = deposit_snapshot(&spec, &DepositParams { seed: 2, ..p })
        .unwrap()
        .to_json();
    assert_ne!(a, c);
}

#[test]
fn sequential_packing_fractions_are_plausible() {
    // Sequential (steepest descent) deposits are loose random packings; the paper's Fig. 3
    // puts pentagons near 0.7 and disks near 0.8. Guard against gross regressions.
    let p = DepositParams::default();
    let disks = deposit_snapshot(&ShapeSpec::disk(), &p)
        .unwrap()
        .observables;
    let pent = deposit_snapshot(&ShapeSpec::lookup("pentagon").unwrap(), &p)
        .unwrap()
        .observables;
    let (pd, pp) = (disks.phi.unwrap(), pent.phi.unwrap());
    assert!((0.76..0.86).contains(&pd), "disks phi {pd}");
    assert!((0.64..0.76).contains(&pp), "pentagons phi {pp}");
    assert!(pd > pp);
    // Every sequential grain rests on two supports or a spanning face: <z> near 3-4.
    assert!((3.0..4.6).contains(&disks.z.unwrap()), "{:?}", disks.z);
    assert!((2.8..4.6).contains(&pent.z.unwrap()), "{:?}", pent.z);
}

/// `Bed::top_circle`, which reads only the grid's top rows, is the highest circumcircle top
/// of the grains the grid holds, exactly: for disks of radii 0.05 to 0.5 scattered over
/// 40 diameters of height (a lower row's grain often reaches higher than every grain of the
/// row above), as grains are detached one by one (the fast engine's members), highest
/// centre first.
#[test]
fn top_circle_is_the_highest_circle_held() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let grains: Vec<Disk> = (0..400)
        .map(|_| {
            common::disk(
                rng.random_range(0.05..0.5),
                rng.random_range(0.5..9.5),
                rng.random_range(0.0..40.0),
            )
        })
        .collect();
    let mut bed = common::bed_of(ShapeSpec::disk(), (), 10.0, grains, 0);
    let mut held = vec![true; bed.len()];
    let naive = |bed: &Bed<Disk>, held: &[bool]| {
        (0..bed.len())
            .filter(|&j| held[j])
            .map(|j| bed.grain(j).pose().y + bed.grain(j).radius())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut order: Vec<usize> = (0..bed.len()).collect();
    order.sort_by(|&a, &b| bed.grain(b).pose().y.total_cmp(&bed.grain(a).pose().y));
    for &j in &order {
        assert_eq!(
            bed.top_circle(),
            naive(&bed, &held),
            "before detaching grain {j}"
        );
        bed.detach(j);
        held[j] = false;
    }
    assert_eq!(bed.top_circle(), f64::NEG_INFINITY);
}
