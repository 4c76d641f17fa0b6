//! Exact kernels for convex polygons (counter-clockwise vertices, world frame).
//!
//! Signs: `normal` points from B (the other body) into A (the grain the query is about); a gap
//! is positive apart and negative overlapping. Edge k runs from vertex k to vertex k + 1, and
//! its outward normal is the edge direction turned by -90 degrees.

use crate::contact::{Boundary, Cone, Contact};
use crate::geom::{
    Sense, Vec2, closest_on_segment, cross, entering_root, perp, point_segment_distance, rotate, v2,
};
use std::f64::consts::TAU;

/// Relative tolerance on a segment's parameter when deciding that a crossing lies on it
/// (inclusive: a hit at a segment's very end counts, which can only stop a move early).
const SEGMENT_EPS: f64 = 1e-12;
/// Angle (radians) within which a rotational root is taken for the contact present now.
const ROOT_ANGLE_EPS: f64 = 1e-9;
/// Slack (diameters) on the distance culls of the times of impact, far above rounding: a
/// pair is skipped only when it is farther apart than its travel by more than this.
const CULL_SLACK: f64 = 1e-9;

/// A polygon as the kernels see it: vertices, centre and circumradius (for culling).
#[derive(Clone, Copy, Debug)]
pub struct Shape<'a> {
    /// World-frame vertices, counter-clockwise.
    pub v: &'a [Vec2],
    /// Unit outward normal of each edge (edge k from vertex k to vertex k + 1).
    pub n: &'a [Vec2],
    /// Centre.
    pub c: Vec2,
    /// Circumradius.
    pub r: f64,
    /// A lower bound on the distance from the centre to every edge's line: the inradius, less
    /// at most a part in 1e12 of it (so that the separating-axis test's bounds, which take it
    /// for the inradius, stay within their slack).
    pub a: f64,
}

impl Shape<'_> {
    #[inline]
    fn n(&self) -> usize {
        self.v.len()
    }

    /// Number of sides: `N` when it is not 0 (a caller that knows it when compiling), else
    /// the slices' length.
    #[inline(always)]
    fn sides<const N: usize>(&self) -> usize {
        if N > 0 { N } else { self.v.len() }
    }

    /// Edge k: start, end, outward unit normal.
    #[inline]
    fn edge(&self, k: usize) -> (Vec2, Vec2, Vec2) {
        self.edge_of::<0>(k)
    }

    /// [`Shape::edge`] of a polygon of `N` sides (see [`Shape::sides`]).
    #[inline(always)]
    fn edge_of<const N: usize>(&self, k: usize) -> (Vec2, Vec2, Vec2) {
        let a = self.v[k];
        let b = self.v[if k + 1 == self.sides::<N>() { 0 } else { k + 1 }];
        (a, b, self.n[k])
    }

    /// True when `p` lies within `tol` of the polygon of `N` sides (see [`Shape::sides`]):
    /// inside, or outside with a distance of at most `tol` to its boundary.
    ///
    /// The largest edge separation `s` bounds the distance from below and decides most
    /// points. For `0 < s <= tol`, when `p` projects onto that edge's segment the distance is
    /// `s` (the edge's Voronoi region), and with `s` more than [`WITHIN_SLACK`] below `tol`
    /// the answer is yes; otherwise the least distance to the edges decides. Either way the
    /// answer is the rule's the kernels always followed (out when `s > tol`, else the least
    /// distance decides), the rounding of both being far below the slack.
    #[inline(always)]
    fn within<const N: usize>(&self, p: Vec2, tol: f64) -> bool {
        let (mut s, mut ks) = (f64::NEG_INFINITY, 0);
        for k in 0..self.sides::<N>() {
            let (a, _, n) = self.edge_of::<N>(k);
            let v = n.dot(&(p - a));
            if v > s {
                (s, ks) = (v, k);
            }
        }
        if s <= 0.0 {
            return true;
        }
        if s > tol {
            return false;
        }
        let (a, b, _) = self.edge_of::<N>(ks);
        let ab = b - a;
        let t = (p - a).dot(&ab);
        if s < tol - WITHIN_SLACK && t >= 0.0 && t <= ab.norm_squared() {
            return true;
        }
        (0..self.sides::<N>())
            .map(|k| {
                let (a, b, _) = self.edge_of::<N>(k);
                point_segment_distance(p, a, b)
            })
            .fold(f64::INFINITY, f64::min)
            <= tol
    }
}

/// How far below the tolerance (diameters) an edge separation must lie for
/// [`Shape::within`] to take it as the distance: far above the rounding of either (about
/// 1e-14 at coordinates of 100 diameters).
const WITHIN_SLACK: f64 = 1e-12;

/// The common number of sides of two polygons when it is one of the commonest (3 to 6), else
/// 0: the const argument under which the kernels run for that pair.
#[inline(always)]
fn common_sides(a: &Shape, b: &Shape) -> usize {
    match (a.n(), b.n()) {
        (n @ 3..=6, m) if n == m => n,
        _ => 0,
    }
}

/// Calls the kernel `$f` with the const argument `$n` when it is 3 to 6, else with 0 (the
/// kernels' code with run-time lengths).
macro_rules! by_sides {
    ($n:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $n {
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            _ => $f::<0>($($arg),*),
        }
    };
}

