//! The separating-axis test of two convex polygons and the exact gap built on it.

use super::{CULL_SLACK, Shape};
use crate::geom::{Vec2, closest_on_segment, point_segment_distance, v2, window_atan2};
use std::f64::consts::TAU;

/// Separating-axis test over both polygons' edge normals: the largest separation and its axis
/// (unit, from B into A). The separation is the exact gap when the polygons overlap or when
/// their closest features are a vertex and an edge.
pub fn sat(a: &Shape, b: &Shape) -> (f64, Vec2) {
    let r = sat_features(a, b, f64::INFINITY);
    (r.sep, r.axis)
}

/// The witness of a separating-axis result: the edge (start `e0`, end `e1`) whose normal
/// gives the separation, and the vertex of the other polygon nearest that edge's line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Witness {
    pub(super) e0: Vec2,
    pub(super) e1: Vec2,
    pub(super) vertex: Vec2,
}

/// A separating-axis result: the largest separation found (diameters), its axis (unit, from
/// B into A), and its witness, absent when the test stopped at a bound above its `stop`
/// before evaluating an edge (the separation is then only known to exceed `stop`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Separation {
    pub(super) sep: f64,
    pub(super) axis: Vec2,
    pub(super) witness: Option<Witness>,
}

impl Separation {
    /// A separation known only as the value `sep`, without an edge: a bound, or the start of
    /// a search (minus infinity).
    fn bound(sep: f64) -> Separation {
        Separation {
            sep,
            axis: v2(0.0, 1.0),
            witness: None,
        }
    }
}

/// [`sat`] with its witness; returns early, with some separation above `stop` (or a lower
/// bound on the largest one, from the centres and radii, when that is above `stop`), once
/// one is found.
pub(super) fn sat_features(a: &Shape, b: &Shape, stop: f64) -> Separation {
    // The commonest orders get code for their own number of sides, as `by_sides!` gives the
    // other kernels; matched here on both orders at once, which the separating-axis test's
    // many calls make worth it (measured in `docs/speed.md`).
    match (a.n(), b.n()) {
        (3, 3) => sat_bounded::<3>(a, b, stop),
        (4, 4) => sat_bounded::<4>(a, b, stop),
        (5, 5) => sat_bounded::<5>(a, b, stop),
        (6, 6) => sat_bounded::<6>(a, b, stop),
        (na, nb) if na <= BOUNDED_SAT_MAX && nb <= BOUNDED_SAT_MAX => sat_bounded::<0>(a, b, stop),
        _ if a.windowed() && b.windowed() => sat_windowed(a, b, stop),
        _ => sat_walk(a, b, stop),
    }
}

/// Largest number of sides for which [`sat_bounded`] keeps its bounds on the stack.
pub(super) const BOUNDED_SAT_MAX: usize = 16;

