//! Stage a: the irregular base (model.md, "The die and its base").

use super::params::DepositParams;
use crate::bed::{Bed, STOP_SHORT};
use crate::geom::{Pose, v2};
use crate::grain::{Boundary, Grain};
use crate::rng::{Rng, Stream, stream};
use rand::RngExt;
use std::f64::consts::TAU;

/// Draws a circumradius: half a diameter uniform on [1 - x, 1 + x].
pub(crate) fn draw_radius(rng: &mut Rng, dispersion: f64) -> f64 {
    0.5 * (1.0 + dispersion * (2.0 * rng.random::<f64>() - 1.0))
}

/// Lays the base left to right: each grain with random size and orientation is lowered onto
/// the floor, raised by U[0, base_roughness] and pushed left until it touches its left
/// neighbour (the first, the left wall). Grains are added while the row is narrower than
/// `width`; the die's width W becomes the right edge of the row. Returns the base's size.
pub fn build_base<G: Grain>(bed: &mut Bed<G>, p: &DepositParams) -> usize {
    let mut rng = stream(p.seed, Stream::Base, 0);
    let tol = bed.tol();
    let mut right = 0.0f64;
    let left = v2(-1.0, 0.0);
    while right < p.width {
        let r = draw_radius(&mut rng, p.dispersion);
        let angle = rng.random::<f64>() * TAU;
        let raise = rng.random::<f64>() * p.base_roughness;
        let mut g = G::make(&bed.kind, r, Pose::new(right + r + 1.0, r, angle));
        let lowest = g.y_extent().0;
        let pose = g.pose();
        g.set_pose(Pose::new(pose.x, pose.y - lowest + raise, pose.angle));
        let mut t = g
            .cast_boundary(Boundary::LeftWall, left, f64::INFINITY, tol)
            .unwrap_or(0.0);
        for other in bed.grains() {
            if let Some(s) = g.cast(other, left, t, tol) {
                t = t.min(s);
            }
        }
        let t = (t - STOP_SHORT * tol).max(0.0);
        let pose = g.pose();
        g.set_pose(pose.translated(v2(-t, 0.0)));
        right = right.max(g.x_extent().1);
        bed.push(g, true);
    }
    bed.set_width(right);
    bed.len()
}
