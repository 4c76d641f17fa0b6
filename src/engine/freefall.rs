//! Free-fall certificates: the plain sweep's shortcut for grains that fall freely (random
//! picks and step noise, where the rigid falling group of `engine/event/` does not apply).
//!
//! When a visit of a free grain (no contact but with the walls) ends in a full fall, the grain's
//! *clearance* is measured ([`Bed::fall_clearance`], at most [`HORIZON`]): how far it can fall
//! on from there while staying more than the tolerance and [`GAP_SLACK`] from everything, by
//! the tangent line of its gap to each grain near the fall (the gap of two convex bodies is
//! convex in their relative translation, so it stays above that line). Its later visits fall
//! by their limit at once, without a contact test or a time of impact, while the clearance
//! left exceeds the limit by [`GAP_SLACK`]; each such fall uses up its length. Such a fall is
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
//!   tolerance and [`GAP_SLACK`] of the mover's circumcircle keeps the least of its clearance
//!   and its tangent-line clearance to the mover where the mover now is
//!   ([`Bed::pair_fall_clearance`]), or, without a pair yet, makes the mover its pair.
//!
//! A clearance too short because of one grain is measured again leaving that grain out,
//! which becomes the certificate's *pair* (`Pair`): each visit bounds it on its own, by
//! their tangent line or exactly as the step would ([`Bed::fall_clear`]). A certified fall
//! that stays clear of every body (no grain slid past, the pair within its tangent line)
//! makes and breaks no contact, so it cannot change a resting grain's step: it leaves no
//! mark on the cells ([`Bed::fall_by`] with `mark` off), and the grains at rest near it are not
//! looked at again.
//!
//! Fixed grains, the floor and the walls never move during a deposition, and a vertical fall
//! does not change a gap to a wall. Debug builds check every certified fall against a full
//! step, and that a clear one touches no grain.

use crate::bed::{Bed, Owner};
use crate::geom::Pose;
use crate::grain::Grain;
use smallvec::SmallVec;

/// Farthest clearance measured (diameters): long enough that a certificate serves tens of
/// visits at delta = 0.01, short enough that the grains near the measured fall are few (its
/// swept box is a quarter diameter taller than a visit's).
pub const HORIZON: f64 = 0.25;

use crate::tolerances::GAP_SLACK;
pub use crate::tolerances::SIDE_WIDTH;

/// The certificates of one deposition.
pub struct FreeFalls {
    /// Whether certificates are made (off: every visit is a full step).
    pub enabled: bool,
    /// Per grain, the clearance left (diameters; 0: no certificate).
    left: Vec<f64>,
    /// Per certified grain, the grains it slides past ([`sliding`]).
    slides: Vec<SmallVec<[Slide; 2]>>,
    /// Per certified grain, the one grain its clearance leaves out ([`Pair`]; see
    /// [`FreeFalls::try_fall`]).
    pair: Vec<Option<Pair>>,
    /// Scratch: grains near a mover.
    near: Vec<usize>,
}

impl FreeFalls {
    /// No certificates yet for a bed of `n` grains, certificates made.
    pub fn new(n: usize) -> Self {
        FreeFalls {
            enabled: true,
            left: vec![0.0; n],
            slides: vec![SmallVec::new(); n],
            pair: vec![None; n],
            near: Vec::new(),
        }
    }

