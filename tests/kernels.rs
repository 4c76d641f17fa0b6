//! Tier 1: exact kernels on hand-built hard cases.

mod common;

use approx::assert_relative_eq;
use archtap::bed::{Owner, Step};
use archtap::geom::{Pose, Sense, v2};
use archtap::grain::{Boundary, ContactPoints, Grain};
use archtap::shape::ShapeSpec;
use common::*;
use std::f64::consts::PI;

const DOWN: archtap::geom::Vec2 = archtap::geom::Vec2::new(0.0, -1.0);

/// Pentagon orientations: flat bottom (a vertex on top) and flat top (a vertex at the bottom).
const FLAT_BOTTOM: f64 = PI / 10.0;
const FLAT_TOP: f64 = -PI / 10.0;
const R: f64 = 0.5;

fn inradius5() -> f64 {
    R * (PI / 5.0).cos()
}

#[test]
fn face_on_face_fall_stops_at_contact_with_a_face() {
    let b = poly(5, R, 0.0, 0.0, FLAT_TOP);
    let mut a = poly(5, R, 0.1, 3.0, FLAT_BOTTOM);
    let t = a.cast(&b, DOWN, 10.0, TOL).unwrap();
    assert_relative_eq!(t, 3.0 - 2.0 * inradius5(), epsilon = 1e-12);
    a.set_pose(a.pose().translated(v2(0.0, -(t - 0.25 * TOL))));
    let g = a.gap(&b);
    assert!((0.0..=TOL).contains(&g), "gap {g:e}");
    let c = a.contact(&b, TOL).unwrap();
    assert!(matches!(c.points(), ContactPoints::Face { .. }), "{c:?}");
    assert_relative_eq!(c.normal(), v2(0.0, 1.0), epsilon = 1e-12);
    assert!(c.constrains());
    // A hair further overlaps.
    let mut deeper = a.clone();
    deeper.set_pose(a.pose().translated(v2(0.0, -TOL)));
    assert!(deeper.gap(&b) < 0.0);
    // The two centres sit 2 R cos 36 = 0.809 diameters apart: the paper's "about 0.8".
    assert_relative_eq!(a.pose().y - b.pose().y, 0.809017, epsilon = 1e-5);
}

#[test]
fn vertex_on_vertex_contact_blocks_the_fall_and_balances() {
    let b = poly(5, R, 0.0, 0.0, FLAT_BOTTOM); // vertex up
    let a = poly(5, R, 0.0, 3.0, FLAT_TOP); // vertex down
    let t = a.cast(&b, DOWN, 10.0, TOL).unwrap();
    assert_relative_eq!(t, 2.0, epsilon = 1e-12);
    let mut bed = bed_of(
        ShapeSpec::lookup("pentagon").unwrap(),
        archtap::grain::PolygonKind::new(5).unwrap(),
        10.0,
        vec![b.translated(5.0, 1.0), a.translated(5.0, 1.0)],
        1,
    );
    let first = bed.step(1, None).unwrap();
    assert!(matches!(first, Step::Fell(_)));
    let (_, ct) = bed
        .contacts(1)
        .into_iter()
        .find(|(o, _)| *o == Owner::Grain(0))
        .unwrap();
    assert!(matches!(ct.points(), ContactPoints::Point { .. }));
    assert!(
        ct.constrains(),
        "a vertex resting on a vertex blocks the fall"
    );
    // Straight above: balanced, at rest on a single support.
    assert_eq!(bed.step(1, None).unwrap(), Step::Rest);
    assert_eq!(bed.supports(1), &[Owner::Grain(0)]);
}

/// Offsets helper for polygons in tests.
trait Shifted {
    fn translated(&self, dx: f64, dy: f64) -> Self;
}
impl<G: Grain> Shifted for G {
    fn translated(&self, dx: f64, dy: f64) -> Self {
        let mut g = self.clone();
        g.set_pose(g.pose().translated(v2(dx, dy)));
        g
    }
}

