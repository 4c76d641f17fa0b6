//! One tap of a 1000-grain bed at delta = 0.01, for both engines: from a bed tapped five
//! times, and (fast engine) from the steady state, a bed tapped `STEADY` times at the
//! amplitude measured, where long runs spend nearly all their time: that bed's next tap, and
//! the mean of its next `RUN` taps (taps differ in cost; long runs pay the mean).
//! Random-order rows (`--pmdm-order random`, the plain sweep) stand beside them. `cargo
//! bench --bench tap`; the setup prints the elementary moves per tap.

use archtap::bed::Bed;
use archtap::engine::tap::{Engine, PmdmOrder, TapModel};
use archtap::engine::{DepositParams, TapParams, Workspace, deposit, tap, tap_in};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::{ShapeKind, ShapeSpec};
use criterion::{Criterion, criterion_group, criterion_main};
use std::time::{Duration, Instant};

/// Taps after which a 1000-grain bed taps at its steady cost (the cost per tap settles
/// within about 50 taps of the deposit at A = 1.5).
const STEADY: u64 = 100;

/// Consecutive taps timed together by the steady-state "mean" groups.
const RUN: u64 = 10;

/// The deposit of the default parameters, tapped `taps` times with `p`.
fn tapped<G: Grain>(spec: &ShapeSpec, kind: G::Kind, p: &TapParams, taps: u64) -> Bed<G> {
    let mut bed = deposit::<G>(spec, kind, &DepositParams::default()).unwrap();
    for k in 1..=taps {
        tap(&mut bed, p, 1, k).unwrap();
    }
    let mut probe = bed.clone();
    let s = tap(&mut probe, p, 1, taps + 1).unwrap();
    eprintln!(
        "{} after {taps} taps at A = {}: {} moves, {} sweeps per tap",
        spec.name, p.amplitude, s.moves, s.sweeps
    );
    bed
}

fn bench_tap(c: &mut Criterion) {
    // The former default model (`height+all(0.5)`), whose rows `docs/speed.md` logs; the
    // random-order rows below keep its noise.
    let p = TapParams {
        amplitude: 1.5,
        delta: 0.01,
        model: TapModel::height_all(),
        ..Default::default()
    };
    let spec = ShapeSpec::polygon(5).unwrap();
    let kind = PolygonKind::new(5).unwrap();
    let disks = tapped::<Disk>(&ShapeSpec::disk(), (), &p, 5);
    let pent = tapped::<Polygon>(&spec, kind.clone(), &p, 5);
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
        group(
            c,
            &format!("tap 1000 delta=0.01 {name}"),
            &q,
            &disks,
            &pent,
            6,
            1,
        );
    }
    // Random picks (`--pmdm-order random`): the plain sweep with its memos and the free-fall
    // certificates, from the same beds, at both amplitudes, beside the height-order rows.
    for a in [1.5, 3.0] {
        let q = TapParams {
            amplitude: a,
            model: TapModel {
                pmdm_order: PmdmOrder::Random,
                ..p.model
            },
            ..p.clone()
        };
        group(
            c,
            &format!("tap 1000 delta=0.01 random order A={a}"),
            &q,
            &disks,
            &pent,
            6,
            1,
        );
    }
    for a in [1.5, 3.0] {
        let q = TapParams {
            amplitude: a,
            ..p.clone()
        };
        let disks = tapped::<Disk>(&ShapeSpec::disk(), (), &q, STEADY);
        let pent = tapped::<Polygon>(&spec, kind.clone(), &q, STEADY);
        let name = format!("tap 1000 delta=0.01 fast steady A={a}");
        group(c, &name, &q, &disks, &pent, STEADY + 1, 1);
        let name = format!("tap 1000 delta=0.01 fast steady A={a} mean of {RUN}");
        group(c, &name, &q, &disks, &pent, STEADY + 1, RUN);
    }
}

/// One benchmark group timing taps `k` to `k + taps - 1` of each bed with `q`, reported
/// per tap (the beds' clones are not timed).
fn group(
    c: &mut Criterion,
    name: &str,
    q: &TapParams,
    disks: &Bed<Disk>,
    pent: &Bed<Polygon>,
    k: u64,
    taps: u64,
) {
    fn run<G: Grain>(bed: &Bed<G>, q: &TapParams, k: u64, taps: u64, iters: u64) -> Duration {
        let mut total = Duration::ZERO;
        // The fast engine's buffers, kept from tap to tap as a run keeps them.
        let mut ws = Workspace::new();
        for _ in 0..iters {
            let mut b = bed.clone();
            let t = Instant::now();
            for j in k..k + taps {
                tap_in(&mut b, q, 1, j, &mut ws).unwrap();
            }
            total += t.elapsed() / taps as u32;
        }
        total
    }
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    g.bench_function("disks", |b| b.iter_custom(|n| run(disks, q, k, taps, n)));
    g.bench_function("pentagons", |b| b.iter_custom(|n| run(pent, q, k, taps, n)));
    g.finish();
}

/// Outlines from shape files against regular polygons of as many sides: the irregular
/// pentagon of the catalogue beside the regular one, and a 24-vertex outline (a regular
/// 24-gon's vertices pushed in and out by up to 0.3%, which keeps it convex) beside the 24-gon, whose windowed
/// kernels the outline does without. One tap of a 1000-grain bed tapped five times, A = 1.5,
/// under the default tap model (random picks, the wall shake, delta 0.04).
fn bench_outlines(c: &mut Criterion) {
    let p = TapParams {
        amplitude: 1.5,
        ..Default::default()
    };
    let wobbly: Vec<[f64; 2]> = (0..24)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 24.0;
            let r = 1.0 + 0.003 * (if k % 2 == 0 { 1.0 } else { -1.0 }) * ((k % 5) as f64 / 4.0);
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let unit = archtap::grain::outline::normalise(&wobbly).unwrap();
    let outline24 = ShapeSpec {
        name: "outline24".into(),
        kind: ShapeKind::Outline {
            vertices: unit.iter().map(|v| [v.x, v.y]).collect(),
        },
    };
    let mut g = c.benchmark_group("tap 1000 default model outlines");
    g.sample_size(10);
    for (name, spec) in [
        ("pentagon", ShapeSpec::polygon(5).unwrap()),
        (
            "irregular-pentagon",
            ShapeSpec::lookup("irregular-pentagon").unwrap(),
        ),
        ("24-gon", ShapeSpec::polygon(24).unwrap()),
        ("outline of 24", outline24),
    ] {
        let kind = archtap::engine::polygon_kind(&spec).unwrap();
        let bed = tapped::<Polygon>(&spec, kind, &p, 5);
        g.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let mut b = bed.clone();
                    let t = Instant::now();
                    tap(&mut b, &p, 1, 6).unwrap();
                    total += t.elapsed();
                }
                total
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_tap, bench_outlines);
criterion_main!(benches);
