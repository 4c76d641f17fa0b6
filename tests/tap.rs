//! Tapping: invariants after every tap, the sequential limit, arches in tapped disks,
//! convergence in delta, reproducibility.

mod common;

use archtap::arches::{find_arches, grain_supports};
use archtap::bed::Bed;
use archtap::engine::tap::{PmdmOrder, TapModel, expand, pmdm};
use archtap::engine::{DepositParams, TapParams, deposit, tap};
use archtap::geom::{Pose, v2};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::observables::measure;
use archtap::shape::ShapeSpec;
use common::{assert_resting_bed, assert_resting_bed_within};

fn small() -> DepositParams {
    DepositParams {
        grains: 200,
        width: 10.0,
        ..Default::default()
    }
}

fn mutual_pairs<G: Grain>(bed: &Bed<G>) -> usize {
    find_arches(&grain_supports(bed)).pairs.len()
}

/// Taps `bed` `taps` times at amplitude `a` and step `delta` under `model`, asserting the
/// resting-bed invariants after every tap, with at most `wedged_percent` of the mobile grains
/// wedged (None: [`assert_resting_bed`]'s bound).
fn tap_and_check_under<G: Grain>(
    mut bed: Bed<G>,
    a: f64,
    delta: f64,
    taps: u64,
    model: TapModel,
    wedged_percent: Option<usize>,
) -> Bed<G> {
    let p = TapParams {
        amplitude: a,
        delta,
        model,
        ..Default::default()
    };
    for k in 1..=taps {
        tap(&mut bed, &p, 9, k).unwrap();
        match wedged_percent {
            Some(w) => assert_resting_bed_within(&mut bed, w),
            None => assert_resting_bed(&mut bed),
        };
    }
    bed
}

fn polygon_bed(n: u32, p: &DepositParams) -> Bed<Polygon> {
    deposit::<Polygon>(
        &ShapeSpec::polygon(n).unwrap(),
        PolygonKind::new(n).unwrap(),
        p,
    )
    .unwrap()
}

/// Under the default model (random picks, wall shake) and the former default
/// (`height+all(0.5)`). Random picks wedge a few more grains against a face: of these 188
/// mobile pentagons, at most 9 after any of the 100 taps at delta 0.1 (6 of 188 squares, 24
/// of 184 triangles), so their bound is 6% (triangles: the usual 20%).
#[test]
fn every_tap_leaves_a_valid_resting_bed() {
    let p = small();
    for model in [TapModel::height_all(), TapModel::default()] {
        let bound = (model.pmdm_order == PmdmOrder::Random).then_some(6);
        let check = |bed, a, delta, taps| tap_and_check_under(bed, a, delta, taps, model, bound);
        tap_and_check_under(
            deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap(),
            1.5,
            0.05,
            100,
            model,
            bound,
        );
        check(polygon_bed(5, &p), 1.5, 0.1, 100);
        check(polygon_bed(4, &p), 2.0, 0.05, 100);
        // Huge steps: every move still stops exactly at contact.
        tap_and_check_under(polygon_bed(3, &p), 1.5, 0.5, 100, model, None);
        // Tiny steps, a few taps.
        check(polygon_bed(5, &p), 1.2, 0.002, 3);
        tap_and_check_under(
            deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap(),
            3.0,
            0.2,
            20,
            model,
            bound,
        );
    }
}

/// Random picks (the plain sweep with its certificates) at the extreme steps: the largest
/// accepted (10 diameters: every fall is cut by a contact or the floor), a large one for
/// disks, and a tiny one for flat-based squares, which stand face to face and slide past
/// each other.
#[test]
fn random_picks_leave_a_valid_resting_bed_at_extreme_steps() {
    let random = TapModel {
        pmdm_order: PmdmOrder::Random,
        ..Default::default()
    };
    let p = DepositParams {
        grains: 120,
        width: 8.0,
        ..Default::default()
    };
    // Whole falls at once wedge more polygons against a face: of these 120 pentagons (111
    // mobile) tapped 6 times at A = 1.5, two seeds, 0 to 9 were wedged at delta 2 and 10
    // under either order, 1 to 7 at delta 0.5, 0 to 5 at delta 0.01 (`docs/converge.md`).
    tap_and_check_under(polygon_bed(5, &p), 1.5, 10.0, 6, random, Some(10));
    tap_and_check_under(
        deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap(),
        3.0,
        5.0,
        6,
        random,
        None,
    );
    let flat = DepositParams {
        dispersion: 0.0,
        base_roughness: 0.0,
        ..p
    };
    tap_and_check_under(polygon_bed(4, &flat), 1.5, 0.001, 1, random, None);
}

