//! Exact kernels for convex polygons (counter-clockwise vertices, world frame).
//!
//! Signs: `normal` points from B (the other body) into A (the grain the query is about); a gap
//! is positive apart and negative overlapping. Edge k runs from vertex k to vertex k + 1, and
//! its outward normal is the edge direction turned by -90 degrees.
//!
//! One operation per file: `sat.rs` the separating-axis test and the gap, `contact.rs` the
//! contacts (pairs and boundaries) and the support shortcut, `cast.rs` the translations'
//! times of impact, `rotate.rs` the rotations' and the release of a roll, `touching.rs` the
//! turn of a touching pair, `flush.rs` a many-sided roll's flush landings in closed form.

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

mod cast;
mod contact;
mod flush;
mod rotate;
mod sat;
mod touching;

pub use cast::{cast, cast_boundary};
#[cfg(test)]
pub use contact::tangent_dirs_scanned;
pub use contact::{
    contact, contact_boundary, contact_bounded, contact_supports, tangent_dirs, touches,
};
pub use flush::{
    FLUSH_MIN_SIDES, FlushBounds, FlushPair, Landing, Regular, flush_pair, next_landing,
};
pub use rotate::{release_angle, release_angle_capped, rotate_toi, rotate_toi_boundary};
pub use sat::{gap, gap_below, gap_dir, sat};

use crate::geom::{Vec2, point_segment_distance, window_atan2};
use std::f64::consts::TAU;

/// Relative tolerance on a segment's parameter when deciding that a crossing lies on it
/// (inclusive: a hit at a segment's very end counts, which can only stop a move early).
pub(super) const SEGMENT_EPS: f64 = 1e-12;
/// Angle (radians) within which a rotational root is taken for the contact present now.
pub(super) const ROOT_ANGLE_EPS: f64 = 1e-9;
/// Slack (diameters) on the distance culls of the times of impact, far above rounding: a
/// pair is skipped only when it is farther apart than its travel by more than this.
pub(super) const CULL_SLACK: f64 = 1e-9;

/// A polygon as the kernels see it: vertices, centre and circumradius (for culling).
///
/// Its vertices and edge normals are either stored in the world frame ([`Shape::stored`]) or,
/// for many-sided regular polygons ([`Shape::regular`], from [`WINDOW_MIN_SIDES`] sides),
/// computed when asked for from the unit tables and the orientation's sine and cosine, by the
/// same operations a stored table is built with (turn, scale, then add the centre), so the
/// two give the same values bit for bit. Moving such a polygon costs nothing per vertex.
#[derive(Clone, Copy, Debug)]
pub struct Shape<'a> {
    /// World-frame vertices, counter-clockwise; with `turn`, the unit polygon's.
    v: &'a [Vec2],
    /// Unit outward normal of each edge (edge k from vertex k to vertex k + 1); with `turn`,
    /// at orientation 0.
    n: &'a [Vec2],
    /// Sine and cosine of the orientation when `v` and `n` are the unit tables.
    turn: Option<(f64, f64)>,
    /// Centre.
    pub c: Vec2,
    /// Circumradius.
    pub r: f64,
    /// A lower bound on the distance from the centre to every edge's line: the inradius, less
    /// at most a part in 1e12 of it (so that the separating-axis test's bounds, which take it
    /// for the inradius, stay within their slack).
    pub a: f64,
    /// Polar angle (radians) of vertex 0 about the centre, to rounding: vertex k lies at
    /// `theta + 2 pi k / n`, the normal of edge k at `theta + pi (2k + 1) / n`. Only the
    /// windows of many-sided polygons read it, with a slack far above its rounding.
    pub theta: f64,
    /// How far beyond `a` the farthest edge line lies from the centre (diameters): 0 for a
    /// regular polygon, whose edges all lie at the inradius; set for an outline from a shape
    /// file ([`Shape::with_spread`]), whose bounds widen by it.
    pub spread: f64,
}

impl<'a> Shape<'a> {
    /// A polygon whose world-frame vertices `v` and unit edge normals `n` are stored;
    /// centre `c`, circumradius `r`, inradius bound `a`, vertex 0 at polar angle `theta`.
    pub fn stored(v: &'a [Vec2], n: &'a [Vec2], c: Vec2, r: f64, a: f64, theta: f64) -> Self {
        Shape {
            v,
            n,
            turn: None,
            c,
            r,
            a,
            theta,
            spread: 0.0,
        }
    }

    /// The same polygon with edge lines from `a` to `a + spread` from its centre (an
    /// irregular outline; never windowed).
    pub fn with_spread(self, spread: f64) -> Self {
        Shape { spread, ..self }
    }

    /// A regular polygon from its unit tables (`unit`: vertices on the unit circle, `normals`:
    /// edge normals, both at orientation 0) turned by the angle whose sine and cosine are
    /// `sin_cos`, scaled by `r` and centred at `c`; `a` and `theta` as in [`Shape::stored`].
    pub fn regular(
        unit: &'a [Vec2],
        normals: &'a [Vec2],
        sin_cos: (f64, f64),
        c: Vec2,
        r: f64,
        a: f64,
        theta: f64,
    ) -> Self {
        debug_assert!(unit.len() >= WINDOW_MIN_SIDES);
        Shape {
            v: unit,
            n: normals,
            turn: Some(sin_cos),
            c,
            r,
            a,
            theta,
            spread: 0.0,
        }
    }
}

/// The unit vector `u` turned by the angle of sine `s` and cosine `co`.
#[inline(always)]
pub fn turned(u: Vec2, s: f64, co: f64) -> Vec2 {
    crate::geom::v2(co * u.x - s * u.y, s * u.x + co * u.y)
}

