//! Times of impact of rotations about a pivot, and the angle at which a roll releases.

use super::contact::tangent_dirs;
use super::{CULL_SLACK, ROOT_ANGLE_EPS, Shape, on_segment};
use crate::contact::Boundary;
use crate::geom::{Sense, Vec2, cross, entering_root, rotate, v2};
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