/// Separating-axis test over both polygons' edge normals: the largest separation and its axis
/// (unit, from B into A). The separation is the exact gap when the polygons overlap or when
/// their closest features are a vertex and an edge.
pub fn sat(a: &Shape, b: &Shape) -> (f64, Vec2) {
    let (s, m, _) = sat_features(a, b, f64::INFINITY);
    (s, m)
}

/// The witness of a separating-axis result: the edge (start, end) whose normal gives the
/// separation, and the vertex of the other polygon nearest that edge's line.
type Witness = (Vec2, Vec2, Vec2);

/// [`sat`] with its witness; returns early, with some separation above `stop` (or a lower
/// bound on the largest one, from the centres and radii, when that is above `stop`), once
/// one is found.
fn sat_features(a: &Shape, b: &Shape, stop: f64) -> (f64, Vec2, Witness) {
    // The commonest orders get code for their own number of sides, as `by_sides!` gives the
    // other kernels; matched here on both orders at once, which the separating-axis test's
    // many calls make worth it (measured in `docs/speed.md`).
    match (a.n(), b.n()) {
        (3, 3) => sat_bounded::<3>(a, b, stop),
        (4, 4) => sat_bounded::<4>(a, b, stop),
        (5, 5) => sat_bounded::<5>(a, b, stop),
        (6, 6) => sat_bounded::<6>(a, b, stop),
        (na, nb) if na <= BOUNDED_SAT_MAX && nb <= BOUNDED_SAT_MAX => sat_bounded::<0>(a, b, stop),
        _ => sat_walk(a, b, stop),
    }
}

/// Largest number of sides for which [`sat_bounded`] keeps its bounds on the stack.
const BOUNDED_SAT_MAX: usize = 16;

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
fn sat_bounded<const N: usize>(a: &Shape, b: &Shape, stop: f64) -> (f64, Vec2, Witness) {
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
        for (k, (n, u)) in p.n[..np].iter().zip(ub.iter_mut()).enumerate() {
            *u = n.dot(&d) - aa;
            if k % 2 == 0 {
                even = even.max(*u);
            } else {
                odd = odd.max(*u);
            }
        }
        floor = floor.max(even.max(odd) - (q.r - q.a));
    }
    let floor = floor - CULL_SLACK;
    // A lower bound already above `stop`: some separation above it.
    if floor > stop {
        let z = Vec2::zeros();
        return (floor, v2(0.0, 1.0), (z, z, z));
    }
    // The best separation so far, and where: pass (0: edges of B), edge, vertex of the other.
    let mut best = (f64::NEG_INFINITY, usize::MAX, 0, 0);
    let pairs = [(b, a), (a, b)];
    let result = |(s, pass, k, j): (f64, usize, usize, usize)| {
        if pass == usize::MAX {
            let z = Vec2::zeros();
            return (s, v2(0.0, 1.0), (z, z, z));
        }
        let (p, q) = pairs[pass];
        let sign = if pass == 0 { 1.0 } else { -1.0 };
        let (e0, e1, n) = p.edge(k);
        (s, n * sign, (e0, e1, q.v[j]))
    };
    for (pass, (p, q)) in pairs.into_iter().enumerate() {
        let (np, m) = (p.sides::<N>(), q.sides::<N>());
        let ub = &ub[pass * BOUNDED_SAT_MAX..pass * BOUNDED_SAT_MAX + np];
        let (pn, pv, qv) = (&p.n[..np], &p.v[..np], &q.v[..m]);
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
                best = (s, pass, k, j);
                if s > stop {
                    return result(best);
                }
            }
        }
    }
    result(best)
}

/// [`sat_features`] by walking: one walk around Q serves every edge of P.
fn sat_walk(a: &Shape, b: &Shape, stop: f64) -> (f64, Vec2, Witness) {
    let z = Vec2::zeros();
    let mut best = (f64::NEG_INFINITY, v2(0.0, 1.0), (z, z, z));
    for (p, q, sign) in [(b, a, 1.0), (a, b, -1.0)] {
        // Edge normals of P turn counter-clockwise with k, so the vertex of Q that minimises
        // n_k . w moves counter-clockwise too: one walk around Q serves every edge.
        let m = q.n();
        let val = |k: usize, j: usize| p.n[k].dot(&(q.v[j] - p.v[k]));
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
            let s = val(k, j);
            if s > best.0 {
                let (e0, e1, _) = p.edge(k);
                best = (s, p.n[k] * sign, (e0, e1, q.v[j]));
                if s > stop {
                    return best;
                }
            }
        }
    }
    best
}

/// Exact signed gap between two convex polygons.
pub fn gap(a: &Shape, b: &Shape) -> f64 {
    let (sep, _, w) = sat_features(a, b, f64::INFINITY);
    gap_after_sat(a, b, sep, w)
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
    let (sep, m, (e0, e1, w)) = sat_features(a, b, f64::INFINITY);
    if sep <= 0.0 {
        return (sep, m);
    }
    let e = e1 - e0;
    let t = (w - e0).dot(&e);
    if t >= 0.0 && t <= e.norm_squared() {
        return (sep, m);
    }
    // The closest pair is a vertex and a point of an edge of the other polygon.
    let mut best = (f64::INFINITY, m);
    for (p, q, sign) in [(a, b, 1.0), (b, a, -1.0)] {
        for &w in p.v {
            if (w - q.c).norm() - q.r > best.0 {
                continue;
            }
            for k in 0..q.n() {
                let (e0, e1, _) = q.edge(k);
                let c = closest_on_segment(w, e0, e1);
                let d = (w - c).norm();
                if d < best.0 {
                    // Touching (d = 0): no direction; the separating axis stands in.
                    let u = if d > 0.0 { (w - c) * (sign / d) } else { m };
                    best = (d, u);
                }
            }
        }
    }
    best
}

