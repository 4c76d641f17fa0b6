//! A regular polygon rolling on another through flush landings, in closed form (issue 38).
//!
//! Frames and signs: world frame; both polygons counter-clockwise, vertex k of a polygon at
//! polar angle `angle + 2 pi k / n` about its centre, edge k from vertex k to vertex k + 1,
//! its outward normal the edge's direction turned by -90 degrees. A is the grain that rolls,
//! B the body it rolls on, which stays put.
//!
//! A roll step of A on B hands its pivot over at every landing (model.md, PMDM): the step goes
//! on about the new pivot until its arc is used, the grain is released or stable, or it meets
//! another body. From a **flush** state, A's edge `ka` lying on B's edge `kb` (antiparallel,
//! within the tolerance), the shared segment ends at a vertex of A or a vertex of B on each
//! side, and the roll turns about the end nearest A's centre in x (`Bed::roll`'s pivot rule),
//! in the sense that lowers the centre. Both bodies being convex, the first landing of that
//! turn is flush again:
//!
//! - about A's vertex, the next edge of A (beyond the vertex) comes down onto the line of B's
//!   edge: the turn is the angle from that edge to B's edge reversed, one exterior angle of A
//!   less the present misalignment; no other point of A reaches B first, A lying on one side
//!   of that edge's line and B's boundary turning away from its own edge's line beyond it;
//! - about B's vertex, A's edge comes down onto B's next edge: the turn is one exterior angle
//!   of B less the misalignment.
//!
//! So each part is the angle between two known edges, without a contact query or a time of
//! impact against B, and the landed end's gap to B is the pivot's (a rotation about the pivot
//! keeps its distance to the line it lies on) plus the lift of the part's stop short: a drift
//! over many landings, which [`FlushBounds::gap`] bounds. [`next_landing`] gives one part:
//! its pivot, sense and landing angle, and the flush pair after it; the caller
//! (`Bed::flush_chain`) turns the grain, stopping short of the landing as `Bed::roll` does,
//! and deals with every other body.
//! No part is given where B's edges at the pivot face up less than a guard: far from a
//! release, the fall straight down stays blocked by B.

use super::turned;
use crate::geom::Pose;
use crate::geom::{Sense, Vec2, cross, v2};
use std::f64::consts::TAU;

/// Fewest sides of both polygons for which rolls go through flush landings in closed form
/// (`Grain::flush_pair`): 129, so the 256-gons take it and the committed sets of up to 128
/// sides keep the bits of their landings found part by part (the closed form agrees with
/// them to 1e-7 diameters, but rounds differently).
pub const FLUSH_MIN_SIDES: u32 = 129;

/// Most misalignment (radians) of the two edges of a flush state.
pub const FLUSH_ANGLE: f64 = 1e-4;

/// Shortest shared segment of a flush state, as a fraction of the shorter edge: below it the
/// ends' order is a matter of rounding.
const MIN_OVERLAP: f64 = 1e-6;

/// A regular polygon: pose (centre, and polar angle of vertex 0 kept unwrapped by the
/// caller, so that vertex indices stay), circumradius (diameters), and its vertices on the
/// unit circle at orientation 0 (vertex k at polar angle 2 pi k / n).
#[derive(Clone, Copy, Debug)]
pub struct Regular<'a> {
    pose: Pose,
    r: f64,
    unit: &'a [Vec2],
    sin_cos: (f64, f64),
}

impl<'a> Regular<'a> {
    /// The polygon with `unit` vertices at `pose`, circumradius `r`.
    pub fn new(pose: Pose, r: f64, unit: &'a [Vec2]) -> Self {
        Self::with_sin_cos(pose, r, unit, pose.angle.sin_cos())
    }

    /// [`Regular::new`] with the sine and cosine of the pose's angle known.
    pub fn with_sin_cos(pose: Pose, r: f64, unit: &'a [Vec2], sin_cos: (f64, f64)) -> Self {
        Regular {
            pose,
            r,
            unit,
            sin_cos,
        }
    }

    /// Exterior angle (radians).
    fn ext(&self) -> f64 {
        TAU / self.unit.len() as f64
    }

    /// Vertex `k` (any integer: indices wrap), by the operations of the polygon's own.
    fn vert(&self, k: i64) -> Vec2 {
        let u = self.unit[k.rem_euclid(self.unit.len() as i64) as usize];
        self.pose.centre() + turned(u, self.sin_cos.0, self.sin_cos.1) * self.r
    }

    /// Unit direction of edge `k`.
    fn dir(&self, k: i64) -> Vec2 {
        (self.vert(k + 1) - self.vert(k)).normalize()
    }

