//! The contact types every shape reports and every kernel computes: the die's boundaries, a
//! contact's blocked cone of directions, and the contact itself. They sit below both the
//! shapes (`grain/`) and the pair kernels (`kernels/`).
//!
//! Conventions: world frame, lengths in mean diameters, angles in radians, counter-clockwise
//! positive; a contact's `normal` points from the other body into this grain.

use crate::geom::{Vec2, cross, perp, rotate};

/// The die's fixed boundaries. Each is a solid half-plane; its outward normal points into
/// the die.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Boundary {
    /// The floor, y = 0, solid below.
    Floor,
    /// The left wall, x = 0, solid to the left.
    LeftWall,
    /// The right wall at x = W (diameters), solid to the right.
    RightWall(f64),
}

impl Boundary {
    /// Outward normal `n` and offset `c`: the die is `n . x >= c`.
    #[inline]
    pub fn plane(self) -> (Vec2, f64) {
        match self {
            Boundary::Floor => (Vec2::new(0.0, 1.0), 0.0),
            Boundary::LeftWall => (Vec2::new(1.0, 0.0), 0.0),
            Boundary::RightWall(w) => (Vec2::new(-1.0, 0.0), -w),
        }
    }

    /// Signed distance of `p` from the boundary, positive inside the die.
    #[inline]
    pub fn distance(self, p: Vec2) -> f64 {
        let (n, c) = self.plane();
        n.dot(&p) - c
    }

    /// True for the two frictionless side walls (never a rolling pivot).
    pub fn is_wall(self) -> bool {
        !matches!(self, Boundary::Floor)
    }
}

/// The open cone of directions in which a grain cannot move at a point contact without
/// overlapping the other body. It runs counter-clockwise from `lo` to `hi` (unit vectors) and
/// spans at most pi; a contact with a face or a disk spans exactly pi (a half-plane).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// First boundary direction (unit).
    pub lo: Vec2,
    /// Last boundary direction, counter-clockwise from `lo` (unit).
    pub hi: Vec2,
}

pub use crate::tolerances::{CONE_ANGLE_TOL, STILL_SPEED};

/// A number that increases with the angle atan2(s, c) over (-pi, pi], without trigonometry
/// (the "diamond angle" scaled to [-2, 2]).
#[inline]
pub(crate) fn pseudo_angle(s: f64, c: f64) -> f64 {
    let d = s.abs() + c.abs();
    if d == 0.0 {
        return 0.0;
    }
    let t = s / d;
    if c >= 0.0 {
        t
    } else if s >= 0.0 {
        2.0 - t
    } else {
        -2.0 - t
    }
}

impl Cone {
    /// The half-plane of directions `v` with `n . v < 0`: what a face or a disk with outward
    /// normal `n` (pointing into this grain) blocks.
    pub fn half_plane(n: Vec2) -> Cone {
        let t = perp(n);
        Cone { lo: t, hi: -t }
    }

    /// The smallest cone holding every direction of `dirs`, all of which lie in the closed
    /// half-plane `m . d <= 0` (`m` unit, the separating normal pointing into the grain).
    pub fn spanning(dirs: &[Vec2], m: Vec2) -> Cone {
        let r = -m;
        let mut lo = (f64::INFINITY, dirs[0]);
        let mut hi = (f64::NEG_INFINITY, dirs[0]);
        for &d in dirs {
            let psi = pseudo_angle(cross(r, d), r.dot(&d));
            if psi < lo.0 {
                lo = (psi, d);
            }
            if psi > hi.0 {
                hi = (psi, d);
            }
        }
        Cone { lo: lo.1, hi: hi.1 }
    }

    /// Opening angle from `lo` to `hi`, in `[0, pi]`.
    pub fn span(&self) -> f64 {
        let s = cross(self.lo, self.hi).atan2(self.lo.dot(&self.hi));
        if s < 0.0 {
            s + std::f64::consts::TAU
        } else {
            s
        }
    }

    /// The unit direction halfway between `lo` and `hi`: the most blocked direction.
    pub fn axis(&self) -> Vec2 {
        rotate(self.lo, 0.5 * self.span())
    }

    /// True when moving along `v` would overlap the other body at once. A velocity slower
    /// than [`STILL_SPEED`] blocks nothing: in a rotation at unit angular speed it belongs to a
    /// point within that distance of the pivot, which is the pivot.
    pub fn blocks(&self, v: Vec2) -> bool {
        let len = v.norm();
        if len <= STILL_SPEED {
            return false;
        }
        let eps = CONE_ANGLE_TOL * len;
        cross(self.lo, v) > eps && cross(v, self.hi) > eps
    }
}

/// Where two touching bodies meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactPoints {
    /// A point contact (vertex-edge, vertex-vertex, or anything with a disk) and the cone of
    /// directions it blocks.
    Point {
        /// The contact point (world frame).
        at: Vec2,
        /// Directions blocked at that point.
        cone: Cone,
    },
    /// A face-to-face contact: both ends of the shared segment. It blocks the half-plane
    /// opposite to the normal at every point of the segment.
    Face {
        /// One end of the shared segment.
        a: Vec2,
        /// The other end.
        b: Vec2,
    },
}