/// The gap from a complete separating-axis result `(sep, witness)` of A and B.
fn gap_after_sat(a: &Shape, b: &Shape, sep: f64, (e0, e1, w): Witness) -> f64 {
    if sep <= 0.0 {
        return sep;
    }
    // The witness vertex projects inside the witness edge: the separation is attained by
    // that vertex-edge pair, and no pair of points is closer than the separation.
    let e = e1 - e0;
    let t = (w - e0).dot(&e);
    if t >= 0.0 && t <= e.norm_squared() {
        return sep;
    }
    // Apart: the distance is attained between a vertex and an edge (or two vertices).
    let mut d = f64::INFINITY;
    for (p, q) in [(a, b), (b, a)] {
        for &w in p.v {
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

/// Directions from `p` along the boundary of `s`: towards both neighbours when `p` is (within
/// `tol` of) a vertex, both ways along the edge otherwise.
pub fn tangent_dirs(s: &Shape, p: Vec2, tol: f64) -> [Vec2; 2] {
    by_sides!(s.n(), tangent_dirs_of(s, p, tol))
}

/// [`tangent_dirs`] for a polygon of `N` sides (see [`Shape::sides`]).
#[inline(always)]
fn tangent_dirs_of<const N: usize>(s: &Shape, p: Vec2, tol: f64) -> [Vec2; 2] {
    let n = s.sides::<N>();
    let v = &s.v[..n];
    // Nearest vertex by squared distance (the same vertex whenever it lies within `tol`:
    // no two do), then its distance.
    let kv = v
        .iter()
        .enumerate()
        .map(|(k, &w)| (k, (w - p).norm_squared()))
        .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b })
        .0;
    if (v[kv] - p).norm() <= tol {
        let prev = v[(kv + n - 1) % n];
        let next = v[(kv + 1) % n];
        let w = v[kv];
        return [(prev - w).normalize(), (next - w).normalize()];
    }
    let ke = (0..n)
        .map(|k| {
            let (a, b, _) = s.edge_of::<N>(k);
            (k, (p - closest_on_segment(p, a, b)).norm_squared())
        })
        .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b })
        .0;
    let (a, b, _) = s.edge_of::<N>(ke);
    let e = (b - a).normalize();
    [e, -e]
}

/// The contact between A and B when their gap is at most `tol`.
///
/// Face contact: the touching points spread along the tangent by more than `tol` (faces
/// parallel to within about `tol` / side length); its points are the ends of the shared
/// segment and its normal the separating face's. Point contact otherwise; its cone is spanned
/// by B's boundary directions and the reversed boundary directions of A at the point, and its
/// normal is the reversed cone axis (for a vertex on an edge: the edge's normal; for vertex on
/// vertex: the bisector of the blocked cone, our documented choice).
pub fn contact(a: &Shape, b: &Shape, tol: f64) -> Option<Contact> {
    let (g, m) = touching_gap(a, b, tol)?;
    Some(by_sides!(common_sides(a, b), contact_at(a, b, tol, g, m)))
}

/// [`contact`], with a lower bound on the gap: the circumcircles' distance when they are
/// apart, else the largest separation along the edge normals when it is at most `skin`
/// (the exact gap when they touch), else some lower bound above `skin`. The contact is
/// [`contact`]'s (the same decisions in the same operations).
pub fn contact_bounded(a: &Shape, b: &Shape, tol: f64, skin: f64) -> (Option<Contact>, f64) {
    let dist = (a.c - b.c).norm();
    if dist > a.r + b.r + tol {
        return (None, dist - a.r - b.r);
    }
    let (sep, m, w) = sat_features(a, b, skin.max(tol));
    if sep > tol {
        return (None, sep);
    }
    let g = gap_after_sat(a, b, sep, w);
    if g > tol {
        return (None, g);
    }
    (
        Some(by_sides!(common_sides(a, b), contact_at(a, b, tol, g, m))),
        g,
    )
}

/// The contact of A with B, touching with gap `g` along the separating axis `m`; `N` as in
/// [`Shape::sides`], for both.
#[inline(always)]
fn contact_at<const N: usize>(a: &Shape, b: &Shape, tol: f64, g: f64, m: Vec2) -> Contact {
    let t = perp(m);
    let mut lo = (f64::INFINITY, Vec2::zeros());
    let mut hi = (f64::NEG_INFINITY, Vec2::zeros());
    let mut found = false;
    for (p, q) in [(a, b), (b, a)] {
        for &w in &p.v[..p.sides::<N>()] {
            if (w - q.c).norm() > q.r + tol {
                continue;
            }
            if q.within::<N>(w, tol) {
                found = true;
                let s = t.dot(&w);
                if s < lo.0 {
                    lo = (s, w);
                }
                if s > hi.0 {
                    hi = (s, w);
                }
            }
        }
    }
    if !found {
        // The closest features of touching polygons always include a vertex; reaching here
        // means the overlap is deep. Report the separating axis at the midpoint of the centres.
        return Contact::point(0.5 * (a.c + b.c), m, g);
    }
    if hi.0 - lo.0 > tol {
        return Contact::face(lo.1, hi.1, m, g);
    }
    let at = 0.5 * (lo.1 + hi.1);
    let [b0, b1] = tangent_dirs_of::<N>(b, at, tol);
    let [a0, a1] = tangent_dirs_of::<N>(a, at, tol);
    let cone = Cone::spanning(&[b0, b1, -a0, -a1], m);
    Contact::in_cone(at, cone, g)
}