impl Shape<'_> {
    /// True for a many-sided regular polygon, whose vertices are computed when asked for and
    /// whose kernels visit windows of them (from [`WINDOW_MIN_SIDES`] sides); an outline from
    /// a shape file never is, whatever its number of vertices.
    #[inline(always)]
    pub(super) fn windowed(&self) -> bool {
        self.turn.is_some()
    }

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

    /// True when the vertices are computed when asked for ([`Shape::regular`]).
    #[inline(always)]
    pub(super) fn computed(&self) -> bool {
        self.turn.is_some()
    }

    /// Vertex k (world frame).
    #[inline(always)]
    pub fn vert(&self, k: usize) -> Vec2 {
        match self.turn {
            None => self.v[k],
            Some((s, co)) => self.c + turned(self.v[k], s, co) * self.r,
        }
    }

    /// Unit outward normal of edge k.
    #[inline(always)]
    pub fn normal(&self, k: usize) -> Vec2 {
        match self.turn {
            None => self.n[k],
            Some((s, co)) => turned(self.n[k], s, co),
        }
    }

    /// [`Shape::vert`] of a polygon of `N` sides (stored when `N` > 0: at most six sides).
    #[inline(always)]
    fn vert_of<const N: usize>(&self, k: usize) -> Vec2 {
        if N > 0 { self.v[k] } else { self.vert(k) }
    }

    /// The stored vertices (a polygon of fewer than [`WINDOW_MIN_SIDES`] sides).
    #[inline(always)]
    pub(super) fn stored_verts(&self) -> &[Vec2] {
        debug_assert!(self.turn.is_none());
        self.v
    }

    /// The stored edge normals (a polygon of fewer than [`WINDOW_MIN_SIDES`] sides).
    #[inline(always)]
    pub(super) fn stored_normals(&self) -> &[Vec2] {
        debug_assert!(self.turn.is_none());
        self.n
    }

    /// Every vertex, in index order.
    #[inline]
    pub fn verts(&self) -> impl Iterator<Item = Vec2> + '_ {
        (0..self.n()).map(|k| self.vert(k))
    }

    /// Edge k: start, end, outward unit normal.
    #[inline]
    fn edge(&self, k: usize) -> (Vec2, Vec2, Vec2) {
        self.edge_of::<0>(k)
    }

    /// [`Shape::edge`] of a polygon of `N` sides (see [`Shape::sides`]).
    #[inline(always)]
    fn edge_of<const N: usize>(&self, k: usize) -> (Vec2, Vec2, Vec2) {
        if N > 0 || self.turn.is_none() {
            let a = self.v[k];
            let b = self.v[if k + 1 == self.sides::<N>() { 0 } else { k + 1 }];
            return (a, b, self.n[k]);
        }
        let a = self.vert(k);
        let b = self.vert(if k + 1 == self.n() { 0 } else { k + 1 });
        (a, b, self.normal(k))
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
    ///
    /// From [`WINDOW_MIN_SIDES`] sides, the same answer from the edges near `p`: the largest
    /// separation belongs to the edge whose normal is nearest `p`'s direction from the
    /// centre, that is to the edge whose arc of polar angle holds it (the window of
    /// [`Shape::for_edges_near`] with no reach, one more edge either side), the first by
    /// index among equals as the full scan takes it; the least distance is at most `tol`
    /// only through an edge with a point within `tol` of `p`; points inside the incircle
    /// are inside.
    #[inline(always)]
    fn within<const N: usize>(&self, p: Vec2, tol: f64) -> bool {
        let windowed = N == 0 && self.windowed();
        if windowed && (p - self.c).norm() <= self.a {
            return true;
        }
        let (mut s, mut ks) = (f64::NEG_INFINITY, 0);
        let mut largest = |k: usize| {
            let (a, _, n) = self.edge_of::<N>(k);
            let v = n.dot(&(p - a));
            if v > s || (windowed && v == s && k < ks) {
                (s, ks) = (v, k);
            }
        };
        if windowed {
            self.for_edges_near(p, 0.0, &mut largest);
        } else {
            (0..self.sides::<N>()).for_each(&mut largest);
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
        let mut least = f64::INFINITY;
        let mut nearest = |k: usize| {
            let (a, b, _) = self.edge_of::<N>(k);
            least = least.min(point_segment_distance(p, a, b));
        };
        if windowed {
            self.for_edges_near(p, tol, &mut nearest);
        } else {
            (0..self.sides::<N>()).for_each(&mut nearest);
        }
        least <= tol
    }
}

/// Sides from which the kernels visit only the vertices and edges near where two bodies can
/// meet (angular windows, `Shape::for_edges_near` and the like) instead of every one, and
/// from which a polygon's vertices are computed when asked for ([`Shape::regular`]): every
/// polygon the kernels meet is regular. Below it every vertex and edge is visited, from
/// stored tables.
pub const WINDOW_MIN_SIDES: usize = 17;

/// Slack (diameters, radians) of the edge window, far above rounding.
const WINDOW_SLACK: f64 = 1e-9;

impl Shape<'_> {
    /// Calls `f(k)` for every edge `k` that has a point within `reach` (diameters) of `w`,
    /// and a few more: for a regular polygon of at least [`WINDOW_MIN_SIDES`] sides, the
    /// edges whose arc of polar angle about the centre meets the angle `asin(reach / rho)`
    /// either side of `w`'s (`rho` its distance from the centre: a point within `reach` of
    /// `w` is seen from the centre within that angle of it), one more on each side for
    /// rounding; every edge otherwise, or when that window is wide. The order of the calls
    /// is no contract: callers take the least of what they find.
    #[inline]
    pub(super) fn for_edges_near(&self, w: Vec2, reach: f64, mut f: impl FnMut(usize)) {
        let n = self.n();
        let rel = w - self.c;
        let rho = rel.norm();
        let reach = reach + WINDOW_SLACK;
        if !self.windowed() || reach >= 0.5 * rho {
            (0..n).for_each(f);
            return;
        }
        let step = TAU / n as f64;
        let half = (reach / rho).asin() + WINDOW_SLACK;
        let theta0 = self.theta;
        let phi = window_atan2(rel.y, rel.x);
        let lo = ((phi - half - theta0) / step).floor() as i64 - 1;
        let hi = ((phi + half - theta0) / step).floor() as i64 + 1;
        if hi - lo + 1 >= n as i64 {
            (0..n).for_each(f);
            return;
        }
        for k in lo..=hi {
            f(k.rem_euclid(n as i64) as usize);
        }
    }
}

