//! Plane geometry primitives shared by every kernel.
//!
//! Frame: the die's frame, x to the right, y up, the floor at y = 0, lengths in mean grain
//! diameters. Angles in radians, counter-clockwise positive.

use nalgebra::Vector2;

/// A point or a vector in the die's frame (lengths in mean diameters).
pub type Vec2 = Vector2<f64>;

/// Shorthand constructor for [`Vec2`].
#[inline]
pub fn v2(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// z component of the cross product `a x b` (positive when `b` is counter-clockwise of `a`).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `a` turned by +90 degrees (counter-clockwise).
#[inline]
pub fn perp(a: Vec2) -> Vec2 {
    v2(-a.y, a.x)
}

/// `angle` wrapped into `[0, period)` (radians), as `f64::rem_euclid` gives it; an angle
/// already there (as after any translation) is returned without a call to `fmod`.
#[inline]
pub fn wrap_angle(angle: f64, period: f64) -> f64 {
    if (0.0..period).contains(&angle) {
        angle
    } else {
        angle.rem_euclid(period)
    }
}

/// `u` rotated by `angle` radians about the origin (counter-clockwise positive).
#[inline]
pub fn rotate(u: Vec2, angle: f64) -> Vec2 {
    let (s, c) = angle.sin_cos();
    v2(c * u.x - s * u.y, s * u.x + c * u.y)
}

/// Sense of a rotation about a pivot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// Counter-clockwise (positive angles).
    Ccw,
    /// Clockwise (negative angles).
    Cw,
}

impl Sense {
    /// +1 for counter-clockwise, -1 for clockwise.
    #[inline]
    pub fn sign(self) -> f64 {
        match self {
            Sense::Ccw => 1.0,
            Sense::Cw => -1.0,
        }
    }

    /// The sense in which rotating about `pivot` lowers a centre at `centre`: clockwise when
    /// the centre lies right of the pivot. `None` when the centre is straight above or below it.
    pub fn lowering(centre: Vec2, pivot: Vec2) -> Option<Sense> {
        let dx = centre.x - pivot.x;
        if dx > 0.0 {
            Some(Sense::Cw)
        } else if dx < 0.0 {
            Some(Sense::Ccw)
        } else {
            None
        }
    }
}

/// Position and orientation of a grain: centre `(x, y)` in diameters, `angle` in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Centre, x (diameters).
    pub x: f64,
    /// Centre, y above the floor (diameters).
    pub y: f64,
    /// Orientation (radians, counter-clockwise), reduced modulo the shape's symmetry.
    pub angle: f64,
}

impl Pose {
    /// A pose from its centre and orientation.
    pub fn new(x: f64, y: f64, angle: f64) -> Self {
        Pose { x, y, angle }
    }

    /// The centre as a vector.
    #[inline]
    pub fn centre(&self) -> Vec2 {
        v2(self.x, self.y)
    }

    /// This pose translated by `d`.
    #[inline]
    pub fn translated(&self, d: Vec2) -> Pose {
        Pose::new(self.x + d.x, self.y + d.y, self.angle)
    }

    /// This pose rotated rigidly about `pivot` by `angle` (counter-clockwise positive).
    #[inline]
    pub fn rotated_about(&self, pivot: Vec2, angle: f64) -> Pose {
        let c = pivot + rotate(self.centre() - pivot, angle);
        Pose::new(c.x, c.y, self.angle + angle)
    }
}

/// Largest error (radians) of [`window_atan2`] against the library's `atan2`, with room
/// above its polynomial's interpolation error (2.7e-13); the unit test checks it over a
/// million random and special arguments. The windows that use it widen by at least
/// `WINDOW_SLACK` (1e-9 radians), far above.
pub const WINDOW_ATAN2_ERROR: f64 = 1e-12;

