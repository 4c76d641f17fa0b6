//! Times of impact of rotations about a pivot, and the angle at which a roll releases.

use super::contact::tangent_dirs;
use super::touching::touching_toi;
use super::{CULL_SLACK, ROOT_ANGLE_EPS, Shape, common_sides, meeting_stretch, on_segment};
use crate::contact::Boundary;
use crate::geom::{Sense, Vec2, cross, entering_root, rotate, v2, window_atan2};
use std::f64::consts::TAU;

/// First angle at which a point `w` turning about `pivot` with sign `s` enters the half-plane
/// behind the line through `e0` with outward normal `n`, ignoring a crossing happening now.
#[inline]
pub(super) fn turning_point_root(
    w: Vec2,
    pivot: Vec2,
    s: f64,
    e0: Vec2,
    n: Vec2,
    tol: f64,
) -> Option<f64> {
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
///
/// Two many-sided polygons touching at the pivot (a roll's own pivot body) are answered from
/// the vertices and edges next to it (`touching_toi`), every other pair by the scan
/// (`scanned_toi`); the answer is the scan's either way, bit for bit.
pub fn rotate_toi(
    a: &Shape,
    pivot: Vec2,
    sense: Sense,
    b: &Shape,
    max: f64,
    tol: f64,
) -> Option<f64> {
    if let Some(t) = touching_toi(a, pivot, sense, b, max, tol) {
        debug_assert_eq!(
            t.map(f64::to_bits),
            scanned_toi(a, pivot, sense, b, max, tol).map(f64::to_bits),
            "touching pair's turn about {pivot:?}, {sense:?}, max {max}, tol {tol}: A at {:?} \
             (r {}, theta {}, {} sides), B at {:?} (r {}, theta {}, {} sides)",
            a.c,
            a.r,
            a.theta,
            a.n(),
            b.c,
            b.r,
            b.theta,
            b.n()
        );
        return t;
    }
    scanned_toi(a, pivot, sense, b, max, tol)
}

/// [`rotate_toi`] by the windows of the vertices and edges the turn can reach.
///
/// Many-sided, the turn is first tried up to `TRIAL_TURNS` (2) of A's vertex spacing: a turn
/// about a point of its boundary meets a neighbour that near within about one spacing, and
/// the windows of the shorter turn hold far fewer vertices. The first meeting within the
/// trial is the first within `max` (every test keeps exactly the meetings within its cap);
/// without one the whole turn is scanned.
pub(super) fn scanned_toi(
    a: &Shape,
    pivot: Vec2,
    sense: Sense,
    b: &Shape,
    max: f64,
    tol: f64,
) -> Option<f64> {
    if a.windowed() || b.windowed() {
        let trial = TRIAL_TURNS * TAU / a.n() as f64;
        if trial < max
            && let Some(t) = rotate_toi_within::<0>(a, pivot, sense, b, trial, tol)
        {
            return Some(t);
        }
    }
    by_sides!(
        common_sides(a, b),
        rotate_toi_within(a, pivot, sense, b, max, tol)
    )
}

/// The turn at which the point `w`, turning about `pivot` with sign `s`, first meets the
/// edge `(e0, e1, n)` ([`turning_point_root`]), when that is at most `best` and the point
/// then lies on the edge: the one test of a meeting, which the scan and [`touching_toi`]
/// share, so that both accept the same roots bit for bit.
#[inline(always)]
pub(super) fn meeting_within(
    w: Vec2,
    pivot: Vec2,
    s: f64,
    (e0, e1, n): (Vec2, Vec2, Vec2),
    tol: f64,
    best: f64,
) -> Option<f64> {
    let t = turning_point_root(w, pivot, s, e0, n, tol)?;
    (t <= best && on_segment(pivot + rotate(w - pivot, s * t), e0, e1)).then_some(t)
}

/// The stretch `[from, to]` of P's turn about `pivot` with sign `s`, at most `max`, relative
/// to Q, where their first meeting can lie ([`meeting_stretch`]; the squared distance of
/// the centres is a sinusoid of the turn).
fn meeting_turns(
    p: &Shape,
    pivot: Vec2,
    s: f64,
    q: &Shape,
    max: f64,
    tol: f64,
) -> Option<(f64, f64)> {
    let u = p.c - pivot;
    let v = pivot - q.c;
    // |v + R(s t) u|^2 = alpha cos t + beta sin t + |u|^2 + |v|^2.
    let alpha = 2.0 * v.dot(&u);
    let beta = 2.0 * s * (v.y * u.x - v.x * u.y);
    let base = u.norm_squared() + v.norm_squared();
    let entry = |l: f64| {
        if alpha + base <= l * l {
            Some(0.0)
        } else {
            entering_root(alpha, beta, base - l * l)
        }
    };
    let outer = p.r + q.r + tol + CULL_SLACK;
    let inner = p.a + q.a - tol - CULL_SLACK;
    meeting_stretch(entry, outer, inner, max, WINDOW_TURN_SLACK)
}

/// Vertex spacings of the trial turn of [`rotate_toi`].
const TRIAL_TURNS: f64 = 2.0;

/// [`rotate_toi`] in one scan up to `max`; `N` as in [`Shape::sides`], for both.
#[inline(always)]
fn rotate_toi_within<const N: usize>(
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
        let windowed = N == 0 && q.windowed();
        let mut verts: smallvec::SmallVec<[usize; 32]> = smallvec::SmallVec::new();
        if windowed && !turning_vertices(p, pivot, sp, q, max, tol, &mut verts) {
            continue;
        }
        // Few-sided: every vertex, by index (no list to fill on the hot path).
        let count = if windowed {
            verts.len()
        } else {
            p.sides::<N>()
        };
        for idx in 0..count {
            let w = p.vert_of::<N>(if windowed { verts[idx] } else { idx });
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
            // Many-sided: an arc that stays out of Q's circumcircle over the best turn so far
            // cannot meet Q ([`arc_stays_out`]), told without the arc's trigonometry.
            if windowed && arc_stays_out(u, pivot - q.c, sp, best, q.r + tol + CULL_SLACK) {
                continue;
            }
            // A point turning by at most `max` travels at most `lever max` (arc >= chord):
            // only edges with a point that near can be met; many-sided, by the best so far.
            let turn = if windowed { best } else { max };
            let travel = lever * turn + tol + CULL_SLACK;
            // Many-sided: only the edges near the stretch of the arc where it can first meet
            // Q ([`arc_stretch`]).
            let (centre, reach) = if windowed {
                match arc_stretch(w, pivot, sp, q, best, tol) {
                    Some(x) => x,
                    None => continue,
                }
            } else {
                (w, travel)
            };
            q.for_edges_near(centre, reach, |k| {
                let (e0, e1, n) = q.edge_of::<N>(k);
                // Farther from the edge's line than it travels: it cannot cross that line.
                if n.dot(&(w - e0)).abs() > travel {
                    return;
                }
                // A circle about the pivot that encloses the whole edge never meets it.
                let far = (e0 - pivot).norm_squared().max((e1 - pivot).norm_squared());
                if lever * lever > far + 2.0 * tol * lever + tol * tol {
                    return;
                }
                if let Some(t) = meeting_within(w, pivot, sp, (e0, e1, n), tol, best) {
                    best = t;
                    hit = true;
                }
            });
        }
    }
    hit.then_some(best)
}

