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

/// The upper meeting point of the circles of radius `ra` about `a` and `rb` about `b`.
fn circle_meet(a: (f64, f64), ra: f64, b: (f64, f64), rb: f64) -> (f64, f64) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let d = dx.hypot(dy);
    let along = (ra * ra - rb * rb + d * d) / (2.0 * d);
    let off = (ra * ra - along * along).sqrt();
    let (ux, uy) = (dx / d, dy / d);
    (a.0 + along * ux - off * uy, a.1 + along * uy + off * ux)
}

/// Issue 38, part 1: a disk rolling over its left side neighbour towards a slot of its own
/// width, whose centre's circle about that neighbour is tangent to the right neighbour's
/// contact circle at the release point (the centre at the pivot's height). The slot is the
/// disk's width only to within the gaps moves leave: `pivot_gap` kept to the pivot, and the
/// right neighbour `narrower` closer than an exact slot, so that passing it at the release
/// point overlaps it by `pivot_gap + narrower`. The radii `r` are those of the pocket disks
/// (left, right), the side disks (left, right) and the rolling disk; the pocket disks lie on
/// the floor touching, the side disks at the height of the disk resting in the pocket. The
/// disk starts `start` radians above the release point on its circle about the pivot.
/// Returns the bed and the pocket's centre.
fn tangent_slot(r: [f64; 5], pivot_gap: f64, narrower: f64, start: f64) -> (Bed<Disk>, (f64, f64)) {
    let (a, b) = ((2.0 - r[0], r[0]), (2.0 + r[1], r[1]));
    let pocket = circle_meet(a, r[0] + r[4], b, r[1] + r[4]);
    let left = pocket.0 - (r[2] + r[4]);
    let right = pocket.0 + (r[3] + r[4]) - narrower;
    let arm = r[2] + r[4] + pivot_gap;
    let grains = vec![
        disk(r[0], a.0, a.1),
        disk(r[1], b.0, b.1),
        disk(r[2], left, pocket.1),
        disk(r[3], right, pocket.1),
        disk(r[4], left + arm * start.cos(), pocket.1 + arm * start.sin()),
    ];
    (
        bed_of(ShapeSpec::disk(), (), 4.0 + 2.0 * r[1], grains, 4),
        pocket,
    )
}

/// Asserts that the tangent slot's disk ended in the pocket (within the tolerance of both
/// pocket disks and held by them), touching or overlapping the side disks by no more than
/// the tolerance, and that it cannot fall further.
fn assert_in_tangent_pocket(bed: &Bed<Disk>, pocket: (f64, f64), what: &str) {
    let y = bed.grain(4).pose().y;
    for j in 0..4 {
        let gap = bed.grain(4).gap(bed.grain(j));
        assert!(
            (-TOL..=TOL).contains(&gap),
            "{what}: gap to grain {j}: {gap:e} (the disk ended {:e} above the pocket)",
            y - pocket.1
        );
    }
    let mut sup = bed.supports(4).to_vec();
    sup.sort();
    assert_eq!(
        sup,
        vec![Owner::Grain(0), Owner::Grain(1)],
        "{what}: held by the pocket ({:e} above it)",
        y - pocket.1
    );
    assert_cannot_fall(bed, 4, 1e-6, what);
}

/// The geometry of `archtap deposit --shape disk --grains 800 --dispersion 0
/// --base-roughness 0 --seed 3` (disk 334 in a slot between 321 and 280, 2.8e-6 above the
/// pocket under the earlier rule): the roll about the left side disk releases where the
/// right one's contact circle touches its path, and the disk falls on into the pocket, by
/// PMDM steps of three lengths and by one settle, for gaps and slot mismatches at the size
/// moves leave them. The 1.75e-10 / -1.67e-10 case is the deposit's own.
#[test]
fn a_roll_released_at_a_tangency_falls_on_into_the_pocket() {
    let cases = [
        (1.75e-10, -1.67e-10),
        (0.0, 0.0),
        (1e-10, 1e-10),
        (2.5e-10, 2.5e-10),
        (2.5e-10, -2.5e-10),
        (4e-10, 1e-10),
    ];
    for (pivot_gap, narrower) in cases {
        for delta in [Some(0.01), Some(0.0037), Some(0.0173), None] {
            let (mut bed, pocket) = tangent_slot([0.5; 5], pivot_gap, narrower, 0.6);
            match delta {
                Some(d) => {
                    step_to_rest(&mut bed, 4, d);
                }
                None => {
                    bed.settle(4).unwrap();
                }
            }
            let what =
                format!("pivot gap {pivot_gap:e}, narrower by {narrower:e}, delta {delta:?}");
            assert_in_tangent_pocket(&bed, pocket, &what);
        }
    }
}

/// The tangent slot with every diameter drawn on [1 - 1e-6, 1 + 1e-6] (the slot built to
/// the rolling disk's width from the drawn radii): the disk reaches the pocket in every draw.
#[test]
fn a_roll_released_at_a_tangency_reaches_the_pocket_with_tiny_dispersion() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(38);
    for draw in 0..40 {
        let mut r = [0.0; 5];
        for x in &mut r {
            *x = 0.5 + rng.random_range(-5e-7..5e-7);
        }
        let pivot_gap = rng.random_range(0.0..2.5e-10);
        let narrower = rng.random_range(-2.5e-10..2.5e-10);
        for delta in [Some(0.01), None] {
            let (mut bed, pocket) = tangent_slot(r, pivot_gap, narrower, 0.6);
            match delta {
                Some(d) => {
                    step_to_rest(&mut bed, 4, d);
                }
                None => {
                    bed.settle(4).unwrap();
                }
            }
            assert_in_tangent_pocket(&bed, pocket, &format!("draw {draw}, delta {delta:?}"));
        }
    }
}