    /// The edge whose polar span (from vertex k to vertex k + 1) holds the direction of `q`
    /// from the centre.
    fn edge_towards(&self, q: Vec2) -> i64 {
        let d = q - self.pose.centre();
        ((d.y.atan2(d.x) - self.pose.angle) / self.ext()).floor() as i64
    }
}

/// A flush state: A's edge `ka` lying on B's edge `kb` (indices of the [`Regular`]s).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlushPair {
    ka: i64,
    kb: i64,
}

/// The flush pair of A and B whose face contact has ends `face`: the edges whose polar spans
/// hold the segment's middle.
pub fn flush_pair(a: &Regular, b: &Regular, face: (Vec2, Vec2)) -> FlushPair {
    let mid = (face.0 + face.1) * 0.5;
    FlushPair {
        ka: a.edge_towards(mid),
        kb: b.edge_towards(mid),
    }
}

/// What a flush state must hold for [`next_landing`] to give a part.
#[derive(Clone, Copy, Debug)]
pub struct FlushBounds {
    /// Least upward component of the outward normals of B's edge under the segment and of
    /// the edges next to it (its vertices' release directions).
    pub guard: f64,
    /// Largest gap (diameters) of either end of the shared segment to the other polygon's
    /// edge: each landing in closed form keeps its pivot's gap and adds the stop short's
    /// lift of the landed end, so a roll made only so would drift off the body; above this a
    /// part is made one by one, whose time of impact lands the end on the body.
    pub gap: f64,
}

/// The next part of a roll from a flush state ([`next_landing`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Landing {
    /// Turn about `pivot` in `sense` by up to `angle` (radians), where the next edge lands
    /// flush: the pair `next`.
    Part {
        pivot: Vec2,
        sense: Sense,
        angle: f64,
        next: FlushPair,
    },
    /// The shared segment straddles A's centre: A rests on B.
    Stable,
    /// A state the closed form does not take (edges misaligned by more than
    /// `FLUSH_ANGLE`, a segment too short, an edge facing up less than the guard, a pivot
    /// at or above the centre's height, or one the lowering sense does not turn about): the
    /// roll goes on part by part.
    Stop,
}

