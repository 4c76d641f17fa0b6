//! Issue 23's hard cases: grazing contacts. A move must stop at the true first contact, and
//! side contacts at the same height must not hold a grain.
//!
//! The slot lowered by PMDM steps fails on the engine as it stands, so it is opt-in until the
//! fix lands (`cargo test --test grazing -- --ignored`): a step that ends within
//! sqrt(2 tol r) above the pocket finds the side disks within the tolerance, with normals
//! tilted up by that much, far beyond the cone's 1e-8, and the disk is recorded as resting on
//! them 2e-5 above the pocket. The others pass today and guard the fix.

mod common;

use archtap::bed::{Bed, Owner};
use archtap::grain::{Disk, Grain};
use archtap::shape::ShapeSpec;
use common::*;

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
/// the side disks, whose gap there is (2e-5)^2 / 2, though its fall would pass them.
#[test]
#[ignore = "issue 23: fails until grazing contacts no longer stop a fall"]
fn a_disk_stepped_into_a_slot_of_its_width_reaches_the_pocket() {
    for delta in [0.01, 0.003, 0.0173] {
        let mut bed = slot(300.0 * delta + 2e-5);
        let mut steps = 0;
        while bed.step(4, Some(delta)).unwrap().moved() {
            steps += 1;
            assert!(steps < 100_000);
        }
        assert_in_pocket(&bed, &format!("delta {delta}"));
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