/// The vertices of many-sided P, turning about `pivot` with sign `s` by at most `max`, that
/// can meet Q, into `verts`; false when none can (their circumcircles never come near within
/// the whole turn, which may pass half a revolution). Only the vertices that can face Q
/// during the turn (its centre travels at most |c_P - pivot| times the turn,
/// [`Shape::for_vertices_facing`]), else those that can come within reach of it (every point
/// of P turns at most its lever, at most |c_P - pivot| + r_P, times the turn), from the one
/// nearest Q on, so that the first hits narrow the later vertices' edge windows (a hit
/// beyond the best so far is no use).
#[inline(always)]
fn turning_vertices(
    p: &Shape,
    pivot: Vec2,
    s: f64,
    q: &Shape,
    max: f64,
    tol: f64,
    verts: &mut smallvec::SmallVec<[usize; 32]>,
) -> bool {
    let turn = max.min(std::f64::consts::PI);
    let arm = (p.c - pivot).norm();
    let Some((from, to)) = meeting_turns(p, pivot, s, q, max, tol) else {
        return false;
    };
    // Q's centre from P's at the stretch's start, in P's frame now.
    let rel = rotate(q.c - pivot, -s * from) - (p.c - pivot);
    let span = to - from;
    if !p.for_vertices_facing(rel, q, tol, span, arm * span, |k| verts.push(k)) {
        let turn_reach = (arm + p.r) * turn + tol;
        p.for_vertices_near(q.c, q.r + turn_reach + CULL_SLACK, |k| verts.push(k));
    }
    true
}

