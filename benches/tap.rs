//! One tap of a 1000-grain bed at delta = 0.01, from a tapped bed, for both engines.
//! `cargo bench --bench tap`; the setup prints the elementary moves per tap.

use archtap::bed::Bed;
use archtap::engine::tap::Engine;
use archtap::engine::{DepositParams, TapParams, deposit, tap};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::ShapeSpec;
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

fn tapped<G: Grain>(spec: &ShapeSpec, kind: G::Kind, p: &TapParams) -> Bed<G> {
    let mut bed = deposit::<G>(spec, kind, &DepositParams::default()).unwrap();
    for k in 1..=5 {
        tap(&mut bed, p, 1, k).unwrap();
    }
    let mut probe = bed.clone();
    let s = tap(&mut probe, p, 1, 6).unwrap();
    eprintln!(
        "{}: {} moves, {} sweeps per tap",
        spec.name, s.moves, s.sweeps
    );
    bed
}

fn bench_tap(c: &mut Criterion) {
    let p = TapParams {
        amplitude: 1.5,
        delta: 0.01,
        ..Default::default()
    };
    let disks = tapped::<Disk>(&ShapeSpec::disk(), (), &p);
    let spec = ShapeSpec::polygon(5).unwrap();
    let pent = tapped::<Polygon>(&spec, PolygonKind::new(5).unwrap(), &p);
    for (name, engine, a) in [
        ("reference", Engine::Reference, 1.5),
        ("fast", Engine::Fast, 1.5),
        ("fast A=3", Engine::Fast, 3.0),
    ] {
        let q = TapParams {
            engine,
            amplitude: a,
            ..p.clone()
        };
        let mut g = c.benchmark_group(format!("tap 1000 delta=0.01 {name}"));
        g.sample_size(10);
        g.bench_function("disks", |b| {
            b.iter_batched(
                || disks.clone(),
                |mut bed| tap(&mut bed, &q, 1, 6).unwrap(),
                BatchSize::LargeInput,
            )
        });
        g.bench_function("pentagons", |b| {
            b.iter_batched(
                || pent.clone(),
                |mut bed| tap(&mut bed, &q, 1, 6).unwrap(),
                BatchSize::LargeInput,
            )
        });
        g.finish();
    }
}

criterion_group!(benches, bench_tap);
criterion_main!(benches);