impl Shape<'_> {
    /// The `2 spread + 1` vertices (`edge`: edges, by the polar angle of their middles) whose
    /// polar angles lie nearest `phi`, from the farthest back on: on a regular polygon the
    /// vertex nearest a point, and the farthest along a direction, are the one nearest its
    /// polar angle, and an edge nearest a point outside the incircle is that near too.
    #[inline]
    pub fn indices_near_angle(
        &self,
        phi: f64,
        spread: usize,
        edge: bool,
    ) -> impl Iterator<Item = usize> {
        let n = self.n() as i64;
        let half = if edge { 0.5 } else { 0.0 };
        let k0 = (self.angle_index(phi) - half).round() as i64;
        let s = spread.min((n as usize - 1) / 2) as i64;
        (k0 - s..=k0 + s).map(move |k| k.rem_euclid(n) as usize)
    }

    /// The vertex nearest `p` (the first of [`Shape::for_vertices_near`]'s).
    pub(super) fn nearest_vertex(&self, p: Vec2) -> usize {
        let rel = p - self.c;
        if !self.windowed() || rel.norm() <= WINDOW_SLACK {
            return self.nearest_scanned(p);
        }
        self.wrap(self.angle_index(window_atan2(rel.y, rel.x)).round())
    }

    /// The vertex nearest `p`, by a scan of them all.
    fn nearest_scanned(&self, p: Vec2) -> usize {
        (0..self.n())
            .min_by(|&x, &y| {
                (self.vert(x) - p)
                    .norm_squared()
                    .total_cmp(&(self.vert(y) - p).norm_squared())
            })
            .unwrap_or(0)
    }

    /// The polar angle `phi` in vertex spacings from vertex 0 (vertex k at k).
    #[inline]
    fn angle_index(&self, phi: f64) -> f64 {
        (phi - self.theta) / (TAU / self.n() as f64)
    }

    /// A vertex (or edge) number taken modulo the order.
    #[inline]
    fn wrap(&self, k: f64) -> usize {
        (k as i64).rem_euclid(self.n() as i64) as usize
    }

    /// Calls `f(k)` for every vertex `k` within `reach` (diameters) of the point `p`, and a
    /// few more, the one nearest `p` first: for a regular polygon of at least
    /// [`WINDOW_MIN_SIDES`] sides, the vertices whose polar angle about the centre lies within
    /// `acos((r^2 + D^2 - reach^2) / (2 r D))` of `p`'s (`D` its distance from the centre,
    /// `r` the circumradius on which every vertex lies), one more on each side for rounding;
    /// every vertex otherwise, from the nearest on. `None` of them when no vertex can be
    /// that near. The order of the calls is no contract beyond the first.
    #[inline]
    pub(super) fn for_vertices_near(&self, p: Vec2, reach: f64, mut f: impl FnMut(usize)) {
        let n = self.n();
        let rel = p - self.c;
        let dd = rel.norm();
        let reach = reach + WINDOW_SLACK;
        let all = |f: &mut dyn FnMut(usize), first: usize| {
            for idx in 0..n {
                f((first + idx) % n);
            }
        };
        if !self.windowed() || dd <= WINDOW_SLACK {
            all(&mut f, self.nearest_scanned(p));
            return;
        }
        let r = self.r;
        let kappa = (r * r + dd * dd - reach * reach) / (2.0 * r * dd);
        if kappa > 1.0 + WINDOW_SLACK {
            return;
        }
        let step = TAU / n as f64;
        let mid = self.angle_index(window_atan2(rel.y, rel.x));
        let first = self.wrap(mid.round());
        if kappa <= -1.0 {
            all(&mut f, first);
            return;
        }
        let half = (kappa.min(1.0).acos() + WINDOW_SLACK) / step;
        let lo = (mid - half).floor() as i64 - 1;
        let hi = (mid + half).ceil() as i64 + 1;
        if hi - lo + 1 >= n as i64 {
            all(&mut f, first);
            return;
        }
        let start = mid.round() as i64;
        for k in (start..=hi).chain(lo..start) {
            f(k.rem_euclid(n as i64) as usize);
        }
    }
}

