//! The elementary moves every deposition is made of (model.md, "Contacts, support points,
//! rolling"): a grain that no contact constrains **falls** straight down to its first
//! contact; a constrained grain whose support points straddle its centre's x is **stable**
//! (the rule is `crate::support`); otherwise it **rolls** about its lowest constraining
//! contact, or about the next one if that roll is blocked at once, until a new contact forms
//! or the pivot contact releases it. Walls are frictionless: never a pivot.
//!
//! Every move stops [`STOP_SHORT`] contact tolerances short of its time of impact, so no
//! move overlaps a body it meets; under [`crate::support::ContactRule::Travel`] a disk may pass a body it
//! overlaps by at most [`crate::support::graze_depth`] (3/4 of the tolerance) and end a
//! move there, never deeper.

use super::flush::FlushEnd;
use super::rule;
use super::state::{Bed, Owner, Supports};
use crate::error::{Error, Result};
use crate::geom::{Sense, Vec2, perp, stop_short, v2};
use crate::grain::{Boundary, Contact, ContactPoints, Grain};
use crate::support::straddling;
use smallvec::{SmallVec, smallvec};
use std::f64::consts::{FRAC_PI_2, TAU};

pub use crate::tolerances::STOP_SHORT;
use crate::tolerances::{GAP_SLACK, PROBE_MOVE};

/// Cap on the moves one grain may make in one sequential settle.
pub const MAX_SETTLE_MOVES: usize = 200_000;

/// Cap on the pivot hand-overs one roll step goes on through ([`Bed::roll_on`]); a regular
/// 4096-gon rolling an arc of 0.1 passes about 130.
pub const MAX_HAND_OVERS: usize = 10_000;

/// What [`Bed::fall_clearance`] measured (diameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// How far the grain can fall clear of everything (but the grains left out).
    pub all: f64,
    /// The grain that limits `all` most, and how far the grain can fall leaving it out too.
    pub worst: Option<(usize, f64)>,
}

/// What one call of [`Bed::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// The grain is stable; its supports were recorded.
    Rest,
    /// It fell by this distance (diameters).
    Fell(f64),
    /// It rolled; its centre travelled this arc length (diameters).
    Rolled(f64),
    /// Constrained, not stable, and every roll blocked at once: it stays where it is and its
    /// constraining contacts are recorded as supports.
    Wedged,
}

impl Step {
    /// True for the outcomes in which the grain moved.
    pub fn moved(self) -> bool {
        matches!(self, Step::Fell(_) | Step::Rolled(_))
    }
}

/// What a roll about one pivot did.
enum Rolled {
    /// It rolled by this centre arc (diameters) and the step ends.
    By(f64),
    /// It rolled by this centre arc and met its pivot's body again: a hand-over of the pivot,
    /// after which the step goes on ([`Bed::roll_on`]). `reach`: no point of the grain
    /// travelled farther (diameters).
    HandedOver { arc: f64, reach: f64 },
    /// No roll could start: held by these supports (wedged).
    Blocked(Supports),
}

impl<G: Grain> Bed<G> {
    /// One elementary move of mobile grain `i`: a fall, a roll, or nothing if it is stable.
    ///
    /// `limit` caps the move (PMDM: a fall of at most `delta`, a roll of arc length `delta` of
    /// its centre); `None` moves to the next event (sequential deposition).
    pub fn step(&mut self, i: usize, limit: Option<f64>) -> Result<Step> {
        debug_assert!(!self.fixed[i]);
        let contacts = self.contacts(i);
        let out = self.step_with(i, &contacts, limit);
        self.cache.contacts_buf = contacts;
        out
    }

