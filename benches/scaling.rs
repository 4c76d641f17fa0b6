//! Cost against bed size: one sequential deposit and one tap (A = 1.5, delta = 0.01, from a
//! tapped bed, default fast engine) for disks and pentagons, N from 250 to 16000, the die
//! width growing as sqrt(N) (so the bed height does too). `cargo bench --bench scaling`.

use archtap::bed::Bed;
use archtap::engine::{DepositParams, TapParams, deposit, tap};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::ShapeSpec;
use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};

/// Die width for N grains keeping the paper's aspect (1000 grains, 40 wide).
fn params(n: usize) -> DepositParams {
    DepositParams {
        grains: n,
        width: 40.0 * (n as f64 / 1000.0).sqrt(),
        ..Default::default()
    }
}

fn tapped<G: Grain>(spec: &ShapeSpec, kind: G::Kind, n: usize, p: &TapParams) -> Bed<G> {
    let mut bed = deposit::<G>(spec, kind, &params(n)).unwrap();
    for k in 1..=3 {
        tap(&mut bed, p, 1, k).unwrap();
    }
    bed
}

fn scaling(c: &mut Criterion) {
    let k5 = PolygonKind::new(5).unwrap();
    let pent = ShapeSpec::polygon(5).unwrap();
    let mut g = c.benchmark_group("deposit");
    g.sample_size(10);
    for n in [250usize, 1000, 4000, 16000] {
        g.bench_with_input(BenchmarkId::new("disks", n), &n, |b, &n| {
            b.iter(|| deposit::<Disk>(&ShapeSpec::disk(), (), &params(n)).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("pentagons", n), &n, |b, &n| {
            b.iter(|| deposit::<Polygon>(&pent, k5.clone(), &params(n)).unwrap())
        });
    }
    g.finish();
    let p = TapParams {
        amplitude: 1.5,
        delta: 0.01,
        ..Default::default()
    };
    let mut g = c.benchmark_group("tap");
    g.sample_size(10);
    for n in [250usize, 1000, 4000, 16000] {
        let disks = tapped::<Disk>(&ShapeSpec::disk(), (), n, &p);
        g.bench_with_input(BenchmarkId::new("disks", n), &n, |b, _| {
            b.iter_batched(
                || disks.clone(),
                |mut bed| tap(&mut bed, &p, 1, 4).unwrap(),
                BatchSize::LargeInput,
            )
        });
        let pents = tapped::<Polygon>(&pent, k5.clone(), n, &p);
        g.bench_with_input(BenchmarkId::new("pentagons", n), &n, |b, _| {
            b.iter_batched(
                || pents.clone(),
                |mut bed| tap(&mut bed, &p, 1, 4).unwrap(),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, scaling);
criterion_main!(benches);