/// Slack of [`contact_supports`]'s shortcut: how far (diameters) the witness vertex must lie
/// from the witness edge's ends beyond what the tolerance needs, and how far below the
/// horizontal (in `m_y`) the separating axis must point. Far above rounding (1e-14 at
/// coordinates of 100 diameters), far below any grain's side.
const SUPPORT_SLACK: f64 = 1e-6;

/// True exactly when [`contact`] of A with B reports a contact that supports A
/// ([`Contact::supports`]), mostly without building it.
///
/// Shortcut: the separating axis `m` (from B into A) points below the horizontal
/// (`m_y < -SUPPORT_SLACK`), the separation is within the tolerance either way, and its
/// witness is a vertex `w` of one polygon over the interior of the other's edge, clear of the
/// edge's ends by `SUPPORT_SLACK + 4 tol / sin(exterior angle)` (both sides longer than
/// 1000 tol). Then every other vertex within `tol` of the other polygon lies more than
/// `tol` from `w` along the edge, so the contact is a face on that edge (normal `m`) or a
/// point at `w` whose cone holds both directions along the edge (`w` is not within `tol` of
/// its ends, and that edge is the nearest to `w`) and the directions into `w`'s polygon,
/// which lie on one side of the edge: a half-plane, normal `m`. Either way the normal
/// presses A from above and blocks no fall, so no support. Every other case builds the
/// contact.
pub fn contact_supports(a: &Shape, b: &Shape, tol: f64) -> bool {
    let Some((sep, m, w)) = sat_up_to(a, b, tol) else {
        return false;
    };
    if m.y < -SUPPORT_SLACK && sep >= -tol && clear_of_ends(a, b, tol, w) {
        return false;
    }
    let g = gap_after_sat(a, b, sep, w);
    g <= tol && by_sides!(common_sides(a, b), contact_at(a, b, tol, g, m)).supports()
}

/// True when the witness vertex `w` projects onto the witness edge `[e0, e1]` clear of both
/// ends by `SUPPORT_SLACK + 4 tol / s`, `s` the smaller sine of the two polygons' exterior
/// angles (a point on an edge that far from its ends is more than `3 tol` from every other
/// edge), and both polygons' sides are longer than 1000 `tol`.
fn clear_of_ends(a: &Shape, b: &Shape, tol: f64, (e0, e1, w): Witness) -> bool {
    let side2 = |s: &Shape| (s.v[1] - s.v[0]).norm_squared();
    let sin_ext = |s: &Shape| cross(s.n[0], s.n[1]).abs();
    let long = (1e3 * tol).powi(2);
    if side2(a) <= long || side2(b) <= long {
        return false;
    }
    let e = e1 - e0;
    let l2 = e.norm_squared();
    let end = (SUPPORT_SLACK + 4.0 * tol / sin_ext(a).min(sin_ext(b))) * l2.sqrt();
    let t = (w - e0).dot(&e);
    t > end && t < l2 - end
}

/// The gap of A to B and the separating axis when the gap is at most `tol`: the test that
/// decides whether [`contact`] reports a contact.
fn touching_gap(a: &Shape, b: &Shape, tol: f64) -> Option<(f64, Vec2)> {
    gap_up_to(a, b, tol)
}

/// The exact gap of A and B and their separating axis when the gap is at most `limit`; the
/// circumcircles and the separating axes rule out the pairs farther apart first.
fn gap_up_to(a: &Shape, b: &Shape, limit: f64) -> Option<(f64, Vec2)> {
    let (sep, m, w) = sat_up_to(a, b, limit)?;
    let g = gap_after_sat(a, b, sep, w);
    (g <= limit).then_some((g, m))
}

/// The complete separating-axis result of A and B (separation, axis, witness) unless their
/// circumcircles or that test put them farther apart than `limit`.
fn sat_up_to(a: &Shape, b: &Shape, limit: f64) -> Option<(f64, Vec2, Witness)> {
    if (a.c - b.c).norm() > a.r + b.r + limit {
        return None;
    }
    let (sep, m, w) = sat_features(a, b, limit);
    (sep <= limit).then_some((sep, m, w))
}

/// True exactly when [`contact`] reports a contact of A with B.
pub fn touches(a: &Shape, b: &Shape, tol: f64) -> bool {
    touching_gap(a, b, tol).is_some()
}

/// The contact of A with a boundary when within `tol` of it.
pub fn contact_boundary(a: &Shape, bd: Boundary, tol: f64) -> Option<Contact> {
    let (n, _) = bd.plane();
    let t = perp(n);
    let mut lo = (f64::INFINITY, Vec2::zeros());
    let mut hi = (f64::NEG_INFINITY, Vec2::zeros());
    let mut g = f64::INFINITY;
    for &w in a.v {
        let d = bd.distance(w);
        g = g.min(d);
        if d <= tol {
            let s = t.dot(&w);
            if s < lo.0 {
                lo = (s, w);
            }
            if s > hi.0 {
                hi = (s, w);
            }
        }
    }
    if g > tol {
        return None;
    }
    if hi.0 - lo.0 > tol {
        return Some(Contact::face(lo.1, hi.1, n, g));
    }
    Some(Contact::point(lo.1, n, g))
}

