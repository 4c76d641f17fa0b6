//! Kernels and whole deposits. `cargo bench --bench kernels`.

use archtap::engine::{DepositParams, deposit};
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

criterion_group!(benches, kernels, deposits);
criterion_main!(benches);