/// Slack (diameters) of the trigonometry-free bound [`arc_stays_out`]: a point it keeps out
/// stays out by this much more than the culls' own slack, so that no root the exact tests
/// would find within the turn (whose rounding near a tangency reaches 1e-8 radians) is left
/// out.
pub(super) const BOUND_SLACK: f64 = 1e-7;

/// Lower bound over `t` in `[0, turn]` (`turn <= pi`) of `f0 + a (cos t - 1) + b sin t`:
/// `a (cos t - 1) >= -a t^2 / 2` for `a >= 0` (else `>= 0`), `b sin t >= b t` for `b < 0`
/// (else `>= 0`).
#[inline]
pub(super) fn trig_lower_bound(f0: f64, a: f64, b: f64, turn: f64) -> f64 {
    f0 - a.max(0.0) * 0.5 * turn * turn + b.min(0.0) * turn
}

/// True when the point `pivot + u`, turning about the pivot with sign `s` by at most `turn`
/// radians, stays farther than `radius` plus [`BOUND_SLACK`] from the centre at
/// `pivot - v`: its squared distance `|v + R(s t) u|^2 = |v + u|^2 + 2 v.u (cos t - 1) +
/// 2 s (u x v) sin t` stays above that radius squared ([`trig_lower_bound`]).
#[inline]
fn arc_stays_out(u: Vec2, v: Vec2, s: f64, turn: f64, radius: f64) -> bool {
    if turn > std::f64::consts::PI {
        return false;
    }
    let out = radius + BOUND_SLACK;
    trig_lower_bound(
        (v + u).norm_squared(),
        2.0 * v.dot(&u),
        2.0 * s * cross(u, v),
        turn,
    ) > out * out
}

/// Where on its arc a point `w` turning about `pivot` with sign `s`, by at most `max`, can
/// first meet the regular polygon Q: a point of the arc and a distance within which every
/// such meeting lies; `None` when the arc cannot meet Q within `max`.
///
/// Q lies between its incircle and its circumcircle (grown by the tolerance), so the first
/// meeting lies on the arc between its entry into the circumcircle (or its start, inside it)
/// and its entry into the incircle (or its exit from the circumcircle, or `max`). Two circles
/// meet at two points at most: the arc's circle is inside the circumcircle over an interval
/// of polar angle about the pivot, centred on Q's direction. The stretch's middle point and
/// half its arc length (which bounds the chord to either end) are returned; when the circle
/// lies wholly inside the circumcircle, `w` and the whole travel.
fn arc_stretch(w: Vec2, pivot: Vec2, s: f64, q: &Shape, max: f64, tol: f64) -> Option<(Vec2, f64)> {
    let u = w - pivot;
    let lever = u.norm();
    let to_q = q.c - pivot;
    let d = to_q.norm();
    let whole = (w, lever * max + tol + CULL_SLACK);
    // Half-width of the interval of polar angle (about the pivot) of the arc's circle inside
    // the circle of radius `rad` about Q's centre: None if none of it, PI if all of it.
    let inside = |rad: f64| -> Option<f64> {
        if d >= lever + rad || lever >= d + rad {
            return None;
        }
        if d + lever <= rad {
            return Some(std::f64::consts::PI);
        }
        let c = ((lever * lever + d * d - rad * rad) / (2.0 * lever * d)).clamp(-1.0, 1.0);
        Some(c.acos())
    };
    let outer = q.r + tol + CULL_SLACK;
    let half_out = inside(outer)?;
    // A turn of half a revolution or more could leave the circumcircle and come back.
    if half_out >= std::f64::consts::PI || d <= CULL_SLACK || max >= std::f64::consts::PI {
        return Some(whole);
    }
    let psi = window_atan2(to_q.y, to_q.x);
    let beta = window_atan2(u.y, u.x);
    // Turning angle (>= 0, in the sense s) from the start to the polar angle `a`.
    let ahead = |a: f64| (s * (a - beta)).rem_euclid(TAU);
    // Entry into (and exit from) the interval [psi - h, psi + h] along the turn.
    let enter_exit = |h: f64| -> (f64, f64) {
        let (first, last) = if s > 0.0 {
            (psi - h, psi + h)
        } else {
            (psi + h, psi - h)
        };
        let exit = ahead(last);
        let entry = ahead(first);
        // Inside already when the exit comes before the entry.
        if exit <= entry {
            (0.0, exit)
        } else {
            (entry, exit)
        }
    };
    let slack = WINDOW_ANGLE_SLACK;
    let (t_in, t_out) = enter_exit(half_out + slack);
    if t_in > max {
        return None;
    }
    let mut t_end = t_out.min(max);
    let inner = q.a - CULL_SLACK;
    if inner > 0.0
        && let Some(half_in) = inside(inner)
        && half_in < std::f64::consts::PI
    {
        let (i_in, _) = enter_exit((half_in - slack).max(0.0));
        if i_in >= t_in {
            t_end = t_end.min(i_in);
        }
    }
    if t_end < t_in {
        return None;
    }
    let mid = 0.5 * (t_in + t_end);
    Some((
        pivot + rotate(u, s * mid),
        lever * 0.5 * (t_end - t_in) + tol + CULL_SLACK,
    ))
}

