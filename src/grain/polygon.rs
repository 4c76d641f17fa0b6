//! Convex polygons: regular n-gons (n >= 3; the pentagons of the paper, and any other order)
//! and any convex outline from a shape file ([`super::outline`]).
//!
//! Vertex k of a polygon with centre c, circumradius R and orientation theta is
//! c + R (cos(theta + 2 pi k / n), sin(theta + 2 pi k / n)), counter-clockwise. Edge k runs from
//! vertex k to vertex k + 1; its outward normal is the edge direction turned by -90 degrees.
//! The pose is stored and the vertices rebuilt from it, so repeated rotations never distort
//! the polygon: on each move below [`k::WINDOW_MIN_SIDES`] sides, and from there computed
//! when a kernel asks for one (by the same operations, so the same values), which makes a
//! move cost nothing per vertex. The pair kernels are in [`crate::kernels::polygon`].

use super::{Boundary, Contact, Grain};
use crate::geom::{Pose, Sense, Vec2, polygon_area_in_band, v2, wrap_angle};
use crate::kernels::polygon as k;
use smallvec::{SmallVec, smallvec};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::sync::Arc;

/// Separation (diameters) up to which a contact test finds the largest separation of
/// polygons it finds apart (beyond, it stops at the first axis past it): a lower bound on
/// their gap, with which the bed skips the same step's time-of-impact tests for pairs
/// farther apart than the move can bring them.
const BOUND_SKIN: f64 = 0.05;

/// The shared description of a polygon: its order and its unit vertex table (circumradius 1
/// about its centre, counter-clockwise).
#[derive(Clone, Debug, PartialEq)]
pub struct PolygonKind {
    n: u32,
    unit: Arc<[Vec2]>,
    /// Unit outward normals of the edges at orientation 0 (regular: edge k at angle
    /// pi (2k + 1) / n).
    normals: Arc<[Vec2]>,
    /// Least distance from the centre to an edge's line of the unit polygon (regular:
    /// cos(pi / n)), a little less (a bound for the kernels).
    inradius: f64,
    /// False for an outline from a shape file: no symmetry, no windowed kernels.
    regular: bool,
    /// Irregular: the unit polygon's area, and how far its farthest edge line lies beyond
    /// the nearest (0 for regular polygons, whose edges all lie at the inradius).
    unit_area: f64,
    spread: f64,
}

impl PolygonKind {
    /// A regular polygon with `n` sides; `None` when `n < 3`.
    pub fn new(n: u32) -> Option<Self> {
        if n < 3 {
            return None;
        }
        let unit = (0..n)
            .map(|k| {
                let a = TAU * k as f64 / n as f64;
                v2(a.cos(), a.sin())
            })
            .collect();
        let normals = (0..n)
            .map(|k| {
                let a = std::f64::consts::PI * (2 * k + 1) as f64 / n as f64;
                v2(a.cos(), a.sin())
            })
            .collect();
        // Rounding may put an edge's line a little nearer than cos(pi / n).
        let inradius = (std::f64::consts::PI / n as f64).cos() * (1.0 - 1e-12);
        Some(PolygonKind {
            n,
            unit,
            normals,
            inradius,
            regular: true,
            unit_area: 0.0,
            spread: 0.0,
        })
    }

    /// The polygon whose unit outline is `unit`, in the normal form of
    /// [`super::outline::normalise`] (counter-clockwise, centred, farthest vertex at 1),
    /// which is what makes it a valid kind; 3 to [`super::outline::MAX_VERTICES`] vertices.
    pub fn from_unit(unit: &[Vec2]) -> Self {
        let n = unit.len();
        let normals: Vec<Vec2> = (0..n)
            .map(|k| {
                let e = unit[(k + 1) % n] - unit[k];
                v2(e.y, -e.x) / e.norm()
            })
            .collect();
        let offsets: Vec<f64> = (0..n).map(|k| normals[k].dot(&unit[k])).collect();
        let near = offsets.iter().copied().fold(f64::INFINITY, f64::min);
        let far = offsets.iter().copied().fold(0.0, f64::max);
        PolygonKind {
            n: n as u32,
            unit: unit.into(),
            normals: normals.into(),
            inradius: near * (1.0 - 1e-12),
            regular: false,
            unit_area: super::outline::unit_area(unit),
            spread: far - near * (1.0 - 1e-12),
        }
    }