/// [`sat_features`] by bounds: along the normal `n` of an edge of P, whose line lies the
/// inradius `a_P` from P's centre, the separation of Q is `n . (c_Q - c_P) - a_P` less Q's
/// extent towards P, which lies between Q's inradius and its circumradius (with `a` a hair
/// below the inradius, the upper bound stays one and the lower bound is off by far less than
/// [`CULL_SLACK`]). The largest lower bound is a floor for the result; only
/// the edges whose upper bound reaches it are evaluated, in the order and with the tie rule
/// of [`sat_walk`], so the result is the same. `N` > 0: both polygons have `N` sides (the
/// same operations, with the loops' lengths known when compiling); 0: any numbers up to
/// [`BOUNDED_SAT_MAX`].
#[inline(always)]
pub(super) fn sat_bounded<const N: usize>(a: &Shape, b: &Shape, stop: f64) -> Separation {
    let mut ub = [0.0f64; 2 * BOUNDED_SAT_MAX];
    let mut floor = f64::NEG_INFINITY;
    for (pass, (p, q)) in [(b, a), (a, b)].into_iter().enumerate() {
        let ub = &mut ub[pass * BOUNDED_SAT_MAX..];
        let np = p.sides::<N>();
        let d = q.c - p.c;
        let aa = p.a + q.a;
        // The largest bound, in two interleaved maxima (half the chain of dependent
        // operations); less the extent's spread once, as rounding is monotone.
        let (mut even, mut odd) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for (k, (n, u)) in p.stored_normals()[..np]
            .iter()
            .zip(ub.iter_mut())
            .enumerate()
        {
            *u = n.dot(&d) - aa;
            if k % 2 == 0 {
                even = even.max(*u);
            } else {
                odd = odd.max(*u);
            }
        }
        floor = floor.max(even.max(odd) - (q.r - q.a) - p.spread);
    }
    let floor = floor - CULL_SLACK;
    // A lower bound already above `stop`: some separation above it.
    if floor > stop {
        return Separation::bound(floor);
    }
    // The best separation so far, and where (none before an edge is evaluated): pass (0:
    // edges of B), edge, vertex of the other.
    let mut best: (f64, Option<(usize, usize, usize)>) = (f64::NEG_INFINITY, None);
    let pairs = [(b, a), (a, b)];
    let result = |(s, at): (f64, Option<(usize, usize, usize)>)| {
        let Some((pass, k, j)) = at else {
            return Separation::bound(s);
        };
        let (p, q) = pairs[pass];
        let sign = if pass == 0 { 1.0 } else { -1.0 };
        let (e0, e1, n) = p.edge(k);
        Separation {
            sep: s,
            axis: n * sign,
            witness: Some(Witness {
                e0,
                e1,
                vertex: q.vert(j),
            }),
        }
    };
    for (pass, (p, q)) in pairs.into_iter().enumerate() {
        let (np, m) = (p.sides::<N>(), q.sides::<N>());
        let ub = &ub[pass * BOUNDED_SAT_MAX..pass * BOUNDED_SAT_MAX + np];
        let (pn, pv, qv) = (
            &p.stored_normals()[..np],
            &p.stored_verts()[..np],
            &q.stored_verts()[..m],
        );
        for (k, &u) in ub.iter().enumerate() {
            if u < floor || u + CULL_SLACK <= best.0 {
                continue;
            }
            let n = pn[k];
            let pk = pv[k];
            let val = |x: usize| n.dot(&(qv[x] - pk));
            // The nearest vertex of Q, with the walk's choice between two at the same
            // distance: the first by index for edge 0 (where the walk starts), else the
            // first met going counter-clockwise (the last vertex before vertex 0).
            let mut j = 0;
            let mut s = val(0);
            for x in 1..m {
                let v = val(x);
                if if k == 0 {
                    v.total_cmp(&s).is_lt()
                } else {
                    v < s
                } {
                    s = v;
                    j = x;
                }
            }
            let last = m - 1;
            if k > 0 && j == 0 && val(last) == s {
                j = last;
            }
            if s > best.0 {
                best = (s, Some((pass, k, j)));
                if s > stop {
                    return result(best);
                }
            }
        }
    }
    result(best)
}

/// Index of the edge of the regular polygon `p` whose outward normal points nearest the
/// direction `d` (normals turn counter-clockwise with the edge index), to rounding.
fn nearest_normal(p: &Shape, d: Vec2) -> usize {
    let n = p.n();
    let step = TAU / n as f64;
    let t = (window_atan2(d.y, d.x) - p.theta) / step - 0.5;
    (t.round() as i64).rem_euclid(n as i64) as usize
}

/// Index of the vertex of the regular polygon `q` nearest the direction `d` from its centre,
/// to rounding.
fn nearest_vertex(q: &Shape, d: Vec2) -> usize {
    let m = q.n();
    let step = TAU / m as f64;
    let t = (window_atan2(d.y, d.x) - q.theta) / step;
    (t.round() as i64).rem_euclid(m as i64) as usize
}