#[test]
fn tapped_disks_hold_mutually_supporting_pairs_and_sequential_deposits_none() {
    let mut bed = deposit::<Disk>(&ShapeSpec::disk(), (), &small()).unwrap();
    assert_eq!(mutual_pairs(&bed), 0);
    let p = TapParams {
        amplitude: 1.5,
        delta: 0.02,
        ..Default::default()
    };
    let mut total = 0;
    for k in 1..=20 {
        tap(&mut bed, &p, 3, k).unwrap();
        total += mutual_pairs(&bed);
    }
    assert!(total > 0, "no arches in 20 taps of 200 disks at A = 1.5");
}

/// Raise every mobile grain so that consecutive ones are `gap` apart in height, keeping
/// their order (the paper's sequential limiting case).
fn raise_in_order<G: Grain>(bed: &mut Bed<G>, gap: f64) {
    let mut order: Vec<usize> = (0..bed.len()).filter(|&i| !bed.is_fixed(i)).collect();
    order.sort_by(|&a, &b| bed.grain(a).pose().y.total_cmp(&bed.grain(b).pose().y));
    let top = bed.top();
    for (k, &i) in order.iter().enumerate() {
        let p = bed.grain(i).pose();
        bed.set_pose(i, Pose::new(p.x, top + 2.0 + gap * (k + 1) as f64, p.angle));
    }
}

