//! Tier 2: geometric properties on random poses (proptest), with parry2d-f64 as an
//! independent oracle away from contact (its results near zero gap are not trusted; see
//! shared/docs/ecosystem.md).

mod common;

use archtap::geom::{Pose, Sense, Vec2, rotate, v2};
use archtap::grain::{CONE_ANGLE_TOL, Cone, Contact, Disk, Grain, Polygon, PolygonKind, outline};
use archtap::support::gives_support;
use common::*;
use parry2d_f64::math::{Pose as PPose, Vector as PVec};
use parry2d_f64::shape::ConvexPolygon;
use proptest::prelude::*;

fn to_parry(p: &Polygon) -> ConvexPolygon {
    let pts: Vec<PVec> = p.vertices().iter().map(|v| PVec::new(v.x, v.y)).collect();
    ConvexPolygon::from_convex_polyline_unmodified(pts).unwrap()
}

fn moved<G: Grain>(g: &G, angle: f64, shift: Vec2) -> G {
    let p = g.pose();
    let c = rotate(p.centre(), angle) + shift;
    let mut h = g.clone();
    h.set_pose(Pose::new(c.x, c.y, p.angle + angle));
    h
}

fn sides() -> impl Strategy<Value = u32> {
    prop_oneof![3u32..=8, Just(12u32), Just(64u32)]
}

/// The convex hull (counter-clockwise, monotone chain) of `pts`.
fn hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let it: Vec<[f64; 2]> = if pass == 0 {
            pts.clone()
        } else {
            pts.iter().rev().copied().collect()
        };
        for p in it {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 1e-6 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
    }
    h
}

/// Polygon kinds: regular n-gons, and irregular convex outlines (the hulls of 3 to 24 random
/// points, elongated up to 3:1), which the kernels take without their regular shortcuts.
fn kinds() -> impl Strategy<Value = PolygonKind> {
    let outline = (
        proptest::collection::vec((0.0..std::f64::consts::TAU, 0.3..1.0f64), 3..24),
        1.0..3.0f64,
    )
        .prop_filter_map("a degenerate hull", |(pts, stretch)| {
            let raw: Vec<[f64; 2]> = pts
                .iter()
                .map(|&(a, r)| [stretch * r * a.cos(), r * a.sin()])
                .collect();
            let unit = outline::normalise(&hull(raw)).ok()?;
            Some(PolygonKind::from_unit(&unit))
        });
    prop_oneof![sides().prop_map(|n| PolygonKind::new(n).unwrap()), outline]
}

prop_compose! {
    fn pair()(kind in kinds(), ra in 0.25..0.75f64, rb in 0.25..0.75f64,
              xa in -1.5..1.5f64, ya in -1.5..1.5f64, ta in 0.0..7.0f64,
              xb in -1.5..1.5f64, yb in -1.5..1.5f64, tb in 0.0..7.0f64) -> (Polygon, Polygon) {
        (
            Polygon::make(&kind, ra, Pose::new(xa, ya, ta)),
            Polygon::make(&kind, rb, Pose::new(xb, yb, tb)),
        )
    }
}

/// `g` at the pose (x, y, angle).
fn reposed(g: &Polygon, x: f64, y: f64, angle: f64) -> Polygon {
    let mut h = g.clone();
    h.set_pose(Pose::new(x, y, angle));
    h
}

/// Smallest gap met while moving `g` through `steps` poses from `f(0)` to `f(1)` (exclusive).
fn min_gap_along<G: Grain>(g: &G, other: &G, steps: usize, f: impl Fn(&G, f64) -> G) -> f64 {
    (0..steps)
        .map(|k| f(g, k as f64 / steps as f64).gap(other))
        .fold(f64::INFINITY, f64::min)
}