#[test]
fn nearly_parallel_faces_on_both_sides_of_the_tolerance() {
    let b = poly(5, R, 0.0, 0.0, FLAT_TOP);
    for (tilt, face) in [(1e-12, true), (1e-10, true), (1e-6, false), (1e-4, false)] {
        let mut a = poly(5, R, 0.05, 2.0, FLAT_BOTTOM + tilt);
        let t = a.cast(&b, DOWN, 10.0, TOL).unwrap();
        a.set_pose(a.pose().translated(v2(0.0, -(t - 0.25 * TOL))));
        let c = a.contact(&b, TOL).unwrap();
        let is_face = matches!(c.points(), ContactPoints::Face { .. });
        assert_eq!(is_face, face, "tilt {tilt:e}: {c:?}");
        assert!(c.constrains());
    }
}

#[test]
fn rotation_lands_exactly_face_to_face() {
    // A square resting on one vertex on a flat square, tilted by 10 degrees: turning about
    // that vertex brings one of its faces down onto the other's, after 10 degrees clockwise
    // or 80 degrees counter-clockwise.
    let tilt = 10f64.to_radians();
    let b = poly(4, R, 0.0, 0.0, PI / 4.0);
    let top_b = R * (PI / 4.0).cos();
    for offset in [-0.2, 0.1] {
        let a0 = poly(4, R, 0.0, 0.0, PI / 4.0 + tilt);
        let low = a0
            .vertices()
            .iter()
            .copied()
            .min_by(|p, q| p.y.total_cmp(&q.y))
            .unwrap();
        let a = a0.translated(offset - low.x, top_b - low.y);
        let pivot = a
            .vertices()
            .iter()
            .copied()
            .min_by(|p, q| p.y.total_cmp(&q.y))
            .unwrap();
        for sense in [Sense::Cw, Sense::Ccw] {
            let theta = a.rotate_toi(pivot, sense, &b, PI, TOL).unwrap();
            let expect = if sense == Sense::Cw {
                tilt
            } else {
                PI / 2.0 - tilt
            };
            assert_relative_eq!(theta, expect, epsilon = 1e-9);
            let mut landed = a.clone();
            landed.set_pose(a.pose().rotated_about(pivot, sense.sign() * theta));
            let c = landed.contact(&b, TOL).unwrap();
            assert!(matches!(c.points(), ContactPoints::Face { .. }), "{c:?}");
            assert!(landed.gap(&b) >= -1e-12);
        }
    }
}

#[test]
fn a_grain_between_a_wall_and_a_neighbour_rests_on_both() {
    // A fixed pentagon near the left wall leaves a gap narrower than a grain: a grain dropped
    // into it ends touching the wall and the neighbour, supported by both.
    let kind = archtap::grain::PolygonKind::new(5).unwrap();
    let floor_grain = poly(5, R, 1.15, inradius5(), FLAT_BOTTOM);
    let falling = poly(5, R, 0.5, 3.0, 0.3);
    let mut bed = bed_of(
        ShapeSpec::lookup("pentagon").unwrap(),
        kind,
        6.0,
        vec![floor_grain, falling],
        1,
    );
    bed.settle(1).unwrap();
    let cs = bed.contacts(1);
    assert!(
        cs.iter().any(|(o, _)| *o == Owner::Left),
        "touches the wall: {cs:?}"
    );
    assert!(
        cs.iter().any(|(o, _)| *o == Owner::Grain(0)),
        "touches the neighbour"
    );
    assert_resting_bed(&mut bed);
    assert!(bed.supports(1).contains(&Owner::Left));

    // The same for disks.
    let mut bed = bed_of(
        ShapeSpec::disk(),
        (),
        6.0,
        vec![disk(R, 1.3, R), disk(R, 0.6, 3.0)],
        1,
    );
    bed.settle(1).unwrap();
    assert_resting_bed(&mut bed);
    assert!(bed.supports(1).contains(&Owner::Left) && bed.supports(1).contains(&Owner::Grain(0)));
}