/// `atan2(y, x)` to within [`WINDOW_ATAN2_ERROR`], in `[-pi, pi]` (0 for the origin): for
/// the kernels' angular windows, whose slack is far above that error, never for a result.
/// The ratio of the smaller to the larger of `|x|`, `|y|` is brought to `|w| <= tan(pi / 8)`
/// (one division), where `atan(w) / w` is a degree-7 polynomial in `w^2` (interpolated at
/// Chebyshev nodes; error 2.7e-13), evaluated by Estrin's scheme; then the octant is
/// restored.
#[inline]
pub fn window_atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    const C: [f64; 8] = [
        0.9999999999992447,
        -0.33333333276922494,
        0.19999993053555815,
        -0.14285386553752139,
        0.11103456908947464,
        -0.08992552906150912,
        0.06974197686595265,
        -0.03765510601291402,
    ];
    const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    if den == 0.0 {
        return 0.0;
    }
    let (w, base) = if num > TAN_PI_8 * den {
        ((num - den) / (num + den), FRAC_PI_4)
    } else {
        (num / den, 0.0)
    };
    let t = w * w;
    let t2 = t * t;
    let p = (C[0] + C[1] * t)
        + t2 * (C[2] + C[3] * t)
        + t2 * t2 * ((C[4] + C[5] * t) + t2 * (C[6] + C[7] * t));
    let mut a = base + w * p;
    if swap {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y < 0.0 { -a } else { a }
}

/// Solves `alpha cos(t) + beta sin(t) + gamma = 0` for the one root in `[0, 2 pi)` at which the
/// left side goes from positive to negative (its derivative is negative there).
///
/// This is the form every rotational time of impact takes: a signed distance that is a rigid
/// rotation of a point measured against a line (or a squared distance against a circle).
/// Returns `None` when the left side never changes sign (`|gamma| >= rho`), including the
/// degenerate `alpha = beta = 0`.
pub fn entering_root(alpha: f64, beta: f64, gamma: f64) -> Option<f64> {
    // alpha cos t + beta sin t = rho cos(t - phi0), with phi0 = atan2(beta, alpha).
    // rho cos(t - phi0) = -gamma; derivative -rho sin(t - phi0) < 0 needs sin(t - phi0) > 0,
    // so t - phi0 = +acos(-gamma / rho).
    // Cheap rejection first: no crossing when gamma^2 >= alpha^2 + beta^2.
    if gamma * gamma >= alpha * alpha + beta * beta {
        return None;
    }
    let rho = alpha.hypot(beta);
    if rho <= 0.0 || gamma.abs() >= rho {
        return None;
    }
    let phi0 = beta.atan2(alpha);
    let t = phi0 + (-gamma / rho).acos();
    Some(t.rem_euclid(std::f64::consts::TAU))
}

/// The tangent-line bound of a fall, the one bound every certificate of a fall rests on: a
/// convex grain falling straight down by `d >= 0` (diameters) past a convex body that stays
/// put keeps a gap of at least `gap - d max(u_y, 0)`, where `gap` and the unit `u` (from the
/// body's closest point towards the grain's) are [`crate::grain::Grain::gap_dir`]'s. The gap
/// is a convex function of the translation whose slope at the start, along (0, -1), is
/// `-u_y`: it stays above its tangent line.
#[inline]
pub fn fall_gap_bound(gap: f64, u_y: f64, d: f64) -> f64 {
    gap - fall_gap_rate(u_y) * d
}

/// The slope of [`fall_gap_bound`]: the gap lost per unit of fall, at most.
#[inline]
pub fn fall_gap_rate(u_y: f64) -> f64 {
    u_y.max(0.0)
}

/// The inverse of [`fall_gap_bound`]: how far the grain can fall while its bound stays above
/// `keep` (diameters); infinite when the fall does not close the gap, 0 when the gap is at
/// most `keep` now.
#[inline]
pub fn fall_before_gap(gap: f64, u_y: f64, keep: f64) -> f64 {
    if gap <= keep {
        0.0
    } else if u_y > 0.0 {
        (gap - keep) / u_y
    } else {
        f64::INFINITY
    }
}

/// Moves stop `margin` short of a time of impact `t`; a time shorter than twice the margin is
/// halved instead, so that a grain always gets closer to a contact it is heading for.
#[inline]
pub fn stop_short(t: f64, margin: f64) -> f64 {
    if t > 2.0 * margin {
        t - margin
    } else {
        0.5 * t
    }
}