fn sequential_limit_matches<G: Grain>(mut start: Bed<G>, delta: f64) {
    // One tap first so that the starting order is not the deposit's own.
    tap(
        &mut start,
        &TapParams {
            amplitude: 1.5,
            delta: 0.05,
            ..Default::default()
        },
        5,
        1,
    )
    .unwrap();
    raise_in_order(&mut start, 8.0);
    let mut seq = start.clone();
    let mut order: Vec<usize> = (0..seq.len()).filter(|&i| !seq.is_fixed(i)).collect();
    order.sort_by(|&a, &b| seq.grain(a).pose().y.total_cmp(&seq.grain(b).pose().y));
    for &i in &order {
        seq.settle(i).unwrap();
    }
    let mut fast = start.clone();
    archtap::engine::tap::pmdm_with(
        &mut fast,
        delta,
        0,
        None,
        archtap::engine::tap::Engine::Fast,
    )
    .unwrap();
    let mut pm = start;
    pmdm(&mut pm, delta, 0).unwrap();
    for i in 0..pm.len() {
        assert_eq!(
            pm.grain(i).pose(),
            fast.grain(i).pose(),
            "fast engine, grain {i}"
        );
    }
    for i in 0..pm.len() {
        let (a, b) = (pm.grain(i).pose(), seq.grain(i).pose());
        assert!(
            (a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9,
            "grain {i}: {a:?} vs {b:?}"
        );
        assert_eq!(pm.supports(i), seq.supports(i), "grain {i}");
    }
    assert_eq!(mutual_pairs(&pm), 0, "the sequential limit has no arches");
    assert_resting_bed(&mut pm);
}

#[test]
fn far_apart_grains_deposit_exactly_as_the_sequential_limit() {
    let p = DepositParams {
        grains: 80,
        width: 8.0,
        ..Default::default()
    };
    sequential_limit_matches(deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap(), 0.05);
    sequential_limit_matches(polygon_bed(5, &p), 0.1);
    sequential_limit_matches(polygon_bed(4, &p), 0.37);
}

#[test]
fn expansion_lifts_remove_every_overlap() {
    let mut bed = polygon_bed(5, &small());
    tap(&mut bed, &TapParams::default(), 1, 1).unwrap();
    let lifts = expand(&mut bed, 1.3);
    let tol = bed.tol();
    for i in 0..bed.len() {
        assert!(bed.min_gap(i) >= -tol, "grain {i} overlaps after the lifts");
    }
    // Pentagons do overlap after a pure expansion, so some lifts happen (counted).
    let mut again = polygon_bed(5, &DepositParams { seed: 4, ..small() });
    let total: u64 = (0..5).map(|_| expand(&mut again, 1.5)).sum();
    assert!(lifts + total > 0);
}

/// Steady phi of 200 disks under the height-order PMDM (the former default, `height+all`) at
/// delta = 0.04, 0.02 and 0.01, from the same start, two tap seeds each: it must not depend
/// on delta beyond the seed-to-seed noise (about 0.003 per run here). Under random picks
/// (today's default) delta is the rate at which falling grains drift apart and phi depends
/// on it: the same test there spreads 0.020 (0.744, 0.751, 0.763) and fails.
#[test]
fn steady_phi_does_not_depend_on_delta() {
    let start = deposit::<Disk>(&ShapeSpec::disk(), (), &small()).unwrap();
    let steady = |delta: f64| {
        let p = TapParams {
            amplitude: 1.5,
            delta,
            model: TapModel::height_all(),
            ..Default::default()
        };
        let mut acc = Vec::new();
        for seed in [11, 12] {
            let mut bed = start.clone();
            for k in 1..=120 {
                tap(&mut bed, &p, seed, k).unwrap();
                if k > 20 {
                    acc.push(measure(&mut bed, 1.0, 3.0).phi_bulk.unwrap());
                }
            }
        }
        acc.iter().sum::<f64>() / acc.len() as f64
    };
    let phi = [steady(0.04), steady(0.02), steady(0.01)];
    let spread =
        phi.iter().cloned().fold(f64::MIN, f64::max) - phi.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        spread < 0.006,
        "steady phi at delta 0.04, 0.02, 0.01: {phi:?}, spread {spread}"
    );
}

/// Runs `taps` taps with each engine from `bed`, under the default tap model and under the
/// paper's as written; asserts identical tap statistics, poses (to 1e-9), supports and
/// observables; returns the reference bed of the default model.
fn engines_agree<G: Grain>(bed: &Bed<G>, a: f64, delta: f64, taps: u64) -> Bed<G> {
    engines_agree_under(bed, a, delta, taps, TapModel::as_written());
    engines_agree_under(bed, a, delta, taps, TapModel::default())
}

fn engines_agree_under<G: Grain>(
    bed: &Bed<G>,
    a: f64,
    delta: f64,
    taps: u64,
    model: archtap::engine::tap::TapModel,
) -> Bed<G> {
    use archtap::engine::tap::Engine;
    let run = |engine: Engine| {
        let mut b = bed.clone();
        let p = TapParams {
            amplitude: a,
            delta,
            engine,
            model,
            ..Default::default()
        };
        let stats: Vec<_> = (1..=taps).map(|k| tap(&mut b, &p, 6, k).unwrap()).collect();
        (b, stats)
    };
    let (mut r, rs) = run(Engine::Reference);
    let (mut f, fs) = run(Engine::Fast);
    assert_eq!(rs, fs, "tap statistics differ at A = {a}");
    for i in 0..r.len() {
        let (p, q) = (r.grain(i).pose(), f.grain(i).pose());
        assert!(
            (p.x - q.x).abs() < 1e-9 && (p.y - q.y).abs() < 1e-9,
            "A = {a}, grain {i}: {p:?} vs {q:?}"
        );
        assert_eq!(r.supports(i), f.supports(i), "A = {a}, grain {i}");
    }
    let (mr, mf) = (measure(&mut r, 1.0, 3.0), measure(&mut f, 1.0, 3.0));
    assert_eq!(mr.phi, mf.phi);
    assert_eq!(mr.z, mf.z);
    assert_eq!(mr.arches, mf.arches);
    assert!(f.grid_is_consistent());
    r
}

