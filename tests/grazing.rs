//! Issue 23's hard cases: grazing contacts. A move must stop at the true first contact, and
//! side contacts at the same height must not hold a grain.
//!
//! Under the contact rule the model was first written with (`ContactRule::Cone`) a disk
//! step that ends within sqrt(2 tol r) above the pocket finds the side disks within the
//! tolerance, with normals tilted up by that much, far beyond the cone's 1e-8, and the disk
//! is recorded as resting on them 2e-5 above the pocket; a disk rolling past a neighbour it
//! grazes is wedged against it. The tests below check both defects under the default rule
//! (`Travel`) and that the old rule shows them, so that they are known to discriminate.

mod common;

use archtap::bed::{Bed, Owner};
use archtap::geom::Pose;
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::ShapeSpec;
use archtap::support::ContactRule;
use common::*;

/// Steps grain `i` by PMDM moves of `delta` until it stops; returns the number of moves.
fn step_to_rest<G: Grain>(bed: &mut Bed<G>, i: usize, delta: f64) -> usize {
    let mut steps = 0;
    while bed.step(i, Some(delta)).unwrap().moved() {
        steps += 1;
        assert!(steps < 100_000, "grain {i} does not come to rest");
    }
    steps
}

/// Asserts that grain `i` cannot fall any further: lowered by `drop` (diameters, well above
/// the tolerance and well below the stretch a grazing contact can stop a fall short, 2e-5)
/// it would overlap something, by however little (the gap is exact to rounding).
fn assert_cannot_fall<G: Grain>(bed: &Bed<G>, i: usize, drop: f64, what: &str) {
    let p = bed.grain(i).pose();
    let g = G::make(
        &bed.kind,
        bed.grain(i).radius(),
        Pose::new(p.x, p.y - drop, p.angle),
    );
    let floor = g.y_extent().0;
    let least = (0..bed.len())
        .filter(|&j| j != i)
        .map(|j| g.gap(bed.grain(j)))
        .fold(floor, f64::min);
    assert!(
        least < 0.0,
        "{what}: grain {i} stopped short: lowered by {drop:e} its least gap is {least:e}"
    );
}

/// A disk of diameter 1 dropped into a slot exactly its width: side neighbours with centres
/// 2 apart at the height where the disk, resting in the pocket of two lower disks below, touches
/// them too. It must end in the pocket, touching all four, held by the two below.
fn slot(above: f64) -> Bed<Disk> {
    let r = 0.5;
    let h = 0.5 + (1.0f64 - 0.25).sqrt();
    let grains = vec![
        disk(r, 1.5, 0.5),
        disk(r, 2.5, 0.5),
        disk(r, 1.0, h),
        disk(r, 3.0, h),
        disk(r, 2.0, h + above),
    ];
    bed_of(ShapeSpec::disk(), (), 4.0, grains, 4)
}

/// Asserts that the slot's disk ended in the pocket: within the tolerance of all four
/// neighbours, held by the two below.
fn assert_in_pocket(bed: &Bed<Disk>, what: &str) {
    let h = 0.5 + (1.0f64 - 0.25).sqrt();
    let y = bed.grain(4).pose().y;
    for j in 0..4 {
        let gap = bed.grain(4).gap(bed.grain(j));
        assert!(
            (-1e-9..=1e-9).contains(&gap),
            "{what}: gap to grain {j}: {gap:e} (the disk ended {:e} above the pocket)",
            y - h
        );
    }
    let mut sup = bed.supports(4).to_vec();
    sup.sort();
    assert_eq!(
        sup,
        vec![Owner::Grain(0), Owner::Grain(1)],
        "{what}: held by the two below"
    );
}

#[test]
fn a_disk_dropped_into_a_slot_of_its_width_reaches_the_pocket() {
    let mut bed = slot(3.0);
    bed.settle(4).unwrap();
    assert_in_pocket(&bed, "settle");
}