/// [`sat_walk`]'s result for two regular polygons of at least [`super::WINDOW_MIN_SIDES`] sides, at
/// a cost that does not grow with the number of sides: [`sat_bounded`]'s bounds (along the
/// normal of edge k of P the separation lies within `q.r - q.a` below
/// `u_k = n_k . (c_Q - c_P) - a_P - a_Q`) single out the edges whose bound reaches the largest
/// lower bound, a short run around the edge whose normal points at Q (`u_k` falls off both
/// ways from it as a cosine); each is evaluated at the vertex of Q the walk would stop at,
/// found by walking from two vertices before the one facing the edge. The edges are taken
/// in the walk's order and with its tie rules, so the result is the walk's bit for bit
/// (`tests`: random pairs, 17 to 256 sides, against [`sat_walk`]).
fn sat_windowed(a: &Shape, b: &Shape, stop: f64) -> Separation {
    let pairs = [(b, a), (a, b)];
    let mut peak = [(0usize, 0.0f64); 2];
    let mut floor = f64::NEG_INFINITY;
    for (pass, (p, q)) in pairs.into_iter().enumerate() {
        let np = p.n();
        let d = q.c - p.c;
        let aa = p.a + q.a;
        let ub = |k: usize| p.normal(k).dot(&d) - aa;
        // Climb from the closed-form edge to the largest bound (rounding may put it next door).
        let mut k = nearest_normal(p, d);
        let mut u = ub(k);
        for _ in 0..np {
            let (up, down) = ((k + 1) % np, (k + np - 1) % np);
            let (uu, ud) = (ub(up), ub(down));
            if uu > u && uu >= ud {
                (k, u) = (up, uu);
            } else if ud > u {
                (k, u) = (down, ud);
            } else {
                break;
            }
        }
        peak[pass] = (k, u);
        floor = floor.max(u - (q.r - q.a));
    }
    let floor = floor - CULL_SLACK;
    if floor > stop {
        return Separation::bound(floor);
    }
    let mut best = Separation::bound(f64::NEG_INFINITY);
    let mut run: smallvec::SmallVec<[usize; 16]> = smallvec::SmallVec::new();
    for (pass, (p, q)) in pairs.into_iter().enumerate() {
        let sign = if pass == 0 { 1.0 } else { -1.0 };
        let (np, m) = (p.n(), q.n());
        let d = q.c - p.c;
        let aa = p.a + q.a;
        let ub = |k: usize| p.normal(k).dot(&d) - aa;
        // The edges whose bound reaches the floor: a run about the peak, in index order.
        let (k0, _) = peak[pass];
        run.clear();
        run.push(k0);
        let mut lo = k0;
        while run.len() < np {
            let k = (lo + np - 1) % np;
            if ub(k) < floor {
                break;
            }
            run.push(k);
            lo = k;
        }
        let mut hi = k0;
        while run.len() < np {
            let k = (hi + 1) % np;
            if ub(k) < floor {
                break;
            }
            run.push(k);
            hi = k;
        }
        run.sort_unstable();
        for &k in &run {
            let n = p.normal(k);
            let pk = p.vert(k);
            let val = |x: usize| n.dot(&(q.vert(x) - pk));
            // The walk's vertex: for edge 0 the first nearest by index; else the walk from
            // the vertex it left, which lies before this edge's nearest vertex and reaches it
            // through strictly falling values, as does a walk from two vertices before it.
            let facing = nearest_vertex(q, -n);
            let j = if k == 0 {
                let mut j = (facing + m - 2) % m;
                let mut s = val(j);
                for off in [m - 1, 0, 1, 2] {
                    let x = (facing + off) % m;
                    let v = val(x);
                    if v.total_cmp(&s).is_lt() || (v.total_cmp(&s).is_eq() && x < j) {
                        (j, s) = (x, v);
                    }
                }
                j
            } else {
                let mut j = (facing + m - 2) % m;
                for _ in 0..m {
                    let next = if j + 1 == m { 0 } else { j + 1 };
                    if val(next) < val(j) {
                        j = next;
                    } else {
                        break;
                    }
                }
                j
            };
            if offer(&mut best, val(j), p, k, sign, q.vert(j), stop) {
                return best;
            }
        }
    }
    best
}

/// Keeps the separation `s` along the normal of edge `k` of P (axis turned by `sign` to point
/// from B into A), with the vertex of the other polygon it was measured at, when it beats the
/// best so far; true when it also exceeds `stop` (the test may end).
#[inline]
fn offer(
    best: &mut Separation,
    s: f64,
    p: &Shape,
    k: usize,
    sign: f64,
    vertex: Vec2,
    stop: f64,
) -> bool {
    if s > best.sep {
        let (e0, e1, _) = p.edge(k);
        *best = Separation {
            sep: s,
            axis: p.normal(k) * sign,
            witness: Some(Witness { e0, e1, vertex }),
        };
        return s > stop;
    }
    false
}