#[test]
fn the_fast_engine_reproduces_the_reference() {
    // Three amplitudes for disks and pentagons (the fast engine's free-falling group forms
    // and dissolves differently at each), and triangles.
    let p = small();
    let disks = deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap();
    let pentagons = polygon_bed(5, &p);
    for a in [1.2, 1.5, 3.0] {
        engines_agree(&disks, a, 0.02, 3);
        engines_agree(&pentagons, a, 0.02, 3);
    }
    engines_agree(&polygon_bed(3, &p), 1.2, 0.02, 3);
    // The default step and a large one.
    engines_agree(&pentagons, 1.5, 0.01, 2);
    engines_agree(&pentagons, 1.5, 0.3, 3);
}

#[test]
fn the_fast_engine_reproduces_the_reference_on_hand_built_scenes() {
    use archtap::grain::Disk as D;
    use common::{bed_of, disk, poly};
    let pent = || ShapeSpec::polygon(5).unwrap();
    let k5 = || PolygonKind::new(5).unwrap();
    let h = 0.5 * std::f64::consts::PI / 5.0;
    let inr = 0.5 * (std::f64::consts::PI / 5.0).cos() + 1e-12;
    // A pentagon with a vertical face on its left, 0.02 right of a face-down one's vertex.
    let past_x = 2.0 + 0.5 * h.cos() + 0.5 * (2.0 * h).cos() + 0.02;
    // Pentagons: one high above a face, a touching side-by-side pair falling together onto
    // a vertex, a stacked pair (a lifted contact) falling onto the floor, one against the
    // wall over a neighbour, one dropped past a neighbour's vertex.
    // Orientation h puts a face down (and a vertex up); 0 puts a vertical face on the left.
    let scenes: Vec<Vec<Polygon>> = vec![
        vec![poly(5, 0.5, 3.0, inr, h), poly(5, 0.5, 3.0, 6.0, h)],
        vec![
            poly(5, 0.5, 3.0, 0.5, 0.3),
            poly(5, 0.5, 2.55, 4.0, 0.0),
            poly(5, 0.5, 2.55 + 0.5 + inr + 1e-10, 4.0, 0.0),
        ],
        vec![
            poly(5, 0.5, 1.0, inr, h),
            poly(5, 0.5, 3.0, 5.0, h),
            poly(5, 0.5, 3.05, 5.0 + 0.5 + inr + 1e-10, h),
        ],
        vec![poly(5, 0.5, 0.6, 0.46, 0.1), poly(5, 0.5, 0.5, 3.0, 0.7)],
        // Dropped from high above (a member of the free-falling group, asleep under the
        // ceiling), then past a face-down pentagon's side vertex, 0.02 from it: too close
        // to stay in the group, it falls past without tests, by the gap's tangent line.
        vec![poly(5, 0.5, 2.0, inr, h), poly(5, 0.5, past_x, 8.0, 0.0)],
    ];
    // (Level with it, the dropped one's vertical face is 0.02 from that vertex.)
    let level = poly(5, 0.5, past_x, inr + 0.1, 0.0);
    assert!((level.gap(&scenes[4][0]) - 0.02).abs() < 1e-9);
    for (k, grains) in scenes.into_iter().enumerate() {
        let bed = bed_of(pent(), k5(), 6.0, grains, 1);
        for i in 0..bed.len() {
            assert!(
                bed.min_gap(i) >= 0.0,
                "scene {k}: grain {i} overlaps at the start"
            );
        }
        let mut done = bed.clone();
        archtap::engine::tap::pmdm(&mut done, 0.01, 0).unwrap();
        assert_resting_bed(&mut done);
        fast_equals_reference(&bed, 0.01, k);
        fast_equals_reference(&bed, 0.001, k);
    }
    // Disks: a disk over a two-disk pocket, a column of three touching disks, a disk
    // falling beside the wall past a resting one, one dropped past a resting one.
    let scenes: Vec<Vec<D>> = vec![
        vec![
            disk(0.5, 2.0, 0.5),
            disk(0.5, 3.0, 0.5),
            disk(0.5, 2.5, 5.0),
        ],
        vec![
            disk(0.5, 2.0, 0.5),
            disk(0.5, 2.3, 4.0),
            disk(0.5, 2.3, 5.0),
            disk(0.5, 2.3, 6.0),
        ],
        vec![
            disk(0.5, 1.5, 0.5),
            disk(0.5, 0.5, 2.0),
            disk(0.5, 0.52, 6.0),
        ],
        // Dropped from high above, past a resting disk 0.02 from it, onto the floor.
        vec![
            disk(0.5, 1.5, 0.5),
            disk(0.5, 4.0, 0.5),
            disk(0.5, 5.02, 9.0),
        ],
    ];
    for (k, grains) in scenes.into_iter().enumerate() {
        let bed = bed_of(ShapeSpec::disk(), (), 6.0, grains, 1);
        fast_equals_reference(&bed, 0.01, 10 + k);
    }
}