/// The same slot, the disk lowered by PMDM steps of delta (as every tap lowers it) from a
/// height that brings it, after whole steps, 2e-5 above the pocket: within the tolerance of
/// the side disks, whose gap there is (2e-5)^2 / 2, though its fall would pass them. The
/// cone rule stops it there, on the side disks.
#[test]
fn a_disk_stepped_into_a_slot_of_its_width_reaches_the_pocket() {
    for delta in [0.01, 0.003, 0.0173] {
        let mut bed = slot(300.0 * delta + 2e-5);
        step_to_rest(&mut bed, 4, delta);
        assert_in_pocket(&bed, &format!("delta {delta}"));
        assert_cannot_fall(&bed, 4, 1e-6, &format!("delta {delta}"));

        let mut old = slot(300.0 * delta + 2e-5);
        old.set_contact_rule(ContactRule::Cone);
        step_to_rest(&mut old, 4, delta);
        let mut sup = old.supports(4).to_vec();
        sup.sort();
        assert_eq!(sup, vec![Owner::Grain(2), Owner::Grain(3)], "cone rule");
    }
}

/// The slot with every diameter drawn on [1 - 1e-6, 1 + 1e-6]: the disk either reaches the
/// pocket or rests on the side disks where it first touches them, never above that; the
/// same for each of 40 draws and two step lengths, by steps and by one settle.
#[test]
fn a_disk_in_a_slot_with_tiny_dispersion_stops_at_its_first_contact() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(23);
    let mut held_by_sides = 0;
    for draw in 0..40 {
        let r: Vec<f64> = (0..5)
            .map(|_| 0.5 + rng.random_range(-5e-7..5e-7))
            .collect();
        for delta in [Some(0.01), Some(0.0037), None] {
            // The base disks on the floor touching at the middle, the side disks 2 apart and
            // raised clear of them.
            let h = 0.5 + 0.75f64.sqrt() + 2e-6;
            let grains = vec![
                disk(r[0], 2.0 - r[0], r[0]),
                disk(r[1], 2.0 + r[1], r[1]),
                disk(r[2], 1.0, h),
                disk(r[3], 3.0, h),
                disk(r[4], 2.0, h + 3.0 + 2e-5),
            ];
            let mut bed = bed_of(ShapeSpec::disk(), (), 4.0, grains, 4);
            match delta {
                Some(d) => {
                    step_to_rest(&mut bed, 4, d);
                }
                None => {
                    bed.settle(4).unwrap();
                }
            }
            let what = format!("draw {draw}, delta {delta:?}");
            assert_cannot_fall(&bed, 4, 1e-6, &what);
            for j in 0..4 {
                let gap = bed.grain(4).gap(bed.grain(j));
                assert!(gap >= -TOL, "{what}: overlaps grain {j} by {:e}", -gap);
            }
            let sup = bed.supports(4);
            assert!(!sup.is_empty(), "{what}: no supports");
            if sup.contains(&Owner::Grain(2)) && sup.contains(&Owner::Grain(3)) {
                held_by_sides += 1;
            }
        }
    }
    // Some draws make the slot narrower than the disk: both outcomes are seen.
    assert!(held_by_sides > 0 && held_by_sides < 120, "{held_by_sides}");
}

/// A disk rolling down its supporter past a neighbour above that its path only grazes (the
/// centre's circle tangent to the neighbour's): it must roll on past it and reach the floor.
/// The cone rule wedges it against the neighbour when a step ends within the grazing stretch.
#[test]
fn a_disk_rolls_past_a_neighbour_it_grazes() {
    let (a, c) = ((1.0, 0.5), (1.0 + 3f64.sqrt(), 1.5));
    let delta = 0.01;
    for rule in [ContactRule::Travel, ContactRule::Cone] {
        // Start 100 steps of delta (radians: the path's radius is 1) plus 2e-5 before the
        // tangent point at 30 degrees.
        let th = std::f64::consts::FRAC_PI_6 + 100.0 * delta + 2e-5;
        let grains = vec![
            disk(0.5, a.0, a.1),
            disk(0.5, c.0, c.1),
            disk(0.5, a.0 + th.cos(), a.1 + th.sin()),
        ];
        let mut bed = bed_of(ShapeSpec::disk(), (), 6.0, grains, 2);
        bed.set_contact_rule(rule);
        step_to_rest(&mut bed, 2, delta);
        let y = bed.grain(2).pose().y;
        match rule {
            ContactRule::Travel => {
                assert!((y - 0.5).abs() <= 1e-9, "it stopped at y = {y}");
                assert_eq!(bed.supports(2), &[Owner::Floor]);
            }
            ContactRule::Cone => {
                assert!(y > 1.0, "the cone rule let it pass (y = {y})");
                let mut sup = bed.supports(2).to_vec();
                sup.sort();
                assert_eq!(sup, vec![Owner::Grain(0), Owner::Grain(1)]);
            }
        }
    }
}