#[test]
fn falls_and_rolls_stop_within_the_tolerance_and_a_hair_further_overlaps() {
    for n in [3u32, 4, 5, 6, 64] {
        let kind = archtap::grain::PolygonKind::new(n).unwrap();
        let grains = vec![poly(n, R, 2.0, 0.6, 0.1), poly(n, R, 2.37, 3.0, 0.7)];
        let mut bed = bed_of(ShapeSpec::polygon(n).unwrap(), kind, 6.0, grains, 1);
        let mut rolled = false;
        for _ in 0..50 {
            let before = bed.grain(1).pose();
            match bed.step(1, None).unwrap() {
                Step::Rest | Step::Wedged => break,
                Step::Fell(_) | Step::Rolled(_) => {
                    rolled |= bed.grain(1).pose().angle != before.angle;
                    let g = bed.grain(1).gap(bed.grain(0));
                    let gf = bed.grain(1).boundary_overlap(Boundary::Floor);
                    assert!(
                        g >= 0.0 && (g <= TOL || gf >= -TOL || g > 1e-6),
                        "n = {n}: gap {g:e}"
                    );
                }
            }
        }
        assert!(rolled, "n = {n}: the off-centre grain rolls");
        // The first contact: replay the fall and check the gap window and the hair.
        let a = poly(n, R, 2.37, 3.0, 0.7);
        let b = poly(n, R, 2.0, 0.6, 0.1);
        let t = a.cast(&b, DOWN, 10.0, TOL).unwrap();
        let stop = a.translated(0.0, -(t - 0.25 * TOL));
        let g = stop.gap(&b);
        assert!((0.0..=TOL).contains(&g), "n = {n}: gap {g:e}");
        assert!(a.translated(0.0, -(t + 1e-9)).gap(&b) < 0.0, "n = {n}");
    }
}

#[test]
fn many_sided_polygons_approach_disks() {
    let (ra, rb) = (0.5, 0.45);
    for n in [16u32, 64, 256] {
        let a = poly(n, ra, 0.3, 3.0, 0.0);
        let b = poly(n, rb, 0.0, 0.0, 0.0);
        let t = a.cast(&b, DOWN, 10.0, TOL).unwrap();
        let da = disk(ra, 0.3, 3.0);
        let db = disk(rb, 0.0, 0.0);
        let td = da.cast(&db, DOWN, 10.0, TOL).unwrap();
        // Circumscribed polygons sit inside the disk by at most r (1 - cos(pi/n)).
        let bound = (ra + rb) * (1.0 - (PI / n as f64).cos()) * 2.5;
        assert!(
            (t - td).abs() <= bound && t >= td - 1e-12,
            "n = {n}: {t} vs {td}"
        );
    }
}

#[test]
fn kernels_are_exact_far_from_the_origin() {
    let shift = 1e4;
    let b = poly(5, R, 0.0, 0.0, FLAT_TOP);
    let a = poly(5, R, 0.13, 2.0, 0.4);
    let t0 = a.cast(&b, DOWN, 10.0, TOL).unwrap();
    let t1 = a
        .translated(shift, shift)
        .cast(&b.translated(shift, shift), DOWN, 10.0, TOL)
        .unwrap();
    assert_relative_eq!(t0, t1, epsilon = 1e-10);
    let p = v2(0.2, 0.41);
    let r0 = a.rotate_toi(p, Sense::Cw, &b, PI, TOL);
    let r1 = a.translated(shift, shift).rotate_toi(
        p + v2(shift, shift),
        Sense::Cw,
        &b.translated(shift, shift),
        PI,
        TOL,
    );
    match (r0, r1) {
        (Some(x), Some(y)) => assert_relative_eq!(x, y, epsilon = 1e-9),
        (None, None) => {}
        other => panic!("{other:?}"),
    }
    assert_relative_eq!(
        a.gap(&b),
        a.translated(shift, shift).gap(&b.translated(shift, shift)),
        epsilon = 1e-10
    );
}