/// One PMDM deposition by each engine from `bed`: identical poses and supports.
fn fast_equals_reference<G: Grain>(bed: &Bed<G>, delta: f64, scene: usize) {
    use archtap::engine::tap::{Engine, pmdm_with};
    let mut r = bed.clone();
    let mut f = bed.clone();
    let a = pmdm_with(&mut r, delta, 0, None, Engine::Reference).unwrap();
    let b = pmdm_with(&mut f, delta, 0, None, Engine::Fast).unwrap();
    assert_eq!(a, b, "scene {scene}: sweeps and moves");
    for i in 0..r.len() {
        assert_eq!(
            r.grain(i).pose(),
            f.grain(i).pose(),
            "scene {scene}, grain {i}"
        );
        assert_eq!(r.supports(i), f.supports(i), "scene {scene}, grain {i}");
    }
    assert!(f.grid_is_consistent());
}

/// Opt-in (about a minute in release: `cargo test --release --test tap -- --ignored`): the
/// fast engine against the reference over 90 taps of the default 1000-pentagon bed at
/// A = 1.1, tapped as `archtap tap` taps it. A bug in the gap direction once made the fast
/// engine leave the reference here from tap 87 on, which the short comparisons above missed.
#[test]
#[ignore = "opt-in: a long run, about a minute in release"]
fn the_fast_engine_reproduces_the_reference_over_a_long_gentle_run() {
    use archtap::engine::tap::Engine;
    let dp = DepositParams::default();
    let bed = polygon_bed(5, &dp);
    let params = |engine| TapParams {
        amplitude: 1.1,
        delta: 0.01,
        engine,
        ..Default::default()
    };
    let (pr, pf) = (params(Engine::Reference), params(Engine::Fast));
    let (mut r, mut f) = (bed.clone(), bed);
    for k in 1..=90 {
        let (sr, sf) = (
            tap(&mut r, &pr, dp.seed, k).unwrap(),
            tap(&mut f, &pf, dp.seed, k).unwrap(),
        );
        assert_eq!(sr, sf, "tap {k}");
    }
    for i in 0..r.len() {
        assert_eq!(r.grain(i).pose(), f.grain(i).pose(), "grain {i}");
        assert_eq!(r.supports(i), f.supports(i), "grain {i}");
    }
}