impl Shape<'_> {
    /// Calls `f(k)` for every vertex `k` whose signed distance `nrm . w - off` from the line
    /// with unit normal `nrm` (a boundary's: positive on the side `nrm` points to) is at most
    /// `reach` (diameters), and a few more, in index order: for a regular polygon of at
    /// least [`WINDOW_MIN_SIDES`] sides, vertex k lies at the distance `dc - r cos(psi_k)`
    /// (`dc` the centre's, `psi_k` the vertex's polar angle from `-nrm`'s), so only the
    /// vertices within `acos((dc - reach) / r)` of `-nrm`'s angle can, one more on each side
    /// for rounding; every vertex otherwise, or when that window is wide.
    #[inline]
    pub fn for_vertices_within_of_line(
        &self,
        nrm: Vec2,
        off: f64,
        reach: f64,
        f: impl FnMut(usize),
    ) {
        let n = self.n();
        if !self.windowed() {
            (0..n).for_each(f);
            return;
        }
        let kappa = (nrm.dot(&self.c) - off - reach - WINDOW_SLACK) / self.r;
        if kappa > 1.0 {
            return;
        }
        if kappa <= -1.0 {
            (0..n).for_each(f);
            return;
        }
        let step = TAU / n as f64;
        let mid = self.angle_index((-nrm.y).atan2(-nrm.x));
        let half = (kappa.acos() + WINDOW_SLACK) / step;
        let lo = (mid - half).floor() as i64 - 1;
        let hi = (mid + half).ceil() as i64 + 1;
        if hi - lo + 1 >= n as i64 {
            (0..n).for_each(f);
            return;
        }
        let mut ks: smallvec::SmallVec<[usize; 32]> =
            (lo..=hi).map(|k| k.rem_euclid(n as i64) as usize).collect();
        ks.sort_unstable();
        ks.into_iter().for_each(f);
    }
}

impl Shape<'_> {
    /// The vertices that lie nearest the polar angle `phi` at some moment while the polygon
    /// turns with sign `s` from `from` to `to` radians (its orientation then `theta + s t`),
    /// [`FACING_MARGIN`] more on each side; every vertex when that is most of them. On a
    /// regular polygon the vertex farthest along a direction is the one nearest its polar
    /// angle, and the next lies back by about `r (2 pi / n)^2 / 2` (6e-7 diameters at 4096
    /// sides, far beyond rounding), so a turning polygon first meets a line through one of
    /// these.
    pub(super) fn indices_facing_over_turn(
        &self,
        phi: f64,
        s: f64,
        from: f64,
        to: f64,
    ) -> impl Iterator<Item = usize> + use<> {
        let n = self.n() as i64;
        let step = TAU / n as f64;
        let at_start = self.angle_index(phi) - s * from / step;
        let at_end = self.angle_index(phi) - s * to / step;
        let lo = at_start.min(at_end).floor() as i64 - FACING_MARGIN;
        let hi = at_start.max(at_end).ceil() as i64 + FACING_MARGIN;
        let (lo, hi) = if hi - lo + 1 >= n {
            (0, n - 1)
        } else {
            (lo, hi)
        };
        (lo..=hi).map(move |k| k.rem_euclid(n) as usize)
    }
}

/// Vertices taken beyond each end of [`Shape::indices_facing_over_turn`]'s sweep: one for
/// the rounding of the polar angles, one for the neighbour that meets a line at the same
/// moment (an edge parallel to it).
const FACING_MARGIN: i64 = 2;

impl Shape<'_> {
    /// Calls `f(k)` for every vertex `k` of this regular polygon P that can come within
    /// `tol` of the polygon Q (only its radii are read) while P moves from where Q's centre
    /// lies at `rel` from P's, in P's frame now, turning by at most `turn` radians about any
    /// point and its centre travelling at most `travel` (diameters) relative to Q, as long as
    /// the two do not overlap by more than `tol`; a few more, the vertex facing Q first.
    /// Returns false, calling nothing, when it has no narrow window (fewer than
    /// [`WINDOW_MIN_SIDES`] sides, or the pair too close or the motion too long): the caller
    /// then takes its own.
    ///
    /// Not overlapping, the centres lie at least `d = a_P + a_Q - tol` apart, and a vertex
    /// within `tol` of Q lies in Q's circumcircle grown by `tol`: seen from P's centre, within
    /// the half-angle `h` of that circle's lens with P's circumcircle, largest at `d`.
    /// Meanwhile the direction from P's centre to Q's turns, in P's frame, by at most
    /// `turn + travel / d`. So the vertices whose polar angle lies within that plus `h` of
    /// `rel`'s direction, one more on each side for rounding.
    pub(super) fn for_vertices_facing(
        &self,
        rel: Vec2,
        q: &Shape,
        tol: f64,
        turn: f64,
        travel: f64,
        mut f: impl FnMut(usize),
    ) -> bool {
        let (qr, qa) = (q.r, q.a);
        let n = self.n();
        if !self.windowed() {
            return false;
        }
        let dist = rel.norm();
        let d = self.a + qa - tol - CULL_SLACK;
        if d <= 0.25 * (self.r + qr) || dist < d {
            return false;
        }
        let grown = qr + tol + CULL_SLACK;
        let cos_h = (self.r * self.r + d * d - grown * grown) / (2.0 * self.r * d);
        let h = cos_h.clamp(-1.0, 1.0).acos();
        let half = h + turn + travel / d + WINDOW_SLACK;
        let step = TAU / n as f64;
        if half >= 0.25 * TAU {
            return false;
        }
        let mid = self.angle_index(window_atan2(rel.y, rel.x));
        let lo = (mid - half / step).floor() as i64 - 1;
        let hi = (mid + half / step).ceil() as i64 + 1;
        if hi - lo + 1 >= n as i64 {
            return false;
        }
        let start = mid.round() as i64;
        for k in (start..=hi).chain(lo..start) {
            f(k.rem_euclid(n as i64) as usize);
        }
        true
    }
}

