//! The parts of a roll step made as flush landings in closed form (issue 38): a regular
//! polygon of many sides rolling on another, each part the angle between two known edges
//! (`kernels::polygon::next_landing`), the other bodies met as `Bed::roll` meets them. The
//! argument is in `docs/engine.md`, "Flush landings in closed form".

use super::rule;
use super::state::{Bed, Owner};
use crate::geom::{Pose, Sense, Vec2, stop_short};
use crate::grain::{Boundary, Contact, ContactPoints, Grain};
use crate::kernels::polygon::{FlushBounds, Landing};
use crate::support::straddling;
use crate::tolerances::{GAP_SLACK, STOP_SHORT};
use smallvec::SmallVec;

/// What a chain of flush landings did ([`Bed::flush_chain`]).
pub(super) struct Flush {
    /// Arc its centre travelled (diameters).
    pub(super) arc: f64,
    /// Farthest any point of the grain travelled, bounded part by part (diameters).
    pub(super) reach: f64,
    /// Why it ended.
    pub(super) end: FlushEnd,
}

/// How a chain of flush landings ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum FlushEnd {
    /// The step's arc is used.
    Arc,
    /// It met another body: the step ends.
    Met,
    /// The grain is stable on the body it rolls on.
    Stable,
    /// At a landing, for the roll to go on part by part.
    Handed,
}

/// Farthest (diameters) any point of a grain travels in one chain of flush landings
/// ([`Bed::flush_chain`]): the reach of the query that bounds the other bodies.
pub const FLUSH_SWEEP: f64 = 0.1;

/// Least upward component of the outward normals of the edges of the body rolled on at a
/// flush landing's pivot (`kernels::polygon::next_landing`): far above the cone's angular
/// tolerance, so that the fall straight down stays blocked by that body alone and the roll's
/// release angle is infinite (`kernels::polygon::release_angle`).
pub const FLUSH_GUARD: f64 = 0.01;

/// The rolling grain at the chain's pose, for the kernels that meet other bodies: its pose
/// is set only when they ask (most parts meet nothing near).
struct Ghost<G: Grain> {
    grain: G,
    fresh: bool,
}

impl<G: Grain> Ghost<G> {
    /// The grain at `pose`, the chain's pose now.
    fn at(&mut self, pose: Pose) -> &G {
        if !self.fresh {
            self.grain.set_pose(pose);
            self.fresh = true;
        }
        &self.grain
    }

    /// The chain's pose changed: the copy's pose is set again when next asked.
    fn moved(&mut self) {
        self.fresh = false;
    }
}

/// One part of a chain: the turn about `pivot` in `sense` of at most `max` (radians), no
/// point of the grain farther than `lever` (diameters) from the pivot.
struct Part {
    pivot: Vec2,
    sense: Sense,
    max: f64,
    lever: f64,
}

