//! The time of impact of a turn about a point where two many-sided polygons touch, from the
//! vertices and edges next to it (the sector argument, `docs/engine.md`, "The parts'
//! shortcuts"): the value the scan of [`super::rotate`] finds, bit for bit.

use super::rotate::{BOUND_SLACK, meeting_within, trig_lower_bound};
use super::{CULL_SLACK, Shape};
use crate::geom::{Sense, Vec2, point_segment_distance, window_atan2};

/// Vertices either side of the edge under the pivot that [`touching_toi`] tests (and the
/// edges either side of that edge).
const TOUCHING_SPAN: i64 = 1;

/// [`rotate_toi`] of two many-sided polygons touching at the pivot (within the tolerance of
/// both boundaries), from the vertices and edges next to it; `None` when the pair is not
/// such (not both many-sided, or the pivot off a boundary).
///
/// Why those suffice (the sector argument): seen from a point of both boundaries, each
/// convex body lies within an angle of at most half a turn whose sides are its boundary's
/// two rays from the point, along its edges there; the two angles meet only at the point.
/// Turning A about it turns A's angle rigidly, so the first meeting comes when A's ray on
/// the closing side reaches B's, and it is made by the nearer of the two rays' far ends: a
/// vertex of A or of B next to the pivot, landing on an edge next to it (within the shorter
/// of the two edges, so within one vertex spacing of either polygon's vertex or edge under
/// the pivot). Every pair of such a vertex and edge is tested with the scan's own root and
/// segment test, so the least root is the scan's: the same value, bit for bit (debug builds
/// check it against [`super::rotate::scanned_toi`]).
///
/// Not such a pair either: one whose vertices next to the pivot leave no line through it
/// between the two polygons, or lie behind an edge next to it by more than the tolerance
/// (they overlap), or whose turn presses a vertex next to the pivot into the other
/// polygon's edge it touches now (the gap on the closing side is shut).
pub(super) fn touching_toi(
    a: &Shape,
    pivot: Vec2,
    sense: Sense,
    b: &Shape,
    max: f64,
    tol: f64,
) -> Option<Option<f64>> {
    if !(a.windowed() && b.windowed()) {
        return None;
    }
    let on = tol + CULL_SLACK;
    // B first: a roll's pivot lies on A's boundary at every call, so B's test refuses the
    // grains other than the pivot's body, at once.
    let near_b = Near::of(b, pivot, on)?;
    let near_a = Near::of(a, pivot, on)?;
    if !near_a.apart_from(&near_b, pivot, on) {
        return None;
    }
    let s = sense.sign();
    let mut best = max;
    let mut hit = false;
    // A's vertices turn with sign s against B's edges; in A's frame B's vertices turn with
    // sign -s against A's edges (as in the scan).
    for (p, q, sp) in [(&near_a, &near_b, s), (&near_b, &near_a, -s)] {
        for &w in &p.verts {
            let u = w - pivot;
            let lever = u.norm();
            if lever <= tol {
                continue;
            }
            for &(e0, e1, n) in &q.edges {
                let reach = lever * best + tol + CULL_SLACK;
                let d0 = n.dot(&(w - e0));
                let beta = sp * (n.y * u.x - n.x * u.y);
                // A vertex within the edge's slab and touching its line now (or behind it)
                // while the turn presses it in (a face turned into its partner), or behind it
                // by more than the tolerance (the pair overlaps): the gap on the closing side
                // is shut, the sector argument does not hold, and the scan, which leaves a
                // crossing happening now out, decides. The margin `on` keeps this test on
                // the safe side of the root's own `tol` test, whose rounding differs.
                if d0 <= on && (d0 < -tol || beta < 0.0) && in_slab(w, e0, e1, on) {
                    return None;
                }
                // Farther from the edge (or its line) than it travels (arc >= chord): it
                // cannot meet it.
                if d0.abs() > reach || point_segment_distance(w, e0, e1) > reach {
                    continue;
                }
                let alpha = n.dot(&u);
                // Its distance from the edge's line stays positive over the best turn so far
                // ([`trig_lower_bound`]): no root within it.
                if best <= std::f64::consts::PI
                    && trig_lower_bound(d0, alpha, beta, best) > BOUND_SLACK
                {
                    continue;
                }
                if let Some(t) = meeting_within(w, pivot, sp, (e0, e1, n), tol, best) {
                    best = t;
                    hit = true;
                }
            }
        }
    }
    Some(hit.then_some(best))
}

/// True when the point `w` projects onto the segment `[e0, e1]`, or within `d` of it.
#[inline]
fn in_slab(w: Vec2, e0: Vec2, e1: Vec2, d: f64) -> bool {
    let e = e1 - e0;
    let l = e.norm();
    (w - e0).dot(&e) >= -d * l && (w - e1).dot(&e) <= d * l
}

/// The vertices and edges of a many-sided polygon next to a point of its boundary
/// ([`touching_toi`]).
struct Near {
    verts: [Vec2; 2 * TOUCHING_SPAN as usize + 2],
    edges: [(Vec2, Vec2, Vec2); 2 * TOUCHING_SPAN as usize + 1],
}

impl Near {
    /// Those of `shape` about the edge whose arc of polar angle holds `p`; `None` when `p`
    /// lies farther than `on` from the boundary (by the largest separation from those edges'
    /// lines, which is the distance inside and a lower bound on it outside).
    fn of(shape: &Shape, p: Vec2, on: f64) -> Option<Near> {
        let rel = p - shape.c;
        // Off the ring between the inradius and the circumradius: off the boundary.
        let d2 = rel.norm_squared();
        let (lo, hi) = (shape.a - on, shape.r + on);
        if d2 > hi * hi || (lo > 0.0 && d2 < lo * lo) {
            return None;
        }
        let n = shape.n() as i64;
        let k0 = shape.angle_index(window_atan2(rel.y, rel.x)).floor() as i64;
        let vert = |i: i64| shape.vert((k0 - TOUCHING_SPAN + i).rem_euclid(n) as usize);
        let verts: [Vec2; 2 * TOUCHING_SPAN as usize + 2] = std::array::from_fn(|i| vert(i as i64));
        let edges: [(Vec2, Vec2, Vec2); 2 * TOUCHING_SPAN as usize + 1] =
            std::array::from_fn(|i| {
                let k = (k0 - TOUCHING_SPAN + i as i64).rem_euclid(n) as usize;
                (verts[i], verts[i + 1], shape.normal(k))
            });
        let sep = edges
            .iter()
            .map(|&(e0, _, nrm)| nrm.dot(&(p - e0)))
            .fold(f64::NEG_INFINITY, f64::max);
        (sep.abs() <= on).then_some(Near { verts, edges })
    }

    /// True when a line through `p` along one of the edges of either polygon leaves this
    /// one's vertices next to `p` on one side and `other`'s on the other (within `on`). A
    /// convex body lies within the angle its boundary's rays from a point of it span, rays
    /// to its vertices next to that point, so the line then parts the whole bodies: the
    /// pair does not overlap (beyond `on`), which the sector argument needs.
    fn apart_from(&self, other: &Near, p: Vec2, on: f64) -> bool {
        let parts = |n: Vec2| {
            self.verts.iter().all(|v| n.dot(&(v - p)) <= on)
                && other.verts.iter().all(|v| n.dot(&(v - p)) >= -on)
        };
        self.edges.iter().any(|&(_, _, n)| parts(n))
            || other.edges.iter().any(|&(_, _, n)| parts(-n))
    }
}