/// The free-fall certificates behind random picks and step noise (`engine/freefall.rs`)
/// against the reference: the same tap statistics, poses bit for bit, supports and
/// observables, on disks, pentagons, squares (also monodisperse on a flat base, sliding past
/// each other), 64-gons and a high-dispersion pentagon bed, at a gentle,
/// a middle and a strong amplitude, with the wall shake alone and with the all-grain noise,
/// at steps from 0.001 to 0.5, and with step noise under height order.
#[test]
fn free_fall_certificates_reproduce_the_reference() {
    use archtap::engine::tap::{Engine, XNoise};
    fn agree<G: Grain>(bed: &Bed<G>, a: f64, model: TapModel, step_noise: f64, what: &str) {
        agree_at(bed, a, 0.02, model, step_noise, what);
    }
    fn agree_at<G: Grain>(
        bed: &Bed<G>,
        a: f64,
        delta: f64,
        model: TapModel,
        step_noise: f64,
        what: &str,
    ) {
        let run = |engine: Engine| {
            let mut b = bed.clone();
            let p = TapParams {
                amplitude: a,
                delta,
                step_noise,
                engine,
                model,
                ..Default::default()
            };
            let stats: Vec<_> = (1..=2).map(|k| tap(&mut b, &p, 3, k).unwrap()).collect();
            (b, stats)
        };
        let (mut r, rs) = run(Engine::Reference);
        let (mut f, fs) = run(Engine::Fast);
        assert_eq!(rs, fs, "{what}, A = {a}: tap statistics");
        for i in 0..r.len() {
            assert_eq!(
                r.grain(i).pose(),
                f.grain(i).pose(),
                "{what}, A = {a}, grain {i}"
            );
            assert_eq!(r.supports(i), f.supports(i), "{what}, A = {a}, grain {i}");
        }
        let (mr, mf) = (measure(&mut r, 1.0, 3.0), measure(&mut f, 1.0, 3.0));
        assert_eq!(
            (mr.phi, mr.z, mr.arches),
            (mf.phi, mf.z, mf.arches),
            "{what}"
        );
        assert!(f.grid_is_consistent());
    }
    let model = |pmdm_order, x_noise| TapModel {
        pmdm_order,
        x_noise,
        ..Default::default()
    };
    let random = model(PmdmOrder::Random, XNoise::All);
    let p = DepositParams {
        grains: 150,
        width: 8.0,
        ..Default::default()
    };
    let disks = deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap();
    let pentagons = polygon_bed(5, &p);
    for a in [1.2, 1.5, 3.0] {
        agree(&disks, a, random, 0.0, "disks");
        agree(&pentagons, a, random, 0.0, "pentagons");
    }
    agree(&polygon_bed(4, &p), 1.5, random, 0.0, "squares");
    // Monodisperse squares on a flat base stand face to face with vertical sides, their
    // corners level: grains slide past each other and corners pass corners (the sliding
    // certificates, `freefall::Slide`).
    // (300 grains, tapped once first: a smaller or fresher bed meets too few passings to
    // tell a certificate that forgets one.)
    let aligned = DepositParams {
        grains: 300,
        width: 12.0,
        dispersion: 0.0,
        base_roughness: 0.0,
        ..p.clone()
    };
    let mut squares = polygon_bed(4, &aligned);
    let once = TapParams {
        model: random,
        ..Default::default()
    };
    tap(&mut squares, &once, 3, 1).unwrap();
    agree(&squares, 1.5, random, 0.0, "aligned squares");
    agree(
        &squares,
        1.5,
        model(PmdmOrder::Height, XNoise::All),
        0.5,
        "aligned squares, step noise",
    );
    let wide = DepositParams {
        dispersion: 0.6,
        ..p.clone()
    };
    agree(&polygon_bed(5, &wide), 2.0, random, 0.0, "dispersion 0.6");
    agree(
        &disks,
        2.0,
        model(PmdmOrder::Random, XNoise::Wall),
        0.0,
        "disks, wall shake",
    );
    agree(
        &pentagons,
        1.5,
        model(PmdmOrder::Height, XNoise::All),
        0.5,
        "step noise",
    );
    // Many sides (the windowed kernels, and pairs that slide past each other's near-flat
    // sides), and the extreme steps: a thousandth of a diameter (certificates that serve
    // hundreds of visits) and half a diameter (longer than HORIZON: none serves two).
    let few = DepositParams {
        grains: 80,
        ..p.clone()
    };
    agree(&polygon_bed(64, &few), 1.5, random, 0.0, "64-gons");
    let wall = model(PmdmOrder::Random, XNoise::Wall);
    agree_at(&polygon_bed(5, &few), 1.2, 0.001, wall, 0.0, "delta 0.001");
    agree_at(&pentagons, 2.0, 0.5, wall, 0.0, "delta 0.5");
    agree_at(&disks, 2.0, 0.5, wall, 0.0, "disks, delta 0.5");
}