/// True when `q` lies on the segment `[e0, e1]` up to [`SEGMENT_EPS`] of its length.
#[inline]
fn on_segment(q: Vec2, e0: Vec2, e1: Vec2) -> bool {
    let e = e1 - e0;
    let s = (q - e0).dot(&e) / e.norm_squared();
    (-SEGMENT_EPS..=1.0 + SEGMENT_EPS).contains(&s)
}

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
fn cast_of<const N: usize>(a: &Shape, b: &Shape, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
    let mut best = max;
    let mut hit = false;
    // Vertices of P moving along `d` against the edges of Q (P = A with d = dir, then
    // P = B with d = -dir in A's frame).
    for (p, q, d) in [(a, b, dir), (b, a, -dir)] {
        // Only vertices whose ray passes within the circumcircle of Q can hit it (a mask
        // for up to 64 vertices, one machine word; larger polygons test every vertex).
        let pv = &p.v[..p.sides::<N>()];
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
                let d0 = n.dot(&(w - e0));
                if d0 <= tol {
                    continue;
                }
                let t = d0 / -rate;
                if t <= best && on_segment(w + d * t, e0, e1) {
                    best = t;
                    hit = true;
                }
            }
        }
    }
    hit.then_some(best)
}

/// Distance A can translate along `dir` before touching a boundary.
pub fn cast_boundary(a: &Shape, bd: Boundary, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
    let (n, _) = bd.plane();
    let rate = n.dot(&dir);
    if rate >= 0.0 {
        return None;
    }
    let mut best: Option<f64> = None;
    for &w in a.v {
        let d0 = bd.distance(w);
        if d0 <= tol {
            continue;
        }
        let t = d0 / -rate;
        if t <= max && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    }
    best
}

/// First angle at which a point `w` turning about `pivot` with sign `s` enters the half-plane
/// behind the line through `e0` with outward normal `n`, ignoring a crossing happening now.
#[inline]
fn turning_point_root(w: Vec2, pivot: Vec2, s: f64, e0: Vec2, n: Vec2, tol: f64) -> Option<f64> {
    // d(t) = n . (pivot + R(s t) u - e0) = alpha cos t + beta sin t + gamma.
    let u = w - pivot;
    let alpha = n.dot(&u);
    let beta = s * (n.y * u.x - n.x * u.y);
    let gamma = n.dot(&(pivot - e0));
    let d0 = alpha + gamma;
    if d0.abs() <= tol && beta < 0.0 {
        return None;
    }
    let t = entering_root(alpha, beta, gamma)?;
    if d0.abs() <= tol && !(ROOT_ANGLE_EPS..=TAU - ROOT_ANGLE_EPS).contains(&t) {
        return None;
    }
    Some(t)
}

/// Angle A can turn about `pivot` in `sense`, at most `max`, before touching B. Vertices at
/// the pivot are skipped (they do not move), and so are crossings happening now.
pub fn rotate_toi(
    a: &Shape,
    pivot: Vec2,
    sense: Sense,
    b: &Shape,
    max: f64,
    tol: f64,
) -> Option<f64> {
    // Cull: A sweeps the annulus about the pivot between rho - r_A and rho + r_A.
    let rho = (a.c - pivot).norm();
    let dist = (b.c - pivot).norm();
    if dist - b.r > rho + a.r + tol || dist + b.r < rho - a.r - tol {
        return None;
    }
    // Cull: no point of A travels further than (rho + r_A) max, so B must come that close.
    let reach = (rho + a.r) * max.min(std::f64::consts::PI) + tol;
    if (b.c - a.c).norm() - a.r - b.r > reach {
        return None;
    }
    let s = sense.sign();
    let mut best = max;
    let mut hit = false;
    // A's vertices turn with sign s against B's edges; in A's frame B's vertices turn with
    // sign -s against A's edges.
    for (p, q, sp) in [(a, b, s), (b, a, -s)] {
        for &w in p.v {
            let u = w - pivot;
            let lever = u.norm();
            if lever <= tol {
                continue;
            }
            let dq = (q.c - pivot).norm();
            if dq - q.r > lever + tol || lever > dq + q.r + tol {
                continue;
            }
            // Relative to the other body every point travels at most its lever times max.
            if (w - q.c).norm() - q.r > lever * max.min(std::f64::consts::PI) + tol {
                continue;
            }
            // A point turning by at most `max` travels at most `lever max` (arc >= chord).
            let travel = lever * max + tol + CULL_SLACK;
            for k in 0..q.n() {
                let (e0, e1, n) = q.edge(k);
                // Farther from the edge's line than it travels: it cannot cross that line.
                if n.dot(&(w - e0)).abs() > travel {
                    continue;
                }
                // A circle about the pivot that encloses the whole edge never meets it.
                let far = (e0 - pivot).norm_squared().max((e1 - pivot).norm_squared());
                if lever * lever > far + 2.0 * tol * lever + tol * tol {
                    continue;
                }
                if let Some(t) = turning_point_root(w, pivot, sp, e0, n, tol)
                    && t <= best
                    && on_segment(pivot + rotate(u, sp * t), e0, e1)
                {
                    best = t;
                    hit = true;
                }
            }
        }
    }
    hit.then_some(best)
}

