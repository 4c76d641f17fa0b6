//! Polygons of growing order approach disks: kernels, and the steady state of a small bed.

mod common;

use archtap::geom::{Vec2, v2};
use archtap::grain::Grain;
use common::*;
use std::f64::consts::PI;

#[test]
fn many_sided_kernels_converge_to_the_disks_like_one_over_n_squared() {
    let poses = [
        (0.3, 1.2, 0.1, 0.7),
        (-0.8, 0.4, 1.3, 2.0),
        (0.05, -1.1, 2.2, 0.4),
        (1.0, 0.9, 0.0, 3.1),
    ];
    let (ra, rb) = (0.5, 0.45);
    let mut last_err = f64::INFINITY;
    for n in [8u32, 16, 32, 64, 128] {
        let bound = (ra + rb) * (1.0 - (PI / n as f64).cos());
        let mut worst: f64 = 0.0;
        for &(x, y, ta, tb) in &poses {
            let (da, db) = (disk(ra, x, y), disk(rb, 0.0, 0.0));
            let (pa, pb) = (poly(n, ra, x, y, ta), poly(n, rb, 0.0, 0.0, tb));
            let (gd, gp) = (da.gap(&db), pa.gap(&pb));
            // A circumscribed polygon lies inside its disk and outside the inscribed one.
            assert!(
                gp >= gd - 1e-12 && gp <= gd + bound + 1e-12,
                "n = {n}: {gp} vs {gd} (bound {bound})"
            );
            worst = worst.max(gp - gd);
            // Slide them into contact along the line of centres: the normals agree to 2 pi / n.
            let dir: Vec2 = (v2(0.0, 0.0) - v2(x, y)).normalize();
            let t = pa.cast(&pb, dir, 10.0, TOL).unwrap();
            let mut touching = pa.clone();
            touching.set_pose(pa.pose().translated(dir * (t - 0.25 * TOL)));
            let c = touching.contact(&pb, TOL).unwrap();
            let angle = c.normal().dot(&(-dir)).clamp(-1.0, 1.0).acos();
            assert!(
                angle <= 2.0 * PI / n as f64 + 1e-9,
                "n = {n}: normal off by {angle}"
            );
        }
        assert!(worst <= bound + 1e-12);
        assert!(
            worst <= last_err + 1e-15,
            "the error does not shrink with n"
        );
        last_err = worst;
    }
    // The bound itself shrinks like 1/n^2: quadrupling when n halves.
    let b = |n: f64| 1.0 - (PI / n).cos();
    assert!((b(32.0) / b(64.0) - 4.0).abs() < 0.01);
}

fn steady_phi(shape: &str, dir: &std::path::Path) -> (f64, f64) {
    let out = dir.join(shape.replace(':', "_"));
    archtap_ok(&[
        "tap",
        "--shape",
        shape,
        "--grains",
        "150",
        "--width",
        "8",
        "--taps",
        "30",
        "--delta",
        "0.05",
        "--last",
        "20",
        "--out",
        out.to_str().unwrap(),
    ]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (
        s["columns"]["phi"]["mean"].as_f64().unwrap(),
        s["columns"]["phi"]["se"].as_f64().unwrap(),
    )
}

#[test]
fn a_small_bed_of_64_gons_packs_like_disks() {
    let d = tempfile::tempdir().unwrap();
    let (p64, e64) = steady_phi("polygon:64", d.path());
    let (pd, ed) = steady_phi("disk", d.path());
    let (p5, e5) = steady_phi("pentagon", d.path());
    let comb = (e64 * e64 + ed * ed).sqrt();
    assert!(
        (p64 - pd).abs() <= 3.0 * comb + 0.002,
        "64-gons {p64} ± {e64}, disks {pd} ± {ed}"
    );
    // ... while pentagons clearly do not.
    assert!(
        pd - p5 > 3.0 * (ed * ed + e5 * e5).sqrt(),
        "disks {pd}, pentagons {p5}"
    );
}