/// Distance from point `p` to the segment `[a, b]`.
#[inline]
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    (p - closest_on_segment(p, a, b)).norm()
}

/// The point of segment `[a, b]` nearest `p` (`a` when the segment is a point).
pub fn closest_on_segment(p: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a + ab * t
}

/// Area of the part of a disk of radius `r` lying below the height `h` measured from its
/// centre (`h` clamped to `[-r, r]`).
pub fn disk_area_below(r: f64, h: f64) -> f64 {
    let h = h.clamp(-r, r);
    r * r * (std::f64::consts::PI - (h / r).acos()) + h * (r * r - h * h).max(0.0).sqrt()
}

/// Shoelace area of a simple polygon (positive when counter-clockwise).
pub fn polygon_area(vs: &[Vec2]) -> f64 {
    let n = vs.len();
    let mut a = 0.0;
    for k in 0..n {
        a += cross(vs[k], vs[(k + 1) % n]);
    }
    0.5 * a
}

/// Area of the part of a convex polygon lying in the horizontal band `y0 <= y <= y1`
/// (Sutherland-Hodgman clipping against the two lines, then the shoelace formula).
pub fn polygon_area_in_band(vs: &[Vec2], y0: f64, y1: f64) -> f64 {
    if y1 <= y0 {
        return 0.0;
    }
    let above = clip_at_height(vs, y0, true);
    let both = clip_at_height(&above, y1, false);
    polygon_area(&both).max(0.0)
}

/// Area of the convex polygon `vs` inside the rectangle `[x0, x1] x [y0, y1]`, exactly
/// (clipped by the rectangle's four sides).
pub fn polygon_area_in_rect(vs: &[Vec2], x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    if y1 <= y0 || x1 <= x0 {
        return 0.0;
    }
    let p = clip_at_height(vs, y0, true);
    let p = clip_at_height(&p, y1, false);
    let p = clip_at_abscissa(&p, x0, true);
    let p = clip_at_abscissa(&p, x1, false);
    polygon_area(&p).max(0.0)
}

/// Keeps the part of the polygon `vs` right of (`keep_right`) or left of the line `x = level`.
fn clip_at_abscissa(vs: &[Vec2], level: f64, keep_right: bool) -> Vec<Vec2> {
    // The mirror of the height clip: swap the axes, clip, swap back (orientation is
    // reversed twice, so kept).
    let swapped: Vec<Vec2> = vs.iter().map(|p| v2(p.y, p.x)).collect();
    clip_at_height(&swapped, level, keep_right)
        .into_iter()
        .map(|p| v2(p.y, p.x))
        .collect()
}

/// Area of the disk of radius `r` centred at the origin inside the quadrant
/// `x <= a, y <= b`, exactly.
///
/// With s(x) = sqrt(r^2 - x^2), the quadrant holds the chord y in [-s, min(b, s)] at each x:
/// length 2 s where s <= b, b + s where -s < b < s, nothing where b <= -s. For |b| < r the
/// middle case is |x| < xb = sqrt(r^2 - b^2); the integral of s is
/// S(x) = (x s + r^2 asin(x / r)) / 2.
pub fn disk_area_in_quadrant(r: f64, a: f64, b: f64) -> f64 {
    if a <= -r || b <= -r {
        return 0.0;
    }
    let prim = |x: f64| {
        let x = x.clamp(-r, r);
        0.5 * (x * (r * r - x * x).max(0.0).sqrt() + r * r * (x / r).clamp(-1.0, 1.0).asin())
    };
    let hi = a.min(r);
    // Integral of (c s + d) over [lo, hi'] with hi' = min(hi, end), for c in {0, 1, 2}.
    let piece = |lo: f64, end: f64, c: f64, d: f64| {
        let e = end.min(hi);
        if e <= lo {
            0.0
        } else {
            c * (prim(e) - prim(lo)) + d * (e - lo)
        }
    };
    if b >= r {
        return piece(-r, r, 2.0, 0.0);
    }
    let xb = (r * r - b * b).max(0.0).sqrt();
    let outer = if b >= 0.0 { 2.0 } else { 0.0 };
    piece(-r, -xb, outer, 0.0) + piece(-xb, xb, 1.0, b) + piece(xb, r, outer, 0.0)
}