/// The part that follows the flush state `pair` of A on B: its pivot (the end of the shared
/// segment nearest A's centre in x), the lowering sense, and the angle to the next flush
/// landing. With `stable` (the straddling rule for a face contact from one point to another
/// with a normal), a segment that straddles the centre gives [`Landing::Stable`]. A state
/// outside `bounds` gives [`Landing::Stop`].
pub fn next_landing(
    a: &Regular,
    b: &Regular,
    pair: FlushPair,
    bounds: FlushBounds,
    stable: Option<&dyn Fn(f64, Vec2, Vec2, Vec2) -> bool>,
) -> Landing {
    let guard = bounds.guard;
    let FlushPair { ka, kb } = pair;
    let (b0, b1) = (b.vert(kb), b.vert(kb + 1));
    let lb = (b1 - b0).norm();
    let tb = (b1 - b0) / lb;
    let nb = v2(tb.y, -tb.x);
    let (a0, a1) = (a.vert(ka), a.vert(ka + 1));
    let da = (a1 - a0).normalize();
    // B's edges next to this one face up too (at a pivot within the tolerance of their
    // vertex, the release reads them): outward normals' y is minus the directions' x.
    if da.dot(&tb) >= 0.0
        || cross(da, -tb).abs() > FLUSH_ANGLE
        || nb.y < guard
        || -b.dir(kb - 1).x < guard
        || -b.dir(kb + 1).x < guard
    {
        return Landing::Stop;
    }
    // The shared segment along B's edge, from vertex kb (t = 0) to kb + 1 (t = lb); A's edge
    // runs the other way.
    let (t0, t1) = ((a0 - b0).dot(&tb), (a1 - b0).dot(&tb));
    if t0.min(lb) - t1.max(0.0) <= MIN_OVERLAP * lb.min((a1 - a0).norm()) {
        return Landing::Stop;
    }
    // Each end, and whether it is A's vertex.
    let high = if t0 < lb { (a0, true) } else { (b1, false) };
    let low = if t1 > 0.0 { (a1, true) } else { (b0, false) };
    // Each end's gap to the other polygon's edge line: an end of A above B's edge, an end of
    // B below A's (A's outward normal points at B).
    let na = v2(da.y, -da.x);
    let gap = |(q, of_a): (Vec2, bool)| {
        if of_a {
            (q - b0).dot(&nb)
        } else {
            (q - a0).dot(&na)
        }
    };
    if gap(high).max(gap(low)) > bounds.gap {
        return Landing::Stop;
    }
    let c = a.pose.centre();
    if stable.is_some_and(|f| f(c.x, low.0, high.0, nb)) {
        return Landing::Stable;
    }
    // B's edge facing up, the high end (larger t, counter-clockwise along B) is the left
    // one, turned about counter-clockwise.
    let at_high = (high.0.x - c.x).abs() <= (low.0.x - c.x).abs();
    let ((pivot, of_a), sense) = if at_high {
        (high, Sense::Ccw)
    } else {
        (low, Sense::Cw)
    };
    // The centre above the pivot (the cap that keeps it so does not act) and the turn the
    // lowering one.
    if c.y <= pivot.y || Sense::lowering(c, pivot) != Some(sense) {
        return Landing::Stop;
    }
    // The edge that turns, the direction it lands in, and the flush pair after the landing.
    let (turning, onto, next) = match (of_a, at_high) {
        (true, true) => (a.dir(ka - 1), -tb, (ka - 1, kb)),
        (true, false) => (a.dir(ka + 1), -tb, (ka + 1, kb)),
        (false, true) => (da, -b.dir(kb + 1), (ka, kb + 1)),
        (false, false) => (da, -b.dir(kb - 1), (ka, kb - 1)),
    };
    let angle = sense.sign() * cross(turning, onto).atan2(turning.dot(&onto));
    if !(angle > 0.0 && angle < 4.0 * a.ext().max(b.ext())) {
        return Landing::Stop;
    }
    Landing::Part {
        pivot,
        sense,
        angle,
        next: FlushPair {
            ka: next.0,
            kb: next.1,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn unit(n: u32) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let a = TAU * k as f64 / n as f64;
                v2(a.cos(), a.sin())
            })
            .collect()
    }

    /// Two regular polygons face to face, A above B, A's centre beyond the end of their
    /// shared segment (right of it for `side` 1, left for -1): each landing turns A by one
    /// exterior angle (the same for both, of as many sides), in the sense that lowers the
    /// centre, and leaves the pair flush again on the next edges (else no part would
    /// follow), so that the chain goes on down B.
    #[test]
    fn each_landing_turns_by_one_exterior_angle_and_lands_flush() {
        for (n, ra, rb, side) in [(4096u32, 0.5, 0.5, 1.0), (1024, 0.45, 0.55, -1.0)] {
            let u = unit(n);
            let ext = TAU / n as f64;
            let edge = |r: f64| 2.0 * r * (PI / n as f64).sin();
            let dx = side * (0.5 * edge(rb) + 0.2 * edge(ra));
            // B's edge n/4 faces straight up; A's edge 3n/4 straight down.
            let tb = PI / 2.0 - PI * (2.0 * (n / 4) as f64 + 1.0) / n as f64;
            let ta = -PI / 2.0 - PI * (2.0 * (3 * n / 4) as f64 + 1.0) / n as f64;
            let (ia, ib) = ((PI / n as f64).cos() * ra, (PI / n as f64).cos() * rb);
            let b = Regular::new(Pose::new(0.0, 0.0, tb), rb, &u);
            let mut pose = Pose::new(dx, ia + ib, ta);
            let a = Regular::new(pose, ra, &u);
            // The shared segment: from A's edge end to B's.
            let ends = (dx - side * 0.5 * edge(ra), side * 0.5 * edge(rb));
            let mut pair = flush_pair(&a, &b, (v2(ends.0, ib), v2(ends.1, ib)));
            let bounds = FlushBounds {
                guard: 0.01,
                gap: 1e-9,
            };
            let mut turned = 0.0;
            for k in 0..20 {
                let a = Regular::new(pose, ra, &u);
                let Landing::Part {
                    pivot,
                    sense,
                    angle,
                    next,
                } = next_landing(&a, &b, pair, bounds, None)
                else {
                    panic!("{n}-gon, landing {k}: no part");
                };
                // Rolling away from the centre's side: right of B's centre, clockwise.
                assert_eq!(sense, if dx > 0.0 { Sense::Cw } else { Sense::Ccw });
                assert!(
                    (angle - ext).abs() < 1e-9,
                    "{n}-gon, landing {k}: {angle} against {ext}"
                );
                pose = pose.rotated_about(pivot, sense.sign() * angle);
                pair = next;
                turned += angle;
            }
            // Twenty exterior angles down B, the centre lower and farther out.
            assert!((turned - 20.0 * ext).abs() < 1e-9, "{n}-gon: {turned}");
            assert!(
                pose.y < ia + ib && pose.x.abs() > dx.abs(),
                "{n}-gon: {pose:?}"
            );
        }
    }
}