    /// A visit of grain `i` limited to `limit` (diameters) by its certificate, if it has one
    /// that covers it: the grain falls by `limit`. Returns whether it did.
    ///
    /// A certificate that leaves out a grain `j` (its *pair*, a grain the fall comes near:
    /// one resting on it, one it rides down onto) covers the visit only when, checked
    /// exactly, no contact with `j` constrains the fall and a fall by `limit` does not meet
    /// `j` ([`Bed::fall_clear`]): the step then finds nothing else either, so it falls by
    /// `limit`. After a fall that came that near, `j`'s own certificate is bounded by the
    /// grain where it is now (as after a full step).
    pub fn try_fall<G: Grain>(&mut self, bed: &mut Bed<G>, i: usize, limit: f64) -> bool {
        if self.left[i] - limit <= GAP_SLACK {
            // A certificate used up: a grain that fell freely all along it is likely to be
            // free still; its clearance is measured anew where it is now.
            if self.left[i] <= 0.0 || !self.slides[i].is_empty() {
                self.drop(i);
                return false;
            }
            if !self.certify(bed, i, limit, &[]) {
                return false;
            }
        }
        if !self.slides[i].is_empty() {
            let yi = bed.grain(i).pose().y;
            let margin = slide_margin(bed.tol());
            if self.slides[i]
                .iter()
                .any(|sl| !sl.holds(yi, bed.grain(sl.j as usize).pose(), limit, margin))
            {
                self.drop(i);
                return false;
            }
        }
        // Whether the fall stays farther than the tolerance and GAP_SLACK from every body, and
        // the pair it comes nearer to, if any.
        let mut clear = self.slides[i].is_empty();
        let mut near_pair = None;
        if let Some(p) = &mut self.pair[i] {
            match p.check(bed, i, limit) {
                PairCheck::Blocks => {
                    self.drop(i);
                    return false;
                }
                PairCheck::Near => {
                    clear = false;
                    near_pair = Some(p.j as usize);
                }
                PairCheck::Clear => {}
            }
        }
        #[cfg(debug_assertions)]
        audit(bed, i, limit, self.left[i], clear);
        self.left[i] -= limit;
        // A fall that stays clear of everything changes no grain's contacts: the grains at
        // rest need not look at it.
        bed.fall_by(i, limit, !clear);
        if let Some(p) = &mut self.pair[i] {
            p.clear -= limit;
        }
        // A fall the tangent line kept clear of the pair is one of the certified falls the
        // pair's own certificate allows for (rule 2 of `docs/engine.md`); one that came nearer
        // bounds it, as a full step would.
        if let Some(j) = near_pair {
            self.bound_by(bed, j, i);
        }
        true
    }

    /// Certifies grain `i` for falls limited to `limit` where it is now, leaving out the
    /// grains `except` (bounded otherwise): by its clearance, or by its clearance leaving out
    /// the grain that limits it most, made its pair. Returns whether it is certified.
    fn certify<G: Grain>(
        &mut self,
        bed: &mut Bed<G>,
        i: usize,
        limit: f64,
        except: &[u32],
    ) -> bool {
        let c = bed.fall_clearance(i, HORIZON, GAP_SLACK, except);
        let (left, pair) = match c.worst {
            _ if c.all - limit > GAP_SLACK => (c.all, None),
            Some((j, without)) if without - limit > GAP_SLACK => {
                (without, Some(Pair::new(bed, i, j)))
            }
            _ => {
                self.drop(i);
                return false;
            }
        };
        self.left[i] = left;
        self.pair[i] = pair;
        true
    }

    /// Bounds grain `j`'s certificate (if any) by grain `i` where it is now, after `i`
    /// moved otherwise than by a fall its own certificate covers against `j`: `j` keeps the
    /// least of its clearance left and its tangent-line clearance to `i`
    /// ([`Bed::pair_fall_clearance`]), or, when that would shorten it and `j` has no pair
    /// yet, makes `i` its pair. Grains slid past or paired are checked at each visit instead.
    fn bound_by<G: Grain>(&mut self, bed: &Bed<G>, j: usize, i: usize) {
        let left = self.left[j];
        if left <= 0.0
            || self.pair[j].is_some_and(|p| p.j as usize == i)
            || self.slides[j].iter().any(|sl| sl.j as usize == i)
        {
            return;
        }
        let c = bed.pair_fall_clearance(j, i, GAP_SLACK);
        if c < left {
            if self.pair[j].is_none() {
                self.pair[j] = Some(Pair::new(bed, j, i));
            } else {
                self.left[j] = c;
            }
        }
    }

    /// Grain `i` loses its certificate.
    fn drop(&mut self, i: usize) {
        self.left[i] = 0.0;
        self.slides[i].clear();
        self.pair[i] = None;
    }

    /// After a full step of grain `i` limited to `limit` that moved it (`fell`: it fell by
    /// `limit` exactly): brings the certificates near its new place up to date, and
    /// certifies it when it fell by its limit and, where it is now, nothing but the walls
    /// and the grains it slides past (`sliding`) comes near.
    pub fn after_move<G: Grain>(&mut self, bed: &mut Bed<G>, i: usize, limit: f64, fell: bool) {
        if !self.enabled {
            return;
        }
        self.drop(i);
        self.update_near(bed, i);
        if !fell {
            return;
        }
        let slides = sliding(bed, i);
        let except: SmallVec<[u32; 2]> = slides.iter().map(|sl| sl.j).collect();
        if self.certify(bed, i, limit, &except) {
            self.slides[i] = slides;
        }
    }