    /// True for a regular polygon (false for an outline from a shape file).
    pub fn is_regular(&self) -> bool {
        self.regular
    }

    /// The unit outline (circumradius 1 about the centre, counter-clockwise, orientation 0).
    pub fn unit_vertices(&self) -> &[Vec2] {
        &self.unit
    }

    /// Number of sides.
    pub fn sides(&self) -> u32 {
        self.n
    }

    /// True when its polygons compute their vertices when asked for instead of storing them
    /// (from [`k::WINDOW_MIN_SIDES`] sides: a move then costs nothing per vertex).
    #[inline(always)]
    fn computes_vertices(&self) -> bool {
        self.regular && self.n as usize >= k::WINDOW_MIN_SIDES
    }
}

/// A regular polygon with circumradius `r` (diameters) at a pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    kind: PolygonKind,
    r: f64,
    pose: Pose,
    /// World-frame vertices and edge normals, kept inside the grain for up to six sides
    /// (beside its pose: the kernels read them for every pair).
    verts: SmallVec<[Vec2; 6]>,
    normals: SmallVec<[Vec2; 6]>,
    /// The vertices relative to the centre, and the orientation they and the normals were
    /// built for with its sine and cosine (a translation keeps them all).
    offsets: Vec<Vec2>,
    trig: (f64, f64, f64),
}

impl Polygon {
    /// Least and greatest `coord` of the vertices, `coord` growing along the polar angle
    /// `phi`: many-sided, from the vertices nearest `phi` and `phi + pi` alone (a regular
    /// polygon's farthest vertex along a direction is the one nearest its angle; the next
    /// lies farther back by about `r (2 pi / n)^2 / 2`, far beyond rounding), the same values.
    #[inline(always)]
    fn extent(&self, coord: impl Fn(&Vec2) -> f64, phi: f64) -> (f64, f64) {
        if !self.computed() {
            return self
                .verts
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    let x = coord(v);
                    (lo.min(x), hi.max(x))
                });
        }
        let sh = self.shape();
        let over = |a: f64, f: fn(f64, f64) -> f64, init: f64| {
            sh.indices_near_angle(a, 2, false)
                .fold(init, |m, k| f(m, coord(&sh.vert(k))))
        };
        (
            over(phi + PI, f64::min, f64::INFINITY),
            over(phi, f64::max, f64::NEG_INFINITY),
        )
    }

    /// The view the kernels work on: the stored vertices, or from [`k::WINDOW_MIN_SIDES`]
    /// sides the unit tables and the orientation (vertices computed when asked for).
    #[inline]
    pub fn shape(&self) -> k::Shape<'_> {
        let c = self.pose.centre();
        let a = self.r * self.kind.inradius;
        if self.computed() {
            let (_, s, co) = self.trig;
            return k::Shape::regular(
                &self.kind.unit,
                &self.kind.normals,
                (s, co),
                c,
                self.r,
                a,
                self.pose.angle,
            );
        }
        k::Shape::stored(&self.verts, &self.normals, c, self.r, a, self.pose.angle)
            .with_spread(self.r * self.kind.spread)
    }

    /// This regular polygon at `pose`, as the flush landings see it.
    fn regular(&self, pose: Pose) -> k::Regular<'_> {
        if pose.angle.to_bits() == self.trig.0.to_bits() {
            return k::Regular::with_sin_cos(
                pose,
                self.r,
                &self.kind.unit,
                (self.trig.1, self.trig.2),
            );
        }
        k::Regular::new(pose, self.r, &self.kind.unit)
    }

    /// True when the vertices are computed when asked for ([`PolygonKind::computes_vertices`]).
    #[inline(always)]
    fn computed(&self) -> bool {
        self.kind.computes_vertices()
    }

    /// The shoelace area of the vertices (square diameters), clamped at 0: what the clipped
    /// areas give, bit for bit, for a polygon wholly inside the region (clipping keeps every
    /// vertex, in order), without building the clipped lists.
    fn shoelace(&self) -> f64 {
        let sh = self.shape();
        let n = self.kind.n as usize;
        let mut a = 0.0;
        // Each vertex computed once, the sum in the same order.
        let first = sh.vert(0);
        let mut here = first;
        for k in 0..n {
            let next = if k + 1 == n { first } else { sh.vert(k + 1) };
            a += crate::geom::cross(here, next);
            here = next;
        }
        (0.5 * a).max(0.0)
    }
}

