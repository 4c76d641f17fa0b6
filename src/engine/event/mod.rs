//! The fast PMDM: the reference sweep, with free fall computed lazily.
//!
//! Grains falling freely together move as one rigid *group* that is not visited: a member's
//! pose is computed only when it is checked (lowered by `delta` per sweep by the reference's
//! own floating-point operation), and it leaves the group, to be visited by the reference
//! rules, once its clearance to anything outside falls below `Margins::keep`, farther than
//! anything outside can approach it in one sweep. Resting grains are re-tested only when
//! something that touched them moves; a grain whose surroundings have all fallen a full
//! `delta` since its last test falls without one. Visited grains are visited in the
//! reference's order and each visit calls the same [`Bed::step`], so the result equals the
//! reference sweep's (the tests compare poses, supports and observables on every seeded bed
//! tried). The argument, step by step, is in `docs/engine.md`.

mod checks;
mod joining;
mod lines;
mod tracking;
mod workspace;

pub use workspace::Workspace;

use crate::bed::{Bed, Step};
use crate::engine::rest::RestMemo;
use crate::error::{Error, Result};
use crate::geom::{Pose, v2};
use crate::grain::Grain;
use crate::grid::Grid;
use checks::*;
use lines::KeptLines;
use std::cmp::Reverse;
use tracking::*;

/// The fast PMDM's state through one deposition: the bed, the margins, the group, and what
/// the engine tracks of every grain. One method per stage of a sweep.
struct FastPmdm<'b, G: Grain> {
    bed: &'b mut Bed<G>,
    /// The buffers a deposition fills and empties again, the caller's.
    ws: &'b mut Workspace,
    delta: f64,
    tol: f64,
    m: Margins,
    /// A grain farther than this from a grain about to fall can neither touch it nor meet
    /// its fall.
    out_of_reach: f64,
    /// A grain farther than this from a moving one before its move cannot touch it after:
    /// no point moves more than `reach delta`.
    closable: f64,
    state: Vec<State>,
    group: Group,
    resting: RestMemo,
    awake: Vec<usize>,
    next_awake: Vec<usize>,
    dirty: Vec<usize>,
    sweep_of: SweepMarks,
    moves: u64,
    /// Visit clock; for each grain the visit since which it has fallen a full delta at
    /// every visit (NEVER: it has not), and the visit of its last test.
    now: u64,
    streak: Vec<u64>,
    tested_at: Vec<u64>,
    cand: Candidates,
    span: Vec<(usize, usize)>,
    kept: KeptLines,
    ceiling: Ceiling,
}

impl<'b, G: Grain> FastPmdm<'b, G> {
    fn new(bed: &'b mut Bed<G>, delta: f64, ws: &'b mut Workspace) -> Self {
        let n = bed.len();
        let tol = bed.tol();
        let reach = bed
            .grains()
            .iter()
            .map(|g| g.roll_reach())
            .fold(1.0, f64::max);
        let m = Margins::new(delta, tol, reach);
        let state: Vec<State> = (0..n)
            .map(|i| {
                if bed.is_fixed(i) {
                    State::Fixed
                } else {
                    State::Awake
                }
            })
            .collect();
        let group = Group {
            grid: Grid::new(bed.width(), bed.cell()),
            pose: vec![Pose::new(0.0, 0.0, 0.0); n],
            since: vec![0; n],
            frame_y: vec![0.0; n],
            wake: vec![0; n],
            wheel: ws.take_wheel(),
            members: 0,
        };
        let resting = RestMemo::new(n);
        let awake: Vec<usize> = (0..n).filter(|&i| !bed.is_fixed(i)).collect();
        let next_awake: Vec<usize> = Vec::new();
        let dirty: Vec<usize> = Vec::new();
        let sweep_of = SweepMarks::new(n);
        let moves = 0u64;
        // Visit clock; for each grain the visit since which it has fallen a full delta at every
        // visit (NEVER: it has not), and the visit of its last test.
        let now = 0u64;
        let streak = vec![NEVER; n];
        let tested_at = vec![0u64; n];
        let cand = Candidates::new(n);
        let span = vec![(0usize, 0usize); n];
        let kept = KeptLines::new(n);
        // A grain farther than this from a grain about to fall can neither touch it nor meet
        // its fall.
        let out_of_reach = delta + tol + GAP_SLACK;
        // A grain farther than this from a moving one before its move cannot touch it after:
        // no point moves more than `reach delta`.
        let closable = reach * delta + tol + GAP_SLACK;
        let ceiling = Ceiling {
            // Nothing is in the group yet: the bed's grid holds every grain.
            base: bed.top_circle() + CEILING_HEADROOM,
            since: 1,
            rise: m.approach - delta,
        };
        ws.clear();
        FastPmdm {
            bed,
            ws,
            delta,
            tol,
            m,
            out_of_reach,
            closable,
            state,
            group,
            resting,
            awake,
            next_awake,
            dirty,
            sweep_of,
            moves,
            now,
            streak,
            tested_at,
            cand,
            span,
            kept,
            ceiling,
        }
    }

