//! Kernels and whole deposits. `cargo bench --bench kernels`.

use archtap::contact::ContactPoints;
use archtap::engine::{DepositParams, TapParams, deposit, tap};
use archtap::geom::{Pose, Sense, v2};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::ShapeSpec;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

const TOL: f64 = 1e-9;

fn kernels(c: &mut Criterion) {
    let k5 = PolygonKind::new(5).unwrap();
    let a = Polygon::make(&k5, 0.5, Pose::new(0.31, 0.83, 0.4));
    let b = Polygon::make(&k5, 0.48, Pose::new(0.0, 0.0, 1.1));
    let down = v2(0.0, -1.0);
    let pivot = a.vertices()[3];
    c.bench_function("pentagon gap", |bn| {
        bn.iter(|| black_box(&a).gap(black_box(&b)))
    });
    c.bench_function("pentagon contact", |bn| {
        bn.iter(|| black_box(&a).contact(black_box(&b), TOL))
    });
    c.bench_function("pentagon fall toi", |bn| {
        bn.iter(|| black_box(&a).cast(black_box(&b), down, 10.0, TOL))
    });
    c.bench_function("pentagon rotation toi", |bn| {
        bn.iter(|| black_box(&a).rotate_toi(pivot, Sense::Cw, black_box(&b), 3.0, TOL))
    });
    // One PMDM roll step: an arc of 0.01 at a lever of about 0.5.
    c.bench_function("pentagon rotation toi, one step", |bn| {
        bn.iter(|| black_box(&a).rotate_toi(pivot, Sense::Cw, black_box(&b), 0.02, TOL))
    });
    let da = Disk::make(&(), 0.5, Pose::new(0.31, 1.2, 0.0));
    let db = Disk::make(&(), 0.48, Pose::new(0.0, 0.0, 0.0));
    c.bench_function("disk contact", |bn| {
        bn.iter(|| black_box(&da).contact(black_box(&db), TOL))
    });
    c.bench_function("disk fall toi", |bn| {
        bn.iter(|| black_box(&da).cast(black_box(&db), down, 10.0, TOL))
    });
    c.bench_function("disk roll toi", |bn| {
        bn.iter(|| black_box(&da).rotate_toi(v2(2.0, 0.0), Sense::Cw, black_box(&db), 3.0, TOL))
    });
}