/// Area of the disk of radius `r` centred at `c` inside the rectangle `[x0, x1] x [y0, y1]`,
/// exactly (inclusion-exclusion of four quadrants).
pub fn disk_area_in_rect(c: Vec2, r: f64, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    if y1 <= y0 || x1 <= x0 {
        return 0.0;
    }
    let q = |x: f64, y: f64| disk_area_in_quadrant(r, x - c.x, y - c.y);
    (q(x1, y1) - q(x0, y1) - q(x1, y0) + q(x0, y0)).max(0.0)
}

/// Keeps the part of the polygon `vs` above (`keep_above`) or below the line `y = level`.
fn clip_at_height(vs: &[Vec2], level: f64, keep_above: bool) -> Vec<Vec2> {
    let side = |p: Vec2| if keep_above { p.y - level } else { level - p.y };
    let n = vs.len();
    let mut out = Vec::with_capacity(n + 2);
    for k in 0..n {
        let a = vs[k];
        let b = vs[(k + 1) % n];
        let (fa, fb) = (side(a), side(b));
        if fa >= 0.0 {
            out.push(a);
        }
        if (fa >= 0.0) != (fb >= 0.0) {
            let t = fa / (fa - fb);
            out.push(v2(a.x + (b.x - a.x) * t, level));
        }
    }
    out
}

/// `y` less `d`, `k` times over, each subtraction rounded as `y - d` rounds: bit for bit
/// the loop `for _ in 0..k { y = y - d }`, in a few operations per binade of `y` crossed
/// instead of one per step.
///
/// Within the binade `[2^e, 2^(e+1))` the doubles are the multiples of `u = 2^(e-52)`, so
/// while `y - d` stays in it, rounding to the nearest one takes away `d` rounded to a
/// multiple of `u`, the same `D` at every step (`y` being one); a step that leaves the binade,
/// a tie (`d / u` a half-integer, where the rounding goes to even), a non-positive or
/// non-normal value and `d` not positive and finite are done as the loop does them.
pub fn lowered(y: f64, d: f64, k: u64) -> f64 {
    let (mut y, mut k) = (y, k);
    while k > 0 {
        if !(d > 0.0 && d.is_finite() && y.is_finite() && y >= LOWERED_SMALLEST) {
            y -= d;
            k -= 1;
            continue;
        }
        // The binade's bottom and spacing, and y's height above the bottom (exact).
        let low = f64::from_bits(y.to_bits() & EXPONENT_BITS);
        let u = low * f64::EPSILON;
        let g = y - low;
        let q = d / u;
        let whole = q.floor();
        let frac = q - whole;
        if g < d || frac == 0.5 {
            y -= d;
            k -= 1;
            continue;
        }
        let big = (if frac < 0.5 { whole } else { whole + 1.0 }) * u;
        if big == 0.0 {
            // Each step rounds back to y.
            return y;
        }
        // Step j (from 0) stays in the binade when g - j D >= d (exact: multiples of u).
        let stays = |j: u64| g - j as f64 * big >= d;
        if stays(k - 1) {
            return y - k as f64 * big;
        }
        let mut m = ((g - d) / big).floor() as u64 + 1;
        while m > 0 && !stays(m - 1) {
            m -= 1;
        }
        while stays(m) {
            m += 1;
        }
        y -= m as f64 * big;
        k -= m;
    }
    y
}

/// The exponent field of a double.
const EXPONENT_BITS: u64 = 0x7ff0_0000_0000_0000;

