//! Times of impact of translations: how far a polygon can move along a direction before it
//! touches another polygon or a boundary.

use super::{CULL_SLACK, Shape, common_sides, meeting_stretch, on_segment};
use crate::contact::Boundary;
use crate::geom::{Vec2, cross};

/// Distance A can translate along the unit `dir`, at most `max`, before a vertex of one
/// polygon enters an edge of the other. Pairs within `tol` of a line now are left to the
/// caller's contacts.
pub fn cast(a: &Shape, b: &Shape, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
    // Cull with the circumcircles: B must lie ahead, within the swept strip.
    let rel = b.c - a.c;
    let reach = a.r + b.r + tol;
    if cross(dir, rel).abs() > reach || dir.dot(&rel) < -reach || dir.dot(&rel) > max + reach {
        return None;
    }
    by_sides!(common_sides(a, b), cast_of(a, b, dir, max, tol))
}

/// [`cast`] past its cull; `N` as in [`Shape::sides`], for both.
#[inline(always)]
pub(super) fn cast_of<const N: usize>(
    a: &Shape,
    b: &Shape,
    dir: Vec2,
    max: f64,
    tol: f64,
) -> Option<f64> {
    let mut best = max;
    let mut hit = false;
    // Vertices of P moving along `d` against the edges of Q (P = A with d = dir, then
    // P = B with d = -dir in A's frame).
    for (p, q, d) in [(a, b, dir), (b, a, -dir)] {
        if q.windowed() {
            if let Some(t) = cast_windowed(p, q, d, best, tol) {
                best = t;
                hit = true;
            }
            continue;
        }
        // Only vertices whose ray passes within the circumcircle of Q can hit it (a mask
        // for up to 64 vertices, one machine word; larger polygons test every vertex).
        // (Many-sided against few-sided, as only tests pair them: P's vertices built.)
        let built: Vec<Vec2>;
        let pv: &[Vec2] = if N == 0 && p.computed() {
            built = p.verts().collect();
            &built
        } else {
            &p.stored_verts()[..p.sides::<N>()]
        };
        let cull = pv.len() <= 64;
        let mut mask: u64 = 0;
        if cull {
            for (i, &w) in pv.iter().enumerate() {
                let rel = q.c - w;
                if cross(d, rel).abs() <= q.r + tol && d.dot(&rel) >= -(q.r + tol) {
                    mask |= 1u64 << i;
                }
            }
            if mask == 0 {
                continue;
            }
        }
        for k in 0..q.sides::<N>() {
            let (e0, e1, n) = q.edge_of::<N>(k);
            let rate = n.dot(&d);
            if rate >= 0.0 {
                continue;
            }
            for (vi, &w) in pv.iter().enumerate() {
                if cull && mask & (1u64 << vi) == 0 {
                    continue;
                }
                if let Some(t) = crossing(w, d, rate, e0, e1, n, tol, best) {
                    best = t;
                    hit = true;
                }
            }
        }
    }
    hit.then_some(best)
}