#[test]
fn disk_roll_over_a_disk_releases_at_the_supporters_height() {
    let b = disk(0.5, 0.0, 0.0);
    let a = disk(0.5, 0.3, (1.0f64 - 0.09).sqrt());
    let p = a.pivot(v2(0.0, 0.0), Some(&b));
    assert_eq!(p, v2(0.0, 0.0));
    let rel = a.release_angle(p, Sense::Cw, Some(&b), TOL);
    let phi = (a.pose().y).atan2(0.3);
    assert_relative_eq!(rel, phi, epsilon = 1e-14);
    let mut bed = bed_of(
        ShapeSpec::disk(),
        (),
        10.0,
        vec![b.translated(5.0, 1.0), a.translated(5.0, 1.0)],
        1,
    );
    let s = bed.step(1, None).unwrap();
    assert!(matches!(s, Step::Rolled(_)));
    let c = bed.grain(1).pose();
    assert_relative_eq!(c.y, 1.0, epsilon = 1e-12);
    assert_relative_eq!(c.x, 6.0, epsilon = 1e-9);
}

#[test]
fn disk_kernels_match_their_closed_forms() {
    let a = disk(0.5, 0.3, 2.0);
    let b = disk(0.4, 0.0, 0.0);
    let t = a.cast(&b, DOWN, 10.0, TOL).unwrap();
    assert_relative_eq!(t, 2.0 - (0.81f64 - 0.09).sqrt(), epsilon = 1e-14);
    assert_relative_eq!(a.gap(&b), (0.09f64 + 4.0).sqrt() - 0.9, epsilon = 1e-15);
    // A disk turning about the origin at radius 1 meets a disk at (0, -1) of radius 0.2 ...
    let c = disk(0.3, 1.0, 0.0);
    let k = disk(0.2, 0.0, -1.0);
    let th = c.rotate_toi(v2(0.0, 0.0), Sense::Cw, &k, PI, TOL).unwrap();
    // ... when the centres are 0.5 apart: 2 - 2 cos(phi) = 0.25 with phi = pi/2 - th.
    let phi = (1.0f64 - 0.125).acos();
    assert_relative_eq!(th, PI / 2.0 - phi, epsilon = 1e-12);
    assert!(
        c.rotate_toi(v2(0.0, 0.0), Sense::Ccw, &k, PI / 2.0, TOL)
            .is_none()
    );
    let _ = Pose::new(0.0, 0.0, 0.0);
}

/// A roll about a pivot on the grain's own face moves its far vertex by more than twice the
/// centre's arc: up to `roll_reach` (3 for triangles), which the fast PMDM's margins use.
#[test]
fn a_roll_on_a_face_moves_points_up_to_the_roll_reach() {
    use archtap::grain::PolygonKind;
    let delta = 0.01;
    for n in [3u32, 4, 5] {
        let r = 0.5;
        let inr = r * (PI / n as f64).cos();
        // A fixed polygon with a vertex up; above it one with a face down, touching that
        // vertex a little right of the face's middle, so that it rolls clockwise.
        let up = PI / 2.0;
        let down = -PI / 2.0 - PI / n as f64;
        let base = poly(n, r, 3.0, 1.0, up);
        let top = poly(n, r, 3.02, 1.0 + r + inr + 0.25 * TOL, down);
        let mut bed = bed_of(
            ShapeSpec::polygon(n).unwrap(),
            PolygonKind::new(n).unwrap(),
            6.0,
            vec![base, top],
            1,
        );
        let before = bed.grain(1).vertices().to_vec();
        let c0 = bed.grain(1).pose().centre();
        let step = bed.step(1, Some(delta)).unwrap();
        assert!(matches!(step, Step::Rolled(_)), "n = {n}: {step:?}");
        let c1 = bed.grain(1).pose().centre();
        assert!(
            (c1 - c0).norm() <= delta * (1.0 + 1e-9),
            "n = {n}: the centre moved too far"
        );
        let far = before
            .iter()
            .zip(bed.grain(1).vertices().iter())
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        let reach = bed.grain(1).roll_reach();
        assert!(
            far <= reach * delta * (1.0 + 1e-9),
            "n = {n}: {far} beyond {reach} delta"
        );
        assert!(
            far > 2.0 * delta,
            "n = {n}: the far vertex moved only {far}"
        );
    }
}

