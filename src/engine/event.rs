//! The fast PMDM: the reference sweep, with free fall computed lazily.
//!
//! Grains falling freely together move as one rigid *group* that is not visited: a member's
//! pose is computed only when it is checked (lowered by `delta` per sweep by the reference's
//! own floating-point operation), and it leaves the group, to be visited by the reference
//! rules, once its clearance to anything outside falls below [`Margins::keep`], farther than
//! anything outside can approach it in one sweep. Resting grains are re-tested only when
//! something that touched them moves; a grain whose surroundings have all fallen a full
//! `delta` since its last test falls without one. Visited grains are visited in the
//! reference's order and each visit calls the same [`Bed::step`], so the result equals the
//! reference sweep's (the tests compare poses, supports and observables on every seeded bed
//! tried). The argument, step by step, is in `docs/engine.md`.

use crate::bed::{Bed, Step};
use crate::error::{Error, Result};
use crate::geom::{Pose, lowered, v2};
use crate::grain::{Boundary, Grain};
use crate::grid::Grid;
use smallvec::SmallVec;
use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The clearances (diameters) that govern the free-falling group, for a step `delta`, a
/// contact tolerance `tol` and grains none of whose points moves more than `reach delta` in
/// one elementary move ([`Grain::roll_reach`]).
#[derive(Clone, Copy, Debug)]
pub struct Margins {
    /// A member whose gap to anything outside the group falls below this leaves it:
    /// `approach + 2 tol` (what is farther cannot meet a member's fall or a visited grain's
    /// move in one sweep), plus a slack of 1e-9 (`GAP_SLACK`). A grain joins with at least this gap too (measured
    /// when the sweep is over, so it holds at the next sweep's start).
    pub keep: f64,
    /// Radius of the clearance searches: `keep + 1/2`. A member that is not above the
    /// ceiling by more sleeps at most `1 / (2 approach)` sweeps between checks (16 at
    /// delta = 0.01 for pentagons). A wider search lets members sleep longer but costs more
    /// per check (the widths tried are in `docs/engine.md`).
    pub search: f64,
    /// Radius of a candidate's clearance search: `keep + 1/10`. Candidacy needs to know
    /// only whether a grain is `keep` clear; a new member is checked again within a few
    /// sweeps (cheaper than searching as far as `search`: `docs/engine.md`).
    pub probe: f64,
    /// The most a member and a moving grain outside the group approach each other in one
    /// sweep: `(1 + reach) delta` (the member falls `delta`).
    pub approach: f64,
    /// PMDM step.
    pub delta: f64,
}

impl Margins {
    /// The margins for a step `delta`, a contact tolerance `tol` and a point reach `reach`
    /// (at least 1).
    pub fn new(delta: f64, tol: f64, reach: f64) -> Self {
        let approach = (1.0 + reach) * delta;
        let keep = approach + 2.0 * tol + GAP_SLACK;
        Margins {
            keep,
            search: keep + SEARCH_BEYOND_KEEP,
            probe: keep + PROBE_BEYOND_KEEP,
            approach,
            delta,
        }
    }

    /// False when a grain whose clearance was `clear` at sweep `then` cannot have come
    /// `keep` clear of everything by sweep `now` (clearances grow by at most `approach` per
    /// sweep): its candidacy for the group need not be evaluated.
    fn could_join(&self, clear: f64, then: u64, now: u64) -> bool {
        clear + self.approach * (now - then) as f64 >= self.keep
    }

    /// Sweeps after which a member must be checked again, from its clearances (at least
    /// `keep`) to resting bodies and the floor, `fixed`, which it approaches by `delta` per
    /// sweep, and to moving ones, `moving`, which approach by at most `approach`. Anything
    /// beyond the search radius may be moving.
    fn sleep(&self, fixed: f64, moving: f64) -> u64 {
        let d = self.delta;
        sleep_for(
            ((fixed.min(self.search) - self.keep) / d)
                .min((moving.min(self.search) - self.keep) / self.approach),
        )
    }
}

/// How far (diameters) the clearance searches reach beyond [`Margins::keep`] (1/2).
const SEARCH_BEYOND_KEEP: f64 = 0.5;

/// How far (diameters) a candidate's clearance search reaches beyond [`Margins::keep`]
/// (1/10).
const PROBE_BEYOND_KEEP: f64 = 0.1;

/// Sweeps until the next check of a member that keeps its margin for `sweeps` more sweep
/// starts (the whole part of it; at least one).
fn sleep_for(sweeps: f64) -> u64 {
    // From 1 on, the cast's truncation is the floor (without a libm call); below 1, and for
    // infinite or NaN counts, the next sweep.
    if sweeps >= 1.0 && sweeps.is_finite() {
        (sweeps as u64).saturating_add(1)
    } else {
        1
    }
}

/// Headroom (diameters) a new ceiling leaves above the highest grain outside the group (1,
/// the cheapest of the values tried: `docs/engine.md`).
const CEILING_HEADROOM: f64 = 1.0;

/// Sweeps between the recomputations that lower the ceiling (8, the cheapest of the values
/// tried: `docs/engine.md`).
const CEILING_EVERY: u64 = 8;