/// Below this [`lowered`] steps one at a time (far above the subnormal doubles, whose
/// spacing is not that of their binade).
const LOWERED_SMALLEST: f64 = 1e-280;

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn lowered_is_the_loop_of_subtractions_bit_for_bit() {
        let naive = |mut y: f64, d: f64, k: u64| {
            for _ in 0..k {
                y -= d;
            }
            y
        };
        // A small deterministic generator (no dependence on the rand crate's streams).
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let ds = [
            0.01,
            0.001,
            0.002,
            0.005,
            0.02,
            0.05,
            0.1,
            0.3,
            1.0 / 3.0,
            0.5,
            1e-9,
        ];
        let mut ys = vec![
            0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 0.75, 40.0, 1e-3, 123.456, 3.0,
        ];
        for p in [1.0f64, 2.0, 4.0, 8.0, 16.0, 32.0] {
            for b in 1..4u64 {
                ys.push(f64::from_bits(p.to_bits() + b));
                ys.push(f64::from_bits(p.to_bits() - b));
            }
        }
        for _ in 0..400 {
            ys.push((next() % 4_000_000) as f64 * 1e-5 + (next() % 1000) as f64 * 1e-17);
        }
        for &y in &ys {
            for &d in &ds {
                for k in [0u64, 1, 2, 3, 5, 16, 17, 100, 1000, 5000] {
                    let (got, want) = (lowered(y, d, k), naive(y, d, k));
                    assert_eq!(got.to_bits(), want.to_bits(), "{y} less {d} {k} times");
                }
                let k = next() % 20_000;
                let (got, want) = (lowered(y, d, k), naive(y, d, k));
                assert_eq!(got.to_bits(), want.to_bits(), "{y} less {d} {k} times");
            }
        }
        // Random steps, among them dyadic ones (exact subtractions, ties).
        for _ in 0..3000 {
            let y = (next() % 1_000_000) as f64 * 1e-4;
            let d = match next() % 3 {
                0 => (1 + next() % 1000) as f64 * 1e-5,
                1 => (1 + next() % 64) as f64 / 1024.0,
                _ => f64::from_bits(0x3f80_0000_0000_0000 | (next() >> 12)),
            };
            let k = next() % 3000;
            let (got, want) = (lowered(y, d, k), naive(y, d, k));
            assert_eq!(got.to_bits(), want.to_bits(), "{y} less {d} {k} times");
        }
    }

    #[test]
    fn wrap_angle_is_rem_euclid_bit_for_bit() {
        let tau = std::f64::consts::TAU;
        for period in [tau, tau / 5.0, tau / 3.0, tau / 64.0] {
            let below = f64::from_bits(period.to_bits() - 1);
            for a in [
                0.0,
                -0.0,
                1e-300,
                -1e-300,
                0.3,
                below,
                period,
                -below,
                -period,
                3.5 * period,
                -7.25 * period,
                1e6,
                f64::NAN,
            ] {
                let (got, want) = (wrap_angle(a, period), a.rem_euclid(period));
                assert!(
                    got.to_bits() == want.to_bits() || got.is_nan() && want.is_nan(),
                    "{a} mod {period}: {got} against {want}"
                );
            }
        }
    }

    #[test]
    fn entering_root_of_a_rotating_point_against_a_line() {
        // Point (1, 0) rotating counter-clockwise about the origin against the line y = 0.5,
        // outward side y < 0.5: d = 0.5 - y = 0.5 - sin t, so alpha = 0, beta = -1, gamma = 0.5.
        let t = entering_root(0.0, -1.0, 0.5).unwrap();
        assert_relative_eq!(t, PI / 6.0, epsilon = 1e-15);
        assert!(entering_root(0.0, -1.0, 1.5).is_none());
        assert!(entering_root(0.0, 0.0, 0.0).is_none());
    }

    #[test]
    fn disk_band_areas() {
        assert_relative_eq!(disk_area_below(1.0, 0.0), PI / 2.0, epsilon = 1e-15);
        assert_relative_eq!(disk_area_below(1.0, 2.0), PI, epsilon = 1e-15);
        assert_relative_eq!(disk_area_below(1.0, -1.0), 0.0, epsilon = 1e-15);
    }

    #[test]
    fn square_band_area() {
        let sq = [v2(0.0, 0.0), v2(1.0, 0.0), v2(1.0, 1.0), v2(0.0, 1.0)];
        assert_relative_eq!(polygon_area(&sq), 1.0);
        assert_relative_eq!(polygon_area_in_band(&sq, 0.25, 0.5), 0.25, epsilon = 1e-15);
        assert_relative_eq!(polygon_area_in_band(&sq, -1.0, 2.0), 1.0, epsilon = 1e-15);
        assert_relative_eq!(polygon_area_in_band(&sq, 2.0, 3.0), 0.0);
    }

    #[test]
    fn rectangle_areas_of_disks_match_a_fine_polygon_and_partition_exactly() {
        // A regular 20 000-gon of circumradius r has area within 2e-8 relative of the disk's:
        // an independent check of the quadrant integral.
        let (r, c) = (0.37, v2(1.3, 2.1));
        let n = 20_000;
        let fine: Vec<Vec2> = (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                c + v2(r * t.cos(), r * t.sin())
            })
            .collect();
        let cases = [
            (0.0, 0.0, 5.0, 5.0),
            (1.3, 2.1, 5.0, 5.0),
            (1.0, 1.9, 1.5, 2.2),
            (1.5, 1.5, 1.6, 3.0),
            (0.9, 2.4, 1.2, 2.47),
            (1.6, 1.7, 1.7, 1.8),
            (1.7, 1.0, 2.0, 3.0),
        ];
        for (x0, y0, x1, y1) in cases {
            let exact = disk_area_in_rect(c, r, x0, y0, x1, y1);
            let approx = polygon_area_in_rect(&fine, x0, y0, x1, y1);
            assert!(
                (exact - approx).abs() <= 3e-8 * std::f64::consts::PI * r * r,
                "{x0} {y0} {x1} {y1}: {exact} vs {approx}"
            );
        }
        // Four rectangles meeting at any point hold the whole disk; a full-width rectangle
        // is the band.
        for (px, py) in [(1.3, 2.1), (1.1, 2.3), (1.6, 1.8), (0.0, 0.0), (1.66, 2.1)] {
            let sum = disk_area_in_rect(c, r, -9.0, -9.0, px, py)
                + disk_area_in_rect(c, r, px, -9.0, 9.0, py)
                + disk_area_in_rect(c, r, -9.0, py, px, 9.0)
                + disk_area_in_rect(c, r, px, py, 9.0, 9.0);
            assert_relative_eq!(sum, std::f64::consts::PI * r * r, epsilon = 1e-14);
        }
        let band = disk_area_below(r, 2.3 - c.y) - disk_area_below(r, 1.9 - c.y);
        assert_relative_eq!(
            disk_area_in_rect(c, r, -9.0, 1.9, 9.0, 2.3),
            band,
            epsilon = 1e-14
        );
        assert_eq!(disk_area_in_rect(c, r, 2.0, 0.0, 1.0, 5.0), 0.0);
        let sq = [v2(0.0, 0.0), v2(1.0, 0.0), v2(1.0, 1.0), v2(0.0, 1.0)];
        assert_relative_eq!(
            polygon_area_in_rect(&sq, 0.25, -1.0, 0.5, 0.5),
            0.125,
            epsilon = 1e-15
        );
    }

    /// `window_atan2` stays within its stated error of the library's `atan2` over random
    /// arguments of every scale and sign, the axes, the diagonals and tiny and huge values.
    #[test]
    fn window_atan2_is_within_its_error() {
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut worst: f64 = 0.0;
        let mut check = |y: f64, x: f64| {
            let (got, want) = (window_atan2(y, x), y.atan2(x));
            // pi and -pi are the same direction (atan2 gives -pi for a -0 sine).
            let d = (got - want).abs();
            worst = worst.max(d.min(std::f64::consts::TAU - d));
        };
        for _ in 0..1_000_000 {
            let scale = 10f64.powf(6.0 * next());
            check(next() * scale, next() * scale);
        }
        for k in 0..100_000 {
            let a = (k as f64 / 100_000.0 - 0.5) * 7.0;
            check(a.sin(), a.cos());
            check(1e-12 * a.sin(), 1e-12 * a.cos());
            check(1e12 * a.sin(), 1e12 * a.cos());
        }
        for (y, x) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1e-300, 1.0),
            (1.0, 1e-300),
        ] {
            check(y, x);
        }
        assert!(worst <= WINDOW_ATAN2_ERROR, "worst error {worst:e}");
        assert!(
            worst > 0.0,
            "identical to the library: the test would not see a change"
        );
        assert_eq!(window_atan2(0.0, 0.0), 0.0);
    }
}