    /// How far grain `i` can fall straight down from where it is (diameters, at most
    /// `horizon`) while staying more than `tol + margin` from everything but the grains
    /// `except` (which the caller bounds otherwise): from the tangent line of its gap to
    /// each grain the fall can meet ([`Grain::gap_line`]: the gap after a fall `t` is at least
    /// `gap - u_y t`, the gap being convex in the translation), and from its gap to the floor
    /// (a fall does not change its gaps to the walls). 0 when something is that close now.
    ///
    /// Also the grain that limits it most and how far the grain can fall leaving that one
    /// out too (`worst`; none when no grain limits it below the floor's and the horizon's
    /// bound).
    pub fn fall_clearance(
        &mut self,
        i: usize,
        horizon: f64,
        margin: f64,
        except: &[u32],
    ) -> Clearance {
        let near_gap = self.tol + margin;
        let g = &self.grains[i];
        let (x0, x1) = g.x_extent();
        let (y0, y1) = g.y_extent();
        if y0 <= near_gap {
            return Clearance {
                all: 0.0,
                worst: None,
            };
        }
        // The floor's and the horizon's bound, the least pair bound and the next.
        let base = horizon.min(y0 - near_gap);
        let (mut first, mut worst, mut second) = (base, None, base);
        // As in a fall: a grain the fall can meet has its centre within half a cell of the
        // swept box.
        let reach = self.grid.cell() * 0.5;
        let (c, r) = (g.pose().centre(), g.radius());
        let near = self.near(x0 - reach, y0 - horizon - reach, x1 + reach, y1 + reach, i);
        for &j in &near {
            // A grain whose circumcircle stays farther than `tol + margin` from the fall
            // (as far as the second bound reaches) cannot shorten either bound.
            let o = &self.grains[j];
            let q = o.pose().centre();
            let dy = if q.y > c.y {
                q.y - c.y
            } else {
                (c.y - second - q.y).max(0.0)
            };
            let reach = r + o.radius() + near_gap;
            if (q.x - c.x).powi(2) + dy * dy > reach * reach || except.contains(&(j as u32)) {
                continue;
            }
            let b = self.pair_fall_clearance(i, j, margin);
            if b < first {
                second = first;
                (first, worst) = (b, Some(j));
            } else if b < second {
                second = b;
            }
            if second <= 0.0 {
                break;
            }
        }
        self.cache.near_buf = near;
        Clearance {
            all: first,
            worst: worst.map(|j| (j, second)),
        }
    }

    /// How far grain `i` can fall straight down (diameters) while staying more than
    /// `tol + margin` from grain `j` where it is, by the tangent line of their gap; infinite
    /// when the fall does not close the gap, 0 when the gap is that small now.
    pub fn pair_fall_clearance(&self, i: usize, j: usize, margin: f64) -> f64 {
        let (gap, u) = self.grains[i].gap_line(&self.grains[j]);
        crate::geom::fall_before_gap(gap, u.y, self.tol + margin)
    }

    /// A free fall of grain `i` by `d` (diameters) that the caller knows [`Bed::step`] would
    /// make (`Step::Fell(d)`): the pose translated as a fall translates it, no supports.
    /// `mark` off: the caller knows too that the fall stays farther than the tolerance from
    /// every body all along, so it makes or breaks no contact and leaves no mark on the cells
    /// ([`Bed::moved_near_cell_since`] does not see it).
    pub fn fall_by(&mut self, i: usize, d: f64, mark: bool) {
        debug_assert!(self.supports[i].is_empty());
        let p = self.grains[i].pose();
        self.set_pose_with(i, p.translated(v2(0.0, -d)), mark);
    }

    fn step_with(
        &mut self,
        i: usize,
        contacts: &[(Owner, Contact)],
        limit: Option<f64>,
    ) -> Result<Step> {
        let c = self.grains[i].pose().centre();
        let constrained = contacts.iter().any(|(_, ct)| ct.constrains());
        if !constrained {
            self.supports[i].clear();
            return self.fall(i, contacts, limit);
        }
        if let Some(sup) = straddling(c.x, contacts, self.tol) {
            self.supports[i] = sup;
            return Ok(Step::Rest);
        }
        self.supports[i].clear();
        match self.roll_lowest(i, contacts, limit) {
            Rolled::By(arc) => Ok(Step::Rolled(arc)),
            Rolled::HandedOver { arc, reach } => self.roll_on(i, arc, reach, limit),
            Rolled::Blocked(wedge) => {
                // Wedged: held by its lowest pivot and what blocks the roll about it.
                self.supports[i] = wedge;
                Ok(Step::Wedged)
            }
        }
    }