/// A member of the fast PMDM's free-falling group touching a grain that had just left it, as
/// met in a 1000-pentagon run at A = 1.1: the gap with its direction must still be the gap
/// (it once skipped the zero distance and reported the next one, 0.28).
#[test]
fn gap_direction_of_touching_pentagons_is_the_gap() {
    let a = poly(
        5,
        0.5085796406505088,
        31.724379775716123,
        21.405575963578606,
        2.5067635142130007e-15,
    );
    let b = poly(
        5,
        0.5146264219500831,
        30.896588682324765,
        21.087795104992107,
        0.6283185307179564,
    );
    let (g, _) = a.gap_dir(&b);
    assert!((g - a.gap(&b)).abs() <= 1e-12, "{g} vs {}", a.gap(&b));
    assert!(g <= TOL, "{g}");
}

/// Issue 38, part 2: a roll step covers its arc delta through pivot hand-overs. A regular
/// n-gon dropped onto the top of a fixed one of its size, a little off the apex, rolls down
/// it vertex by vertex (each new contact with the body it rolls on hands the pivot over):
/// every roll step before the release moves its centre by exactly delta, however many
/// vertices it passes; one step of delta ends where steps of delta / 3 and 2 delta / 3 end
/// (the same path); and each step leaves the pair touching and not overlapping.
#[test]
fn a_roll_step_goes_on_through_pivot_hand_overs() {
    use archtap::grain::PolygonKind;
    for (n, delta) in [
        (16u32, 0.3),
        (64, 0.2),
        (256, 0.1),
        (1024, 0.05),
        (4096, 0.04),
    ] {
        let kind = PolygonKind::new(n).unwrap();
        let start = || {
            let grains = vec![poly(n, R, 3.0, 1.0, 0.0), poly(n, R, 3.07, 3.0, 0.013)];
            let mut bed = bed_of(ShapeSpec::polygon(n).unwrap(), kind.clone(), 6.0, grains, 1);
            // Falls onto the fixed grain.
            assert!(matches!(bed.step(1, None).unwrap(), Step::Fell(_)));
            bed
        };
        let mut bed = start();
        // Steps that keep the centre within about 50 degrees of the top.
        let steps = ((0.8 / delta) as usize).min(6);
        let mut full = 0;
        for k in 0..steps {
            let before = bed.grain(1).pose();
            match bed.step(1, Some(delta)).unwrap() {
                Step::Rolled(arc) => {
                    // Still on the fixed grain's upper half: no release yet.
                    assert!(bed.grain(1).pose().y > 1.0 + 0.5, "{n}-gon, step {k}");
                    assert_relative_eq!(arc, delta, max_relative = 1e-9);
                    full += 1;
                    // The centre turned about points of the fixed grain's boundary: it kept
                    // its distance from the fixed centre within the polygons' corner depth.
                    let d0 = (before.centre() - bed.grain(0).pose().centre()).norm();
                    let d1 = (bed.grain(1).pose().centre() - bed.grain(0).pose().centre()).norm();
                    assert!((d1 - d0).abs() < 2.0 * R * (1.0 - (PI / n as f64).cos()) + 1e-9);
                }
                other => panic!("{n}-gon, step {k}: {other:?}"),
            }
            let gap = bed.grain(1).gap(bed.grain(0));
            assert!(
                (-TOL..=TOL).contains(&gap),
                "{n}-gon, step {k}: gap {gap:e}"
            );
        }
        assert_eq!(full, steps);
        // One step against two shorter ones: the same path.
        let (mut one, mut two) = (start(), start());
        one.step(1, Some(delta)).unwrap();
        let Step::Rolled(a) = two.step(1, Some(delta / 3.0)).unwrap() else {
            panic!("{n}-gon: no roll");
        };
        two.step(1, Some(delta - a)).unwrap();
        let (p, q) = (one.grain(1).pose(), two.grain(1).pose());
        assert!(
            (p.centre() - q.centre()).norm() < 1e-8 && (p.angle - q.angle).abs() < 1e-8,
            "{n}-gon: {p:?} against {q:?}"
        );
    }
}