/// The stretch `[from, to]` of a move, at most `max` (its own unit: diameters or radians),
/// where a grain's first meeting with a body can lie, given `entry(l)`: the first moment at
/// which a measure of their distance (the centres', or the centre's from a line) falls to
/// `l`, 0 when it is there already, `None` when it never does. From the moment it reaches
/// `outer` (the circumcircles grown by the tolerance: before, no point of one can meet the
/// other) to the moment it would reach `inner` (the incircles shrunk by it: they overlap by
/// then), each widened by `slack`; `None` when it never reaches `outer` within `max`, and
/// the whole move when it is within `inner` already (deeper than the tolerance: no bed
/// holds such a pair).
pub(super) fn meeting_stretch(
    entry: impl Fn(f64) -> Option<f64>,
    outer: f64,
    inner: f64,
    max: f64,
    slack: f64,
) -> Option<(f64, f64)> {
    let from = entry(outer)?;
    if from > max + slack {
        return None;
    }
    let to = match entry(inner) {
        Some(0.0) => return Some((0.0, max)),
        Some(t) => (t + slack).min(max),
        None => max,
    };
    Some(((from - slack).max(0.0), to))
}

/// How far below the tolerance (diameters) an edge separation must lie for
/// [`Shape::within`] to take it as the distance: far above the rounding of either (about
/// 1e-14 at coordinates of 100 diameters).
pub(super) const WITHIN_SLACK: f64 = 1e-12;

/// The common number of sides of two polygons when it is one of the commonest (3 to 6), else
/// 0: the const argument under which the kernels run for that pair.
#[inline(always)]
pub(super) fn common_sides(a: &Shape, b: &Shape) -> usize {
    match (a.n(), b.n()) {
        (n @ 3..=6, m) if n == m => n,
        _ => 0,
    }
}