    /// The roll of a constrained grain that is not stable, given its `contacts`: about its
    /// lowest constraining contact, or about the next one if that roll is blocked at once.
    fn roll_lowest(
        &mut self,
        i: usize,
        contacts: &[(Owner, Contact)],
        limit: Option<f64>,
    ) -> Rolled {
        let c = self.grains[i].pose().centre();
        // Pivot candidates: constraining contacts other than walls, lowest first. A face
        // contact pivots about its end nearest the centre's x.
        let mut pivots: SmallVec<[(f64, Owner, Vec2); 4]> = contacts
            .iter()
            .filter(|(o, ct)| !matches!(o, Owner::Left | Owner::Right) && ct.constrains())
            .map(|(o, ct)| {
                let q = match ct.points() {
                    ContactPoints::Point { at, .. } => at,
                    ContactPoints::Face { a, b } => {
                        if (a.x - c.x).abs() <= (b.x - c.x).abs() {
                            a
                        } else {
                            b
                        }
                    }
                };
                (q.y, *o, q)
            })
            .collect();
        pivots.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut wedge: Option<Supports> = None;
        for &(_, owner, q) in &pivots {
            match self.roll(i, owner, q, contacts, limit) {
                Ok(rolled) => return rolled,
                Err(blocker) => {
                    if wedge.is_none() {
                        wedge = Some(match blocker {
                            Some(b) if b != owner => smallvec![owner, b],
                            _ => smallvec![owner],
                        });
                    }
                }
            }
        }
        Rolled::Blocked(wedge.unwrap_or_default())
    }

    /// The rest of a roll step whose roll met its pivot's own body again after a centre arc
    /// `done` (model.md, PMDM: a contact that only hands the pivot over to the next vertex or
    /// edge of the body rolled on does not end the step). While the grain is constrained and
    /// not stable, it rolls on about the pivot the rule picks now, with what is left of the
    /// arc `limit` (`None`: to the next event, as in sequential deposition); the step ends at
    /// the arc's end, at release, at stability, at a contact with any other body, or when
    /// every roll is blocked at once. Each part is exactly the step [`Bed::step`] would make
    /// next with nothing else moving in between; a state that would make the next step a
    /// rest, a fall or a wedge ends the step without making it.
    ///
    /// `reach`: no point of the grain travelled farther in the part before (diameters); each
    /// part's contact query keeps the gaps the one before bounded less that
    /// ([`Bed::contacts_after`]), so that the neighbours a roll cannot reach are not tested
    /// again at each hand-over.
    fn roll_on(
        &mut self,
        i: usize,
        mut done: f64,
        mut reach: f64,
        limit: Option<f64>,
    ) -> Result<Step> {
        // Parts of ever shorter hand-overs (a time of impact halved again and again) end the
        // step after this many: the step is then what it was before hand-overs went on, a
        // roll to the last one.
        for _ in 0..MAX_HAND_OVERS {
            let rest = match limit {
                Some(d) if d - done <= 0.0 => return Ok(Step::Rolled(done)),
                Some(d) => Some(d - done),
                None => None,
            };
            let contacts = self.contacts_after(i, Some(reach));
            let c = self.grains[i].pose().centre();
            let go_on = contacts.iter().any(|(_, ct)| ct.constrains())
                && straddling(c.x, &contacts, self.tol).is_none();
            // Flush landings on a many-sided body in closed form (other bodies met by their
            // times of impact, as part by part).
            if go_on && let Some(ch) = self.flush_chain(i, &contacts, rest) {
                self.cache.contacts_buf = contacts;
                done += ch.arc;
                match ch.end {
                    FlushEnd::Arc | FlushEnd::Met | FlushEnd::Stable => {
                        return Ok(Step::Rolled(done));
                    }
                    FlushEnd::Handed => {
                        reach = ch.reach;
                        continue;
                    }
                }
            }
            let next = if go_on {
                self.roll_lowest(i, &contacts, rest)
            } else {
                Rolled::Blocked(Supports::new())
            };
            self.cache.contacts_buf = contacts;
            match next {
                Rolled::By(arc) => return Ok(Step::Rolled(done + arc)),
                Rolled::HandedOver { arc, reach: r } => {
                    done += arc;
                    reach = r;
                }
                Rolled::Blocked(_) => return Ok(Step::Rolled(done)),
            }
        }
        Ok(Step::Rolled(done))
    }

