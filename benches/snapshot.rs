//! The snapshot writer's cost on many-sided beds: `Snapshot::to_json` (one grain per line) and,
//! for comparison, `serde_json`'s pretty printer, on sequential deposits of 400 256-gons and
//! 100 4096-gons. `cargo bench --bench snapshot`; the sizes are printed once per bed.

use archtap::engine::{DepositParams, deposit};
use archtap::grain::{Polygon, PolygonKind};
use archtap::observables::{WALL_MARGIN, WINDOW_MARGIN, measure};
use archtap::shape::ShapeSpec;
use archtap::snapshot::Snapshot;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn bed(n: u32, grains: usize, width: f64) -> Snapshot {
    let params = DepositParams {
        grains,
        width,
        ..Default::default()
    };
    let spec = ShapeSpec::polygon(n).unwrap();
    let mut bed = deposit::<Polygon>(&spec, PolygonKind::new(n).unwrap(), &params).unwrap();
    let obs = measure(&mut bed, WINDOW_MARGIN, WALL_MARGIN);
    Snapshot::from_bed(&bed, &params, obs)
}

fn writer(c: &mut Criterion) {
    let mut g = c.benchmark_group("snapshot writer");
    g.sample_size(10);
    for (n, grains, width) in [(256u32, 400usize, 15.0), (4096, 100, 8.0)] {
        let snap = bed(n, grains, width);
        let ours = snap.to_json();
        let pretty = serde_json::to_string_pretty(&snap).unwrap();
        println!(
            "polygon:{n}, {grains} grains: one grain per line {} bytes, pretty {} bytes",
            ours.len(),
            pretty.len()
        );
        g.bench_with_input(BenchmarkId::new("one grain per line", n), &snap, |b, s| {
            b.iter(|| s.to_json())
        });
        g.bench_with_input(BenchmarkId::new("pretty", n), &snap, |b, s| {
            b.iter(|| serde_json::to_string_pretty(s).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, writer);
criterion_main!(benches);