/// Issue 38: flush landings in closed form (`kernels::polygon::flush`, regular polygons of
/// at least `FLUSH_MIN_SIDES` sides) end each roll where the parts found one by one end it
/// (`Bed::set_part_by_part`: a contact query and a time of impact at each landing), to 1e-7
/// diameters and radians: steps of delta down the top of a fixed grain of another size,
/// and a roll to the next event (the deposit's), which goes on past the flush landings' guard
/// to the release. Each step leaves the pair touching, not overlapping.
#[test]
fn flush_landings_in_closed_form_end_where_the_parts_end() {
    use archtap::grain::PolygonKind;
    for (n, ra, rb, delta) in [
        (129u32, R, R, 0.05),
        (256, R, R, 0.04),
        (256, 0.47, 0.53, 0.04),
        (1024, 0.47, 0.53, 0.04),
        (4096, R, R, 0.04),
        (4096, 0.53, 0.47, 0.02),
        (4096, 0.3, 0.7, 0.02),
    ] {
        let kind = PolygonKind::new(n).unwrap();
        let start = |parts: bool| {
            let grains = vec![poly(n, rb, 3.0, 1.0, 0.0), poly(n, ra, 3.07, 3.0, 0.013)];
            let mut bed = bed_of(ShapeSpec::polygon(n).unwrap(), kind.clone(), 6.0, grains, 1);
            bed.set_part_by_part(parts);
            assert!(matches!(bed.step(1, None).unwrap(), Step::Fell(_)));
            bed
        };
        let near = |p: Pose, q: Pose| {
            let turn = ((p.angle - q.angle) / (2.0 * PI / n as f64)).round() * 2.0 * PI / n as f64;
            (p.centre() - q.centre()).norm() < 1e-7 && (p.angle - q.angle - turn).abs() < 1e-7
        };
        let (mut closed, mut parts) = (start(false), start(true));
        let mut differ = false;
        for k in 0..6 {
            let (a, b) = (
                closed.step(1, Some(delta)).unwrap(),
                parts.step(1, Some(delta)).unwrap(),
            );
            let (Step::Rolled(x), Step::Rolled(y)) = (a, b) else {
                panic!("{n}-gon, step {k}: {a:?} and {b:?}");
            };
            assert_relative_eq!(x, y, max_relative = 1e-9);
            let (p, q) = (closed.grain(1).pose(), parts.grain(1).pose());
            assert!(near(p, q), "{n}-gon, step {k}: {p:?} against {q:?}");
            differ |= p != q;
            for bed in [&closed, &parts] {
                let gap = bed.grain(1).gap(bed.grain(0));
                assert!(
                    (-TOL..=TOL).contains(&gap),
                    "{n}-gon, step {k}: gap {gap:e}"
                );
            }
        }
        // The closed form ran: its rounding is not the parts'.
        assert!(differ, "{n}-gon: the two rolls are the same bit for bit");
        // A third grain in the way: the roll meets it (a time of impact of the closed form's
        // parts against another body) and the pair comes to rest on both.
        let (mut closed, mut parts) = (start(false), start(true));
        for bed in [&mut closed, &mut parts] {
            bed.push(poly(n, rb, 3.0 + 2.0 * rb + 0.1, 1.3, 0.2), true);
        }
        for k in 0..60 {
            let (a, b) = (
                closed.step(1, Some(delta)).unwrap(),
                parts.step(1, Some(delta)).unwrap(),
            );
            let (p, q) = (closed.grain(1).pose(), parts.grain(1).pose());
            assert!(
                near(p, q),
                "{n}-gon, neighbour, step {k}: {p:?} against {q:?}"
            );
            match (a, b) {
                (Step::Rolled(x), Step::Rolled(y)) => {
                    assert_relative_eq!(x, y, max_relative = 1e-6)
                }
                (Step::Fell(x), Step::Fell(y)) => assert_relative_eq!(x, y, max_relative = 1e-6),
                (Step::Rest, Step::Rest) | (Step::Wedged, Step::Wedged) => break,
                _ => panic!("{n}-gon, neighbour, step {k}: {a:?} and {b:?}"),
            }
            for bed in [&closed, &parts] {
                assert!(
                    bed.min_gap(1) >= -TOL,
                    "{n}-gon, neighbour, step {k}: overlap"
                );
            }
            assert!(k < 59, "{n}-gon, neighbour: no rest in 60 steps");
        }
        assert_eq!(closed.supports(1), parts.supports(1), "{n}-gon, neighbour");
        // To the next event: the release, past the guard.
        let (mut closed, mut parts) = (start(false), start(true));
        let (a, b) = (closed.step(1, None).unwrap(), parts.step(1, None).unwrap());
        assert!(
            matches!((a, b), (Step::Rolled(_), Step::Rolled(_))),
            "{n}-gon: {a:?}, {b:?}"
        );
        let (p, q) = (closed.grain(1).pose(), parts.grain(1).pose());
        assert!(near(p, q), "{n}-gon, to the release: {p:?} against {q:?}");
        assert!(p.y < 1.0 + 0.5, "{n}-gon: released at {p:?}");
    }
}

