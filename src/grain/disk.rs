//! Disks: the round grain of the paper's comparison runs.
//!
//! Kernels follow `shared/docs/geometry-notes.md`: a fall against a disk is a ray against the
//! circle of radius r_i + r_j; a roll is the centre turning about the supporter's centre, and
//! its first contact with disk k is a circle-circle crossing.

use super::{Boundary, Contact, Grain};
use crate::geom::{Pose, Sense, Vec2, disk_area_below, entering_root, v2, wrap_angle};
use crate::support::graze_depth;
use std::f64::consts::{PI, TAU};

/// A disk of radius `r` (diameters) at a pose; its orientation is kept only for drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct Disk {
    r: f64,
    pose: Pose,
}

/// Angle (radians) within which a rotational root is taken for the contact present now.
const ROOT_ANGLE_EPS: f64 = 1e-9;

impl Disk {
    #[inline]
    fn c(&self) -> Vec2 {
        self.pose.centre()
    }

    /// The centre turning about `pivot` in `sense` by `t` against disk `other`:
    /// f(t) = |m + R(s t) u|^2 - R^2 with u = c - p, m = p - c_k, R = r + r_k, that is
    /// `alpha cos t + beta sin t + gamma` with alpha = 2 m . u,
    /// beta = 2 s (m_y u_x - m_x u_y), gamma = |m|^2 + |u|^2 - R^2. Returns them and R.
    #[inline]
    fn turn_coefficients(&self, pivot: Vec2, sense: Sense, other: &Self) -> (f64, f64, f64, f64) {
        let u = self.c() - pivot;
        let m = pivot - other.c();
        let rr = self.r + other.r;
        let s = sense.sign();
        let alpha = 2.0 * m.dot(&u);
        let beta = 2.0 * s * (m.y * u.x - m.x * u.y);
        let gamma = m.norm_squared() + u.norm_squared() - rr * rr;
        (alpha, beta, gamma, rr)
    }
}

impl Grain for Disk {
    type Kind = ();

    fn make(_: &(), radius: f64, pose: Pose) -> Self {
        let mut d = Disk { r: radius, pose };
        d.set_pose(pose);
        d
    }

    fn pose(&self) -> Pose {
        self.pose
    }

    fn set_pose(&mut self, pose: Pose) {
        self.pose = Pose::new(pose.x, pose.y, wrap_angle(pose.angle, TAU));
    }

    fn radius(&self) -> f64 {
        self.r
    }

    fn area(&self) -> f64 {
        PI * self.r * self.r
    }