/// Squares and hexagons lowered into a slot of exactly their width between two of their
/// kind, their facing sides vertical (and, for hexagons, also with vertices pointing at each
/// other): the grain must reach the floor, by steps and by one settle, under both rules
/// (polygons' contacts are flat: the rules coincide).
#[test]
fn polygons_reach_the_floor_of_a_slot_of_their_width() {
    use std::f64::consts::{FRAC_PI_4, FRAC_PI_6};
    // (sides, circumradius, angle, half-width across the slot's facing sides)
    let cases = [
        (4, std::f64::consts::FRAC_1_SQRT_2, FRAC_PI_4, 0.5),
        (6, 1.0 / 3f64.sqrt(), FRAC_PI_6, 0.5),
        (6, 0.5, 0.0, 0.5),
    ];
    for (n, r, angle, half) in cases {
        let kind = PolygonKind::new(n).unwrap();
        // The centre's height resting on the floor.
        let low = -poly(n, r, 0.0, 0.0, angle).y_extent().0;
        for rule in [ContactRule::Travel, ContactRule::Cone] {
            for delta in [Some(0.01), Some(0.0037), None] {
                let grains: Vec<Polygon> = vec![
                    poly(n, r, 2.0 - 2.0 * half, low, angle),
                    poly(n, r, 2.0 + 2.0 * half, low, angle),
                    poly(n, r, 2.0, low + 3.0 + 2e-5, angle),
                ];
                let mut bed = bed_of(ShapeSpec::polygon(n).unwrap(), kind.clone(), 4.0, grains, 2);
                bed.set_contact_rule(rule);
                match delta {
                    Some(d) => {
                        step_to_rest(&mut bed, 2, d);
                    }
                    None => {
                        bed.settle(2).unwrap();
                    }
                }
                let what = format!("{n}-gon at {angle}, {rule:?}, delta {delta:?}");
                let y = bed.grain(2).pose().y;
                assert!(
                    (y - low).abs() <= 1e-9,
                    "{what}: stopped at y = {y}, floor at {low}"
                );
                assert_eq!(bed.supports(2), &[Owner::Floor], "{what}");
            }
        }
    }
}

/// A square sliding down along a neighbour's vertical face, half a tolerance from it, by
/// PMDM steps and by one sequential settle: it must reach the floor, held by the floor alone.
#[test]
fn a_square_slides_down_a_neighbours_vertical_face_to_the_floor() {
    use archtap::grain::PolygonKind;
    let r = std::f64::consts::FRAC_1_SQRT_2;
    let q = std::f64::consts::FRAC_PI_4;
    for delta in [Some(0.01), None] {
        let grains = vec![poly(4, r, 1.0, 0.5, q), poly(4, r, 2.0 + 0.5e-9, 3.5, q)];
        let mut bed = bed_of(
            ShapeSpec::polygon(4).unwrap(),
            PolygonKind::new(4).unwrap(),
            4.0,
            grains,
            1,
        );
        match delta {
            Some(d) => {
                let mut steps = 0;
                while bed.step(1, Some(d)).unwrap().moved() {
                    steps += 1;
                    assert!(steps < 100_000);
                }
            }
            None => {
                bed.settle(1).unwrap();
            }
        }
        let y = bed.grain(1).pose().y;
        assert!(
            (y - 0.5).abs() <= 1e-9,
            "{delta:?}: the square stopped at y = {y}"
        );
        assert_eq!(bed.supports(1), &[Owner::Floor], "{delta:?}");
    }
}