    fn fall(
        &mut self,
        i: usize,
        contacts: &[(Owner, Contact)],
        limit: Option<f64>,
    ) -> Result<Step> {
        let down = v2(0.0, -1.0);
        if contacts.iter().any(|(_, ct)| ct.constrains()) {
            return Ok(Step::Wedged);
        }
        let g = &self.grains[i];
        let (x0, x1) = g.x_extent();
        let (y0, y1) = g.y_extent();
        // A grain the fall can meet has its extent within `tol` of the swept box, so its
        // centre within its radius more: half a cell.
        let reach = self.grid.cell() * 0.5;
        let max = limit.unwrap_or(f64::INFINITY);
        let near = self.near(
            x0 - reach,
            y0 - max.min(1e9) - reach,
            x1 + reach,
            y1 + reach,
            i,
        );
        let g = &self.grains[i];
        let apart = self.cache.memo && self.cache.apart_of == i;
        // The floor, unless out of the fall's reach.
        let floor_gap = Boundary::Floor.distance(g.pose().centre()) - g.radius();
        let mut best = if floor_gap > max + self.tol + GAP_SLACK {
            None
        } else {
            g.cast_boundary(Boundary::Floor, down, max, self.tol)
        };
        for &j in &near {
            let cap = best.unwrap_or(max);
            // A grain farther than the cast's length cannot be met.
            if apart && self.cache.apart[j] > cap + self.tol + GAP_SLACK {
                continue;
            }
            let o = &self.grains[j];
            let hit = rule::cast(self.rule, g, o, down, cap, self.tol);
            if let Some(t) = hit
                && best.is_none_or(|b| t < b)
            {
                best = Some(t);
            }
        }
        self.cache.near_buf = near;
        let t = match (best, limit) {
            // Under the travel rule a pair touching now may meet at once (rounding).
            (Some(t), _) if t <= 0.0 => return Ok(Step::Wedged),
            (Some(t), _) => stop_short(t, STOP_SHORT * self.tol),
            (None, Some(d)) => d,
            (None, None) => {
                return Err(Error::NoSettle { grain: i, moves: 0 });
            }
        };
        let p = self.grains[i].pose();
        self.set_pose(i, p.translated(v2(0.0, -t)));
        Ok(Step::Fell(t))
    }

    /// Tries a roll about the contact at `q` with `owner`; returns the centre's arc length
    /// (as [`Rolled::HandedOver`] when the roll ended meeting `owner` again), or, when the
    /// roll cannot start, the contact that blocks it (if any).
    fn roll(
        &mut self,
        i: usize,
        owner: Owner,
        q: Vec2,
        contacts: &[(Owner, Contact)],
        limit: Option<f64>,
    ) -> std::result::Result<Rolled, Option<Owner>> {
        let g = &self.grains[i];
        let c = g.pose().centre();
        let r = g.radius();
        let other = match owner {
            Owner::Grain(j) => Some(&self.grains[j]),
            _ => None,
        };
        let p = g.pivot(q, other);
        let sense = Sense::lowering(c, p).ok_or(None)?;
        let s = sense.sign();
        let vel = |x: Vec2| perp(x - p) * s;
        let arm = (c - p).norm();
        let lever = arm + r;
        if let Some((o, _)) = contacts.iter().find(|(o, ct)| {
            ct.blocks_motion(vel)
                && match o {
                    Owner::Grain(j) => {
                        rule::holds_roll(self.rule, g, p, sense, &self.grains[*j], self.tol, lever)
                    }
                    _ => true,
                }
        }) {
            return Err(Some(*o));
        }
        let at = match (other, contacts.iter().find(|(o, _)| *o == owner)) {
            (Some(o), Some((_, ct))) => Some((o, ct)),
            _ => None,
        };
        let step = limit.map_or(f64::INFINITY, |d| d / arm);
        let mut max = if other.is_some() && at.is_none() {
            g.release_angle(p, sense, other, self.tol).min(step)
        } else {
            g.release_angle_capped(p, sense, at, self.tol, step)
        };
        // At most the turn that brings the centre straight below the pivot: at least a
        // quarter turn while the centre is not below the pivot's level, so it matters only
        // when the rest allow more than 1.5 rad.
        if c.y < p.y || max >= 1.5 {
            let phi = (c.y - p.y).atan2(c.x - p.x);
            let cap = match sense {
                Sense::Cw => (phi + FRAC_PI_2).rem_euclid(TAU),
                Sense::Ccw => (-FRAC_PI_2 - phi).rem_euclid(TAU),
            };
            max = max.min(cap);
        }
        if max <= 0.0 {
            return Err(None);
        }
        let best = self.turn_toi(i, owner, p, sense, max, lever);
        let (theta, again) = match best {
            // Under the travel rule a pair touching now may meet at once (rounding).
            Some((t, _)) if t <= 0.0 => return Err(None),
            Some((t, by)) => (stop_short(t, STOP_SHORT * self.tol / lever), by == owner),
            None => (max, false),
        };
        let pose = self.grains[i].pose().rotated_about(p, s * theta);
        self.set_pose(i, pose);
        Ok(if again {
            Rolled::HandedOver {
                arc: theta * arm,
                reach: theta * lever,
            }
        } else {
            Rolled::By(theta * arm)
        })
    }