/// [`sat_features`] by walking: one walk around Q serves every edge of P.
pub(super) fn sat_walk(a: &Shape, b: &Shape, stop: f64) -> Separation {
    let mut best = Separation::bound(f64::NEG_INFINITY);
    for (p, q, sign) in [(b, a, 1.0), (a, b, -1.0)] {
        // Edge normals of P turn counter-clockwise with k, so the vertex of Q that minimises
        // n_k . w moves counter-clockwise too: one walk around Q serves every edge.
        let m = q.n();
        let val = |k: usize, j: usize| p.normal(k).dot(&(q.vert(j) - p.vert(k)));
        let mut j = (0..m)
            .min_by(|&x, &y| val(0, x).total_cmp(&val(0, y)))
            .unwrap_or(0);
        for k in 0..p.n() {
            let mut steps = 0;
            while steps < m {
                let next = if j + 1 == m { 0 } else { j + 1 };
                if val(k, next) < val(k, j) {
                    j = next;
                    steps += 1;
                } else {
                    break;
                }
            }
            if offer(&mut best, val(k, j), p, k, sign, q.vert(j), stop) {
                return best;
            }
        }
    }
    best
}

/// Exact signed gap between two convex polygons.
pub fn gap(a: &Shape, b: &Shape) -> f64 {
    let r = sat_features(a, b, f64::INFINITY);
    gap_after_sat(a, b, r.sep, r.witness)
}

/// [`gap`] when it is below `limit` (the same value), else `None`.
pub fn gap_below(a: &Shape, b: &Shape, limit: f64) -> Option<f64> {
    gap_up_to(a, b, limit)
        .map(|(g, _)| g)
        .filter(|&g| g < limit)
}

/// The gap of two polygons that do not overlap, and the unit direction from B's closest
/// point to A's: the rate at which the gap grows as A translates along a unit vector `v` is
/// `u . v`. When they overlap, the (negative) separation and its axis.
pub fn gap_dir(a: &Shape, b: &Shape) -> (f64, Vec2) {
    let Separation {
        sep,
        axis: m,
        witness,
    } = sat_features(a, b, f64::INFINITY);
    if sep <= 0.0 {
        return (sep, m);
    }
    if witness.is_some_and(|w| w.projects_inside()) {
        return (sep, m);
    }
    // From 17 sides, edge windows; the witness pair's distance bounds the least one.
    let bound = witness
        .filter(|_| a.windowed() && b.windowed())
        .map(|w| point_segment_distance(w.vertex, w.e0, w.e1));
    closest_pair(a, b, m, bound)
}

/// [`gap_dir`] past its separating-axis test: the least distance between a vertex of one
/// polygon and an edge of the other, the first such pair in the scan's order (A's vertices
/// against B's edges, then B's against A's, by index), and the unit direction from the
/// edge's point to the vertex (turned to point into A); `m` stands in for the direction when
/// they touch. With `bound`, the distance of some vertex-edge pair, each vertex is tested
/// only against the edges within the least distance found so far, starting a hair above the
/// bound ([`Shape::for_edges_near`]), in index order: the pairs left out are farther than
/// that, so the result is the full scan's bit for bit.
pub(super) fn closest_pair(a: &Shape, b: &Shape, m: Vec2, bound: Option<f64>) -> (f64, Vec2) {
    let mut best = (
        bound.map_or(f64::INFINITY, |d| d * (1.0 + 1e-9) + 1e-300),
        m,
    );
    for (p, q, sign) in [(a, b, 1.0), (b, a, -1.0)] {
        let pair = |w: Vec2, k: usize, best: &mut (f64, Vec2)| {
            let (e0, e1, _) = q.edge(k);
            let c = closest_on_segment(w, e0, e1);
            let d = (w - c).norm();
            if d < best.0 {
                // Touching (d = 0): no direction; the separating axis stands in.
                let u = if d > 0.0 { (w - c) * (sign / d) } else { m };
                *best = (d, u);
            }
        };
        // Only the vertices within Q's circumradius and the bound of its centre can be
        // nearer than the bound: many-sided, those of P's window, in index order.
        // Few-sided, every vertex by index (no list to fill).
        let window = (bound.is_some() && p.computed()).then(|| {
            let mut ws: smallvec::SmallVec<[usize; 32]> = smallvec::SmallVec::new();
            p.for_vertices_near(q.c, q.r + best.0, |k| ws.push(k));
            ws.sort_unstable();
            ws
        });
        let every = 0..if window.is_some() { 0 } else { p.n() };
        for w in window.into_iter().flatten().chain(every).map(|k| p.vert(k)) {
            if (w - q.c).norm() - q.r > best.0 {
                continue;
            }
            if bound.is_some() {
                // In index order, as the full scan meets them (ties between neighbouring
                // edges at their shared vertex round differently).
                let mut ks: smallvec::SmallVec<[usize; 16]> = smallvec::SmallVec::new();
                q.for_edges_near(w, best.0, |k| ks.push(k));
                ks.sort_unstable();
                for k in ks {
                    pair(w, k, &mut best);
                }
            } else {
                for k in 0..q.n() {
                    pair(w, k, &mut best);
                }
            }
        }
    }
    best
}