/// Slack (radians) of [`arc_stretch`]'s angles, far above the rounding of `acos` near its
/// ends.
const WINDOW_ANGLE_SLACK: f64 = 1e-7;

/// Angle A can turn about `pivot` before touching a boundary.
///
/// Many-sided, only the vertices that face the boundary at some moment of the stretch of the
/// turn where the first meeting can lie are tested (`Shape::indices_facing_over_turn`: a
/// convex polygon first meets a line with its vertex nearest it, the one whose polar angle
/// lies nearest the line's outward direction). That stretch runs from the moment A's
/// circumcircle, grown by the tolerance, reaches the line to the moment its incircle, shrunk
/// by it, would (A lies between the two); the centre's distance to the line is a sinusoid
/// of the turn, so both moments are closed-form. The per-vertex tests are the whole turn's,
/// so the least root among those vertices is the least among all.
pub fn rotate_toi_boundary(
    a: &Shape,
    pivot: Vec2,
    sense: Sense,
    bd: Boundary,
    max: f64,
    tol: f64,
) -> Option<f64> {
    if !a.computed() {
        return boundary_roots(
            a.stored_verts().iter().copied(),
            pivot,
            sense,
            bd,
            max,
            max,
            tol,
        );
    }
    let (nrm, off) = bd.plane();
    let s = sense.sign();
    // The centre's distance to the line after a turn t: alpha cos t + beta sin t + gamma.
    let u = a.c - pivot;
    let alpha = nrm.dot(&u);
    let beta = s * (nrm.y * u.x - nrm.x * u.y);
    let gamma = nrm.dot(&pivot) - off;
    // First turn at which that distance falls to `level` (0 when it is there already).
    let reaches = |level: f64| {
        if alpha + gamma <= level {
            Some(0.0)
        } else {
            entering_root(alpha, beta, gamma - level)
        }
    };
    let facing = (-nrm.y).atan2(-nrm.x);
    let (from, to) = meeting_stretch(
        reaches,
        a.r + tol + CULL_SLACK,
        a.a - tol - CULL_SLACK,
        max,
        WINDOW_TURN_SLACK,
    )?;
    let ks = a.indices_facing_over_turn(facing, s, from, to);
    boundary_roots(ks.map(|k| a.vert(k)), pivot, sense, bd, max, max, tol)
}

/// Slack (radians) on the stretch of [`rotate_toi_boundary`]'s turn: far above the rounding
/// of a root near a tangency (about 1e-8 radians).
const WINDOW_TURN_SLACK: f64 = 1e-6;

/// The least root within `cap` of the vertices `ws` turning about `pivot` into the
/// boundary, each tested as in a turn of `max` (at least `cap`).
fn boundary_roots(
    ws: impl Iterator<Item = Vec2>,
    pivot: Vec2,
    sense: Sense,
    bd: Boundary,
    cap: f64,
    max: f64,
    tol: f64,
) -> Option<f64> {
    let (n, c) = bd.plane();
    let e0 = n * c;
    let s = sense.sign();
    let mut best: Option<f64> = None;
    for w in ws {
        let lever = (w - pivot).norm();
        if lever <= tol {
            continue;
        }
        // Farther from the boundary than it can travel.
        if n.dot(&(w - e0)).abs() > lever * max + tol + CULL_SLACK {
            continue;
        }
        if let Some(t) = turning_point_root(w, pivot, s, e0, n, tol)
            && t <= cap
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
pub(super) const RELEASE_SHORTCUT_MAX: f64 = 3.0;
/// Angle (radians) by which the shortcut of [`release_angle_capped`] wants the release to
/// exceed the cap: far above the rounding of either computation (about 1e-15).
pub(super) const RELEASE_SHORTCUT_MARGIN: f64 = 1e-9;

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
pub(super) fn releases_beyond(a_dirs: [Vec2; 2], sense: Sense, m: Vec2, angle: f64) -> bool {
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
pub(super) fn release_from(a_dirs: [Vec2; 2], sense: Sense, b_dirs: [Vec2; 2], m: Vec2) -> f64 {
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