/// 400 cases per property, from a fixed seed unless `PROPTEST_RNG_SEED` is set (then from
/// that one): every run of the suite meets the same cases, and other seeds can be searched.
fn config() -> ProptestConfig {
    let mut c = ProptestConfig::with_cases(400);
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = proptest::test_runner::RngSeed::Fixed(20_261_214);
    }
    c
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn polygon_gap_is_symmetric_and_rigid((a, b) in pair(), phi in 0.0..7.0f64, sx in -1e3..1e3f64, sy in -1e3..1e3f64) {
        let g = a.gap(&b);
        prop_assert!((g - b.gap(&a)).abs() <= 1e-12);
        let (a2, b2) = (moved(&a, phi, v2(sx, sy)), moved(&b, phi, v2(sx, sy)));
        prop_assert!((g - a2.gap(&b2)).abs() <= 1e-9, "{} vs {}", g, a2.gap(&b2));
    }

    /// The gap's direction is its gradient, and (convexity) the gap after any translation
    /// stays above the tangent line: what lets a free-falling group member sleep beside a
    /// resting grain.
    #[test]
    fn gap_direction_bounds_the_gap_along_a_translation((a, b) in pair(), ang in 0.0..7.0f64, t in 0.0..2.0f64) {
        let (g, u) = a.gap_dir(&b);
        // The same gap as Grain::gap everywhere, touching and overlapping included.
        prop_assert!((g - a.gap(&b)).abs() <= 1e-12, "{} vs {}", g, a.gap(&b));
        // Touching: a vertex of B exactly on an edge of A.
        let (e0, e1) = (a.vertices()[0], a.vertices()[1]);
        let mid = (e0 + e1) * 0.5;
        let w = b.vertices()[0];
        let touch = moved(&b, 0.0, mid - w);
        let (tg, _) = a.gap_dir(&touch);
        prop_assert!((tg - a.gap(&touch)).abs() <= 1e-12, "touching: {} vs {}", tg, a.gap(&touch));
        prop_assume!(g > 1e-3);
        prop_assert!((u.norm() - 1.0).abs() <= 1e-12);
        let v = v2(ang.cos(), ang.sin());
        let h = 1e-7;
        let slope = (moved(&a, 0.0, v * h).gap(&b) - g) / h;
        prop_assert!((slope - u.dot(&v)).abs() <= 1e-5, "slope {} against {}", slope, u.dot(&v));
        let later = moved(&a, 0.0, v * t).gap(&b);
        prop_assert!(later >= g + t * u.dot(&v) - 1e-12, "{} below {}", later, g + t * u.dot(&v));
        // The same for disks.
        let (pa, pb) = (a.pose(), b.pose());
        let (da, db) = (disk(0.5, pa.x, pa.y), disk(0.25, pb.x, pb.y));
        let (dg, du) = da.gap_dir(&db);
        if dg > 1e-3 {
            let later = moved(&da, 0.0, v * t).gap(&db);
            prop_assert!(later >= dg + t * du.dot(&v) - 1e-12);
        }
    }

    /// The bounded contact test reports the same contact and a true lower bound on the gap
    /// (the bed skips time-of-impact tests with it).
    #[test]
    fn bounded_contacts_agree_and_bound_the_gap((a, b) in pair(), near in 0.0..1.0f64) {
        // Pull B towards A so that many pairs touch or nearly do.
        let pb = b.pose();
        let c = a.pose().centre() + (pb.centre() - a.pose().centre()) * near;
        let b = reposed(&b, c.x, c.y, pb.angle);
        let (ct, lb) = a.contact_bounded(&b, TOL);
        prop_assert_eq!(ct, a.contact(&b, TOL));
        if ct.is_none() {
            prop_assert!(lb > TOL);
            prop_assert!(lb <= a.gap(&b) + 1e-12, "bound {} above the gap {}", lb, a.gap(&b));
        }
    }

    /// The bounded gap is the gap, exactly, when below the limit (the tap's expansion finds
    /// overlaps with it).
    #[test]
    fn gap_below_a_limit_is_the_gap((a, b) in pair(), near in 0.0..1.0f64, limit in -0.3..0.3f64) {
        let pb = b.pose();
        let c = a.pose().centre() + (pb.centre() - a.pose().centre()) * near;
        let b = reposed(&b, c.x, c.y, pb.angle);
        let g = a.gap(&b);
        prop_assert_eq!(a.gap_below(&b, limit), (g < limit).then_some(g));
        prop_assert_eq!(a.gap_below(&b, -TOL), (g < -TOL).then_some(g));
    }

    #[test]
    fn polygon_gap_agrees_with_parry_away_from_contact((a, b) in pair()) {
        let g = a.gap(&b);
        let (pa, pb) = (to_parry(&a), to_parry(&b));
        let id = PPose::IDENTITY;
        if g > 1e-6 {
            let d = parry2d_f64::query::distance(&id, &pa, &id, &pb).unwrap().distance;
            // Parry's distance (GJK) ends within its own tolerance of the exact one: it was
            // 1.35e-9 above ours for two 64-gons 0.44 apart, where ours matched the least
            // vertex-edge distance to 1e-16 (the saved regression case).
            prop_assert!((d - g).abs() <= 1e-8, "ours {} parry {}", g, d);
        } else if g < -1e-6 {
            prop_assert!(parry2d_f64::query::intersection_test(&id, &pa, &id, &pb).unwrap().intersecting);
        }
    }

    /// The provided methods a shape overrides to answer faster give what their definitions
    /// give (`Grain`'s doc): `touches` is whether a contact is reported, and the capped
    /// release is the release capped, bit for bit, about the contact point of pairs slid
    /// together.
    #[test]
    fn fast_overrides_equal_their_definitions((a, b) in pair(), cap in 0.0..3.0f64) {
        let dir = (b.pose().centre() - a.pose().centre()).normalize();
        if a.gap(&b) > 1e-6 && let Some(t) = a.cast(&b, dir, 10.0, TOL) {
            for back in [0.25 * TOL, 2.0 * TOL] {
                let mut a2 = a.clone();
                a2.set_pose(a.pose().translated(dir * (t - back)));
                let ct = a2.contact(&b, TOL);
                prop_assert_eq!(a2.touches(&b, TOL), ct.is_some());
                let Some(ct) = ct else { continue };
                let q = ct.support_points().next().expect("a contact has a point");
                let p = a2.pivot(q, Some(&b));
                for sense in [Sense::Cw, Sense::Ccw] {
                    let full = a2.release_angle(p, sense, Some(&b), TOL);
                    prop_assert_eq!(a2.release_angle_at(p, sense, Some((&b, &ct)), TOL), full);
                    let capped = a2.release_angle_capped(p, sense, Some((&b, &ct)), TOL, cap);
                    prop_assert_eq!(capped.to_bits(), full.min(cap).to_bits());
                }
            }
        }
    }

    /// The areas a shape may override (`area`, `area_in_band`) equal their definition from
    /// `area_in_rect` (over rectangles with room beside the grain), for polygons (regular and
    /// outlines) and disks, in bands that cut the grain, miss it or hold it whole.
    #[test]
    fn area_overrides_equal_their_definitions((a, _b) in pair(), r in 0.25..0.75f64,
                                              y0 in -1.0..1.0f64, h in 0.0..2.0f64) {
        fn check<G: Grain>(g: &G, y0: f64, h: f64) -> Result<(), TestCaseError> {
            let ((x0, x1), (lo, hi), pad) = (g.x_extent(), g.y_extent(), g.radius());
            let (x0, x1) = (x0 - pad, x1 + pad);
            let whole = g.area_in_rect(x0, lo - pad, x1, hi + pad);
            prop_assert!((g.area() - whole).abs() <= 1e-12 * whole, "{} vs {}", g.area(), whole);
            let (b0, b1) = (g.pose().y + y0, g.pose().y + y0 + h);
            let band = g.area_in_rect(x0, b0, x1, b1);
            prop_assert!((g.area_in_band(b0, b1) - band).abs() <= 1e-12, "{} vs {band}", g.area_in_band(b0, b1));
            Ok(())
        }
        check(&a, y0, h)?;
        check(&disk(r, 0.3, -0.2), y0, h)?;
    }

    #[test]
    fn contacts_are_symmetric((a, b) in pair()) {
        // Slide a onto b so that many cases touch.
        let dir = (b.pose().centre() - a.pose().centre()).normalize();
        if a.gap(&b) > 1e-6 && let Some(t) = a.cast(&b, dir, 10.0, TOL) {
            let mut a2 = a.clone();
            a2.set_pose(a.pose().translated(dir * (t - 0.25 * TOL)));
            let (c1, c2) = (a2.contact(&b, TOL), b.contact(&a2, TOL));
            prop_assert!(c1.is_some() && c2.is_some());
            let (c1, c2) = (c1.unwrap(), c2.unwrap());
            prop_assert!((c1.normal() + c2.normal()).norm() <= 1e-6, "{:?} {:?}", c1.normal(), c2.normal());
            prop_assert!((c1.gap - c2.gap).abs() <= 1e-12);
        }
    }

    /// Whether a contact supports a grain is decided as the contact decides it (the fast
    /// engine asks a resting grain only this of a grain that moved beside it), on pairs slid
    /// together along any direction and on vertices placed on vertices, each nudged by up to
    /// two tolerances either way, in both orders.
    #[test]
    fn support_is_decided_as_the_contact_decides((a, b) in pair(), ang in 0.0..7.0f64,
                                                 k in 0usize..64, l in 0usize..64, off in -2.0..2.0f64) {
        let agree = |p: &Polygon, q: &Polygon| -> Result<(), TestCaseError> {
            for (x, y) in [(p, q), (q, p)] {
                let full = x.contact(y, TOL).is_some_and(|c| gives_support(&c));
                prop_assert_eq!(x.supported_by(y, TOL), full, "{:?} on {:?}", x.pose(), y.pose());
            }
            Ok(())
        };
        let dir = v2(ang.cos(), ang.sin());
        let shifted = |g: &Polygon, d: Vec2| moved(g, 0.0, d);
        // Slid along `dir` from far away onto `a`.
        let far = shifted(&b, a.pose().centre() - b.pose().centre() - dir * 3.0);
        if let Some(t) = far.cast(&a, dir, 10.0, TOL) {
            agree(&a, &shifted(&far, dir * (t + off * TOL)))?;
        }
        // Vertex on vertex, nudged along `dir`.
        let (va, vb) = (a.vertices(), b.vertices());
        let at = va[k % va.len()] - vb[l % vb.len()] + dir * (off * TOL);
        agree(&a, &shifted(&b, at))?;
    }

    /// A point contact's support is decided as its exact normal decides it (the cone's
    /// reversed axis, which `supports` mostly estimates), on cones of every opening up to a
    /// half-plane and a hair beyond, with normals near the threshold and anywhere.
    #[test]
    fn support_of_a_cone_is_decided_by_its_exact_normal(near in any::<bool>(), phi in -3.2..3.2f64,
                                                        k in -300i32..300, open in 0.0..1.0f64,
                                                        shape in 0usize..4) {
        // The normal's angle: anywhere, or with its y within 3e-9 of -CONE_ANGLE_TOL.
        let phi = if near {
            let y = -CONE_ANGLE_TOL + k as f64 * 1e-11;
            if phi > 0.0 { y.asin() } else { std::f64::consts::PI - y.asin() }
        } else {
            phi
        };
        let span = match shape {
            0 => std::f64::consts::PI * open,
            1 => std::f64::consts::PI - 1e-3 * open,
            2 => std::f64::consts::PI + (open - 0.5) * 1e-13,
            _ => std::f64::consts::PI,
        };
        let axis = -v2(phi.cos(), phi.sin());
        let cone = Cone { lo: rotate(axis, -0.5 * span), hi: rotate(axis, 0.5 * span) };
        let c = Contact::in_cone(v2(0.3, -0.2), cone, 0.0);
        let exact = c.normal().y >= -CONE_ANGLE_TOL || c.constrains();
        prop_assert_eq!(c.normal_not_from_above() || c.constrains(), exact, "{:?}, normal {:?}", cone, c.normal());
    }

    #[test]
    fn a_cast_stops_at_first_contact((a, b) in pair(), ang in 0.0..7.0f64) {
        let dir = v2(ang.cos(), ang.sin());
        prop_assume!(a.gap(&b) > 1e-6);
        let max = 5.0;
        match a.cast(&b, dir, max, TOL) {
            Some(t) => {
                let at = |g: &Polygon, s: f64| { let mut h = g.clone(); h.set_pose(g.pose().translated(dir * s)); h };
                let g_hit = at(&a, t).gap(&b);
                prop_assert!(g_hit.abs() <= 1e-9, "gap at hit {:e}", g_hit);
                prop_assert!(min_gap_along(&a, &b, 64, |g, s| at(g, s * t)) >= -1e-9);
                prop_assert!(at(&a, t + 1e-6).gap(&b) < 0.0, "a hair further overlaps");
            }
            None => {
                let at = |g: &Polygon, s: f64| { let mut h = g.clone(); h.set_pose(g.pose().translated(dir * (s * max))); h };
                prop_assert!(min_gap_along(&a, &b, 200, at) >= -1e-9);
            }
        }
    }

    #[test]
    fn a_rotation_stops_at_first_contact((a, b) in pair(), k in 0usize..64, ccw in any::<bool>()) {
        prop_assume!(a.gap(&b) > 1e-6);
        let pivot = a.vertices()[k % a.vertices().len()];
        let sense = if ccw { Sense::Ccw } else { Sense::Cw };
        let turn = |g: &Polygon, th: f64| { let mut h = g.clone(); h.set_pose(g.pose().rotated_about(pivot, sense.sign() * th)); h };
        let max = 2.0;
        match a.rotate_toi(pivot, sense, &b, max, TOL) {
            Some(th) => {
                let g_hit = turn(&a, th).gap(&b);
                prop_assert!(g_hit.abs() <= 1e-8, "gap at hit {:e}", g_hit);
                prop_assert!(min_gap_along(&a, &b, 64, |g, s| turn(g, s * th)) >= -1e-9);
            }
            None => prop_assert!(min_gap_along(&a, &b, 400, |g, s| turn(g, s * max)) >= -1e-9),
        }
    }

    #[test]
    fn disk_rolls_stop_at_first_contact(ra in 0.25..0.75f64, rb in 0.25..0.75f64, rk in 0.25..0.75f64,
                                        ang in 0.0..7.0f64, xk in -2.0..2.0f64, yk in -2.0..2.0f64, ccw in any::<bool>()) {
        let b = disk(rb, 0.0, 0.0);
        let a = disk(ra, (ra + rb) * ang.cos(), (ra + rb) * ang.sin());
        let k = disk(rk, xk, yk);
        prop_assume!(a.gap(&k) > 1e-6 && b.gap(&k) > -1.0);
        let sense = if ccw { Sense::Ccw } else { Sense::Cw };
        let p = a.pivot(v2(0.0, 0.0), Some(&b));
        let turn = |g: &Disk, th: f64| { let mut h = g.clone(); h.set_pose(g.pose().rotated_about(p, sense.sign() * th)); h };
        match a.rotate_toi(p, sense, &k, 3.0, TOL) {
            Some(th) => {
                prop_assert!(turn(&a, th).gap(&k).abs() <= 1e-9);
                prop_assert!(min_gap_along(&a, &k, 64, |g, s| turn(g, s * th)) >= -1e-9);
            }
            None => prop_assert!(min_gap_along(&a, &k, 300, |g, s| turn(g, s * 3.0)) >= -1e-9),
        }
        // The roll keeps the supporter touching.
        prop_assert!(turn(&a, 0.7).gap(&b).abs() <= 1e-12);
    }
}