/// The pair kernels against the number of sides n (a pair apart, as in `kernels`, and for
/// the contact a pair slid into touch), up to 4096 sides (the kernels take any n;
/// `shape::MAX_SIDES` bounds what the CLI accepts). `cargo bench --bench kernels -- sides`.
fn sides(c: &mut Criterion) {
    let mut g = c.benchmark_group("sides");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_millis(200));
    g.measurement_time(std::time::Duration::from_secs(1));
    for n in [3u32, 5, 8, 16, 32, 64, 128, 256, 1024, 4096] {
        let k = PolygonKind::new(n).unwrap();
        let a = Polygon::make(&k, 0.5, Pose::new(0.31, 0.83, 0.4));
        let b = Polygon::make(&k, 0.48, Pose::new(0.0, 0.0, 1.1));
        let towards = (b.pose().centre() - a.pose().centre()).normalize();
        let t = a.cast(&b, towards, 10.0, TOL).unwrap();
        let mut touching = a.clone();
        touching.set_pose(a.pose().translated(towards * (t - 0.25 * TOL)));
        let pivot = a.vertices()[(3 * n / 5) as usize];
        let down = v2(0.0, -1.0);
        g.bench_function(format!("n={n} gap"), |bn| {
            bn.iter(|| black_box(&a).gap(black_box(&b)))
        });
        g.bench_function(format!("n={n} contact"), |bn| {
            bn.iter(|| black_box(&touching).contact(black_box(&b), TOL))
        });
        g.bench_function(format!("n={n} fall toi"), |bn| {
            bn.iter(|| black_box(&a).cast(black_box(&b), down, 10.0, TOL))
        });
        g.bench_function(format!("n={n} rotation toi, one step"), |bn| {
            bn.iter(|| black_box(&a).rotate_toi(pivot, Sense::Cw, black_box(&b), 0.02, TOL))
        });
        // A roll step as the PMDM makes it: about the contact point of a pair in touch (the
        // pair above overlaps from about 16 sides on, its circumradii summing to more than
        // their distance, so that most vertices of each lie near the other).
        let far = Polygon::make(
            &k,
            0.48,
            Pose::new(0.31 + towards.x * 1.2, 0.83 + towards.y * 1.2, 1.1),
        );
        let t2 = a.cast(&far, towards, 10.0, TOL).unwrap();
        let mut near = a.clone();
        near.set_pose(a.pose().translated(towards * (t2 - 0.25 * TOL)));
        let fc = far.pose().centre();
        let contact = *near
            .vertices()
            .iter()
            .min_by(|p, q| (**p - fc).norm().total_cmp(&(**q - fc).norm()))
            .unwrap();
        g.bench_function(format!("n={n} rotation toi, one step, touching"), |bn| {
            bn.iter(|| black_box(&near).rotate_toi(contact, Sense::Cw, black_box(&far), 0.02, TOL))
        });
        // The same about the pair's own contact point (the pivot a roll takes), which the
        // nearest vertex above need not be: from 17 sides the kernel answers such a pair
        // from the vertices and edges next to the pivot.
        let pivot = match near.contact(&far, TOL).expect("in touch").points() {
            ContactPoints::Point { at, .. } => at,
            ContactPoints::Face { a, .. } => a,
        };
        g.bench_function(
            format!("n={n} rotation toi, about the contact point"),
            |bn| {
                bn.iter(|| {
                    black_box(&near).rotate_toi(pivot, Sense::Cw, black_box(&far), 0.02, TOL)
                })
            },
        );
        g.bench_function(format!("n={n} set pose"), |bn| {
            let mut m = a.clone();
            bn.iter(|| m.set_pose(black_box(Pose::new(0.3, 0.8, 0.41))))
        });
    }
    g.finish();
}

/// One tap of a 400-grain bed (width 15, A = 1.5, delta = 0.01, the default tap model) of
/// n-gons against n, from a deposit tapped twice: `cargo bench --bench kernels -- "sides tap"`.
fn side_taps(c: &mut Criterion) {
    let mut g = c.benchmark_group("sides tap");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_millis(500));
    g.measurement_time(std::time::Duration::from_secs(2));
    let p = DepositParams {
        grains: 400,
        width: 15.0,
        ..Default::default()
    };
    let t = TapParams::default();
    for n in [5u32, 64, 256, 1024, 4096] {
        let spec = ShapeSpec::polygon(n).unwrap();
        let mut bed = deposit::<Polygon>(&spec, PolygonKind::new(n).unwrap(), &p).unwrap();
        for k in 1..=2 {
            tap(&mut bed, &t, 1, k).unwrap();
        }
        g.bench_function(format!("n={n} 400 grains"), |bn| {
            bn.iter_batched(
                || bed.clone(),
                |mut b| tap(&mut b, &t, 1, 3).unwrap(),
                criterion::BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

fn deposits(c: &mut Criterion) {
    let mut g = c.benchmark_group("deposit 1000");
    g.sample_size(20);
    let p = DepositParams::default();
    g.bench_function("disks", |bn| {
        bn.iter(|| deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap())
    });
    let spec = ShapeSpec::polygon(5).unwrap();
    let k5 = PolygonKind::new(5).unwrap();
    g.bench_function("pentagons", |bn| {
        bn.iter(|| deposit::<Polygon>(&spec, k5.clone(), &p).unwrap())
    });
    g.finish();
}

criterion_group!(benches, kernels, sides, side_taps, deposits);
criterion_main!(benches);