    fn vertices(&self) -> std::borrow::Cow<'_, [Vec2]> {
        std::borrow::Cow::Borrowed(&[])
    }

    fn y_extent(&self) -> (f64, f64) {
        (self.pose.y - self.r, self.pose.y + self.r)
    }

    fn x_extent(&self) -> (f64, f64) {
        (self.pose.x - self.r, self.pose.x + self.r)
    }

    fn area_in_band(&self, y0: f64, y1: f64) -> f64 {
        if y1 <= y0 {
            return 0.0;
        }
        disk_area_below(self.r, y1 - self.pose.y) - disk_area_below(self.r, y0 - self.pose.y)
    }

    fn area_in_rect(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
        crate::geom::disk_area_in_rect(self.pose.centre(), self.r, x0, y0, x1, y1)
    }

    fn top_in_slab(&self, x0: f64, x1: f64) -> Option<f64> {
        let dx = self.pose.x.clamp(x0, x1) - self.pose.x;
        if dx.abs() >= self.r {
            return None;
        }
        Some(self.pose.y + (self.r * self.r - dx * dx).sqrt())
    }

    fn gap(&self, other: &Self) -> f64 {
        (self.c() - other.c()).norm() - self.r - other.r
    }

    fn contact_bounded(&self, other: &Self, tol: f64) -> (Option<Contact>, f64) {
        let (gap, n) = self.gap_dir(other);
        let c = (gap <= tol).then(|| Contact::point(other.c() + n * other.r, n, gap));
        (c, gap)
    }

    fn gap_dir(&self, other: &Self) -> (f64, Vec2) {
        let d = self.c() - other.c();
        let dist = d.norm();
        let u = if dist > 0.0 { d / dist } else { v2(0.0, 1.0) };
        (dist - self.r - other.r, u)
    }

    fn contact(&self, other: &Self, tol: f64) -> Option<Contact> {
        let (gap, n) = self.gap_dir(other);
        (gap <= tol).then(|| Contact::point(other.c() + n * other.r, n, gap))
    }

    fn contact_boundary(&self, b: Boundary, tol: f64) -> Option<Contact> {
        let gap = b.distance(self.c()) - self.r;
        if gap > tol {
            return None;
        }
        let (n, _) = b.plane();
        Some(Contact::point(self.c() - n * self.r, n, gap))
    }

    fn boundary_overlap(&self, b: Boundary) -> f64 {
        self.r - b.distance(self.c())
    }

    fn cast(&self, other: &Self, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
        // |c + t dir - c_k| = R: t^2 + 2 b t + (|D|^2 - R^2) = 0 with D = c - c_k, b = dir . D.
        let d = self.c() - other.c();
        let rr = self.r + other.r;
        if d.norm() - rr <= tol {
            return None;
        }
        let b = dir.dot(&d);
        if b >= 0.0 {
            return None;
        }
        let disc = b * b - (d.norm_squared() - rr * rr);
        if disc < 0.0 {
            return None;
        }
        let t = (-b - disc.sqrt()).max(0.0);
        (t <= max).then_some(t)
    }

    fn cast_passing(&self, other: &Self, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
        // The centre's ray c + t dir against the circle of radius R = r + r_k about c_k: it
        // passes at h = sqrt(|D|^2 - b^2) from c_k (D = c - c_k, b = dir . D), and overlaps
        // only when h < R: R^2 - h^2 = b^2 - (|D|^2 - R^2) = disc > 0, by more than a
        // grazing (h < R - graze_depth, so that a slot of the disk's width to within the
        // gaps moves leave is passed).
        let d = self.c() - other.c();
        let rr = self.r + other.r;
        let b = dir.dot(&d);
        if b >= 0.0 {
            return None;
        }
        let c0 = d.norm_squared() - rr * rr;
        let disc = b * b - c0;
        if disc <= 2.0 * rr * graze_depth(tol) {
            return None;
        }
        // The entering root -b - sqrt(disc), written without cancellation for the touching
        // pairs (c0 near 0); 0 when they overlap now (by rounding, or by a grazing pass the
        // disk is in the middle of) and the fall would pass deeper than a graze.
        let t = if c0 <= 0.0 {
            0.0
        } else {
            c0 / (-b + disc.sqrt())
        };
        (t <= max).then_some(t)
    }

    fn rotate_toi_passing(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: &Self,
        max: f64,
        tol: f64,
    ) -> Option<f64> {
        // f(t) as in `rotate_toi`: the squared distance of the turning centre from c_k less
        // R^2. It dips below 0 only when its least value gamma - rho does, by more than a
        // grazing ([`graze_depth`]: the centre's circle crossing the other's, not passing it).
        let (alpha, beta, gamma, rr) = self.turn_coefficients(pivot, sense, other);
        if gamma - alpha.hypot(beta) >= -2.0 * rr * graze_depth(tol) {
            return None;
        }
        // Overlapping by rounding now and turning in: blocked at once.
        if alpha + gamma <= 0.0 && beta < 0.0 {
            return Some(0.0);
        }
        let t = entering_root(alpha, beta, gamma)?;
        // A root just short of a full turn is one just before now, rounded below zero.
        let t = if t > TAU - ROOT_ANGLE_EPS && beta < 0.0 {
            0.0
        } else {
            t
        };
        (t <= max).then_some(t)
    }

    fn cast_boundary(&self, b: Boundary, dir: Vec2, max: f64, tol: f64) -> Option<f64> {
        let (n, _) = b.plane();
        let d0 = b.distance(self.c()) - self.r;
        let rate = n.dot(&dir);
        if d0 <= tol || rate >= 0.0 {
            return None;
        }
        let t = d0 / -rate;
        (t <= max).then_some(t)
    }

    fn roll_reach(&self) -> f64 {
        // The pivot is a supporter's centre (at least r away) or a point of the rim.
        2.0
    }

    fn pivot(&self, at: Vec2, other: Option<&Self>) -> Vec2 {
        other.map_or(at, |o| o.c())
    }

    fn rotate_toi(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: &Self,
        max: f64,
        tol: f64,
    ) -> Option<f64> {
        if self.gap(other) <= tol {
            return None;
        }
        let (alpha, beta, gamma, _) = self.turn_coefficients(pivot, sense, other);
        let t = entering_root(alpha, beta, gamma)?;
        (t <= max).then_some(t)
    }

    fn rotate_toi_boundary(
        &self,
        pivot: Vec2,
        sense: Sense,
        b: Boundary,
        max: f64,
        tol: f64,
    ) -> Option<f64> {
        // d(t) = n . (p + R(s t) u) - c0 - r.
        let (n, c0) = b.plane();
        let u = self.c() - pivot;
        let s = sense.sign();
        let alpha = n.dot(&u);
        let beta = s * (n.y * u.x - n.x * u.y);
        let gamma = n.dot(&pivot) - c0 - self.r;
        let d0 = alpha + gamma;
        if d0 <= tol && beta < 0.0 {
            return None;
        }
        let t = entering_root(alpha, beta, gamma)?;
        if d0 <= tol && !(ROOT_ANGLE_EPS..=TAU - ROOT_ANGLE_EPS).contains(&t) {
            return None;
        }
        (t <= max).then_some(t)
    }

    fn release_angle(&self, pivot: Vec2, sense: Sense, other: Option<&Self>, _tol: f64) -> f64 {
        if other.is_none() {
            return f64::INFINITY;
        }
        // The normal turns with the centre about the pivot; it releases when horizontal.
        let n = self.c() - pivot;
        let phi = n.y.atan2(n.x);
        if phi <= 0.0 {
            return 0.0;
        }
        match sense {
            Sense::Cw => phi,
            Sense::Ccw => PI - phi,
        }
    }
}