    /// The deposition: sweeps until one moves nothing (returns the sweeps and the moves),
    /// at most `cap` of them.
    fn run(&mut self, cap: u64) -> Result<(u64, u64)> {
        let e = self;
        for s in 0..=cap {
            if s == 0 {
                e.seed();
            } else {
                e.check_members(s);
                #[cfg(debug_assertions)]
                audit(
                    e.bed,
                    s,
                    &e.state,
                    &mut e.group,
                    &e.ceiling,
                    &e.m,
                    e.delta,
                    &e.streak,
                    &mut e.ws.bounds,
                );
                if !e.sweep(s)? {
                    return Ok((s, e.moves));
                }
            }
            e.join(s);
        }
        // Leave no grain detached, even on an error.
        e.release(cap);
        Err(Error::SweepCap { sweeps: cap })
    }

    /// Before the first sweep every mobile grain is a candidate: those clear of everything
    /// join at once (they would fall a full delta in it) and are never tested in it.
    fn seed(&mut self) {
        self.ws.candidates.extend(self.awake.iter().copied());
        self.next_awake.extend(self.awake.iter().copied());
    }

    /// Stage A: the members due for a check at the start of sweep `s` are checked; those
    /// within the margin of something outside leave the group.
    fn check_members(&mut self, s: u64) {
        // A. Members due for a check, at the sweep's start. In the first sweep and every
        // few sweeps after it, the ceiling comes down to the highest grain outside the
        // group (never up: members' sleeps rely on it).
        if s.is_multiple_of(CEILING_EVERY) || s == 1 {
            let base = self
                .ceiling
                .at(s)
                // The members are detached from the bed's grid: it holds what is
                // outside the group.
                .min(self.bed.top_circle() + CEILING_HEADROOM);
            self.ceiling.base = base;
            self.ceiling.since = s;
        }
        self.group.due(s, &mut self.ws.check);
        while let Some((i, scheduled)) = self.ws.check.pop() {
            if self.state[i] != State::Falling {
                continue;
            }
            let pose = self.group.pose_at(i, s, self.delta);
            let (gap, sleep) = member_check(
                self.bed,
                i,
                pose,
                &self.m,
                &mut self.ws.bounds,
                Outside::at(&self.state, &self.streak, &self.ceiling, s),
                Some(&mut self.kept.members[i]),
            );
            // A scheduled member had at least `keep` at the last sweep's start, and nothing
            // moves faster. (One checked because a neighbour left may touch it.)
            debug_assert!(
                !scheduled || gap >= self.m.keep - self.m.approach - GAP_SLACK,
                "member {i} was checked too late: clearance {gap} at sweep {s}"
            );
            if let Some(k) = sleep {
                self.group.schedule(i, s + k);
                continue;
            }
            // Leave the group: back into the bed's grid, visited from this sweep on.
            self.group.grid.remove(i, pose.x, self.group.frame_y[i]);
            self.group.members -= 1;
            self.bed.attach(i, pose);
            self.state[i] = State::Awake;
            self.awake.push(i);
            // It has just come within the margin of something outside the group (near
            // the landing front): as a candidate it counts as refused `LEAVER_REFUSALS`
            // times in a row (joining later changes no result; evaluated at once, it was
            // refused about 2200 times per steady pentagon tap).
            self.cand.clear[i] = gap;
            self.cand.evaluated[i] = s;
            self.cand.rejections[i] = LEAVER_REFUSALS;
            self.cand.retry[i] = retry_after(s, LEAVER_REFUSALS);
            // Above the ceiling: raise it, and reschedule every member by the new one.
            let top = self.bed.grain(i).y_extent().1;
            if top > self.ceiling.at(s) {
                self.ceiling.base = top + CEILING_HEADROOM;
                self.ceiling.since = s;
                for (j, _) in self
                    .state
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| **t == State::Falling)
                {
                    // Its lowest point now, from below (the fall of its centre so far,
                    // less a margin for rounding).
                    let low = self.group.pose[j].y
                        - self.delta * (s - self.group.since[j]) as f64
                        - GAP_SLACK
                        - self.bed.grain(j).radius();
                    let above = low - self.ceiling.base - self.m.keep;
                    if above < 0.0 {
                        self.ws.check.push((j, false));
                    } else {
                        let at = s + sleep_for(above / self.m.approach);
                        if at < self.group.wake[j] {
                            self.group.schedule(j, at);
                        }
                    }
                }
            }
            // Members near it no longer move with it: reschedule them by their distance.
            self.group.near(
                self.bed,
                i,
                pose.x,
                self.group.frame_y[i],
                &self.m,
                &mut self.ws.touched,
            );
            for &(j, d) in &self.ws.touched {
                if d < self.m.keep {
                    self.ws.check.push((j, false));
                } else {
                    let at = s + self.m.sleep(d, d);
                    if at < self.group.wake[j] {
                        self.group.schedule(j, at);
                    }
                }
            }
        }
    }

    /// Stage B: the sweep over the visited grains, in increasing height at its start, each
    /// visit the reference's [`Bed::step`] or a fall it would give. Returns whether anything
    /// moved (the members' falls included).
    fn sweep(&mut self, s: u64) -> Result<bool> {
        let falling = self.group.members as u64;
        self.ws.queue.clear();
        self.ws.order.clear();
        for &i in self.awake.iter().chain(self.dirty.iter()) {
            if self.sweep_of.queued[i] != s && self.state[i] != State::Falling {
                self.sweep_of.queued[i] = s;
                self.ws.order.push(self.bed.visit_key(i));
            }
        }
        self.ws.order.sort_unstable();
        let mut next = 0;
        self.dirty.clear();
        self.awake.clear();
        let mut moved_any = falling > 0;
        loop {
            // The lower of the two heads: the order at the sweep's start, and the resting
            // grains woken above the grain visited.
            let from_queue = self
                .ws
                .queue
                .peek()
                .is_some_and(|Reverse(b)| self.ws.order.get(next).is_none_or(|a| b < a));
            let (key, i) = if from_queue {
                self.ws.queue.pop().expect("peeked").0
            } else if let Some(&a) = self.ws.order.get(next) {
                next += 1;
                a
            } else {
                break;
            };
            moved_any |= self.visit(s, key, i as usize)?;
        }
        self.moves += falling;
        Ok(moved_any)
    }

    /// One visit of grain `i` (height key `key`) in sweep `s`: its step, or the fall by
    /// delta the step would give in lockstep, and what the visit tells the others. Returns
    /// whether it moved.
    fn visit(&mut self, s: u64, key: u64, i: usize) -> Result<bool> {
        // `queued` lets each grain into the sweep's order once.
        debug_assert!(
            self.sweep_of.visited[i] != s,
            "grain {i} visited twice in sweep {s}"
        );
        self.sweep_of.visited[i] = s;
        self.now += 1;
        let old = self.bed.grain(i).pose();
        let was_resting = self.state[i] == State::Resting;
        let (lockstep, carries) = self.in_lockstep(i);
        let step = if lockstep {
            self.bed.set_pose(i, old.translated(v2(0.0, -self.delta)));
            Step::Fell(self.delta)
        } else {
            self.tested_at[i] = self.now;
            self.bed.step(i, Some(self.delta))?
        };
        // Members near a grain that moves in other ways than they do (a resting grain
        // that starts moving, or one that stops falling a full delta, which members
        // take to fall with them) must expect it to approach at `approach` from the
        // next sweep on.
        let moved = matches!(step, Step::Fell(_) | Step::Rolled(_));
        let broke = self.streak[i] != NEVER && step != Step::Fell(self.delta);
        if step == Step::Fell(self.delta) {
            if self.streak[i] == NEVER {
                self.streak[i] = self.now;
            }
        } else {
            self.streak[i] = NEVER;
        }
        if (was_resting && moved) || broke {
            self.warn_members(s, i, old);
        }
        if !moved {
            // A stable grain's test depends on its supporting contacts alone; a
            // wedged grain's rolls on all of them.
            self.state[i] = State::Resting;
            self.resting.record(self.bed, i, step == Step::Rest);
            return Ok(false);
        }
        self.moves += 1;
        self.state[i] = State::Awake;
        self.next_awake.push(i);
        // A candidate for the group, unless it cannot have come clear of
        // everything since it was last found too close.
        if step == Step::Fell(self.delta)
            && s >= self.cand.retry[i]
            && self
                .m
                .could_join(self.cand.clear[i], self.cand.evaluated[i], s)
        {
            self.ws.candidates.push(i);
        }
        // Resting grains it touched before or touches now: their test depends
        // on their contacts alone. Visited later in this sweep if they come
        // after it in the order, else in the next. (After a move in lockstep,
        // none but those resting on it: it touches nothing new.)
        if !lockstep || carries {
            self.wake_resting(s, key, i, old, lockstep);
        }
        Ok(true)
    }

    /// Whether grain `i` moves in lockstep (and whether some resting grain it carries
    /// counted as clear).
    ///
    /// Lockstep: when it and every grain its test could involve have fallen a full
    /// delta at every visit since its last test, its surroundings are those of that
    /// test translated, and so is the result. Grains out of reach do not count, nor
    /// grains its fall by delta cannot bring within the tolerance (the gap stays
    /// above its tangent line), unless resting on it. Nor do grains for which the
    /// test's own part for the pair finds no contact that constrains it and no
    /// impact in the fall (grains it slides past, or that rest on it: those are
    /// then told of its move, as after a test).
    fn in_lockstep(&mut self, i: usize) -> (bool, bool) {
        let t0 = self.tested_at[i];
        let mut carries = false;
        let lockstep = self.streak[i] <= t0
            && self
                .bed
                .circle_region_all(i, self.delta, self.out_of_reach, |j| {
                    if self.streak[j] <= t0 || self.bed.circle_gap(i, j) > self.out_of_reach {
                        return true;
                    }
                    if !self.resting.touched(j, i) {
                        return tangent_clear(
                            self.bed,
                            i,
                            j,
                            &mut self.kept.tangents[i],
                            self.streak[i],
                            self.delta,
                        );
                    }
                    let clear = self.bed.fall_clear(i, j, self.delta);
                    carries |= clear;
                    clear
                });
        (lockstep, carries)
    }

    /// Tells the members near grain `i`, which left `old` other than by a fall of delta in
    /// sweep `s`, when to check themselves again.
    fn warn_members(&mut self, s: u64, i: usize, old: Pose) {
        // Its frame position; members may have fallen this sweep already
        // (delta), and both move until the sweep ends (approach).
        let fy = old.y + self.delta * s as f64;
        self.group
            .near(self.bed, i, old.x, fy, &self.m, &mut self.ws.touched);
        for &(j, d) in &self.ws.touched {
            // Its clearance at the next sweep's start is at least d.
            let d = d - self.delta - self.m.approach;
            let at = if d < self.m.keep {
                s + 1
            } else {
                s + 1 + self.m.sleep(d, d)
            };
            if at < self.group.wake[j] {
                self.group.schedule(j, at);
            }
        }
    }

    /// Marks for a visit the resting grains around grain `i`'s old place `old` and its new
    /// one whose tests its move may change: later in this sweep if they come after it
    /// (`key`) in the order, else in the next.
    fn wake_resting(&mut self, s: u64, key: u64, i: usize, old: Pose, lockstep: bool) {
        // One query covers the grains around both places, each once.
        let new = self.bed.grain(i).pose();
        let h = self.bed.cell();
        self.bed.for_each_in(
            old.x.min(new.x) - h,
            old.y.min(new.y) - h,
            old.x.max(new.x) + h,
            old.y.max(new.y) + h,
            |j| self.ws.around.push(j),
        );
        for j in self.ws.around.drain(..) {
            if self.state[j] != State::Resting {
                continue;
            }
            let kj = self.bed.visit_key(j);
            let later = kj > (key, i as u32);
            // After a move in lockstep nothing else touches it: every resting
            // grain its test could involve but those resting on it was found
            // out of reach or clear of the fall by its tangent line.
            if (later && self.sweep_of.queued[j] == s)
                || (!later && self.sweep_of.marked[j] == s)
                || !(self.resting.touched(j, i)
                    || !lockstep
                        && self.bed.gap_before_move(i, j) <= self.closable
                        // A new contact matters to a stable grain only when it
                        // supports it (`engine/rest.rs`).
                        && self.resting.counts_now(self.bed, j, i))
            {
                continue;
            }
            if later {
                self.sweep_of.queued[j] = s;
                self.ws.queue.push(Reverse(kj));
            } else {
                self.sweep_of.marked[j] = s;
                self.dirty.push(j);
            }
        }
    }

    /// Leaves no grain detached (after the sweep cap).
    fn release(&mut self, cap: u64) {
        for (i, st) in self.state.iter().enumerate() {
            if *st == State::Falling {
                let pose = self.group.pose_at(i, cap + 1, self.delta);
                self.bed.attach(i, pose);
            }
        }
    }
}

/// The fast PMDM (see the module's documentation). Returns (sweeps, moves), the moves
/// counting each member's fall in each sweep, as the reference counts them.
pub fn pmdm_fast<G: Grain>(
    bed: &mut Bed<G>,
    delta: f64,
    cap: u64,
    ws: &mut Workspace,
) -> Result<(u64, u64)> {
    let mut e = FastPmdm::new(bed, delta, ws);
    let result = e.run(cap);
    let wheel = std::mem::take(&mut e.group.wheel);
    e.ws.keep_wheel(wheel);
    result
}