/// The contact rule changes nothing for polygons (their contacts are flat, and `Polygon`
/// answers the rule's blocking questions with the cone's): squares, pentagons and hexagons with
/// dispersion 0.3, deposited and tapped 6 times at A = 1.3 and 2.5 under each rule, end in
/// the same poses bit for bit, with the same supports; disks do not (the rule is for them).
#[test]
fn the_contact_rule_changes_nothing_for_polygons() {
    use archtap::support::ContactRule;
    fn run<G: Grain>(spec: &ShapeSpec, kind: G::Kind, rule: ContactRule) -> Bed<G> {
        let p = DepositParams {
            grains: 150,
            width: 8.0,
            dispersion: 0.3,
            contact_rule: rule,
            ..Default::default()
        };
        let mut bed = deposit::<G>(spec, kind, &p).unwrap();
        for (k, a) in [1.3, 2.5, 1.3, 2.5, 1.3, 2.5].into_iter().enumerate() {
            let t = TapParams {
                amplitude: a,
                ..Default::default()
            };
            tap(&mut bed, &t, 5, k as u64 + 1).unwrap();
        }
        bed
    }
    fn same<G: Grain>(a: &Bed<G>, b: &Bed<G>) -> bool {
        (0..a.len())
            .all(|i| a.grain(i).pose() == b.grain(i).pose() && a.supports(i) == b.supports(i))
    }
    for n in [4, 5, 6] {
        let spec = ShapeSpec::polygon(n).unwrap();
        let kind = PolygonKind::new(n).unwrap();
        let cone = run::<Polygon>(&spec, kind.clone(), ContactRule::Cone);
        let travel = run::<Polygon>(&spec, kind, ContactRule::Travel);
        assert!(same(&cone, &travel), "{n}-gons differ between the rules");
    }
    let cone = run::<Disk>(&ShapeSpec::disk(), (), ContactRule::Cone);
    let travel = run::<Disk>(&ShapeSpec::disk(), (), ContactRule::Travel);
    assert!(!same(&cone, &travel), "disks do not depend on the rule");
}

/// Deposits `grains` grains of catalogue shape `name` and taps them `taps` times at
/// A = 1.2, 1.5 and 3 in turn, asserting the resting-bed invariants (no overlap beyond the
/// tolerance, every grain at rest on supports that touch it, straddle it and hold it) after
/// the deposit and after the last tap.
fn catalogue_shape_rests(name: &str, grains: usize, width: f64, taps: u64) {
    shape_rests(
        name,
        grains,
        width,
        taps,
        DepositParams::default().dispersion,
    );
}

/// [`catalogue_shape_rests`] at the size dispersion `dispersion`.
fn shape_rests(name: &str, grains: usize, width: f64, taps: u64, dispersion: f64) {
    fn go<G: Grain>(spec: &ShapeSpec, kind: G::Kind, p: &DepositParams, taps: u64) {
        let mut bed = deposit::<G>(spec, kind, p).unwrap();
        assert_resting_bed(&mut bed);
        for k in 1..=taps {
            let t = TapParams {
                amplitude: [1.2, 1.5, 3.0][k as usize % 3],
                ..Default::default()
            };
            tap(&mut bed, &t, 3, k).unwrap();
        }
        assert_resting_bed(&mut bed);
    }
    let spec = ShapeSpec::lookup(name).unwrap();
    let p = DepositParams {
        grains,
        width,
        dispersion,
        ..Default::default()
    };
    match archtap::engine::polygon_kind(&spec) {
        None => go::<Disk>(&spec, (), &p, taps),
        Some(kind) => go::<Polygon>(&spec, kind, &p, taps),
    }
}