impl<G: Grain> Bed<G> {
    /// The parts of a roll of grain `i` whose only contact, `contacts`, is a face on one
    /// grain, made as flush landings in closed form ([`Grain::flush_landing`]) with the arc
    /// `rest` left (`None`: to the next event), and the grain moved to where they end; `None`
    /// when its shapes have no such roll or no part can be made.
    ///
    /// Each part is the turn `Bed::roll` would make next against the body rolled on, and the
    /// others are met as it meets them: the grains within [`FLUSH_SWEEP`] of it (by their
    /// circumcircles, a lower bound on the gap, less what the grain travelled so far) and the
    /// boundaries within a part's reach are tested with the turn's time of impact, and a
    /// grain that a part brings within the tolerance and [`GAP_SLACK`] ends the chain there
    /// (the next part's contact query then finds it, as part by part). The chain ends at the
    /// arc's end, at a contact with another body (the step's end), when the grain is stable,
    /// or, for the roll to go on part by part, before a part would take it farther than
    /// [`FLUSH_SWEEP`] in all or where the closed form does not apply.
    pub(super) fn flush_chain(
        &mut self,
        i: usize,
        contacts: &[(Owner, Contact)],
        rest: Option<f64>,
    ) -> Option<Flush> {
        let [(Owner::Grain(j), ct)] = contacts else {
            return None;
        };
        let ContactPoints::Face { a, b } = ct.points() else {
            return None;
        };
        let j = *j;
        if self.part_by_part {
            return None;
        }
        let mut pair = self.grains[i].flush_pair(&self.grains[j], (a, b))?;
        let (tol, e) = (self.tol, self.tol + GAP_SLACK);
        let r = self.grains[i].radius();
        let start = self.grains[i].pose();
        let mut near = std::mem::take(&mut self.cache.circles_buf);
        self.near_circles(i, start.centre(), FLUSH_SWEEP + e, &mut near);
        near.retain(|&(_, k)| k as usize != j);
        let mut ghost = Ghost {
            grain: self.grains[i].clone(),
            fresh: true,
        };
        let mut pose = start;
        let (mut arc, mut reach, mut parts) = (0.0, 0.0, 0usize);
        let arc_max = rest.unwrap_or(f64::INFINITY);
        let stable = |cx: f64, p: Vec2, q: Vec2, normal: Vec2| {
            straddling(cx, &[(0u8, Contact::face(p, q, normal, 0.0))], tol).is_some()
        };
        let bounds = FlushBounds {
            guard: FLUSH_GUARD,
            gap: STOP_SHORT * tol,
        };
        let end = loop {
            let check = (parts > 0).then_some(&stable as &dyn Fn(f64, Vec2, Vec2, Vec2) -> bool);
            let (pivot, sense, land, next) =
                match ghost
                    .grain
                    .flush_landing(pose, &self.grains[j], pair, bounds, check)
                {
                    Landing::Part {
                        pivot,
                        sense,
                        angle,
                        next,
                    } => (pivot, sense, angle, next),
                    Landing::Stable => break FlushEnd::Stable,
                    Landing::Stop => break FlushEnd::Handed,
                };
            let arm = (pose.centre() - pivot).norm();
            let lever = arm + r;
            let max = land.min((arc_max - arc) / arm);
            if reach + max * lever > FLUSH_SWEEP {
                break FlushEnd::Handed;
            }
            let part = Part {
                pivot,
                sense,
                max,
                lever,
            };
            let mut close: SmallVec<[u32; 4]> = SmallVec::new();
            let hit = self.flush_meeting(&mut ghost, pose, &part, &near, reach, &mut close);
            let (turn, done) = match hit {
                // Touching another body now (rounding): part by part decides.
                Some(t) if t <= 0.0 => break FlushEnd::Handed,
                Some(t) => (stop_short(t, STOP_SHORT * tol / lever), Some(FlushEnd::Met)),
                None if land > max => (max, Some(FlushEnd::Arc)),
                None => (stop_short(land, STOP_SHORT * tol / lever), None),
            };
            pose = pose.rotated_about(pivot, sense.sign() * turn);
            ghost.moved();
            arc = if done == Some(FlushEnd::Arc) {
                arc_max
            } else {
                arc + turn * arm
            };
            reach += turn * lever;
            parts += 1;
            if let Some(end) = done {
                break end;
            }
            if self.flush_brought_near(&mut ghost, pose, &close) {
                break FlushEnd::Handed;
            }
            pair = next;
        };
        self.cache.circles_buf = near;
        if parts == 0 {
            return None;
        }
        self.set_pose(i, pose);
        Some(Flush { arc, reach, end })
    }

    /// The first meeting (radians) of the turn `part` of the grain at `pose` with another
    /// body: the grains of `near` (circumcircle distances at the chain's start, sorted) that
    /// the turn may reach after the chain's travel `reach`, pushed to `close`, and the
    /// boundaries within its reach, by the kernels `Bed::turn_toi` uses.
    fn flush_meeting(
        &self,
        ghost: &mut Ghost<G>,
        pose: Pose,
        part: &Part,
        near: &[(f64, u32)],
        reach: f64,
        close: &mut SmallVec<[u32; 4]>,
    ) -> Option<f64> {
        let (tol, r) = (self.tol, ghost.grain.radius());
        let span = part.max * part.lever + tol + GAP_SLACK;
        let (p, sense) = (part.pivot, part.sense);
        // The least time of impact so far, which caps the next test.
        let least = |hit: Option<f64>, t: Option<f64>| match (hit, t) {
            (Some(h), Some(t)) if t < h => Some(t),
            (None, t) => t,
            (h, _) => h,
        };
        let mut hit: Option<f64> = None;
        for &(_, k) in near.iter().take_while(|&&(lb, _)| lb - reach <= span) {
            close.push(k);
            let cap = hit.unwrap_or(part.max);
            let o = &self.grains[k as usize];
            let t = rule::rotate_toi(self.rule, ghost.at(pose), p, sense, o, cap, tol);
            hit = least(hit, t);
        }
        let c = pose.centre();
        for bd in self.boundaries() {
            if bd.distance(c) - r > span {
                continue;
            }
            let cap = hit.unwrap_or(part.max);
            hit = least(
                hit,
                ghost.at(pose).rotate_toi_boundary(p, sense, bd, cap, tol),
            );
        }
        hit
    }

    /// Whether the grain at `pose` lies within the tolerance and [`GAP_SLACK`] of a grain of
    /// `close` or of a boundary: the next part's contact query must see it.
    fn flush_brought_near(&self, ghost: &mut Ghost<G>, pose: Pose, close: &[u32]) -> bool {
        let e = self.tol + GAP_SLACK;
        let (c, r) = (pose.centre(), ghost.grain.radius());
        let walls: SmallVec<[Boundary; 3]> = self
            .boundaries()
            .into_iter()
            .filter(|bd| bd.distance(c) - r <= e)
            .collect();
        if close.is_empty() && walls.is_empty() {
            return false;
        }
        let g = ghost.at(pose);
        close
            .iter()
            .any(|&k| g.gap_below(&self.grains[k as usize], e).is_some())
            || walls.iter().any(|&bd| -g.boundary_overlap(bd) <= e)
    }
}