/// True when `q` lies on the segment `[e0, e1]` up to [`SEGMENT_EPS`] of its length.
#[inline]
pub(super) fn on_segment(q: Vec2, e0: Vec2, e1: Vec2) -> bool {
    let e = e1 - e0;
    let s = (q - e0).dot(&e) / e.norm_squared();
    (-SEGMENT_EPS..=1.0 + SEGMENT_EPS).contains(&s)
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
    use super::cast::*;
    use super::contact::*;
    use super::rotate::*;
    use super::sat::*;
    use super::*;
    use crate::contact::Boundary;
    use crate::geom::Pose;
    use crate::geom::{Sense, rotate, v2};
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
        for n in [3u32, 5, 6, 12, 17, 32, 100, 256] {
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
        // (and, from 17 sides, the windowed test and closest pair equal the full scans)
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in (3..=BOUNDED_SAT_MAX as u32).chain([17, 23, 32, 64, 128, 256]) {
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
                    assert_eq!(f, w, "n = {n}, case {case}");
                    if n as usize >= WINDOW_MIN_SIDES {
                        // The contact from the windowed vertices is the full loop's.
                        for tol in [1e-9, 0.05] {
                            if let Some((g, m)) = touching_gap(p, q, tol) {
                                assert_eq!(
                                    contact::contact_scanning::<0>(p, q, tol, g, m, true),
                                    contact::contact_scanning::<0>(p, q, tol, g, m, false),
                                    "n = {n}, case {case}"
                                );
                            }
                        }
                        // The closest pair with edge windows is the full scan's.
                        if let Some(wt) = f.witness.filter(|_| f.sep > 0.0) {
                            let bound =
                                crate::geom::point_segment_distance(wt.vertex, wt.e0, wt.e1);
                            assert_eq!(
                                sat::closest_pair(p, q, f.axis, Some(bound)),
                                sat::closest_pair(p, q, f.axis, None),
                                "n = {n}, case {case}"
                            );
                        }
                    }
                    for stop in [1e-9, 0.05] {
                        let (ws, fs) = (sat_walk(p, q, stop).sep, sat_features(p, q, stop).sep);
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

    /// A touching pair's turn about its contact point is found from the vertices and edges
    /// next to the pivot ([`touching::touching_toi`]): the same value, bit for bit, as the
    /// scan of the windows, for many-sided pairs of 17 to 4096 sides (some of two orders),
    /// near-monodisperse and dispersed (one up to six times the other), anywhere in a bed
    /// 50 wide, slid into touch with gaps from within the tolerance to overlaps beyond it
    /// (point and face contacts, either end of a face), turned both ways by short turns and
    /// by turns past half a revolution, a hit and no hit both common. A face the turn
    /// presses and a pair that overlaps are refused (the scan decides).
    #[test]
    fn a_touching_pair_s_turn_is_the_scan_s() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
        let tol = 1e-9;
        let orders = [17u32, 24, 64, 256, 1024, 4096];
        let (mut hits, mut misses, mut faces, mut refused) = (0, 0, 0, 0);
        for n in orders {
            let kind = PolygonKind::new(n).unwrap();
            for case in 0..400 {
                let nb = if case % 4 == 3 {
                    orders[rng.random_range(0..orders.len())]
                } else {
                    n
                };
                let kind_b = PolygonKind::new(nb).unwrap();
                let radii = if case % 2 == 0 { 0.45..0.55 } else { 0.1..0.6 };
                let ra = rng.random_range(radii.clone());
                let rb = rng.random_range(radii);
                let pa = Pose::new(
                    rng.random_range(0.0..50.0),
                    rng.random_range(0.0..50.0),
                    rng.random_range(0.0..7.0),
                );
                let a = Polygon::make(&kind, ra, pa);
                let ang: f64 = rng.random_range(0.0..7.0);
                let dir = v2(ang.cos(), ang.sin());
                // Every third pair face to face: B turned so that an edge faces A's nearest.
                let tb = if case % 3 == 0 {
                    let (step_a, step_b) = (TAU / n as f64, TAU / nb as f64);
                    let ka = ((ang - pa.angle) / step_a - 0.5).round();
                    let na = pa.angle + step_a * (ka + 0.5);
                    na + std::f64::consts::PI - step_b * 0.5
                } else {
                    rng.random_range(0.0..7.0)
                };
                let start = Pose::new(pa.x + dir.x * 2.0, pa.y + dir.y * 2.0, tb);
                let b = Polygon::make(&kind_b, rb, start);
                let t = b.cast(&a, -dir, 4.0, tol).expect("B meets A");
                // From a gap of about the tolerance to an overlap of three times it.
                let slide = t - [0.25, 0.999, -0.5, -1.5, -3.0][case % 5] * tol;
                let c = start.centre() - dir * slide;
                let b = Polygon::make(&kind_b, rb, Pose::new(c.x, c.y, tb));
                let (sa, sb) = (a.shape(), b.shape());
                let Some(ct) = contact(&sa, &sb, tol) else {
                    continue;
                };
                let pivots = match ct.points() {
                    ContactPoints::Point { at, .. } => vec![at],
                    ContactPoints::Face { a, b } => {
                        faces += 1;
                        vec![a, b]
                    }
                };
                for pivot in pivots {
                    for sense in [Sense::Cw, Sense::Ccw] {
                        let max = [1e-6, 0.003, 0.05, 0.5, 3.0, 4.0, 6.5][rng.random_range(0..7)];
                        let scan = rotate::scanned_toi(&sa, pivot, sense, &sb, max, tol);
                        let Some(fast) = touching::touching_toi(&sa, pivot, sense, &sb, max, tol)
                        else {
                            refused += 1;
                            continue;
                        };
                        assert_eq!(
                            fast.map(f64::to_bits),
                            scan.map(f64::to_bits),
                            "n {n}/{nb} case {case} {sense:?} max {max}"
                        );
                        if fast.is_some() {
                            hits += 1;
                        } else {
                            misses += 1;
                        }
                    }
                }
            }
        }
        assert!(
            hits > 2000 && misses > 1000 && faces > 200 && refused > faces,
            "{hits} hits, {misses} misses, {faces} faces, {refused} refused"
        );
        // Overlapping pairs the first versions got wrong: 24-gons, the pivot a vertex of A
        // where it crosses B's boundary (from the windows' test); 48-gons face to face and
        // 4096-gons after hand-overs, overlapping by 1.5 and 2 times the tolerance, the pivot
        // a vertex of A (from a review's stress test).
        let cases = [
            (
                24,
                [
                    3.671877211126543,
                    23.436441675235116,
                    0.11450898015855743,
                    0.40335402963579225,
                ],
                [
                    4.281565899370765,
                    23.836697495549274,
                    0.12034621431168996,
                    0.45277476282499124,
                ],
                [3.8323211164075857, 23.80651224483178],
                Sense::Ccw,
                3.0,
            ),
            (
                48,
                [
                    15.36530413337605,
                    32.84728160483574,
                    0.04499370926213073,
                    0.2778105659151183,
                ],
                [
                    14.360813895519394,
                    32.25485407272184,
                    0.04499370926214044,
                    0.8903532573006718,
                ],
                [15.113682217877999, 32.72953135143827],
                Sense::Cw,
                3.5,
            ),
            (
                4096,
                [
                    5.93963793567266,
                    16.790328105586493,
                    0.00032378889074634266,
                    0.6265029108286643,
                ],
                [
                    5.2603570004588915,
                    17.632074254033796,
                    0.0003209770174751915,
                    0.4551439079072638,
                ],
                [5.5459606061728595, 17.27769231698243],
                Sense::Ccw,
                6.0,
            ),
        ];
        for (n, pa, pb, pivot, sense, max) in cases {
            let kind = PolygonKind::new(n).unwrap();
            let a = Polygon::make(&kind, pa[3], Pose::new(pa[0], pa[1], pa[2]));
            let b = Polygon::make(&kind, pb[3], Pose::new(pb[0], pb[1], pb[2]));
            let (sa, sb) = (a.shape(), b.shape());
            let pivot = v2(pivot[0], pivot[1]);
            let scan = rotate::scanned_toi(&sa, pivot, sense, &sb, max, tol);
            let fast = touching::touching_toi(&sa, pivot, sense, &sb, max, tol);
            assert!(
                fast.is_none() || fast == Some(scan),
                "n {n}: {fast:?} against {scan:?}"
            );
        }
    }

    /// The edge windows of many-sided polygons change no result: the fall and rotation
    /// times of impact equal, bit for bit, those of every vertex against every edge (the
    /// kernels' loops before the windows), for pairs of 17- to 256-gons placed at random
    /// near each other, touching, sliding into touch and turning about a vertex, with short
    /// and long travels.
    #[test]
    fn edge_windows_change_no_time_of_impact() {
        fn brute_cast(a: &Shape, b: &Shape, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
            let mut best = max;
            let mut hit = false;
            for (p, q, d) in [(a, b, dir), (b, a, -dir)] {
                for k in 0..q.n() {
                    let (e0, e1, n) = q.edge(k);
                    let rate = n.dot(&d);
                    if rate >= 0.0 {
                        continue;
                    }
                    for w in p.verts() {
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
        fn brute_rotate(
            a: &Shape,
            pivot: Vec2,
            sense: Sense,
            b: &Shape,
            max: f64,
            tol: f64,
        ) -> Option<f64> {
            let s = sense.sign();
            let mut best = max;
            let mut hit = false;
            for (p, q, sp) in [(a, b, s), (b, a, -s)] {
                for w in p.verts() {
                    let u = w - pivot;
                    if u.norm() <= tol {
                        continue;
                    }
                    for k in 0..q.n() {
                        let (e0, e1, n) = q.edge(k);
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
        // Two polygons of circumradii in [0.4, 0.6], anywhere in a 50-wide square at any
        // angle, their centres `dist` apart.
        fn random_pair(
            rng: &mut rand_chacha::ChaCha8Rng,
            kind: &PolygonKind,
            dist: std::ops::Range<f64>,
            radii: std::ops::Range<f64>,
        ) -> (Polygon, Polygon) {
            let pa = Pose::new(
                rng.random_range(0.0..50.0),
                rng.random_range(0.0..50.0),
                rng.random_range(0.0..7.0),
            );
            let (ra, rb) = (rng.random_range(radii.clone()), rng.random_range(radii));
            let a = Polygon::make(kind, ra, pa);
            let ang: f64 = rng.random_range(0.0..7.0);
            // In sums of the circumradii (about diameters for the monodisperse pairs).
            let dist = rng.random_range(dist) * (ra + rb);
            let pb = Pose::new(
                pa.x + dist * ang.cos(),
                pa.y + dist * ang.sin(),
                rng.random_range(0.0..7.0),
            );
            (a, Polygon::make(kind, rb, pb))
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        let tol = 1e-9;
        let (mut casts, mut turns) = (0, 0);
        // Near-monodisperse pairs, then dispersed ones (circumradii 0.05 to 1: one grain up to
        // twenty times the other).
        let cases = [17u32, 24, 32, 64, 65, 100, 128, 256]
            .map(|n| (n, 0.4..0.6, 150))
            .into_iter()
            .chain([17u32, 64, 256, 512].map(|n| (n, 0.05..1.0, 60)));
        for (n, radii, pairs) in cases {
            let kind = PolygonKind::new(n).unwrap();
            for _ in 0..pairs {
                let (a, b) = random_pair(&mut rng, &kind, 0.8..1.3, radii.clone());
                let pa = a.pose();
                let (sa, sb) = (a.shape(), b.shape());
                for _ in 0..4 {
                    let t: f64 = rng.random_range(0.0..7.0);
                    let dir = v2(t.cos(), t.sin());
                    let max = [1e-5, 0.01, 0.3, 10.0][rng.random_range(0..4)];
                    let got = cast(&sa, &sb, dir, max, tol);
                    assert_eq!(got, brute_cast(&sa, &sb, dir, max, tol), "n {n} cast");
                    casts += got.is_some() as usize;
                    // Slid into touch along dir: a pair in contact, then the same turned.
                    if let Some(t) = got {
                        let mut a2 = a.clone();
                        a2.set_pose(pa.translated(dir * (t - 0.25 * tol)));
                        let s2 = a2.shape();
                        let k = rng.random_range(0..n as usize);
                        let pivot = s2.vert(k);
                        for sense in [Sense::Cw, Sense::Ccw] {
                            let max = [1e-6, 0.02, 0.5, 3.0, 5.0][rng.random_range(0..5)];
                            let r = rotate_toi(&s2, pivot, sense, &sb, max, tol);
                            assert_eq!(
                                r,
                                brute_rotate(&s2, pivot, sense, &sb, max, tol),
                                "n {n} rotate"
                            );
                            turns += r.is_some() as usize;
                        }
                    }
                }
            }
        }
        assert!(
            casts > 300 && turns > 150,
            "too few hits to compare: {casts} casts, {turns} turns"
        );
        // A turn of more than half a revolution before the two come near (an unlimited roll
        // of the sequential deposit can be that long): P two diameters from the pivot, Q a
        // three-quarter turn ahead of it.
        for n in [17u32, 64, 256] {
            let kind = PolygonKind::new(n).unwrap();
            let a = Polygon::make(&kind, 0.5, Pose::new(12.0, 10.0, 0.3));
            let b = Polygon::make(&kind, 0.5, Pose::new(10.0, 8.0, 0.1));
            let (sa, sb) = (a.shape(), b.shape());
            let pivot = v2(10.0, 10.0);
            let r = rotate_toi(&sa, pivot, Sense::Ccw, &sb, 5.0, tol);
            assert_eq!(
                r,
                brute_rotate(&sa, pivot, Sense::Ccw, &sb, 5.0, tol),
                "n {n} long turn"
            );
            assert!(r.is_some_and(|t| t > std::f64::consts::PI), "n {n}: {r:?}");
        }
        // The gap of separated pairs: every vertex against every edge, as before the windows.
        let mut apart = 0;
        for n in [17u32, 32, 64, 100, 256] {
            let kind = PolygonKind::new(n).unwrap();
            for _ in 0..400 {
                let (a, b) = random_pair(&mut rng, &kind, 0.9..1.2, 0.4..0.6);
                let (sa, sb) = (a.shape(), b.shape());
                let r = sat_features(&sa, &sb, f64::INFINITY);
                if r.sep <= 0.0 || r.witness.is_some_and(|w| w.projects_inside()) {
                    continue;
                }
                let got = gap_after_sat(&sa, &sb, r.sep, r.witness);
                apart += 1;
                let mut d = f64::INFINITY;
                for (p, q) in [(&sa, &sb), (&sb, &sa)] {
                    for w in p.verts() {
                        for k in 0..q.n() {
                            let (e0, e1, _) = q.edge(k);
                            d = d.min(point_segment_distance(w, e0, e1));
                        }
                    }
                }
                assert_eq!(got.to_bits(), d.to_bits(), "n {n}: gap {got} against {d}");
            }
        }
        assert!(apart > 100, "too few vertex-vertex gaps: {apart}");
    }

    /// Many-sided polygons computing their vertices when asked for give every kernel's
    /// result bit for bit as with the vertex tables stored (the representation before):
    /// pairs placed at random near each other and near the floor and walls, touching,
    /// falling, sliding and turning about a vertex, short and long travels, 17 to 4096 sides.
    #[test]
    fn computed_vertices_change_no_result() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(29);
        let tol = 1e-9;
        let width = 60.0;
        let bounds = [
            Boundary::Floor,
            Boundary::LeftWall,
            Boundary::RightWall(width),
        ];
        let (mut hits, mut touching) = (0usize, 0usize);
        for n in [17u32, 24, 64, 257, 1000, 4096] {
            let kind = PolygonKind::new(n).unwrap();
            for case in 0..120 {
                let r = rng.random_range(0.4..0.6);
                // Near a boundary: the centre within the circumradius and a little of it.
                let bd = bounds[case % 3];
                let off = r * rng.random_range(0.97..1.1);
                let along = rng.random_range(5.0..55.0);
                let c = match bd {
                    Boundary::Floor => v2(along, off),
                    Boundary::LeftWall => v2(off, along),
                    Boundary::RightWall(w) => v2(w - off, along),
                };
                let mut a =
                    Polygon::make(&kind, r, Pose::new(c.x, c.y, rng.random_range(0.0..7.0)));
                // Onto the boundary (touching) in half the cases, and out of it in all: beds
                // never hold a grain deeper in a boundary than the tolerance.
                if case % 2 == 0 || a.boundary_overlap(bd) > 0.0 {
                    let d = a.boundary_overlap(bd);
                    let (nrm, _) = bd.plane();
                    let p = a.pose().translated(nrm * (d + 0.25 * tol));
                    a.set_pose(p);
                }
                let ang: f64 = rng.random_range(0.0..7.0);
                let dist = rng.random_range(0.85..1.3);
                let pb = Pose::new(
                    c.x + dist * ang.cos(),
                    c.y + dist * ang.sin(),
                    rng.random_range(0.0..7.0),
                );
                let b = Polygon::make(&kind, rng.random_range(0.4..0.6), pb);
                let (va, vb) = (a.vertices().into_owned(), b.vertices().into_owned());
                let normals = |s: &Shape| (0..s.n()).map(|k| s.normal(k)).collect::<Vec<_>>();
                let (sa, sb) = (a.shape(), b.shape());
                assert!(sa.computed() && sb.computed());
                let (na, nb) = (normals(&sa), normals(&sb));
                let ta = Shape::stored(&va, &na, sa.c, sa.r, sa.a, sa.theta);
                let tb = Shape::stored(&vb, &nb, sb.c, sb.r, sb.a, sb.theta);
                assert_eq!(
                    gap(&sa, &sb).to_bits(),
                    gap(&ta, &tb).to_bits(),
                    "n {n} gap"
                );
                assert_eq!(gap_dir(&sa, &sb), gap_dir(&ta, &tb), "n {n} gap_dir");
                let ct = contact(&sa, &sb, tol);
                assert_eq!(ct, contact(&ta, &tb, tol), "n {n} contact");
                assert_eq!(
                    contact_supports(&sa, &sb, tol),
                    contact_supports(&ta, &tb, tol)
                );
                let cb = contact_boundary(&sa, bd, tol);
                assert_eq!(cb, contact_boundary(&ta, bd, tol), "n {n} boundary contact");
                touching += cb.is_some() as usize;
                for _ in 0..3 {
                    let t: f64 = rng.random_range(0.0..7.0);
                    let dir = v2(t.cos(), t.sin());
                    let max = [0.001, 0.02, 0.5, 10.0][rng.random_range(0..4)];
                    let got = cast(&sa, &sb, dir, max, tol);
                    assert_eq!(got, cast(&ta, &tb, dir, max, tol), "n {n} cast");
                    let got_b = cast_boundary(&sa, bd, dir, max, tol);
                    assert_eq!(
                        got_b,
                        cast_boundary(&ta, bd, dir, max, tol),
                        "n {n} cast bd"
                    );
                    hits += got.is_some() as usize + got_b.is_some() as usize;
                    // Turning about a vertex (the lowest towards the boundary when touching).
                    let k = match cb {
                        Some(_) if rng.random_range(0..2) == 0 => (0..n as usize)
                            .min_by(|&x, &y| bd.distance(va[x]).total_cmp(&bd.distance(va[y])))
                            .unwrap(),
                        _ => rng.random_range(0..n as usize),
                    };
                    let pivot = va[k];
                    for sense in [Sense::Cw, Sense::Ccw] {
                        let max = [0.003, 0.02, 0.5, 3.0][rng.random_range(0..4)];
                        let r = rotate_toi(&sa, pivot, sense, &sb, max, tol);
                        assert_eq!(
                            r,
                            rotate_toi(&ta, pivot, sense, &tb, max, tol),
                            "n {n} turn"
                        );
                        let rb = rotate_toi_boundary(&sa, pivot, sense, bd, max, tol);
                        assert_eq!(
                            rb,
                            rotate_toi_boundary(&ta, pivot, sense, bd, max, tol),
                            "n {n} turn against {bd:?}"
                        );
                        hits += r.is_some() as usize + rb.is_some() as usize;
                        assert_eq!(tangent_dirs(&sa, pivot, tol), tangent_dirs(&ta, pivot, tol));
                    }
                }
            }
        }
        assert!(
            hits > 1000 && touching > 200,
            "too few cases: {hits} hits, {touching} touching"
        );
    }
}