/// Angle A can turn about `pivot` before touching a boundary.
pub fn rotate_toi_boundary(
    a: &Shape,
    pivot: Vec2,
    sense: Sense,
    bd: Boundary,
    max: f64,
    tol: f64,
) -> Option<f64> {
    let (n, c) = bd.plane();
    let e0 = n * c;
    let s = sense.sign();
    let mut best: Option<f64> = None;
    for &w in a.v {
        let lever = (w - pivot).norm();
        if lever <= tol {
            continue;
        }
        // Farther from the boundary than it can travel.
        if n.dot(&(w - e0)).abs() > lever * max + tol + CULL_SLACK {
            continue;
        }
        if let Some(t) = turning_point_root(w, pivot, s, e0, n, tol)
            && t <= max
            && best.is_none_or(|b| t < b)
        {
            best = Some(t);
        }
    }
    best
}

/// Angle of rotation of A about `pivot` in `sense` after which the contact there no longer
/// blocks a straight fall.
///
/// At the pivot the directions A cannot move in form the cone spanned by the other body's
/// boundary directions `b_dirs` and A's reversed boundary directions (`m`: the contact normal,
/// into A). Turning A turns only its own directions; the fall is free once straight down
/// leaves the cone. Infinite when the other body's directions alone keep it blocked.
pub fn release_angle(
    a: &Shape,
    pivot: Vec2,
    sense: Sense,
    b_dirs: [Vec2; 2],
    m: Vec2,
    tol: f64,
) -> f64 {
    release_from(tangent_dirs(a, pivot, tol), sense, b_dirs, m)
}

/// Largest cap for which [`release_angle_capped`] tries its shortcut (radians, below pi).
const RELEASE_SHORTCUT_MAX: f64 = 3.0;
/// Angle (radians) by which the shortcut of [`release_angle_capped`] wants the release to
/// exceed the cap: far above the rounding of either computation (about 1e-15).
const RELEASE_SHORTCUT_MARGIN: f64 = 1e-9;

/// `release_angle(..).min(cap)`, the same value, without the other body's directions (asked
/// of `b_dirs` only when needed) or any `atan2` when A's own directions at the pivot show
/// that the release lies more than `cap` away.
///
/// The release is at least `cap` when, measured counter-clockwise from the contact's
/// reversed normal, one of A's reversed directions lies `cap` beyond straight down in the
/// turning sense (beyond for a clockwise turn, before for a counter-clockwise one): the turn
/// must bring it back to straight down first. Straight down turned by `cap` plus a margin is
/// compared with A's directions by a monotone pseudo-angle.
pub fn release_angle_capped(
    a: &Shape,
    pivot: Vec2,
    sense: Sense,
    b_dirs: impl FnOnce() -> [Vec2; 2],
    m: Vec2,
    tol: f64,
    cap: f64,
) -> f64 {
    let a_dirs = tangent_dirs(a, pivot, tol);
    if releases_beyond(a_dirs, sense, m, cap) {
        return cap;
    }
    release_from(a_dirs, sense, b_dirs(), m).min(cap)
}

/// True when the release from A's boundary directions `a_dirs` at the pivot surely lies
/// beyond `angle` (in `(0, RELEASE_SHORTCUT_MAX)`; false is always safe): straight down,
/// turned against the turn by `angle` plus [`RELEASE_SHORTCUT_MARGIN`], still lies short of
/// one of A's reversed directions, by a monotone pseudo-angle from the contact's reversed
/// normal.
fn releases_beyond(a_dirs: [Vec2; 2], sense: Sense, m: Vec2, angle: f64) -> bool {
    if !(angle > 0.0 && angle < RELEASE_SHORTCUT_MAX) {
        return false;
    }
    let r = -m;
    let key = |d: Vec2| crate::contact::pseudo_angle(cross(r, d), r.dot(&d));
    let down = v2(0.0, -1.0);
    let ahead = match sense {
        Sense::Cw => 1.0,
        Sense::Ccw => -1.0,
    };
    let w = rotate(down, ahead * (angle + RELEASE_SHORTCUT_MARGIN));
    let (kd, kw) = (key(down), key(w));
    match sense {
        // No wrap past the half-turn: the turned direction still lies after `down`. A key of
        // exactly 2 is the half-turn, where `atan2` may say -pi (a -0 sine): no shortcut.
        Sense::Cw => {
            kw > kd
                && a_dirs.iter().any(|&d| {
                    let k = key(-d);
                    k >= kw && k < 2.0
                })
        }
        Sense::Ccw => kw < kd && a_dirs.iter().any(|&d| key(-d) <= kw),
    }
}

/// [`release_angle`] from A's boundary directions at the pivot.
fn release_from(a_dirs: [Vec2; 2], sense: Sense, b_dirs: [Vec2; 2], m: Vec2) -> f64 {
    let r = -m;
    let psi = |d: Vec2| cross(r, d).atan2(r.dot(&d));
    let down = psi(v2(0.0, -1.0));
    let [a0, a1] = a_dirs;
    let (pa0, pa1) = (psi(-a0), psi(-a1));
    let (pb0, pb1) = (psi(b_dirs[0]), psi(b_dirs[1]));
    let eps = crate::contact::CONE_ANGLE_TOL;
    match sense {
        // Clockwise: A's directions decrease in psi; the cone's upper end must pass `down`.
        Sense::Cw => {
            if pb0.max(pb1) > down + eps {
                f64::INFINITY
            } else {
                (pa0.max(pa1) - down).max(0.0)
            }
        }
        Sense::Ccw => {
            if pb0.min(pb1) < down - eps {
                f64::INFINITY
            } else {
                (down - pa0.min(pa1)).max(0.0)
            }
        }
    }
}

