use archtap::engine::{DepositParams, deposit};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::ShapeSpec;

fn check<G: Grain>(name: &str, kind: G::Kind, n: usize) {
    let spec = ShapeSpec::lookup(name).unwrap();
    let p = DepositParams {
        grains: n,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let mut bed = deposit::<G>(&spec, kind, &p).unwrap();
    let el = t.elapsed();
    let mut ming = f64::INFINITY;
    let mut unstable = 0;
    let mut jam = 0;
    for i in 0..bed.len() {
        if bed.is_fixed(i) {
            continue;
        }
        ming = ming.min(bed.min_gap(i));
        if !bed.is_at_rest(i) {
            unstable += 1;
        }
        if bed.supports(i).is_empty() {
            jam += 1;
        }
    }
    println!(
        "{name}: {} grains width {:.3} top {:.3} min gap {:.3e} unstable {unstable} nosup {jam} in {:?}",
        bed.len(),
        bed.width(),
        bed.top(),
        ming,
        el
    );
}

#[test]
fn smoke() {
    check::<Disk>("disk", (), 1000);
    check::<Polygon>("pentagon", PolygonKind::new(5).unwrap(), 1000);
    check::<Polygon>("hexagon", PolygonKind::new(6).unwrap(), 1000);
    check::<Polygon>("triangle", PolygonKind::new(3).unwrap(), 1000);
    check::<Polygon>("square", PolygonKind::new(4).unwrap(), 1000);
}

#[test]
fn diag() {
    let spec = ShapeSpec::lookup("disk").unwrap();
    let p = DepositParams {
        grains: 1000,
        ..Default::default()
    };
    let mut bed = deposit::<Disk>(&spec, (), &p).unwrap();
    let mut shown = 0;
    for i in 0..bed.len() {
        if bed.is_fixed(i) {
            continue;
        }
        if !bed.is_at_rest(i) && shown < 4 {
            shown += 1;
            let c = bed.grain(i).pose();
            println!(
                "grain {i} at {:?} r {} sup {:?}",
                c,
                bed.grain(i).radius(),
                bed.supports(i)
            );
            for (o, ct) in bed.contacts(i) {
                println!(
                    "   {:?} n {:?} gap {:e} cons {} pts {:?}",
                    o,
                    ct.normal,
                    ct.gap,
                    ct.constrains(),
                    ct.support_points().collect::<Vec<_>>()
                );
            }
        }
    }
}
