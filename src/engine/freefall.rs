//! Free-fall certificates: the plain sweep's shortcut for grains that fall freely (random
//! picks and step noise, where the rigid falling group of `engine/event/` does not apply).
//!
//! When a visit of a free grain (no contact but with the walls) ends in a full fall, the grain's
//! *clearance* is measured ([`Bed::fall_clearance`], at most [`HORIZON`]): how far it can fall
//! on from there while staying more than the tolerance and [`MARGIN`] from everything, by
//! the tangent line of its gap to each grain near the fall (the gap of two convex bodies is
//! convex in their relative translation, so it stays above that line). Its later visits fall
//! by their limit at once, without a contact test or a time of impact, while the clearance
//! left exceeds the limit by [`MARGIN`]; each such fall uses up its length. Such a fall is
//! what [`Bed::step`] gives (the argument in `docs/engine.md`, "Free-fall certificates"):
//!
//! - Against bodies that stay put, no gap comes within the tolerance over the certified
//!   fall: no contact forms and no time of impact falls within the next limit, so the step
//!   is `Fell(limit)`.
//! - A body that falls moves relative to the grain only vertically. Below the grain (the
//!   tangent line's slope positive), its fall only raises the line; above it (slope not
//!   positive: the grain's fall does not close the gap), it comes down onto the grain by
//!   its own certified falls, which keep it clear of a grain that is now lower than when they
//!   were measured, or by a full step, below.
//! - After every move made by a full step (a fall, a roll), each certified grain whose
//!   certified region (its circumcircle swept down by its clearance left) comes within the
//!   tolerance and [`MARGIN`] of the mover's circumcircle keeps the least of its clearance
//!   and its tangent-line clearance to the mover where the mover now is
//!   ([`Bed::pair_fall_clearance`]).
//!
//! Fixed grains, the floor and the walls never move during a deposition, and a vertical fall
//! does not change a gap to a wall. Debug builds check every certified fall against a full
//! step.

use crate::bed::Bed;
use crate::grain::Grain;

/// Farthest clearance measured (diameters): long enough that a certificate serves tens of
/// visits at delta = 0.01, short enough that the grains near the measured fall are few (its
/// swept box is a quarter diameter taller than a visit's).
pub const HORIZON: f64 = 0.25;

/// How much more than a visit's limit the clearance left must be (diameters): far above the
/// rounding of times of impact and of repeated translations (1e-13 at 100 diameters).
pub const MARGIN: f64 = 1e-9;

/// The certificates of one deposition.
pub struct FreeFalls {
    /// Whether certificates are made (off: every visit is a full step).
    pub enabled: bool,
    /// Per grain, the clearance left (diameters; 0: no certificate).
    left: Vec<f64>,
    /// Scratch: grains near a mover.
    near: Vec<usize>,
}

impl FreeFalls {
    /// No certificates yet for a bed of `n` grains, certificates made.
    pub fn new(n: usize) -> Self {
        FreeFalls {
            enabled: true,
            left: vec![0.0; n],
            near: Vec::new(),
        }
    }

    /// A visit of grain `i` limited to `limit` (diameters) by its certificate, if it has one
    /// that covers it: the grain falls by `limit`. Returns whether it did.
    pub fn try_fall<G: Grain>(&mut self, bed: &mut Bed<G>, i: usize, limit: f64) -> bool {
        if self.left[i] - limit <= MARGIN {
            // A certificate used up: the grain fell freely all along it, so it is likely to
            // be free still; measure its clearance anew where it is now.
            if self.left[i] <= 0.0 {
                return false;
            }
            let c = bed.fall_clearance(i, HORIZON, MARGIN);
            if c - limit <= MARGIN {
                self.left[i] = 0.0;
                return false;
            }
            self.left[i] = c;
        }
        #[cfg(debug_assertions)]
        audit(bed, i, limit, self.left[i]);
        self.left[i] -= limit;
        bed.fall_by(i, limit);
        true
    }

    /// After a full step of grain `i` limited to `limit` that moved it (`fell`: it fell by
    /// `limit` exactly, and `free`: it had no contact before): brings the certificates near
    /// its new place up to date, and certifies it when it fell freely.
    pub fn after_move<G: Grain>(
        &mut self,
        bed: &mut Bed<G>,
        i: usize,
        limit: f64,
        fell: bool,
        free: bool,
    ) {
        if !self.enabled {
            return;
        }
        self.left[i] = 0.0;
        self.update_near(bed, i);
        if fell && free {
            let c = bed.fall_clearance(i, HORIZON, MARGIN);
            if c - limit > MARGIN {
                self.left[i] = c;
            }
        }
    }

    /// Brings the certificates near grain `i`, which a full step just moved, up to date: a
    /// certified grain whose region (its circumcircle swept down by its clearance left) may
    /// come within the tolerance and [`MARGIN`] of grain `i`'s circumcircle, keeps as clearance the
    /// least of what it had and its tangent-line clearance to grain `i` now
    /// ([`Bed::pair_fall_clearance`]).
    fn update_near<G: Grain>(&mut self, bed: &Bed<G>, i: usize) {
        let e = bed.tol() + MARGIN;
        let g = bed.grain(i);
        let (c, rg) = (g.pose().centre(), g.radius());
        // A certified grain whose region meets the circle has its centre within its radius
        // (at most half a cell) of it, or above it by its clearance (at most HORIZON).
        let r = rg + 0.5 * bed.cell() + e;
        self.near.clear();
        bed.for_each_in(c.x - r, c.y - r, c.x + r, c.y + r + HORIZON, |j| {
            self.near.push(j)
        });
        for &j in &self.near {
            let left = self.left[j];
            if left <= 0.0 {
                continue;
            }
            // The circumcircle of grain j swept down by its clearance left, against grain
            // i's circumcircle.
            let o = bed.grain(j);
            let q = o.pose().centre();
            let dy = if c.y > q.y {
                c.y - q.y
            } else {
                (q.y - left - c.y).max(0.0)
            };
            let reach = rg + o.radius() + e;
            if (c.x - q.x).powi(2) + dy * dy <= reach * reach {
                self.left[j] = left.min(bed.pair_fall_clearance(j, i, MARGIN));
            }
        }
    }
}

/// Debug builds: the certified fall of grain `i` by `limit` is what a full step gives.
#[cfg(debug_assertions)]
fn audit<G: Grain>(bed: &mut Bed<G>, i: usize, limit: f64, left: f64) {
    let pose = bed.grain(i).pose();
    let cts: Vec<_> = bed
        .contacts(i)
        .into_iter()
        .map(|(o, c)| (o, c.gap, c.normal()))
        .collect();
    let (step, free) = bed
        .step_free(i, Some(limit))
        .expect("a step of a free grain");
    let after = bed.grain(i).pose();
    bed.set_pose(i, pose);
    bed.set_supports(i, Vec::new());
    assert!(
        step == crate::bed::Step::Fell(limit) && free,
        "grain {i} certified for {left} but its step is {step:?} (free: {free}) at {pose:?}, contacts {cts:?}"
    );
    assert_eq!(after, pose.translated(crate::geom::v2(0.0, -limit)));
}