impl Witness {
    /// True when the witness vertex projects inside the witness edge: the separation is
    /// then attained by that vertex-edge pair, and no pair of points is closer.
    pub(super) fn projects_inside(&self) -> bool {
        let e = self.e1 - self.e0;
        let t = (self.vertex - self.e0).dot(&e);
        t >= 0.0 && t <= e.norm_squared()
    }
}

/// The gap from a separating-axis result `(sep, witness)` of A and B (without a witness,
/// the gap is found from the vertex-edge distances).
pub(super) fn gap_after_sat(a: &Shape, b: &Shape, sep: f64, witness: Option<Witness>) -> f64 {
    if sep <= 0.0 {
        return sep;
    }
    if witness.is_some_and(|w| w.projects_inside()) {
        return sep;
    }
    // Apart: the distance is attained between a vertex and an edge (or two vertices).
    let mut d = f64::INFINITY;
    for (p, q) in [(a, b), (b, a)] {
        if q.windowed() {
            // Many-sided: the vertex nearest Q first, then the others within Q's
            // circumradius and the least distance so far of its centre (no other can be
            // nearer), each against the edges within that distance; the least distance does
            // not depend on the order. Before any distance is known, the edges facing the
            // first vertex give one (the window with no reach).
            let visit = |w: Vec2, d: &mut f64| {
                if (w - q.c).norm() - q.r > *d {
                    return;
                }
                let nearer = |k: usize, d: &mut f64| {
                    let (e0, e1, _) = q.edge(k);
                    *d = d.min(point_segment_distance(w, e0, e1));
                };
                if d.is_infinite() {
                    q.for_edges_near(w, 0.0, |k| nearer(k, d));
                }
                let reach = *d;
                q.for_edges_near(w, reach, |k| nearer(k, d));
            };
            let first = p.nearest_vertex(q.c);
            visit(p.vert(first), &mut d);
            if p.computed() {
                p.for_vertices_near(q.c, q.r + d, |k| {
                    if k != first {
                        visit(p.vert(k), &mut d);
                    }
                });
            } else {
                for k in (0..p.n()).filter(|&k| k != first) {
                    visit(p.vert(k), &mut d);
                }
            }
            continue;
        }
        // Few-sided Q (never computed); P's vertices from its table when it has one.
        let built: Vec<Vec2>;
        let pv: &[Vec2] = if p.computed() {
            built = p.verts().collect();
            &built
        } else {
            p.stored_verts()
        };
        for &w in pv {
            if (w - q.c).norm() - q.r > d {
                continue;
            }
            for k in 0..q.n() {
                let (e0, e1, _) = q.edge(k);
                d = d.min(point_segment_distance(w, e0, e1));
            }
        }
    }
    d
}

/// The gap of A to B and the separating axis when the gap is at most `tol`: the test that
/// decides whether [`contact`] reports a contact.
pub(super) fn touching_gap(a: &Shape, b: &Shape, tol: f64) -> Option<(f64, Vec2)> {
    gap_up_to(a, b, tol)
}

/// The exact gap of A and B and their separating axis when the gap is at most `limit`; the
/// circumcircles and the separating axes rule out the pairs farther apart first.
pub(super) fn gap_up_to(a: &Shape, b: &Shape, limit: f64) -> Option<(f64, Vec2)> {
    let r = sat_up_to(a, b, limit)?;
    let g = gap_after_sat(a, b, r.sep, r.witness);
    (g <= limit).then_some((g, r.axis))
}

/// The complete separating-axis result of A and B (separation, axis, witness) unless their
/// circumcircles or that test put them farther apart than `limit`.
pub(super) fn sat_up_to(a: &Shape, b: &Shape, limit: f64) -> Option<Separation> {
    if (a.c - b.c).norm() > a.r + b.r + limit {
        return None;
    }
    let r = sat_features(a, b, limit);
    (r.sep <= limit).then_some(r)
}