/// Largest depth of a regular polygon's edges below its circumcircle, as a fraction of its
/// circumradius (`1 - cos(pi / n)`), for which the free-fall certificates take the circles'
/// tangent line (`Grain::gap_line`): from 223 sides, where the circles' gap is short of the
/// polygons' by at most 1e-4 radii, a few thousandths of the PMDM's default step.
pub const CIRCLE_LINE_DEPTH: f64 = 1e-4;

impl Grain for Polygon {
    type Kind = PolygonKind;

    fn make(kind: &PolygonKind, radius: f64, pose: Pose) -> Self {
        // Many-sided: no tables of its own (the vertices are computed when asked for).
        let stored = if kind.computes_vertices() {
            0
        } else {
            kind.n as usize
        };
        let mut p = Polygon {
            kind: kind.clone(),
            r: radius,
            pose,
            verts: smallvec![Vec2::zeros(); stored],
            normals: smallvec![Vec2::zeros(); stored],
            offsets: vec![Vec2::zeros(); stored],
            trig: (f64::NAN, 0.0, 1.0),
        };
        p.set_pose(pose);
        p
    }

    fn pose(&self) -> Pose {
        self.pose
    }

    fn set_pose(&mut self, pose: Pose) {
        // A regular polygon's orientation is kept modulo its symmetry, an outline's modulo
        // a whole turn.
        let sym = if self.kind.regular {
            TAU / self.kind.n as f64
        } else {
            TAU
        };
        self.pose = Pose::new(pose.x, pose.y, wrap_angle(pose.angle, sym));
        let c = self.pose.centre();
        // Bitwise: 0 and -0 have sines of different signs.
        let turned = self.trig.0.to_bits() != self.pose.angle.to_bits();
        if turned {
            let (s, co) = self.pose.angle.sin_cos();
            self.trig = (self.pose.angle, s, co);
        }
        // Many-sided polygons keep no tables: their loops are empty. The kernels compute
        // the vertices by these same operations ([`k::Shape::vert`]).
        if turned {
            let (_, s, co) = self.trig;
            for (o, u) in self.offsets.iter_mut().zip(self.kind.unit.iter()) {
                *o = k::turned(*u, s, co) * self.r;
            }
            for (m, u) in self.normals.iter_mut().zip(self.kind.normals.iter()) {
                *m = k::turned(*u, s, co);
            }
        }
        for (v, o) in self.verts.iter_mut().zip(self.offsets.iter()) {
            *v = c + *o;
        }
    }

    fn radius(&self) -> f64 {
        self.r
    }

    fn area(&self) -> f64 {
        if !self.kind.regular {
            return self.kind.unit_area * self.r * self.r;
        }
        let n = self.kind.n as f64;
        0.5 * n * self.r * self.r * (TAU / n).sin()
    }

