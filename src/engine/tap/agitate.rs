//! Stage c, the agitation: the expansion by A with its lifts (c.1), the wall shake (c.2) and
//! the all-grain horizontal noise.

use super::sweep::by_height;
use crate::bed::{Bed, STOP_SHORT};
use crate::geom::{Pose, v2};
use crate::grain::{Boundary, Grain};
use crate::rng::{Stream, stream};
use rand::RngExt;

/// Stage c.1: y <- A y for every mobile grain, then, visiting grains in increasing height,
/// lifts any grain overlapping an already visited one (or the base) straight up until it
/// clears. Returns the number of lifts.
pub fn expand<G: Grain>(bed: &mut Bed<G>, amplitude: f64) -> u64 {
    let tol = bed.tol();
    for i in 0..bed.len() {
        if !bed.is_fixed(i) {
            let p = bed.grain(i).pose();
            bed.set_pose(i, Pose::new(p.x, p.y * amplitude, p.angle));
        }
    }
    let mut order = Vec::new();
    by_height(bed, &mut order);
    let mut visited: Vec<bool> = (0..bed.len()).map(|i| bed.is_fixed(i)).collect();
    let mut lifts = 0;
    for &i in &order {
        loop {
            let worst = bed
                .overlapping(i)
                .into_iter()
                .filter(|&(j, _)| visited[j])
                .map(|(j, _)| j)
                .min();
            let Some(j) = worst else { break };
            let lift = clearing_lift(bed.grain(i), bed.grain(j), tol);
            let p = bed.grain(i).pose();
            bed.set_pose(i, p.translated(v2(0.0, lift + STOP_SHORT * tol)));
            lifts += 1;
        }
        visited[i] = true;
    }
    lifts
}

/// Smallest straight-up translation that separates `a` from `b` (they overlap): cast `a`
/// down onto `b` from above both.
fn clearing_lift<G: Grain>(a: &G, b: &G, tol: f64) -> f64 {
    let h = b.y_extent().1 - a.y_extent().0 + 1.0;
    let mut above = a.clone();
    above.set_pose(a.pose().translated(v2(0.0, h)));
    match above.cast(b, v2(0.0, -1.0), h + 1.0, tol) {
        Some(t) => (h - t).max(0.0),
        None => h,
    }
}

/// Stage c.2: every mobile grain touching a wall gets one try at a move of U[0, A - 1]
/// towards the die's centre, kept only if it overlaps nothing; visited in increasing id.
/// A grain touches a wall when it is in contact with it (gap at most the contact tolerance),
/// or, with `wall_gap` set, when its distance to the wall is at most `wall_gap`.
/// Draws come from the tap's own stream `(seed, Tap, tap)`. Returns (accepted, tried).
pub fn shake<G: Grain>(
    bed: &mut Bed<G>,
    amplitude: f64,
    wall_gap: Option<f64>,
    seed: u64,
    tap: u64,
) -> (u64, u64) {
    let mut rng = stream(seed, Stream::Tap, tap);
    let (tol, w) = (bed.tol(), bed.width());
    let (mut accepted, mut tried) = (0, 0);
    for i in 0..bed.len() {
        if bed.is_fixed(i) {
            continue;
        }
        let g = bed.grain(i);
        let touches = |b: Boundary| match wall_gap {
            None => g.contact_boundary(b, tol).is_some(),
            Some(gap) => -g.boundary_overlap(b) <= gap,
        };
        let left = touches(Boundary::LeftWall);
        let right = touches(Boundary::RightWall(w));
        if !(left || right) {
            continue;
        }
        tried += 1;
        let u = rng.random::<f64>() * (amplitude - 1.0);
        let p = g.pose();
        let towards = if p.x < 0.5 * w { 1.0 } else { -1.0 };
        bed.set_pose(i, p.translated(v2(towards * u, 0.0)));
        if bed.overlaps_anything(i) {
            bed.set_pose(i, p);
        } else {
            accepted += 1;
        }
    }
    (accepted, tried)
}

/// Stage c.3 (with `x_noise = all`): every mobile grain, in increasing id, gets one try at
/// a horizontal move of U[-width (A - 1), width (A - 1)], kept only if it overlaps nothing
/// (grains, floor and walls) by more than the tolerance. Draws come from the tap's stream
/// `(seed, XNoise, tap)`. Returns the number of moves accepted.
pub fn x_noise_all<G: Grain>(
    bed: &mut Bed<G>,
    amplitude: f64,
    width: f64,
    seed: u64,
    tap: u64,
) -> u64 {
    let mut rng = stream(seed, Stream::XNoise, tap);
    let half = width * (amplitude - 1.0);
    let mut accepted = 0;
    for i in 0..bed.len() {
        if bed.is_fixed(i) {
            continue;
        }
        let u = (2.0 * rng.random::<f64>() - 1.0) * half;
        let p = bed.grain(i).pose();
        bed.set_pose(i, p.translated(v2(u, 0.0)));
        if bed.overlaps_anything(i) {
            bed.set_pose(i, p);
        } else {
            accepted += 1;
        }
    }
    accepted
}