/// The catalogue's irregular outlines (a 2:1 rectangle, a rhombus, an isosceles triangle, an
/// irregular pentagon), each through a deposit and 100 taps, with the resting-bed invariants
/// after each, at the default dispersion and at 0.5.
#[test]
fn the_catalogue_outlines_rest_through_a_deposit_and_100_taps() {
    for name in [
        "rectangle",
        "rhombus",
        "isosceles-triangle",
        "irregular-pentagon",
    ] {
        let spec = ShapeSpec::lookup(name).unwrap();
        assert!(spec.kind.outline().is_some(), "{name} is an outline");
        catalogue_shape_rests(name, 150, 8.0, 100);
        shape_rests(name, 120, 8.0, 10, 0.5);
    }
}

#[test]
fn every_catalogue_shape_rests_before_and_after_taps() {
    for name in archtap::shape::known_names() {
        catalogue_shape_rests(&name, 200, 10.0, 6);
    }
}

/// The same for many-sided polygons, up to the most sides allowed (their kernels visit
/// only the vertices and edges near a meeting).
#[test]
fn many_sided_polygons_rest_before_and_after_taps() {
    for n in [64, 256, archtap::shape::MAX_SIDES] {
        catalogue_shape_rests(&format!("polygon:{n}"), 150, 8.0, 3);
    }
}

/// Many-sided polygons of widely spread sizes (dispersion 0.5: radii from 0.5 to 1.5 times
/// the mean) rest before and after taps too: the kernels' windows for pairs of very
/// different sizes, grains touching both a wall and a neighbour.
#[test]
fn many_sided_polygons_rest_at_high_dispersion() {
    for n in [64, 256, 512] {
        shape_rests(&format!("polygon:{n}"), 150, 8.0, 3, 0.5);
    }
}

/// Issue 23's check at full size: 1000 grains of every catalogue shape, 100 taps.
#[test]
#[ignore = "opt-in: about two minutes in release"]
fn every_catalogue_shape_rests_before_and_after_100_taps_of_1000_grains() {
    for name in archtap::shape::known_names() {
        catalogue_shape_rests(&name, 1000, 40.0, 100);
    }
}

/// The overlap check of the wall shake and the all-grain noise (`Bed::overlaps_anything`,
/// which stops at the first pair and skips the exact gaps its bounds exclude) decides as the
/// smallest gap does (`min_gap < -tol`), on deposited beds of disks, pentagons and 64-gons
/// whose grains are pushed sideways and down into their neighbours by up to a tenth of a
/// diameter and by a few tolerances, against the walls and the floor too.
#[test]
fn the_overlap_check_decides_as_the_smallest_gap() {
    let p = DepositParams {
        grains: 150,
        width: 8.0,
        ..Default::default()
    };
    fn check<G: Grain>(mut bed: Bed<G>) -> (usize, usize) {
        let tol = bed.tol();
        let (mut overlapping, mut tried) = (0, 0);
        for i in 0..bed.len() {
            let p0 = bed.grain(i).pose();
            // Shifts of up to a tenth of a diameter, and of a few tolerances, which bring
            // touching pairs' gaps to either side of `-tol`.
            for k in 0..20 {
                let a = f64::from(k) * std::f64::consts::FRAC_PI_6;
                let d = if k < 12 {
                    0.1 * f64::from(k % 4) / 3.0
                } else {
                    tol * (0.5 + 0.25 * f64::from(k - 12))
                };
                bed.set_pose(i, p0.translated(v2(d * a.cos(), -d * a.sin().abs())));
                let want = bed.min_gap(i) < -tol;
                assert_eq!(bed.overlaps_anything(i), want, "grain {i}, shift {k}");
                overlapping += usize::from(want);
                tried += 1;
            }
            bed.set_pose(i, p0);
        }
        (overlapping, tried)
    }
    let disks = deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap();
    let (o, t) = check(disks);
    assert!(o > t / 4 && o < t, "disks: {o} of {t} overlapping");
    let (o, t) = check(polygon_bed(5, &p));
    assert!(o > t / 4 && o < t, "pentagons: {o} of {t} overlapping");
    let (o, t) = check(polygon_bed(64, &p));
    assert!(o > t / 4 && o < t, "64-gons: {o} of {t} overlapping");
}
