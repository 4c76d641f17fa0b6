use archtap::engine::{DepositParams, TapParams, deposit, tap};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::observables::measure;
use archtap::shape::ShapeSpec;
fn go<G: Grain>(name: &str, kind: G::Kind, a: f64, taps: u64) {
    let p = DepositParams::default();
    let mut bed = deposit::<G>(&ShapeSpec::lookup(name).unwrap(), kind, &p).unwrap();
    let tp = TapParams {
        amplitude: a,
        ..Default::default()
    };
    for k in 1..=taps {
        let t = std::time::Instant::now();
        let s = tap(&mut bed, &tp, 1, k).unwrap();
        let el = t.elapsed();
        let o = measure(&mut bed, 3.0);
        println!(
            "{name} A={a} tap {k}: {:?} {:.1} ms phi {:?} z {:?}",
            s,
            el.as_secs_f64() * 1e3,
            o.phi,
            o.z
        );
    }
}
fn main() {
    let taps = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(3);
    go::<Disk>("disk", (), 1.5, taps);
    go::<Polygon>("pentagon", PolygonKind::new(5).unwrap(), 1.5, taps);
}