/// [`cast_of`]'s vertices of P moving along the unit `d`, at most `max`, against the edges
/// of Q, for Q of at least [`super::WINDOW_MIN_SIDES`] sides: the same crossings, each vertex tested
/// only against the edges near where its ray can first meet Q. That is on the ray's stretch
/// between its entry into Q's circumcircle (grown by the tolerance) and its entry into Q's
/// incircle (or its exit from the circumcircle, when it misses the incircle), since Q lies
/// between the two circles: a stretch at most `r sin(pi / n)` long, so a few edges.
/// Returns the least crossing found below `max`, if any.
fn cast_windowed(p: &Shape, q: &Shape, d: Vec2, max: f64, tol: f64) -> Option<f64> {
    let outer = q.r + tol + CULL_SLACK;
    let inner = (q.a - CULL_SLACK).max(0.0);
    // The ray w + t d against the circles about Q's centre (t = m -+ sqrt(r^2 - h^2)): the
    // stretch [t_in, t_end] where its first meeting with Q can lie, if any.
    let stretch = |w: Vec2| -> Option<(f64, f64)> {
        let rel = q.c - w;
        let m = d.dot(&rel);
        let h2 = (rel.norm_squared() - m * m).max(0.0);
        if h2 > outer * outer {
            return None;
        }
        let out_half = (outer * outer - h2).sqrt();
        let t_end = if h2 < inner * inner {
            m - (inner * inner - h2).sqrt()
        } else {
            m + out_half
        };
        Some(((m - out_half).max(0.0), t_end))
    };
    let mut best = max;
    let mut hit = false;
    let visit = |k: usize, best: &mut f64, hit: &mut bool| {
        let w = p.vert(k);
        let Some((t_in, t_end)) = stretch(w) else {
            return;
        };
        let t_end = t_end.min(*best);
        if t_end < t_in {
            return;
        }
        let mid = w + d * (0.5 * (t_in + t_end));
        q.for_edges_near(mid, 0.5 * (t_end - t_in) + tol, |k| {
            let (e0, e1, n) = q.edge(k);
            let rate = n.dot(&d);
            if rate < 0.0
                && let Some(t) = crossing(w, d, rate, e0, e1, n, tol, *best)
            {
                *best = t;
                *hit = true;
            }
        });
    };
    // Only the vertices that can face Q during the travel ([`Shape::for_vertices_facing`]),
    // the one facing it first; without that window, the vertex nearest Q goes first: its
    // meeting, if any, bounds the others', and only the vertices within Q's circumradius,
    // the tolerance and that bound of Q's centre can meet it sooner (a vertex moves at most
    // its travel). The least meeting does not depend on the order.
    if p.computed() {
        // Circumcircles that never come near: no vertex of P meets Q.
        let (from, to) = translation_stretch(p, q, d, max, tol)?;
        let rel = q.c - p.c - d * from;
        if p.for_vertices_facing(rel, q, tol, 0.0, to - from, |k| {
            visit(k, &mut best, &mut hit)
        }) {
            return hit.then_some(best);
        }
    }
    let first = p.nearest_vertex(q.c);
    visit(first, &mut best, &mut hit);
    p.for_vertices_near(q.c, q.r + tol + CULL_SLACK + best, |k| {
        if k != first {
            visit(k, &mut best, &mut hit);
        }
    });
    hit.then_some(best)
}

/// The stretch `[from, to]` of P's translation along the unit `d`, at most `max`, relative
/// to Q, where their first meeting can lie ([`meeting_stretch`], the distance of the
/// centres: `|rel - t d|` falls to `l` at `t = m - sqrt(l^2 - h^2)`).
fn translation_stretch(p: &Shape, q: &Shape, d: Vec2, max: f64, tol: f64) -> Option<(f64, f64)> {
    let rel = q.c - p.c;
    let m = d.dot(&rel);
    let h2 = (rel.norm_squared() - m * m).max(0.0);
    let entry = |l: f64| -> Option<f64> {
        if rel.norm_squared() <= l * l {
            return Some(0.0);
        }
        if m <= 0.0 || h2 >= l * l {
            return None;
        }
        Some(m - (l * l - h2).sqrt())
    };
    let outer = p.r + q.r + tol + CULL_SLACK;
    let inner = p.a + q.a - tol - CULL_SLACK;
    meeting_stretch(entry, outer, inner, max, STRETCH_SLACK)
}

/// Slack (diameters) of [`translation_stretch`]'s ends: far above the rounding of a circle's
/// entry near a tangency (about 1e-8).
const STRETCH_SLACK: f64 = 1e-6;

/// When the vertex `w`, moving along the unit `d` at the rate `rate` (< 0) towards the line
/// of the edge `[e0, e1]` (outward normal `n`), crosses it on the segment no later than
/// `best`: the distance it travels. A vertex within `tol` of the line now is left to the
/// contacts.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn crossing(
    w: Vec2,
    d: Vec2,
    rate: f64,
    e0: Vec2,
    e1: Vec2,
    n: Vec2,
    tol: f64,
    best: f64,
) -> Option<f64> {
    let d0 = n.dot(&(w - e0));
    if d0 <= tol {
        return None;
    }
    let t = d0 / -rate;
    (t <= best && on_segment(w + d * t, e0, e1)).then_some(t)
}

/// Distance A can translate along `dir` before touching a boundary.
pub fn cast_boundary(a: &Shape, bd: Boundary, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
    let (n, _) = bd.plane();
    let rate = n.dot(&dir);
    if rate >= 0.0 {
        return None;
    }
    let mut best: Option<f64> = None;
    let mut vertex = |w: Vec2| {
        let d0 = bd.distance(w);
        if d0 <= tol {
            return;
        }
        let t = d0 / -rate;
        if t <= max && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    if a.computed() {
        // Many-sided: only the vertices within the travel of the boundary can meet it.
        let (nrm, off) = bd.plane();
        let reach = max * -rate * (1.0 + 1e-12);
        a.for_vertices_within_of_line(nrm, off, reach, |k| vertex(a.vert(k)));
    } else {
        a.stored_verts().iter().for_each(|&w| vertex(w));
    }
    best
}