    fn vertices(&self) -> std::borrow::Cow<'_, [Vec2]> {
        if self.computed() {
            std::borrow::Cow::Owned(self.shape().verts().collect())
        } else {
            std::borrow::Cow::Borrowed(&self.verts)
        }
    }

    fn y_extent(&self) -> (f64, f64) {
        self.extent(|v| v.y, FRAC_PI_2)
    }

    fn x_extent(&self) -> (f64, f64) {
        self.extent(|v| v.x, 0.0)
    }

    fn side_profile(&self, right: bool, width: f64) -> Option<(f64, f64, f64)> {
        let s = if right { 1.0 } else { -1.0 };
        if self.computed() {
            // The farthest x from the extents; the vertices within `width` of it from the
            // window along the line x = far (the same values as the scan below).
            let (lo_x, hi_x) = self.x_extent();
            let far = if right { hi_x } else { -lo_x };
            let sh = self.shape();
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            sh.for_vertices_within_of_line(v2(-s, 0.0), -far, width, |k| {
                let v = sh.vert(k);
                if s * v.x >= far - width {
                    (lo, hi) = (lo.min(v.y), hi.max(v.y));
                }
            });
            return Some((s * far, lo, hi));
        }
        let far = self
            .verts
            .iter()
            .fold(f64::NEG_INFINITY, |m, v| m.max(s * v.x));
        let (lo, hi) = self
            .verts
            .iter()
            .filter(|v| s * v.x >= far - width)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v.y), hi.max(v.y))
            });
        Some((s * far, lo, hi))
    }

    fn area_in_band(&self, y0: f64, y1: f64) -> f64 {
        let (lo, hi) = self.y_extent();
        if y1 > y0 && lo >= y0 && hi <= y1 {
            return self.shoelace();
        }
        polygon_area_in_band(&self.vertices(), y0, y1)
    }

    fn area_in_rect(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
        let ((l, r), (lo, hi)) = (self.x_extent(), self.y_extent());
        if y1 > y0 && x1 > x0 && lo >= y0 && hi <= y1 && l >= x0 && r <= x1 {
            return self.shoelace();
        }
        crate::geom::polygon_area_in_rect(&self.vertices(), x0, y0, x1, y1)
    }

    fn top_in_slab(&self, x0: f64, x1: f64) -> Option<f64> {
        k::top_in_slab(&self.vertices(), x0, x1)
    }

    fn gap(&self, other: &Self) -> f64 {
        k::gap(&self.shape(), &other.shape())
    }

    fn gap_below(&self, other: &Self, limit: f64) -> Option<f64> {
        k::gap_below(&self.shape(), &other.shape(), limit)
    }

    fn contact_bounded(&self, other: &Self, tol: f64) -> (Option<Contact>, f64) {
        k::contact_bounded(&self.shape(), &other.shape(), tol, BOUND_SKIN)
    }

    fn gap_dir(&self, other: &Self) -> (f64, Vec2) {
        k::gap_dir(&self.shape(), &other.shape())
    }

    /// For two polygons that lie within `CIRCLE_LINE_DEPTH` of their circumcircles, the
    /// circumcircles' line: each polygon lies inside its circle, so its gap is at least the
    /// circles' after any translation, and the circles' gap is convex in it (so above its
    /// tangent line). Otherwise [`Grain::gap_dir`]'s.
    fn gap_line(&self, other: &Self) -> (f64, Vec2) {
        let round = |g: &Self| g.kind.regular && 1.0 - g.kind.inradius <= CIRCLE_LINE_DEPTH;
        if !(round(self) && round(other)) {
            return self.gap_dir(other);
        }
        let d = self.pose.centre() - other.pose.centre();
        let dist = d.norm();
        let u = if dist > 0.0 { d / dist } else { v2(0.0, 1.0) };
        (dist - self.r - other.r, u)
    }

    fn contact(&self, other: &Self, tol: f64) -> Option<Contact> {
        k::contact(&self.shape(), &other.shape(), tol)
    }

    fn touches(&self, other: &Self, tol: f64) -> bool {
        k::touches(&self.shape(), &other.shape(), tol)
    }

    fn supported_by(&self, other: &Self, tol: f64) -> bool {
        k::contact_supports(&self.shape(), &other.shape(), tol)
    }

    fn contact_boundary(&self, b: Boundary, tol: f64) -> Option<Contact> {
        k::contact_boundary(&self.shape(), b, tol)
    }

    fn boundary_overlap(&self, b: Boundary) -> f64 {
        if self.computed() {
            // The deepest vertex is the one farthest along the boundary's outward direction
            // (the windows of the extents).
            let (nrm, _) = b.plane();
            let sh = self.shape();
            return sh
                .indices_near_angle((-nrm.y).atan2(-nrm.x), 2, false)
                .map(|k| -b.distance(sh.vert(k)))
                .fold(f64::NEG_INFINITY, f64::max);
        }
        self.verts
            .iter()
            .map(|&v| -b.distance(v))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    fn cast(&self, other: &Self, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
        k::cast(&self.shape(), &other.shape(), dir, max, tol)
    }

    fn cast_boundary(&self, b: Boundary, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
        k::cast_boundary(&self.shape(), b, dir, max, tol)
    }

    fn roll_reach(&self) -> f64 {
        // The pivot is a point of the boundary, at least the inradius R cos(pi / n) from
        // the centre (a neighbour's vertex on one of this grain's faces).
        if !self.kind.regular {
            return 1.0 + 1.0 / self.kind.inradius;
        }
        1.0 + 1.0 / (std::f64::consts::PI / self.kind.n as f64).cos()
    }

    fn pivot(&self, at: Vec2, _other: Option<&Self>) -> Vec2 {
        at
    }

    fn rotate_toi(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: &Self,
        max: f64,
        tol: f64,
    ) -> Option<f64> {
        k::rotate_toi(&self.shape(), pivot, sense, &other.shape(), max, tol)
    }

    // The travel rule's hooks: a polygon keeps the cone's answer under both rules. Its
    // contacts are flat, so along a translation a touching pair's gap changes linearly and
    // the cone decides a move as the rule would, but for stops short of a contact by under
    // 1e-7 diameters (a few in ten thousand to 1e-5, measured: `docs/grazing.md`); the
    // passing casts are the plain ones, and both rules move polygons bit for bit alike
    // (`tests/tap.rs`).

    fn fall_blocked_by(&self, _other: &Self, _ct: &Contact, _tol: f64) -> bool {
        true
    }

    fn cast_passing(&self, other: &Self, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
        self.cast(other, dir, max, tol)
    }

    fn roll_blocked_by(
        &self,
        _pivot: Vec2,
        _sense: Sense,
        _other: &Self,
        _tol: f64,
        _lever: f64,
    ) -> bool {
        true
    }

    fn rotate_toi_passing(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: &Self,
        max: f64,
        tol: f64,
    ) -> Option<f64> {
        self.rotate_toi(pivot, sense, other, max, tol)
    }

    fn rotate_toi_boundary(
        &self,
        pivot: Vec2,
        sense: Sense,
        b: Boundary,
        max: f64,
        tol: f64,
    ) -> Option<f64> {
        k::rotate_toi_boundary(&self.shape(), pivot, sense, b, max, tol)
    }

    fn release_angle(&self, pivot: Vec2, sense: Sense, other: Option<&Self>, tol: f64) -> f64 {
        match other {
            Some(o) => match k::contact(&self.shape(), &o.shape(), tol) {
                Some(c) => self.release_angle_at(pivot, sense, Some((o, &c)), tol),
                None => 0.0,
            },
            None => self.release_angle_at(pivot, sense, None, tol),
        }
    }

    fn release_angle_at(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: Option<(&Self, &Contact)>,
        tol: f64,
    ) -> f64 {
        // Uncapped: the exact release (never NaN, so the min with infinity is the identity).
        self.release_angle_capped(pivot, sense, other, tol, f64::INFINITY)
    }

    fn flush_pair(&self, other: &Self, face: (Vec2, Vec2)) -> Option<k::FlushPair> {
        let many = |g: &Self| g.kind.regular && g.kind.n >= k::FLUSH_MIN_SIDES;
        (many(self) && many(other))
            .then(|| k::flush_pair(&self.regular(self.pose), &other.regular(other.pose), face))
    }

    fn flush_landing(
        &self,
        pose: Pose,
        other: &Self,
        pair: k::FlushPair,
        bounds: k::FlushBounds,
        stable: Option<&dyn Fn(f64, Vec2, Vec2, Vec2) -> bool>,
    ) -> k::Landing {
        k::next_landing(
            &self.regular(pose),
            &other.regular(other.pose),
            pair,
            bounds,
            stable,
        )
    }

    fn release_angle_capped(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: Option<(&Self, &Contact)>,
        tol: f64,
        cap: f64,
    ) -> f64 {
        let (m, o) = match other {
            Some((o, c)) => (c.normal(), Some(o)),
            None => (v2(0.0, 1.0), None),
        };
        let b_dirs = || match o {
            Some(o) => k::tangent_dirs(&o.shape(), pivot, tol),
            None => [v2(1.0, 0.0), v2(-1.0, 0.0)],
        };
        k::release_angle_capped(&self.shape(), pivot, sense, b_dirs, m, tol, cap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The windowed extents, boundary overlaps, side profiles and tangent directions of
    /// many-sided polygons are the whole scans' answers, at any pose, up to 4096 sides (and
    /// for points on the boundary, at vertices and inside edges, as the rolls ask).
    #[test]
    fn windowed_extents_and_tangents_equal_the_scans() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for n in [17u32, 33, 100, 256, 1000, 4096] {
            let kind = PolygonKind::new(n).unwrap();
            for _ in 0..200 {
                let pose = Pose::new(
                    rng.random_range(0.0..50.0),
                    rng.random_range(0.0..50.0),
                    rng.random_range(-7.0..7.0),
                );
                let g = Polygon::make(&kind, rng.random_range(0.3..0.7), pose);
                let verts = g.vertices();
                let fold = |f: fn(&Vec2) -> f64| {
                    verts
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                            (lo.min(f(v)), hi.max(f(v)))
                        })
                };
                assert_eq!(g.x_extent(), fold(|v| v.x), "n {n} x");
                assert_eq!(g.y_extent(), fold(|v| v.y), "n {n} y");
                // The deepest vertex past each boundary, and the vertices along a side.
                for b in [
                    Boundary::Floor,
                    Boundary::LeftWall,
                    Boundary::RightWall(40.0),
                ] {
                    let deepest = verts
                        .iter()
                        .map(|&v| -b.distance(v))
                        .fold(f64::NEG_INFINITY, f64::max);
                    assert_eq!(
                        g.boundary_overlap(b).to_bits(),
                        deepest.to_bits(),
                        "n {n} {b:?}"
                    );
                }
                for (right, width) in [(true, 1e-11), (false, 1e-11), (true, 1e-3), (false, 0.05)] {
                    let s = if right { 1.0 } else { -1.0 };
                    let far = verts.iter().fold(f64::NEG_INFINITY, |m, v| m.max(s * v.x));
                    let (lo, hi) = verts
                        .iter()
                        .filter(|v| s * v.x >= far - width)
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                            (lo.min(v.y), hi.max(v.y))
                        });
                    assert_eq!(
                        g.side_profile(right, width),
                        Some((s * far, lo, hi)),
                        "n {n} side profile {right} {width}"
                    );
                }
                // A vertex, a point along an edge, and a point near the boundary.
                let k = rng.random_range(0..n as usize);
                let (a, b) = (verts[k], verts[(k + 1) % n as usize]);
                let u: f64 = rng.random_range(0.0..1.0);
                let near = a + (b - a) * u + (a - g.pose.centre()) * rng.random_range(-1e-3..1e-3);
                for p in [a, a + (b - a) * u, near] {
                    let got = k::tangent_dirs(&g.shape(), p, 1e-9);
                    let want = k::tangent_dirs_scanned(&g.shape(), p, 1e-9);
                    assert_eq!(got, want, "n {n} tangents at {p:?}");
                }
            }
        }
    }
}