    /// Brings the certificates near grain `i`, which a full step just moved, up to date: a
    /// certified grain whose region (its circumcircle swept down by its clearance left) may
    /// come within the tolerance and [`GAP_SLACK`] of grain `i`'s circumcircle, keeps as clearance the
    /// least of what it had and its tangent-line clearance to grain `i` now
    /// ([`Bed::pair_fall_clearance`]).
    fn update_near<G: Grain>(&mut self, bed: &Bed<G>, i: usize) {
        let e = bed.tol() + GAP_SLACK;
        let g = bed.grain(i);
        let (c, rg) = (g.pose().centre(), g.radius());
        // A certified grain whose region meets the circle has its centre within its radius
        // (at most half a cell) of it, or above it by its clearance (at most HORIZON).
        let r = rg + 0.5 * bed.cell() + e;
        let mut near = std::mem::take(&mut self.near);
        near.clear();
        bed.for_each_in(c.x - r, c.y - r, c.x + r, c.y + r + HORIZON, |j| {
            near.push(j)
        });
        for &j in &near {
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
            if (c.x - q.x).powi(2) + dy * dy > reach * reach {
                continue;
            }
            // A grain slid past is bounded by the checks at each visit ([`Slide::holds`]: a
            // fall keeps it beside the grain across the same vertical line; a roll changes
            // its pose, which ends the certificate), not by a tangent line; so is a pair.
            self.bound_by(bed, j, i);
        }
        self.near = near;
    }
}

/// The grain `j` that a certified grain `i`'s clearance leaves out, and what bounds a
/// fall of `i` against it alone: `clear`, how far `i` can fall clear of `j` by their
/// tangent line ([`Bed::pair_fall_clearance`]) measured with `j` at `pose` and used up by
/// `i`'s falls since. While it exceeds a visit's limit by [`GAP_SLACK`], nothing about `j` can
/// stop the fall; otherwise the visit checks `j` exactly ([`Bed::fall_clear`]).
#[derive(Clone, Copy, Debug)]
struct Pair {
    j: u32,
    pose: Pose,
    clear: f64,
}

impl Pair {
    /// Grain `j` as grain `i`'s pair, measured where both are now.
    fn new<G: Grain>(bed: &Bed<G>, i: usize, j: usize) -> Self {
        Pair {
            j: j as u32,
            pose: bed.grain(j).pose(),
            clear: bed.pair_fall_clearance(i, j, GAP_SLACK),
        }
    }

    /// What the pair makes of a step of grain `i` by `limit`. The tangent line stays a
    /// bound while `i` only falls and `j` stays put, or falls from below it (a finite
    /// clearance: the fall closes the gap, `j` is below, and its fall only raises the line);
    /// otherwise it is measured anew.
    fn check<G: Grain>(&mut self, bed: &Bed<G>, i: usize, limit: f64) -> PairCheck {
        let j = self.j as usize;
        let pj = bed.grain(j).pose();
        let kept = pj == self.pose
            || (pj.x == self.pose.x
                && pj.angle == self.pose.angle
                && pj.y < self.pose.y
                && self.clear.is_finite());
        if !kept || self.clear - limit <= GAP_SLACK {
            *self = Pair::new(bed, i, j);
        }
        if self.clear - limit > GAP_SLACK {
            PairCheck::Clear
        } else if bed.fall_clear(i, j, limit) {
            PairCheck::Near
        } else {
            PairCheck::Blocks
        }
    }
}

/// What a certified grain's pair makes of a visit ([`Pair::check`]).
enum PairCheck {
    /// The fall stays farther than the tolerance and [`GAP_SLACK`] from it.
    Clear,
    /// The fall comes nearer, but nothing about it stops the fall.
    Near,
    /// It may stop the fall: the visit is a full step.
    Blocks,
}

/// A grain that a certified grain `i` slides past: grain `j`, beside it across a vertical
/// line, their facing sides straight up ([`Grain::side_profile`]: a vertex, or a vertical
/// edge, from `lo` to `hi`). With `r = y_i - y_j` (the centres' heights), i's side spans
/// `[lo_i, hi_i] = r + [a_lo, a_hi]` and j's `[b_lo, b_hi]` about `y_j`; the offsets are
/// fixed while both only translate vertically.
///
/// A vertical move of either keeps the line between them: their closest points face each
/// other across it, a contact between them (if any) has a horizontal normal and constrains no
/// fall, and a vertex of one comes within the tolerance of an edge line of the other that it
/// moves towards only where two corners of the sides pass each other (a meeting at a
/// distance of rounding: a polygon's time of impact counts it). So a step of `i` falls by its
/// limit as far as `j` is concerned when, at the step:
/// - j's side reaches above i's lowest point by more than `4 tol + GAP_SLACK` (below it, `i`
///   would rest on j's corner): `b_hi - a_lo - r > margin`;
/// - the fall does not bring i's lower corner to j's (`lo_i - lo_j = r + a_lo - b_lo` not in
///   `(0, limit + GAP_SLACK]`), nor i's upper corner to j's (`r + a_hi - b_hi` likewise). The
///   other passings do not close a gap: i's upper corner passing below j's lower one, or a
///   corner passing the other side's vertical edge.
#[derive(Clone, Copy, Debug)]
struct Slide {
    j: u32,
    /// Grain j's centre x and orientation at the certificate: a move other than a fall
    /// changes one of them, and ends it.
    x: f64,
    angle: f64,
    /// `a_lo - b_lo`.
    lows: f64,
    /// `a_hi - b_hi`.
    highs: f64,
    /// `b_hi - a_lo`.
    reach: f64,
}