/// A ceiling over everything outside the group: at the start of sweep `s` no point of a
/// grain outside it lies above `base + rise (s - since)` (diameters). Lowering it bounds the
/// grains by their circumcircles' tops; a member leaving above it raises it by its own
/// exact top (in the paper's beds about once in 20 taps at A = 1.5).
///
/// It holds through the moves (no point moves up more than `rise = reach delta` in a sweep,
/// and a grain moves at most once per sweep); a member that leaves above it raises it, and
/// every member is rescheduled by the new ceiling. A member's gap to anything outside the
/// group is at least its height above the ceiling, which closes at most at `approach` per
/// sweep: members high above the landing front sleep long.
#[derive(Clone, Copy, Debug)]
struct Ceiling {
    base: f64,
    since: u64,
    rise: f64,
}

impl Ceiling {
    fn at(&self, s: u64) -> f64 {
        self.base + self.rise * (s - self.since) as f64
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Fixed,
    /// Visited every sweep.
    Awake,
    /// At rest; visited only after something moved near it.
    Resting,
    /// A member of the free-falling group (detached from the bed's grid).
    Falling,
}

/// A candidate rejected k times in a row is not evaluated again before the next sweep that is
/// a multiple of `4 * 2^min(k, MAX_BACKOFF)` (8 after its first rejection, at most 1024).
const MAX_BACKOFF: u32 = 8;

/// Slack (diameters) added to the margins and subtracted from the gaps they are compared
/// with, so that a gap's rounding error never lets a member come closer than its margin.
const GAP_SLACK: f64 = 1e-9;

/// The wait (sweeps) after a candidate's first refusal: 8.
const BACKOFF_FIRST: u64 = 8;

/// The refusals in a row a member leaving the group counts as (4: it is not evaluated
/// before the next multiple of 64 sweeps; the values tried are in `docs/engine.md`).
const LEAVER_REFUSALS: u32 = 4;

/// The first sweep after `s` at which a candidate refused `refusals` times in a row is
/// evaluated again: the next multiple of its wait, so that touching grains, which join
/// together or not at all, come up together again however their waits differ.
fn retry_after(s: u64, refusals: u32) -> u64 {
    let wait = (BACKOFF_FIRST / 2) << refusals;
    (s / wait + 1) * wait
}

/// No visit: the grain is not falling in lockstep.
const NEVER: u64 = u64::MAX;

/// An order key for the heights: ascending keys are ascending `f64::total_cmp`.
fn height_key(y: f64) -> u64 {
    let b = y.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

/// Group bookkeeping: a member's pose was `pose` at the start of sweep `since`; its position
/// in the group's own grid is `(x, y + delta * since)`.
struct Group {
    grid: Grid,
    pose: Vec<Pose>,
    since: Vec<u64>,
    frame_y: Vec<f64>,
    wake: Vec<u64>,
    /// Scheduled checks `(sweep, member)`, in the slot of the sweep modulo [`WHEEL`]; an
    /// entry is stale when the member's `wake` has changed since.
    wheel: Vec<Vec<(u64, u32)>>,
    members: usize,
}

/// Slots of the members' schedule (a timing wheel): a check due `WHEEL` or more sweeps
/// ahead waits in its slot through the earlier turns. Most sleeps are shorter.
const WHEEL: usize = 1024;

/// Room made in each slot of the wheel at the start (entries): most slots never grow past
/// it (a steady pentagon tap schedules about 12 000 checks).
const WHEEL_SLOT: usize = 16;

thread_local! {
    /// The wheel of this thread's last call, its slots' room kept: a tap would otherwise
    /// allocate and free [`WHEEL`] slots.
    static SPARE_WHEEL: RefCell<Vec<Vec<(u64, u32)>>> = const { RefCell::new(Vec::new()) };
}

impl Drop for Group {
    fn drop(&mut self) {
        let wheel = std::mem::take(&mut self.wheel);
        // At a thread's end there is nothing to keep it for.
        let _ = SPARE_WHEEL.try_with(|w| *w.borrow_mut() = wheel);
    }
}

impl Group {
    /// An empty wheel: the thread's spare one if it has one, else a new one.
    fn wheel() -> Vec<Vec<(u64, u32)>> {
        let mut wheel = SPARE_WHEEL
            .try_with(|w| std::mem::take(&mut *w.borrow_mut()))
            .unwrap_or_default();
        if wheel.len() == WHEEL {
            wheel.iter_mut().for_each(Vec::clear);
        } else {
            wheel = (0..WHEEL).map(|_| Vec::with_capacity(WHEEL_SLOT)).collect();
        }
        wheel
    }

    fn schedule(&mut self, i: usize, at: u64) {
        self.wake[i] = at;
        self.wheel[at as usize % WHEEL].push((at, i as u32));
    }

    /// Moves into `out` the members due for a check at sweep `s` (every slot is taken at
    /// its sweep, so none is overdue), dropping stale entries.
    fn due(&mut self, s: u64, out: &mut Vec<(usize, bool)>) {
        let slot = &mut self.wheel[s as usize % WHEEL];
        let wake = &self.wake;
        slot.retain(|&(at, i)| {
            debug_assert!(at >= s, "a check due at sweep {at} was missed");
            if at > s {
                return true;
            }
            if wake[i as usize] == at {
                out.push((i as usize, true));
            }
            false
        });
    }

    /// Writes into `out` every member whose circumcircle comes within
    /// `m.search + m.approach + 2 delta` of that of grain `i` (not a member) at frame
    /// position `(x, fy)`, with that circle distance (less `GAP_SLACK`). Members farther away are
    /// checked before anything moving could reach them; the `approach + 2 delta` cover the
    /// callers' uncertainty about positions mid-sweep.
    fn near<G: Grain>(
        &self,
        bed: &Bed<G>,
        i: usize,
        x: f64,
        fy: f64,
        m: &Margins,
        out: &mut Vec<(usize, f64)>,
    ) {
        out.clear();
        let ri = bed.grain(i).radius();
        let radius = m.search + m.approach + 2.0 * m.delta;
        let reach = radius + bed.cell();
        self.grid
            .for_each_in(x - reach, fy - reach, x + reach, fy + reach, |j| {
                let d = ((x - self.pose[j].x).powi(2) + (fy - self.frame_y[j]).powi(2)).sqrt()
                    - ri
                    - bed.grain(j).radius()
                    - GAP_SLACK;
                if d < radius {
                    out.push((j, d));
                }
            });
    }

    /// Pose of member `i` at the start of sweep `s`: translated by `(0, -delta)` once per
    /// sweep, the reference's own operation, bit for bit ([`lowered`]: a few operations per
    /// binade crossed instead of a chain of dependent subtractions, one per sweep).
    fn pose_at(&mut self, i: usize, s: u64, delta: f64) -> Pose {
        let mut p = self.pose[i];
        let k = s.saturating_sub(self.since[i]);
        if k > 0 {
            // `x + 0.0` is what every translation did to x (x itself, unless -0).
            p = Pose::new(p.x + 0.0, lowered(p.y, delta, k), p.angle);
        }
        self.pose[i] = p;
        self.since[i] = s;
        p
    }
}

/// What the fast engine knows of resting grains: the grains touching each when it was last
/// tested (for a stable grain, those that support it), and whether it was stable.
struct Resting {
    touch: Vec<SmallVec<[u32; 6]>>,
    stable: Vec<bool>,
}

impl Resting {
    fn new(n: usize) -> Self {
        Resting {
            touch: vec![SmallVec::new(); n],
            stable: vec![false; n],
        }
    }
}

/// The sweep in which each grain was last queued, visited, or marked dirty.
struct SweepMarks {
    queued: Vec<u64>,
    visited: Vec<u64>,
    marked: Vec<u64>,
}

impl SweepMarks {
    fn new(n: usize) -> Self {
        SweepMarks {
            queued: vec![0; n],
            visited: vec![0; n],
            marked: vec![0; n],
        }
    }
}

/// The tangent lines the engine keeps in place of exact gaps: per grain, those of its gaps
/// to grains it falls past (see `tangent_clear`); per member, the bounds its checks found
/// on its gaps to grains outside the group.
struct KeptLines {
    tangents: Vec<SmallVec<[Tangent; 2]>>,
    members: Vec<SmallVec<[Line; 4]>>,
}

impl KeptLines {
    fn new(n: usize) -> Self {
        KeptLines {
            tangents: vec![SmallVec::new(); n],
            members: vec![SmallVec::new(); n],
        }
    }
}

/// What the fast engine knows of the grains that may join the group: per grain, whether it
/// is a candidate now and whether it was refused, its clearance to everything outside the
/// group (and to resting bodies and the floor alone) when last evaluated and the sweep of
/// that evaluation, and its refusals in a row with the sweep before which it is not
/// evaluated again (twice as long after each refusal: most would be refused again, near the
/// landing front, and joining later changes no result, only the cost).
struct Candidates {
    is_candidate: Vec<bool>,
    rejected: Vec<bool>,
    clear: Vec<f64>,
    clear_fixed: Vec<f64>,
    evaluated: Vec<u64>,
    rejections: Vec<u32>,
    retry: Vec<u64>,
}

impl Candidates {
    fn new(n: usize) -> Self {
        Candidates {
            is_candidate: vec![false; n],
            rejected: vec![false; n],
            clear: vec![f64::INFINITY; n],
            clear_fixed: vec![0.0; n],
            evaluated: vec![0; n],
            rejections: vec![0; n],
            retry: vec![0; n],
        }
    }
}

/// The fast PMDM (see the module's documentation). Returns (sweeps, moves), the moves
/// counting each member's fall in each sweep, as the reference counts them.
pub fn pmdm_fast<G: Grain>(bed: &mut Bed<G>, delta: f64, cap: u64) -> Result<(u64, u64)> {
    let n = bed.len();
    let tol = bed.tol();
    let reach = bed
        .grains()
        .iter()
        .map(|g| g.roll_reach())
        .fold(1.0, f64::max);
    let m = Margins::new(delta, tol, reach);
    let mut state: Vec<State> = (0..n)
        .map(|i| {
            if bed.is_fixed(i) {
                State::Fixed
            } else {
                State::Awake
            }
        })
        .collect();
    let mut group = Group {
        grid: Grid::new(bed.width(), bed.cell()),
        pose: vec![Pose::new(0.0, 0.0, 0.0); n],
        since: vec![0; n],
        frame_y: vec![0.0; n],
        wake: vec![0; n],
        wheel: Group::wheel(),
        members: 0,
    };
    let mut resting = Resting::new(n);
    let mut awake: Vec<usize> = (0..n).filter(|&i| !bed.is_fixed(i)).collect();
    let mut next_awake: Vec<usize> = Vec::new();
    let mut dirty: Vec<usize> = Vec::new();
    let mut sweep_of = SweepMarks::new(n);
    // The sweep's order: the grains visited from its start, sorted, and those a move queues
    // later in it (resting grains it touched, higher up), merged in by height.
    let mut order: Vec<(u64, u32)> = Vec::new();
    let mut queue: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    let mut candidates: Vec<usize> = Vec::new();
    let mut check: Vec<(usize, bool)> = Vec::new();
    let mut moves = 0u64;
    // Visit clock; for each grain the visit since which it has fallen a full delta at every
    // visit (NEVER: it has not), and the visit of its last test.
    let mut now = 0u64;
    let mut streak = vec![NEVER; n];
    let mut tested_at = vec![0u64; n];
    let mut cand = Candidates::new(n);
    let mut edges: Vec<(u32, f64)> = Vec::new();
    let mut span = vec![(0usize, 0usize); n];
    let mut spread: Vec<usize> = Vec::new();
    let mut bounds: Vec<(f64, u32)> = Vec::new();
    let mut touched: Vec<(usize, f64)> = Vec::new();
    let mut around: Vec<usize> = Vec::new();
    let mut kept = KeptLines::new(n);
    // A grain farther than this from a grain about to fall can neither touch it nor meet
    // its fall.
    let out_of_reach = delta + tol + GAP_SLACK;
    // A grain farther than this from a moving one before its move cannot touch it after:
    // no point moves more than `reach delta`.
    let closable = reach * delta + tol + GAP_SLACK;
    let mut ceiling = Ceiling {
        // Nothing is in the group yet: the bed's grid holds every grain.
        base: bed.top_circle() + CEILING_HEADROOM,
        since: 1,
        rise: m.approach - delta,
    };

    for s in 0..=cap {
        if s == 0 {
            // Before the first sweep every mobile grain is a candidate: those clear of
            // everything join at once (they would fall a full delta in it) and are never
            // tested in it.
            candidates.extend(awake.iter().copied());
            next_awake.extend(awake.iter().copied());
        } else {
            // A. Members due for a check, at the sweep's start. In the first sweep and every
            // few sweeps after it, the ceiling comes down to the highest grain outside the
            // group (never up: members' sleeps rely on it).
            if s % CEILING_EVERY == 0 || s == 1 {
                let base = ceiling
                    .at(s)
                    // The members are detached from the bed's grid: it holds what is
                    // outside the group.
                    .min(bed.top_circle() + CEILING_HEADROOM);
                ceiling.base = base;
                ceiling.since = s;
            }
            group.due(s, &mut check);
            while let Some((i, scheduled)) = check.pop() {
                if state[i] != State::Falling {
                    continue;
                }
                let pose = group.pose_at(i, s, delta);
                let (gap, sleep) = member_check(
                    bed,
                    i,
                    pose,
                    &m,
                    &mut bounds,
                    Outside::at(&state, &streak, &ceiling, s),
                    Some(&mut kept.members[i]),
                );
                // A scheduled member had at least `keep` at the last sweep's start, and nothing
                // moves faster. (One checked because a neighbour left may touch it.)
                debug_assert!(
                    !scheduled || gap >= m.keep - m.approach - GAP_SLACK,
                    "member {i} was checked too late: clearance {gap} at sweep {s}"
                );
                if let Some(k) = sleep {
                    group.schedule(i, s + k);
                    continue;
                }
                // Leave the group: back into the bed's grid, visited from this sweep on.
                group.grid.remove(i, pose.x, group.frame_y[i]);
                group.members -= 1;
                bed.attach(i, pose);
                state[i] = State::Awake;
                awake.push(i);
                // It has just come within the margin of something outside the group (near
                // the landing front): as a candidate it counts as refused `LEAVER_REFUSALS`
                // times in a row (joining later changes no result; evaluated at once, it was
                // refused about 2200 times per steady pentagon tap).
                cand.clear[i] = gap;
                cand.evaluated[i] = s;
                cand.rejections[i] = LEAVER_REFUSALS;
                cand.retry[i] = retry_after(s, LEAVER_REFUSALS);
                // Above the ceiling: raise it, and reschedule every member by the new one.
                let top = bed.grain(i).y_extent().1;
                if top > ceiling.at(s) {
                    ceiling.base = top + CEILING_HEADROOM;
                    ceiling.since = s;
                    for (j, _) in state
                        .iter()
                        .enumerate()
                        .filter(|(_, t)| **t == State::Falling)
                    {
                        // Its lowest point now, from below (the fall of its centre so far,
                        // less a margin for rounding).
                        let low = group.pose[j].y
                            - delta * (s - group.since[j]) as f64
                            - GAP_SLACK
                            - bed.grain(j).radius();
                        let above = low - ceiling.base - m.keep;
                        if above < 0.0 {
                            check.push((j, false));
                        } else {
                            let at = s + sleep_for(above / m.approach);
                            if at < group.wake[j] {
                                group.schedule(j, at);
                            }
                        }
                    }
                }
                // Members near it no longer move with it: reschedule them by their distance.
                group.near(bed, i, pose.x, group.frame_y[i], &m, &mut touched);
                for &(j, d) in &touched {
                    if d < m.keep {
                        check.push((j, false));
                    } else {
                        let at = s + m.sleep(d, d);
                        if at < group.wake[j] {
                            group.schedule(j, at);
                        }
                    }
                }
            }
            let falling = group.members as u64;
            #[cfg(debug_assertions)]
            audit(
                bed,
                s,
                &state,
                &mut group,
                &ceiling,
                &m,
                delta,
                &streak,
                &mut bounds,
            );

            // B. The sweep over the visited grains, in increasing height at the sweep's start.
            queue.clear();
            order.clear();
            for &i in awake.iter().chain(dirty.iter()) {
                if sweep_of.queued[i] != s && state[i] != State::Falling {
                    sweep_of.queued[i] = s;
                    order.push((height_key(bed.grain(i).pose().y), i as u32));
                }
            }
            order.sort_unstable();
            let mut next = 0;
            dirty.clear();
            awake.clear();
            let mut moved_any = falling > 0;
            loop {
                // The lower of the two heads.
                let from_queue = queue
                    .peek()
                    .is_some_and(|Reverse(b)| order.get(next).is_none_or(|a| b < a));
                let (key, i) = if from_queue {
                    queue.pop().expect("peeked").0
                } else if let Some(&a) = order.get(next) {
                    next += 1;
                    a
                } else {
                    break;
                };
                let i = i as usize;
                // `queued` lets each grain into the sweep's order once.
                debug_assert!(
                    sweep_of.visited[i] != s,
                    "grain {i} visited twice in sweep {s}"
                );
                sweep_of.visited[i] = s;
                now += 1;
                let old = bed.grain(i).pose();
                let was_resting = state[i] == State::Resting;
                // Lockstep: when it and every grain its test could involve have fallen a full
                // delta at every visit since its last test, its surroundings are those of that
                // test translated, and so is the result. Grains out of reach do not count, nor
                // grains its fall by delta cannot bring within the tolerance (the gap stays
                // above its tangent line), unless resting on it. Nor do grains for which the
                // test's own part for the pair finds no contact that constrains it and no
                // impact in the fall (grains it slides past, or that rest on it: those are
                // then told of its move, as after a test).
                let t0 = tested_at[i];
                let mut carries = false;
                let lockstep = streak[i] <= t0
                    && bed.circle_region_all(i, delta, out_of_reach, |j| {
                        if streak[j] <= t0 || bed.circle_gap(i, j) > out_of_reach {
                            return true;
                        }
                        if !resting.touch[j].contains(&(i as u32)) {
                            return tangent_clear(
                                bed,
                                i,
                                j,
                                &mut kept.tangents[i],
                                streak[i],
                                delta,
                            );
                        }
                        let clear = bed.fall_clear(i, j, delta);
                        carries |= clear;
                        clear
                    });
                let step = if lockstep {
                    bed.set_pose(i, old.translated(v2(0.0, -delta)));
                    Step::Fell(delta)
                } else {
                    tested_at[i] = now;
                    bed.step(i, Some(delta))?
                };
                // Members near a grain that moves in other ways than they do (a resting grain
                // that starts moving, or one that stops falling a full delta, which members
                // take to fall with them) must expect it to approach at `approach` from the
                // next sweep on.
                let moved = matches!(step, Step::Fell(_) | Step::Rolled(_));
                let broke = streak[i] != NEVER && step != Step::Fell(delta);
                if step == Step::Fell(delta) {
                    if streak[i] == NEVER {
                        streak[i] = now;
                    }
                } else {
                    streak[i] = NEVER;
                }
                if (was_resting && moved) || broke {
                    // Its frame position; members may have fallen this sweep already
                    // (delta), and both move until the sweep ends (approach).
                    let fy = old.y + delta * s as f64;
                    group.near(bed, i, old.x, fy, &m, &mut touched);
                    for &(j, d) in &touched {
                        // Its clearance at the next sweep's start is at least d.
                        let d = d - delta - m.approach;
                        let at = if d < m.keep {
                            s + 1
                        } else {
                            s + 1 + m.sleep(d, d)
                        };
                        if at < group.wake[j] {
                            group.schedule(j, at);
                        }
                    }
                }
                match step {
                    Step::Rest | Step::Wedged => {
                        // A stable grain's test depends on its supporting contacts alone; a
                        // wedged grain's rolls on all of them.
                        state[i] = State::Resting;
                        resting.stable[i] = step == Step::Rest;
                        resting.touch[i].clear();
                        resting.touch[i].extend(bed.last_contact_grains(resting.stable[i]));
                    }
                    Step::Fell(_) | Step::Rolled(_) => {
                        moved_any = true;
                        moves += 1;
                        state[i] = State::Awake;
                        next_awake.push(i);
                        // A candidate for the group, unless it cannot have come clear of
                        // everything since it was last found too close.
                        if step == Step::Fell(delta)
                            && s >= cand.retry[i]
                            && m.could_join(cand.clear[i], cand.evaluated[i], s)
                        {
                            candidates.push(i);
                        }
                        // Resting grains it touched before or touches now: their test depends
                        // on their contacts alone. Visited later in this sweep if they come
                        // after it in the order, else in the next. (After a move in lockstep,
                        // none but those resting on it: it touches nothing new.)
                        if lockstep && !carries {
                            continue;
                        }
                        // One query covers the grains around both places, each once.
                        let new = bed.grain(i).pose();
                        let h = bed.cell();
                        bed.for_each_in(
                            old.x.min(new.x) - h,
                            old.y.min(new.y) - h,
                            old.x.max(new.x) + h,
                            old.y.max(new.y) + h,
                            |j| around.push(j),
                        );
                        for j in around.drain(..) {
                            if state[j] != State::Resting {
                                continue;
                            }
                            let kj = (height_key(bed.grain(j).pose().y), j as u32);
                            let later = kj > (key, i as u32);
                            // After a move in lockstep nothing else touches it: every resting
                            // grain its test could involve but those resting on it was found
                            // out of reach or clear of the fall by its tangent line.
                            if (later && sweep_of.queued[j] == s)
                                || (!later && sweep_of.marked[j] == s)
                                || !(resting.touch[j].contains(&(i as u32))
                                    || !lockstep
                                        && bed.gap_before_move(i, j) <= closable
                                        && if resting.stable[j] {
                                            // A new contact matters to a stable grain only
                                            // when it supports it.
                                            bed.grain(j).supported_by(bed.grain(i), tol)
                                        } else {
                                            bed.grain(j).touches(bed.grain(i), tol)
                                        })
                            {
                                continue;
                            }
                            if later {
                                sweep_of.queued[j] = s;
                                queue.push(Reverse(kj));
                            } else {
                                sweep_of.marked[j] = s;
                                dirty.push(j);
                            }
                        }
                    }
                }
            }
            moves += falling;
            if !moved_any {
                return Ok((s, moves));
            }
        }

        // C. Grains that fell a full delta join the group if they are clear of everything
        // outside it; touching grains join together or not at all.
        for &i in &candidates {
            cand.is_candidate[i] = true;
            cand.rejected[i] = false;
        }
        edges.clear();
        for &i in &candidates {
            let first = edges.len();
            cand.evaluated[i] = s;
            let (cf, cm) = clearances(bed, i, &m, &mut bounds, &state, |j, lb| {
                if !cand.is_candidate[j] {
                    return false;
                }
                // Pairs of candidates: exact gaps only where they decide a rejection.
                if lb >= m.keep {
                    edges.push((j as u32, lb));
                    return true;
                }
                let first = |k: usize| (height_key(bed.grain(k).pose().y), k);
                let gap = if s == 0 && first(i) < first(j) {
                    // Before the first sweep nothing says that near candidates fall together:
                    // they do when the gap of the first visited (i), lowered by up to delta
                    // against the other, stays above the tolerance (above its tangent line).
                    // In that sweep each of the two moves through those relative positions.
                    let (g, u) = bed.grain(i).gap_dir(bed.grain(j));
                    if g - delta * u.y.max(0.0) <= tol + GAP_SLACK {
                        cand.rejected[i] = true;
                        cand.rejected[j] = true;
                    }
                    g
                } else {
                    bed.grain(i).gap(bed.grain(j))
                };
                edges.push((j as u32, gap));
                true
            });
            span[i] = (first, edges.len());
            cand.clear[i] = cf.min(cm);
            cand.clear_fixed[i] = cf;
            if cand.clear[i] < m.keep {
                cand.rejected[i] = true;
            }
        }
        // Rejection spreads along pairs closer than the joining margin (the pair relation
        // is symmetric: each candidate lists the others near it).
        spread.clear();
        spread.extend(candidates.iter().copied().filter(|&i| cand.rejected[i]));
        while let Some(r) = spread.pop() {
            let (a, b) = span[r];
            for &(q, gap) in &edges[a..b] {
                let q = q as usize;
                if gap < m.keep && !cand.rejected[q] {
                    cand.rejected[q] = true;
                    spread.push(q);
                }
            }
        }
        // Every candidate's clearance counts the rejected candidates near it too (for a
        // rejected one, this is what keeps it from being evaluated again too soon).
        for &i in &candidates {
            let (a, b) = span[i];
            for &(q, gap) in &edges[a..b] {
                if cand.rejected[q as usize] {
                    cand.clear[i] = cand.clear[i].min(gap);
                }
            }
        }
        // Grains joining before the first sweep were not tested, but their test in it would
        // give a full fall (that is what joining says): a virtual test at one clock reading,
        // before every visit of the first sweep, from which their streaks begin.
        if s == 0 {
            now += 1;
        }
        for &i in &candidates {
            cand.is_candidate[i] = false;
            if cand.rejected[i] {
                // Most grains refused before the first sweep lacked only the evidence of a
                // sweep: they come up again at its end.
                if s == 0 {
                    continue;
                }
                cand.rejections[i] = (cand.rejections[i] + 1).min(MAX_BACKOFF);
                cand.retry[i] = retry_after(s, cand.rejections[i]);
                continue;
            }
            cand.rejections[i] = 0;
            if s == 0 {
                streak[i] = now;
                tested_at[i] = now;
            }
            let pose = bed.grain(i).pose();
            bed.detach(i);
            state[i] = State::Falling;
            group.members += 1;
            group.pose[i] = pose;
            group.since[i] = s + 1;
            group.frame_y[i] = pose.y + delta * (s + 1) as f64;
            group.grid.insert(i, pose.x, group.frame_y[i]);
            kept.members[i].clear();
            group.schedule(i, s + 1 + m.sleep(cand.clear_fixed[i], cand.clear[i]));
        }
        candidates.clear();
        std::mem::swap(&mut awake, &mut next_awake);
        awake.retain(|&i| state[i] == State::Awake);
        next_awake.clear();
    }
    // Leave no grain detached, even on an error.
    for (i, st) in state.iter().enumerate() {
        if *st == State::Falling {
            let pose = group.pose_at(i, cap + 1, delta);
            bed.attach(i, pose);
        }
    }
    Err(Error::SweepCap { sweeps: cap })
}

/// The tangent line of a falling grain's gap to grain `j`, measured when the grain's centre
/// was at height `y`, in its streak of full falls that began at visit `streak`, and `j` had
/// last moved at clock `j_moved`: the gap is at least `gap - u_y (y - y')` at any lower
/// height `y'` of the same streak while `j` stays put.
#[derive(Clone, Copy, Debug)]
struct Tangent {
    j: u32,
    gap: f64,
    u_y: f64,
    y: f64,
    streak: u64,
    j_moved: u64,
}

/// True when grain `i`, falling a full delta at every visit of its streak (begun at visit
/// `streak`), can fall `delta` more without coming within the tolerance of grain `j`: from
/// the gap's tangent line along the fall, measured now or earlier in the streak while `j`
/// stayed put (`cache`, grain `i`'s lines).
fn tangent_clear<G: Grain>(
    bed: &Bed<G>,
    i: usize,
    j: usize,
    cache: &mut SmallVec<[Tangent; 2]>,
    streak: u64,
    delta: f64,
) -> bool {
    let y = bed.grain(i).pose().y;
    let j_moved = bed.moved_at(j);
    let clear = |t: &Tangent| t.gap - t.u_y.max(0.0) * (t.y - y + delta) > bed.tol() + GAP_SLACK;
    if let Some(t) = cache.iter().find(|t| t.j == j as u32)
        && t.streak == streak
        && t.j_moved == j_moved
        && clear(t)
    {
        return true;
    }
    let (gap, u) = bed.grain(i).gap_dir(bed.grain(j));
    let t = Tangent {
        j: j as u32,
        gap,
        u_y: u.y,
        y,
        streak,
        j_moved,
    };
    cache.retain(|c| c.j != j as u32 && c.streak == streak);
    cache.push(t);
    clear(&t)
}

/// Debug builds' audit of a rotating sample of 16 grains at the start of sweep `s`: a member
/// must be at least `keep` from everything outside the group, and due no later than a check
/// now would make it; any other grain must lie below the ceiling. (Release builds skip it;
/// the engine's results do not depend on it.)
#[cfg(debug_assertions)]
#[allow(clippy::too_many_arguments)]
fn audit<G: Grain>(
    bed: &mut Bed<G>,
    s: u64,
    state: &[State],
    group: &mut Group,
    ceiling: &Ceiling,
    m: &Margins,
    delta: f64,
    streak: &[u64],
    bounds: &mut Vec<(f64, u32)>,
) {
    for k in 0..16u64 {
        let i = ((s * 16 + k) % state.len() as u64) as usize;
        // Nothing outside the group reaches above the ceiling.
        assert!(
            state[i] == State::Falling || bed.grain(i).y_extent().1 <= ceiling.at(s),
            "grain {i} reaches {} above the ceiling at sweep {s}",
            bed.grain(i).y_extent().1 - ceiling.at(s)
        );
        if state[i] == State::Falling {
            let pose = group.pose_at(i, s, delta);
            bed.set_detached_pose(i, pose);
            let (cf, cm) = clearances(bed, i, m, bounds, state, |_, _| false);
            assert!(
                cf.min(cm) >= m.keep - GAP_SLACK,
                "member {i} is {} from the bed at sweep {s}",
                cf.min(cm)
            );
            // No later than a check now would schedule it: the sleeps' bounds only
            // loosen as the sweeps pass, unless something reschedules the member.
            let (_, fresh) = member_check(
                bed,
                i,
                pose,
                m,
                bounds,
                Outside::at(state, streak, ceiling, s),
                None,
            );
            let fresh = fresh.expect("a member within the margin was not checked");
            assert!(
                group.wake[i] <= s + fresh,
                "member {i} sleeps until sweep {}, but a check at sweep {s} gives {fresh} \
                 sweeps",
                group.wake[i]
            );
        }
    }
}

/// What a member's check knows of the grains outside the group: their states, the visit
/// since which each has fallen a full delta at every visit (`NEVER`: it has not), and the
/// [`Ceiling`] over them at this sweep.
#[derive(Clone, Copy)]
struct Outside<'a> {
    state: &'a [State],
    streak: &'a [u64],
    ceiling: f64,
    /// The sweep of the check.
    sweep: u64,
}

impl<'a> Outside<'a> {
    /// What a check at the start of sweep `s` knows.
    fn at(state: &'a [State], streak: &'a [u64], ceiling: &Ceiling, s: u64) -> Self {
        Outside {
            state,
            streak,
            ceiling: ceiling.at(s),
            sweep: s,
        }
    }
}

/// How a grain outside the group moves, as a member's check sees it: at rest, falling with
/// the member (it fell a full delta at its last visit), or moving otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Fixed,
    With,
    Moving,
}