/// Issue 38, part 1, as a whole deposit: monodisperse disks released one at a time onto a
/// flat base build the triangular lattice. For five seeds and three widths (about twenty
/// rows each): phi in the window kept 3 from the walls within 0.01 of the lattice's
/// pi / (2 sqrt 3) = 0.9069, and every grain of the window (1.2 or more from the walls) has
/// rests in its pocket (touching both lattice neighbours below), but for at most 1% of
/// them (none in the deposit of the issue, seed 3, 800 grains, width 40); the window's
/// grains have 5.9 neighbours or more on average (6 but for vacancies). A grain held by
/// side contacts whose centres are level with its own (normals tilted only by grazing)
/// must be unable to fall: falling level with them would overlap one by more than a
/// passing may ([`archtap::support::graze_depth`]; the gaps moves leave add up, and a slot
/// can end up about the tolerance narrower than its grain, an obstruction at the
/// tolerance, from which the few grains off the lattice come). Neighbours count within 10 tolerances: row
/// neighbours, each resting in its own pocket, end up to about 2e-9 apart.
#[test]
fn monodisperse_disks_on_a_flat_base_deposit_into_the_triangular_lattice() {
    use archtap::engine::{DepositParams, deposit};
    use archtap::observables::{WALL_MARGIN, WINDOW_MARGIN, measure};
    let lattice = std::f64::consts::PI / (2.0 * 3f64.sqrt());
    let near = 10.0 * TOL;
    let (mut off, mut counted, mut neighbours) = (0usize, 0usize, 0usize);
    for seed in 1..=5u64 {
        for width in [10.0, 23.0, 40.0] {
            let p = DepositParams {
                grains: (20.0 * width) as usize,
                width,
                dispersion: 0.0,
                base_roughness: 0.0,
                seed,
                ..Default::default()
            };
            let mut bed = deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap();
            assert_resting_bed(&mut bed);
            let obs = measure(&mut bed, WINDOW_MARGIN, WALL_MARGIN);
            let what = format!("seed {seed}, width {width}");
            let inner = obs.phi_inner.unwrap();
            assert!((inner - lattice).abs() <= 0.01, "{what}: phi_inner {inner}");
            let win = obs.window.unwrap();
            let w = bed.width();
            let mut off_here = 0;
            // Lattice neighbours below (centres lower by about 0.87, gaps within 1e-3), and
            // whether each grain rests in its pocket: touching both (the base does).
            let below = |i: usize| -> Vec<(usize, f64)> {
                let c = bed.grain(i).pose().centre();
                (0..bed.len())
                    .filter(|&j| bed.grain(j).pose().centre().y < c.y - 0.5)
                    .map(|j| (j, bed.grain(i).gap(bed.grain(j))))
                    .filter(|x| x.1 <= 1e-3)
                    .collect()
            };
            let in_pocket: Vec<bool> = (0..bed.len())
                .map(|i| bed.is_fixed(i) || below(i).iter().filter(|x| x.1 <= near).count() == 2)
                .collect();
            for i in (0..bed.len()).filter(|&i| !bed.is_fixed(i)) {
                let c = bed.grain(i).pose().centre();
                if c.y < win.y0 || c.y > win.y1 || c.x < 1.2 || c.x > w - 1.2 {
                    continue;
                }
                counted += 1;
                neighbours += (0..bed.len())
                    .filter(|&j| j != i && bed.grain(i).gap(bed.grain(j)) <= near)
                    .count();
                if in_pocket[i] {
                    continue;
                }
                off_here += 1;
            }
            // Side contacts tilted only by grazing (centres level within 1e-3) hold a grain
            // only when it cannot fall: falling level with them would overlap one by more
            // than a passing may.
            for i in (0..bed.len()).filter(|&i| !bed.is_fixed(i)) {
                let c = bed.grain(i).pose().centre();
                let sides: Vec<f64> = bed
                    .supports(i)
                    .iter()
                    .filter_map(|o| match *o {
                        Owner::Grain(j) => Some(bed.grain(j)),
                        _ => None,
                    })
                    .filter(|o| (o.pose().y - c.y).abs() < 1e-3)
                    .map(|o| bed.grain(i).radius() + o.radius() - (o.pose().x - c.x).abs())
                    .collect();
                if sides.len() == 2 {
                    let depth = sides[0].max(sides[1]);
                    assert!(
                        depth > archtap::support::graze_depth(TOL),
                        "{what}: grain {i} held by level side contacts, though falling past them overlaps by only {depth:e}"
                    );
                }
            }
            if seed == 3 && width == 40.0 {
                assert_eq!(off_here, 0, "{what}: grains off the lattice");
            }
            off += off_here;
        }
    }
    assert!(
        off * 100 <= counted,
        "{off} of {counted} window grains off the lattice"
    );
    // Six neighbours each but for the vacancies the grains above their pockets leave.
    let z = neighbours as f64 / counted as f64;
    assert!(z >= 5.9, "mean neighbours in the windows {z}");
    eprintln!("{off} of {counted} window grains above their pocket, mean neighbours {z:.4}");
}