    /// The least angle (radians, at most `max`) by which grain `i` turns about `p` in `sense`
    /// before it meets a boundary or a grain near its swept region (`lever`: the farthest
    /// any of its points lies from the pivot), with the body it meets, if it meets one;
    /// `owner` is the pivot's body.
    fn turn_toi(
        &mut self,
        i: usize,
        owner: Owner,
        p: Vec2,
        sense: Sense,
        max: f64,
        lever: f64,
    ) -> Option<(f64, Owner)> {
        let g = &self.grains[i];
        let (c, r) = (g.pose().centre(), g.radius());
        // Swept region: the grain's box grown by the farthest any point travels.
        let sweep = (max * lever).min(2.0 * lever);
        let (x0, x1) = g.x_extent();
        let (y0, y1) = g.y_extent();
        let reach = self.grid.cell() * 0.5;
        let mut near = self.near(
            x0 - sweep - reach,
            y0 - sweep - reach,
            x1 + sweep + reach,
            y1 + sweep + reach,
            i,
        );
        let g = &self.grains[i];
        let mut best: Option<(f64, Owner)> = None;
        for (b, by) in [
            (Boundary::Floor, Owner::Floor),
            (Boundary::LeftWall, Owner::Left),
            (Boundary::RightWall(self.width), Owner::Right),
        ] {
            let cap = best.map_or(max, |x| x.0);
            // Out of the turn's reach.
            if b.distance(c) - r > cap * lever + self.tol + GAP_SLACK {
                continue;
            }
            if let Some(t) = g.rotate_toi_boundary(p, sense, b, cap, self.tol)
                && best.is_none_or(|x| t < x.0)
            {
                best = Some((t, by));
            }
        }
        // The pivot's own body first: the turn meets it again soonest, as a rule, and a short
        // cap narrows the others' tests (the least time of impact does not depend on the
        // order).
        if let Owner::Grain(j) = owner
            && let Some(k) = near.iter().position(|&x| x == j)
        {
            near.swap(0, k);
        }
        let apart = self.cache.memo && self.cache.apart_of == i;
        for &j in &near {
            let cap = best.map_or(max, |x| x.0);
            // No point turns farther than the cap times the lever.
            if apart && self.cache.apart[j] > cap * lever + self.tol + GAP_SLACK {
                continue;
            }
            let o = &self.grains[j];
            let hit = rule::rotate_toi(self.rule, g, p, sense, o, cap, self.tol);
            if let Some(t) = hit
                && best.is_none_or(|x| t < x.0)
            {
                best = Some((t, Owner::Grain(j)));
            }
        }
        self.cache.near_buf = near;
        best
    }

    /// Moves grain `i` by steepest descent until it is stable (sequential deposition).
    /// Returns the number of elementary moves.
    pub fn settle(&mut self, i: usize) -> Result<usize> {
        for n in 0..MAX_SETTLE_MOVES {
            match self.step(i, None)? {
                Step::Rest | Step::Wedged => return Ok(n),
                Step::Fell(_) | Step::Rolled(_) => {}
            }
        }
        Err(Error::NoSettle {
            grain: i,
            moves: MAX_SETTLE_MOVES,
        })
    }

    /// True when grain `i` is at rest now: one more step would not move it (it is stable, or
    /// wedged with every roll blocked). Leaves the grain and its recorded supports unchanged.
    pub fn is_at_rest(&mut self, i: usize) -> bool {
        let pose = self.grains[i].pose();
        let sup = self.supports[i].clone();
        let moved = self
            .step(i, Some(PROBE_MOVE))
            .map(|s| s.moved())
            .unwrap_or(true);
        self.set_pose(i, pose);
        self.supports[i] = sup;
        !moved
    }
}