/// A bound a member's check found on the member's gap to grain `j`: at least
/// `gap - rate (s - sweep)` at the start of any later sweep `s` while the member stays in
/// the group and, for a resting grain (`Kind::Fixed`), `j` has not moved since (`stamp`, its
/// move clock), for a grain falling with it (`Kind::With`), `j` is in the same streak of
/// full falls (`stamp`, the streak's start). For a moving grain it holds whatever `j` does:
/// no point outside the group moves faster than `approach - delta` per sweep.
#[derive(Clone, Copy, Debug)]
struct Line {
    j: u32,
    kind: Kind,
    stamp: u64,
    gap: f64,
    rate: f64,
    sweep: u64,
}

/// A member's check: its clearance to everything outside the group (at most `m.search`),
/// and the sweeps after which it must be checked again (`None`: it must leave, its
/// clearance is below `m.keep`).
///
/// A member falls straight down by `delta` per sweep. Its gap to a resting body or the
/// floor, which stay where they are, shrinks at first at the rate `u_y` of the gap's
/// direction ([`Grain::gap_dir`]); the gap of two convex bodies is a convex function of the
/// translation, so it stays above that tangent line: a member passing beside a resting
/// grain keeps its clearance. A moving body's points move at most `m.approach - delta`
/// per sweep and the gap is 1-Lipschitz in each body's points, so a gap to a moving body
/// shrinks at most at `delta u_y + m.approach - delta` per sweep.
/// Anything beyond the search radius may approach at `m.approach` per sweep, and is at
/// least the member's height above the ceiling (`outside.ceiling`) away. (A
/// resting body that starts moving reschedules the members near it.)
///
/// The member's pose in the bed is set to `pose` only when an exact gap is needed (its
/// circumcircle tells the rest).
fn member_check<G: Grain>(
    bed: &mut Bed<G>,
    i: usize,
    pose: Pose,
    m: &Margins,
    bounds: &mut Vec<(f64, u32)>,
    outside: Outside,
    mut lines: Option<&mut SmallVec<[Line; 4]>>,
) -> (f64, Option<u64>) {
    let d = m.delta;
    // Anything beyond the search radius may approach at `approach` per sweep, and is at
    // least the member's height above the ceiling away.
    // The circumcircle's lowest point.
    let low = pose.y - bed.grain(i).radius();
    let above = low - outside.ceiling;
    let mut sweeps = (m.search.max(above) - m.keep) / m.approach;
    if above >= m.search {
        // Everything outside the group lies under the ceiling: nothing within the search.
        bounds.clear();
    } else {
        bed.near_circles(i, pose.centre(), m.search, bounds);
    }
    // The floor's gap is at least the circumcircle's (and at most the ceiling's height); at
    // the search radius or more it cannot shorten the sleep.
    let mut posed = false;
    let floor = if low >= m.search {
        low
    } else {
        bed.set_detached_pose(i, pose);
        posed = true;
        -bed.grain(i).boundary_overlap(Boundary::Floor)
    };
    let mut clear = floor.min(m.search);
    sweeps = sweeps.min((floor - m.keep) / d);
    for &(lb, j) in bounds.iter() {
        let j = j as usize;
        // A moving grain that fell a full delta at its last visit falls with the member
        // until it does otherwise, which reschedules the member: their gap stays.
        let kind = match (outside.state[j] == State::Awake, outside.streak[j] != NEVER) {
            (false, _) => Kind::Fixed,
            (true, true) => Kind::With,
            (true, false) => Kind::Moving,
        };
        // Per sweep, the member's own fall closes the gap at most at `own u_y` (none against
        // a grain falling with it) and the moving grain's points `extra` more: at most at
        // `fastest` in all.
        let (own, extra, fastest) = match kind {
            Kind::Fixed => (d, 0.0, d),
            Kind::With => (0.0, 0.0, 0.0),
            Kind::Moving => (d, m.approach - d, m.approach),
        };
        // Its gap, at least lb, approaches at most at `fastest`: it can neither make the
        // member leave nor shorten its sleep.
        if lb >= m.keep && (lb - m.keep) / fastest >= sweeps {
            continue;
        }
        let stamp = match kind {
            Kind::Fixed => bed.moved_at(j),
            Kind::With => outside.streak[j],
            Kind::Moving => 0,
        };
        // An earlier check's bound that still holds and neither makes the member leave nor
        // shortens its sleep: no exact gap.
        let kept = lines.as_deref().and_then(|ls| {
            let k = ls.iter().position(|l| l.j == j as u32)?;
            Some((k, ls[k]))
        });
        if let Some((_, l)) = kept
            && (l.kind == Kind::Moving || (l.kind == kind && l.stamp == stamp))
        {
            let b = l.gap - l.rate * (outside.sweep - l.sweep) as f64;
            if b >= m.keep && (l.rate == 0.0 || (b - m.keep) / l.rate >= sweeps) {
                clear = clear.min(b);
                continue;
            }
        }
        if !posed {
            bed.set_detached_pose(i, pose);
            posed = true;
        }
        let (g, u) = bed.grain(i).gap_dir(bed.grain(j));
        clear = clear.min(g);
        // The gap stays above its tangent line along the fall (a convex function).
        let rate = own * u.y.max(0.0) + extra;
        if rate > 0.0 {
            sweeps = sweeps.min((g - m.keep) / rate);
        }
        if let Some(ls) = lines.as_deref_mut() {
            let line = Line {
                j: j as u32,
                kind,
                stamp,
                gap: g,
                rate,
                sweep: outside.sweep,
            };
            match kept {
                Some((k, _)) => ls[k] = line,
                None => ls.push(line),
            }
        }
    }
    if clear < m.keep {
        return (clear, None);
    }
    (clear, Some(sleep_for(sweeps)))
}

/// Clearances of grain `i` (not in the bed's grid), at most `m.probe`: to resting and base
/// grains and the floor, and to moving grains. Every grain near it goes first to `other`
/// (with its circle distance), which returns true when it takes that grain out of the
/// count. Exact gaps are computed nearest circle first, while they can matter: none once
/// a clearance is below `m.keep` (it is then an upper bound, below the margin).
fn clearances<G: Grain>(
    bed: &Bed<G>,
    i: usize,
    m: &Margins,
    bounds: &mut Vec<(f64, u32)>,
    state: &[State],
    mut other: impl FnMut(usize, f64) -> bool,
) -> (f64, f64) {
    let floor = bed.near_bounds(i, m.probe, bounds);
    let (mut cf, mut cm) = (floor.min(m.probe), m.probe);
    for &(lb, j) in bounds.iter() {
        let j = j as usize;
        // Below the margin the grain is refused, whatever the other gaps: no more of them.
        if other(j, lb) || cf.min(cm) < m.keep {
            continue;
        }
        let c = if state[j] == State::Awake {
            &mut cm
        } else {
            &mut cf
        };
        if lb < *c {
            *c = c.min(bed.grain(i).gap(bed.grain(j)));
        }
    }
    (cf, cm)
}