impl Slide {
    /// Whether a step of the grain (its centre at height `yi`) by `limit` falls as far as
    /// grain j, now at `pj`, is concerned.
    fn holds(&self, yi: f64, pj: Pose, limit: f64, margin: f64) -> bool {
        let r = yi - pj.y;
        let passes = |e: f64| e > 0.0 && e <= limit + GAP_SLACK;
        pj.x.to_bits() == self.x.to_bits()
            && pj.angle.to_bits() == self.angle.to_bits()
            && self.reach - r > margin
            && !passes(r + self.lows)
            && !passes(r + self.highs)
    }
}

/// How far (diameters) a side slid past must reach above the grain's lowest point on it.
fn slide_margin(tol: f64) -> f64 {
    4.0 * tol + GAP_SLACK
}

/// The grains that grain `i`, which a full step just moved straight down, slides past
/// ([`Slide`]), among the contacts of that step (taken before its move). A pair slides when
/// their extents in x are apart (beyond [`SIDE_WIDTH`] of rounding), which a vertical line
/// then separates, and their facing sides are straight. Every other body is left to the
/// clearance measured after the move: one still that near gives none (a grain the fall
/// left behind above it, no longer touching, gives its tangent line).
fn sliding<G: Grain>(bed: &Bed<G>, i: usize) -> SmallVec<[Slide; 2]> {
    let margin = slide_margin(bed.tol());
    let gi = bed.grain(i);
    let yi = gi.pose().y;
    let mut out = SmallVec::new();
    for (owner, _) in bed.last_step_contacts() {
        let Owner::Grain(j) = *owner else {
            continue;
        };
        let gj = bed.grain(j);
        let yj = gj.pose().y;
        // The side of i that faces j, and j's facing side.
        let right = gj.pose().x > gi.pose().x;
        let (Some((xi, ilo, ihi)), Some((xj, jlo, jhi))) = (
            gi.side_profile(right, SIDE_WIDTH),
            gj.side_profile(!right, SIDE_WIDTH),
        ) else {
            continue;
        };
        let apart = if right { xj - xi } else { xi - xj };
        if apart < -SIDE_WIDTH || jhi - ilo <= margin {
            continue;
        }
        out.push(Slide {
            j: j as u32,
            x: gj.pose().x,
            angle: gj.pose().angle,
            lows: (ilo - yi) - (jlo - yj),
            highs: (ihi - yi) - (jhi - yj),
            reach: (jhi - yj) - (ilo - yi),
        });
    }
    out
}

/// Debug builds: the certified fall of grain `i` by `limit` is what a full step gives, and a
/// fall certified `clear` touches no grain before or after it. The check's move and its
/// undoing leave no mark on the cells, so that debug runs skip the grains at rest as
/// release runs do.
#[cfg(debug_assertions)]
fn audit<G: Grain>(bed: &mut Bed<G>, i: usize, limit: f64, left: f64, clear: bool) {
    bed.unstamped(|bed| {
        let pose = bed.grain(i).pose();
        let cts: Vec<_> = bed
            .contacts(i)
            .into_iter()
            .map(|(o, c)| (o, c.gap, c.normal()))
            .collect();
        let step = bed
            .step(i, Some(limit))
            .expect("a step of a certified grain");
        let after = bed.grain(i).pose();
        let touching_after = bed
            .contacts(i)
            .iter()
            .any(|(o, _)| matches!(o, Owner::Grain(_)));
        bed.set_pose(i, pose);
        bed.set_supports(i, Vec::new());
        assert!(
            step == crate::bed::Step::Fell(limit),
            "grain {i} certified for {left} but its step is {step:?} at {pose:?}, contacts {cts:?}"
        );
        assert_eq!(after, pose.translated(crate::geom::v2(0.0, -limit)));
        assert!(
            !clear || !(touching_after || cts.iter().any(|(o, _, _)| matches!(o, Owner::Grain(_)))),
            "grain {i} certified clear of every grain, but it touches one at {pose:?} or after"
        );
    });
}