/// A contact between a grain and another body, as seen from the grain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The normal, or `None` for a point contact whose normal is the reversed axis of its
    /// cone, computed when asked for ([`Contact::normal`]).
    normal: Option<Vec2>,
    /// Gap at the contact (diameters, at most the contact tolerance).
    pub gap: f64,
    /// Contact point(s).
    points: ContactPoints,
    /// Set when the bed's contact rule finds that a straight fall would slide past the
    /// other body although the cone blocks it ([`Contact::slide_past`]).
    slides: bool,
}

/// How far from `CONE_ANGLE_TOL` (in the normal's y) [`Contact::normal_not_from_above`] decides from the
/// cone's bisector without the exact normal: far above the bisector's rounding (about 1e-13
/// for the cones it is taken on) and far below the tolerance.
const BISECTOR_SLACK: f64 = 1e-10;

impl Contact {
    /// A point contact blocking the half-plane opposite to `normal`.
    pub fn point(at: Vec2, normal: Vec2, gap: f64) -> Contact {
        Contact {
            normal: Some(normal),
            gap,
            points: ContactPoints::Point {
                at,
                cone: Cone::half_plane(normal),
            },
            slides: false,
        }
    }

    /// A point contact blocking `cone`; its normal is the reversed axis of the cone (the
    /// direction halfway between its boundaries, turned to point into the grain).
    pub fn in_cone(at: Vec2, cone: Cone, gap: f64) -> Contact {
        Contact {
            normal: None,
            gap,
            points: ContactPoints::Point { at, cone },
            slides: false,
        }
    }

    /// A face-to-face contact along the segment from `a` to `b`, with unit `normal`.
    pub fn face(a: Vec2, b: Vec2, normal: Vec2, gap: f64) -> Contact {
        Contact {
            normal: Some(normal),
            gap,
            points: ContactPoints::Face { a, b },
            slides: false,
        }
    }

    /// Unit normal from the other body into the grain. For a contact made by
    /// [`Contact::in_cone`] it is computed at each call (an `atan2` and a `sincos`).
    pub fn normal(&self) -> Vec2 {
        match (self.normal, self.points) {
            (Some(n), _) => n,
            (None, ContactPoints::Point { cone, .. }) => -cone.axis(),
            (None, ContactPoints::Face { .. }) => unreachable!("a face contact has its normal"),
        }
    }

    /// The contact point(s).
    pub fn points(&self) -> ContactPoints {
        self.points
    }

    /// The contact points (one or two).
    pub fn support_points(&self) -> impl Iterator<Item = Vec2> {
        let (a, b) = match self.points {
            ContactPoints::Point { at, .. } => (at, None),
            ContactPoints::Face { a, b } => (a, Some(b)),
        };
        std::iter::once(a).chain(b)
    }

    /// True when the velocity field `vel(point)` of the grain moves it into the other body at
    /// once at some contact point.
    pub fn blocks_motion(&self, vel: impl Fn(Vec2) -> Vec2) -> bool {
        match self.points {
            ContactPoints::Point { at, cone } => cone.blocks(vel(at)),
            ContactPoints::Face { a, b } => {
                let cone = Cone::half_plane(self.normal());
                cone.blocks(vel(a)) || cone.blocks(vel(b))
            }
        }
    }

    /// True when a straight downward move is blocked: the contact constrains the grain. The
    /// cone decides, unless the bed's contact rule found that the fall slides past the other
    /// body ([`Contact::slide_past`]).
    pub fn constrains(&self) -> bool {
        !self.slides && self.blocks_motion(|_| Vec2::new(0.0, -1.0))
    }

    /// Marks the contact as one a straight fall slides past: it no longer constrains the
    /// grain (`crate::support::ContactRule::Travel`).
    pub fn slide_past(&mut self) {
        self.slides = true;
    }

    /// `normal().y >= -CONE_ANGLE_TOL`, decided for a cone's normal without the exact axis's
    /// trigonometry when an estimate is clear of the threshold by its error bound and
    /// `BISECTOR_SLACK`: the bisector `lo + hi` normalised for a cone well short of a
    /// half-plane (`|lo + hi| >= 1e-3`, `lo` to `hi` counter-clockwise), else `lo` turned by
    /// a right angle, which is off the axis by `asin(|lo + hi| / 2) <= 0.8 |lo + hi|`.
    pub fn normal_not_from_above(&self) -> bool {
        if let (None, ContactPoints::Point { cone, .. }) = (self.normal, self.points) {
            let b = cone.lo + cone.hi;
            let len = b.norm();
            // The normal's y, and how far it can be from the exact one.
            let (ny, off) = if len >= 1e-3 && cross(cone.lo, cone.hi) > 0.0 {
                (-b.y / len, 0.0)
            } else {
                (-cone.lo.x, 0.8 * len)
            };
            if ny - off >= -CONE_ANGLE_TOL + BISECTOR_SLACK {
                return true;
            }
            if ny + off < -CONE_ANGLE_TOL - BISECTOR_SLACK {
                return false;
            }
        }
        self.normal().y >= -CONE_ANGLE_TOL
    }
}