/// Highest y of the polygon `v` over the slab `x0 <= x <= x1`.
pub fn top_in_slab(v: &[Vec2], x0: f64, x1: f64) -> Option<f64> {
    let n = v.len();
    let mut top: Option<f64> = None;
    let mut take = |y: f64| top = Some(top.map_or(y, |t: f64| t.max(y)));
    for k in 0..n {
        let a = v[k];
        let b = v[(k + 1) % n];
        if (x0..=x1).contains(&a.x) {
            take(a.y);
        }
        for x in [x0, x1] {
            if (a.x - x) * (b.x - x) < 0.0 {
                take(a.y + (b.y - a.y) * (x - a.x) / (b.x - a.x));
            }
        }
    }
    top
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Pose;
    use crate::grain::{ContactPoints, Grain, Polygon, PolygonKind};
    use rand::{RngExt, SeedableRng};

    /// `within` answers as the largest edge separation and then the least distance to the
    /// edges do (the answer the kernels always gave), for points inside, on and
    /// near edges and vertices, and at the tolerance itself (where the shortcut must not
    /// decide), with pentagons far from the origin (larger rounding).
    #[test]
    fn within_decides_as_the_least_distance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let tol = 1e-9;
        for n in [3u32, 5, 6, 12] {
            let kind = PolygonKind::new(n).unwrap();
            for case in 0..4000 {
                let c = v2(rng.random_range(0.0..60.0), rng.random_range(0.0..60.0));
                let p = Polygon::make(&kind, 0.5, Pose::new(c.x, c.y, rng.random_range(0.0..7.0)));
                let sh = p.shape();
                let k = rng.random_range(0..n as usize);
                let (a, b, nk) = sh.edge(k);
                // A point on edge k (or at its end), pushed out along its normal or along
                // the outward bisector at the vertex.
                let along = match case % 4 {
                    0 => 0.0,
                    1 => 1.0,
                    _ => rng.random_range(0.0..1.0),
                };
                let on = a + (b - a) * along;
                let out = if case % 8 < 2 {
                    (a - c).normalize()
                } else {
                    nk
                };
                let off = match case % 5 {
                    0 => tol,
                    1 => tol * (1.0 + 1e-6),
                    2 => tol * (1.0 - 1e-6),
                    3 => -rng.random_range(0.0..0.1),
                    _ => rng.random_range(0.0..2.0 * tol),
                };
                let q = on + out * off;
                let least = (0..sh.n())
                    .map(|j| {
                        let (e0, e1, _) = sh.edge(j);
                        point_segment_distance(q, e0, e1)
                    })
                    .fold(f64::INFINITY, f64::min);
                let max_sep = (0..sh.n())
                    .map(|j| {
                        let (e0, _, m) = sh.edge(j);
                        m.dot(&(q - e0))
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                // Past the tolerance by the largest separation, the point is out, whatever
                // the rounding of the distances says.
                let want = max_sep <= 0.0 || max_sep <= tol && least <= tol;
                assert_eq!(
                    sh.within::<0>(q, tol),
                    want,
                    "n {n}, case {case}, point {q:?}"
                );
                if n == 5 {
                    assert_eq!(sh.within::<5>(q, tol), want, "n 5 specialised, case {case}");
                }
            }
        }
    }

    /// The bounded separating-axis test gives the walk's result: the same separation, axis
    /// and witness (also between two vertices at the same distance from an edge's line, as
    /// parallel faces give), and an early stop above the same threshold. The kernels' code
    /// for 3 to 6 sides gives that of run-time lengths, bit for bit.
    #[test]
    fn bounded_sat_equals_the_walk() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in 3..=BOUNDED_SAT_MAX as u32 {
            let kind = PolygonKind::new(n).unwrap();
            for case in 0..3000 {
                let ra = rng.random_range(0.25..0.75);
                let rb = rng.random_range(0.25..0.75);
                let a = Polygon::make(&kind, ra, Pose::new(0.0, 0.0, rng.random_range(0.0..7.0)));
                let ang: f64 = rng.random_range(0.0..7.0);
                let dir = v2(ang.cos(), ang.sin());
                let tb = match case % 3 {
                    // Parallel faces: B turned so that one of its edges faces one of A's.
                    0 => {
                        a.pose().angle
                            + std::f64::consts::PI * rng.random_range(0..2 * n) as f64 / n as f64
                    }
                    _ => rng.random_range(0.0..7.0),
                };
                let mut b = Polygon::make(&kind, rb, Pose::new(dir.x * 2.0, dir.y * 2.0, tb));
                // Slide B onto A (touching, or a little apart or overlapping).
                let (sa, sb) = (a.shape(), b.shape());
                let g = gap(&sa, &sb);
                let off = match case % 4 {
                    0 => 0.0,
                    1 => 1e-10,
                    2 => -1e-3,
                    _ => rng.random_range(-0.2..0.2),
                };
                let c = b.pose().centre() - dir * (g - off);
                b = Polygon::make(&kind, rb, Pose::new(c.x, c.y, tb));
                let (sa, sb) = (a.shape(), b.shape());
                for (p, q) in [(&sa, &sb), (&sb, &sa)] {
                    // The code of each number of sides gives the run-time-length code's
                    // results, bit for bit: contacts (faces and points), directions along
                    // the boundary, and times of impact.
                    for tol in [1e-9, 0.05] {
                        let generic =
                            touching_gap(p, q, tol).map(|(g, m)| contact_at::<0>(p, q, tol, g, m));
                        assert_eq!(contact(p, q, tol), generic, "n = {n}, case {case}");
                        if let Some(c) = generic {
                            let at = c.support_points().next().unwrap();
                            assert_eq!(tangent_dirs(p, at, tol), tangent_dirs_of::<0>(p, at, tol));
                        }
                    }
                    let towards = (q.c - p.c).normalize();
                    let d = rotate(towards, rng.random_range(-0.5..0.5));
                    assert_eq!(
                        by_sides!(n as usize, cast_of(p, q, d, 0.3, 1e-9)),
                        cast_of::<0>(p, q, d, 0.3, 1e-9),
                        "n = {n}, case {case}"
                    );
                    let w = sat_walk(p, q, f64::INFINITY);
                    let f = sat_features(p, q, f64::INFINITY);
                    assert_eq!(f.0, w.0, "n = {n}, case {case}");
                    assert_eq!(f.1, w.1, "n = {n}, case {case}");
                    assert_eq!(f.2, w.2, "n = {n}, case {case}");
                    for stop in [1e-9, 0.05] {
                        let (ws, fs) = (sat_walk(p, q, stop).0, sat_features(p, q, stop).0);
                        assert_eq!(ws > stop, fs > stop);
                        if ws <= stop {
                            assert_eq!(ws, fs);
                        }
                    }
                }
            }
        }
    }

    /// The capped release angle is the exact one capped, bit for bit, for caps on both sides
    /// of the release and within two margins of it, in both senses, about the points of
    /// point contacts and the ends of face contacts of n = 3 to 12; and the shortcut is taken
    /// when the release is clearly beyond the cap.
    #[test]
    fn capped_release_angle_is_the_release_capped() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let tol = 1e-9;
        let (mut below, mut above, mut shortcuts) = (0, 0, 0);
        for n in 3..=12u32 {
            let kind = PolygonKind::new(n).unwrap();
            for case in 0..1500 {
                let ra = rng.random_range(0.25..0.75);
                let rb = rng.random_range(0.25..0.75);
                let a = Polygon::make(&kind, ra, Pose::new(0.0, 0.0, rng.random_range(0.0..7.0)));
                let ang: f64 = rng.random_range(0.0..7.0);
                let dir = v2(ang.cos(), ang.sin());
                let tb = rng.random_range(0.0..7.0);
                let b = Polygon::make(&kind, rb, Pose::new(dir.x * 2.0, dir.y * 2.0, tb));
                // B moved straight towards A until they touch.
                let t = b.cast(&a, -dir, 4.0, tol).expect("B meets A");
                let c = b.pose().centre() - dir * t;
                let b = Polygon::make(&kind, rb, Pose::new(c.x, c.y, tb));
                let (sa, sb) = (a.shape(), b.shape());
                let ct = contact(&sa, &sb, tol).expect("touching");
                let pivot = match ct.points() {
                    ContactPoints::Point { at, .. } => at,
                    ContactPoints::Face { a, b } => {
                        if case % 2 == 0 {
                            a
                        } else {
                            b
                        }
                    }
                };
                let b_dirs = tangent_dirs(&sb, pivot, tol);
                for sense in [Sense::Cw, Sense::Ccw] {
                    let exact = release_angle(&sa, pivot, sense, b_dirs, ct.normal(), tol);
                    let mut caps = vec![0.02, 1e-12, rng.random_range(0.0..3.5)];
                    if exact.is_finite() {
                        for k in [-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0] {
                            caps.push(exact + k * RELEASE_SHORTCUT_MARGIN);
                            caps.push(exact * (1.0 + k * 1e-12));
                        }
                        caps.push(exact - 1e-6);
                    }
                    let a_dirs = tangent_dirs(&sa, pivot, tol);
                    if exact.is_finite() && exact > 1e-3 && exact < 2.9 {
                        // Taken when the release is clearly beyond the cap.
                        let short = 0.999 * exact - 1e-6;
                        assert!(releases_beyond(a_dirs, sense, ct.normal(), short));
                        shortcuts += 1;
                    }
                    for cap in caps {
                        let capped = release_angle_capped(
                            &sa,
                            pivot,
                            sense,
                            || b_dirs,
                            ct.normal(),
                            tol,
                            cap,
                        );
                        assert_eq!(
                            capped.to_bits(),
                            exact.min(cap).to_bits(),
                            "n = {n}, case {case}, {sense:?}: release {exact}, cap {cap}"
                        );
                        if exact < cap {
                            below += 1;
                        } else {
                            above += 1;
                        }
                    }
                }
            }
        }
        // Both sides of the cap were met often.
        assert!(
            below > 10_000 && above > 10_000,
            "{below} below, {above} above"
        );
        assert!(shortcuts > 1_000, "{shortcuts} shortcuts");
    }
}