/// Issue 38: a small many-sided grain rolling down a large one in one roll to the next event
/// (a deposit's), into the groove it makes with a third grain, ends touching both, and in
/// steps of delta stays touching all the way down. Landings in closed form keep their
/// pivot's gap and add the stop short's lift of the landed end, a few 1e-13 diameters a
/// landing, which over the thousand landings of the long roll would pass the tolerance unless
/// a part made one by one lands the end again (`FlushBounds::gap`).
#[test]
fn flush_landings_stay_in_contact_down_a_large_grain() {
    use archtap::grain::PolygonKind;
    for (n, ra, rb) in [(4096u32, 0.25, 1.5), (1024, 0.3, 1.2), (256, 0.3, 1.2)] {
        let kind = PolygonKind::new(n).unwrap();
        let start = || {
            let grains = vec![
                poly(n, rb, 4.0, 1.6, 0.0),
                poly(n, 0.5, 4.0 + rb + 0.52, 1.3, 0.1),
                poly(n, ra, 4.03, 1.6 + rb + 0.5, 0.0),
            ];
            let mut bed = bed_of(ShapeSpec::polygon(n).unwrap(), kind.clone(), 8.0, grains, 2);
            assert!(matches!(bed.step(2, None).unwrap(), Step::Fell(_)));
            bed
        };
        let touching = |bed: &archtap::bed::Bed<archtap::grain::Polygon>, j: usize| {
            let gap = bed.grain(2).gap(bed.grain(j));
            (-TOL..=TOL).contains(&gap)
        };
        let mut bed = start();
        let step = bed.step(2, None).unwrap();
        assert!(matches!(step, Step::Rolled(_)), "{n}-gon: {step:?}");
        assert!(
            touching(&bed, 0) && touching(&bed, 1),
            "{n}-gon: not in the groove"
        );
        let mut bed = start();
        for k in 0..2000 {
            match bed.step(2, Some(0.02)).unwrap() {
                Step::Rolled(_) => {}
                Step::Rest | Step::Wedged => break,
                other => panic!("{n}-gon, step {k}: {other:?}"),
            }
            assert!(touching(&bed, 0) || touching(&bed, 1), "{n}-gon, step {k}");
            assert!(k < 1999, "{n}-gon: no rest");
        }
        assert!(
            touching(&bed, 0) && touching(&bed, 1),
            "{n}-gon: not at rest in the groove"
        );
    }
}
