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

/// The fast PMDM's state through one deposition: the bed, the margins, the group, and what
/// the engine tracks of every grain. One method per stage of a sweep.
struct FastPmdm<'b, G: Grain> {
    bed: &'b mut Bed<G>,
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
    resting: Resting,
    awake: Vec<usize>,
    next_awake: Vec<usize>,
    dirty: Vec<usize>,
    sweep_of: SweepMarks,
    /// The sweep's order: the grains visited from its start, sorted, and those a move
    /// queues later in it (resting grains it touched, higher up), merged in by height.
    order: Vec<(u64, u32)>,
    queue: BinaryHeap<Reverse<(u64, u32)>>,
    candidates: Vec<usize>,
    check: Vec<(usize, bool)>,
    moves: u64,
    /// Visit clock; for each grain the visit since which it has fallen a full delta at
    /// every visit (NEVER: it has not), and the visit of its last test.
    now: u64,
    streak: Vec<u64>,
    tested_at: Vec<u64>,
    cand: Candidates,
    edges: Vec<(u32, f64)>,
    span: Vec<(usize, usize)>,
    spread: Vec<usize>,
    bounds: Vec<(f64, u32)>,
    touched: Vec<(usize, f64)>,
    around: Vec<usize>,
    kept: KeptLines,
    ceiling: Ceiling,
}

impl<'b, G: Grain> FastPmdm<'b, G> {
    fn new(bed: &'b mut Bed<G>, delta: f64) -> Self {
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
            wheel: Group::wheel(),
            members: 0,
        };
        let resting = Resting::new(n);
        let awake: Vec<usize> = (0..n).filter(|&i| !bed.is_fixed(i)).collect();
        let next_awake: Vec<usize> = Vec::new();
        let dirty: Vec<usize> = Vec::new();
        let sweep_of = SweepMarks::new(n);
        // The sweep's order: the grains visited from its start, sorted, and those a move queues
        // later in it (resting grains it touched, higher up), merged in by height.
        let order: Vec<(u64, u32)> = Vec::new();
        let queue: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
        let candidates: Vec<usize> = Vec::new();
        let check: Vec<(usize, bool)> = Vec::new();
        let moves = 0u64;
        // Visit clock; for each grain the visit since which it has fallen a full delta at every
        // visit (NEVER: it has not), and the visit of its last test.
        let now = 0u64;
        let streak = vec![NEVER; n];
        let tested_at = vec![0u64; n];
        let cand = Candidates::new(n);
        let edges: Vec<(u32, f64)> = Vec::new();
        let span = vec![(0usize, 0usize); n];
        let spread: Vec<usize> = Vec::new();
        let bounds: Vec<(f64, u32)> = Vec::new();
        let touched: Vec<(usize, f64)> = Vec::new();
        let around: Vec<usize> = Vec::new();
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
        FastPmdm {
            bed,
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
            order,
            queue,
            candidates,
            check,
            moves,
            now,
            streak,
            tested_at,
            cand,
            edges,
            span,
            spread,
            bounds,
            touched,
            around,
            kept,
            ceiling,
        }
    }

    /// Before the first sweep every mobile grain is a candidate: those clear of everything
    /// join at once (they would fall a full delta in it) and are never tested in it.
    fn seed(&mut self) {
        self.candidates.extend(self.awake.iter().copied());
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
        self.group.due(s, &mut self.check);
        while let Some((i, scheduled)) = self.check.pop() {
            if self.state[i] != State::Falling {
                continue;
            }
            let pose = self.group.pose_at(i, s, self.delta);
            let (gap, sleep) = member_check(
                self.bed,
                i,
                pose,
                &self.m,
                &mut self.bounds,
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
                        self.check.push((j, false));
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
                &mut self.touched,
            );
            for &(j, d) in &self.touched {
                if d < self.m.keep {
                    self.check.push((j, false));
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
        // B. The sweep over the visited grains, in increasing height at the sweep's start.
        self.queue.clear();
        self.order.clear();
        for &i in self.awake.iter().chain(self.dirty.iter()) {
            if self.sweep_of.queued[i] != s && self.state[i] != State::Falling {
                self.sweep_of.queued[i] = s;
                self.order
                    .push((height_key(self.bed.grain(i).pose().y), i as u32));
            }
        }
        self.order.sort_unstable();
        let mut next = 0;
        self.dirty.clear();
        self.awake.clear();
        let mut moved_any = falling > 0;
        loop {
            // The lower of the two heads.
            let from_queue = self
                .queue
                .peek()
                .is_some_and(|Reverse(b)| self.order.get(next).is_none_or(|a| b < a));
            let (key, i) = if from_queue {
                self.queue.pop().expect("peeked").0
            } else if let Some(&a) = self.order.get(next) {
                next += 1;
                a
            } else {
                break;
            };
            let i = i as usize;
            // `queued` lets each grain into the sweep's order once.
            debug_assert!(
                self.sweep_of.visited[i] != s,
                "grain {i} visited twice in sweep {s}"
            );
            self.sweep_of.visited[i] = s;
            self.now += 1;
            let old = self.bed.grain(i).pose();
            let was_resting = self.state[i] == State::Resting;
            // Lockstep: when it and every grain its test could involve have fallen a full
            // delta at every visit since its last test, its surroundings are those of that
            // test translated, and so is the result. Grains out of reach do not count, nor
            // grains its fall by delta cannot bring within the tolerance (the gap stays
            // above its tangent line), unless resting on it. Nor do grains for which the
            // test's own part for the pair finds no contact that constrains it and no
            // impact in the fall (grains it slides past, or that rest on it: those are
            // then told of its move, as after a test).
            let t0 = self.tested_at[i];
            let mut carries = false;
            let lockstep = self.streak[i] <= t0
                && self
                    .bed
                    .circle_region_all(i, self.delta, self.out_of_reach, |j| {
                        if self.streak[j] <= t0 || self.bed.circle_gap(i, j) > self.out_of_reach {
                            return true;
                        }
                        if !self.resting.touch[j].contains(&(i as u32)) {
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
                // Its frame position; members may have fallen this sweep already
                // (delta), and both move until the sweep ends (approach).
                let fy = old.y + self.delta * s as f64;
                self.group
                    .near(self.bed, i, old.x, fy, &self.m, &mut self.touched);
                for &(j, d) in &self.touched {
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
            match step {
                Step::Rest | Step::Wedged => {
                    // A stable grain's test depends on its supporting contacts alone; a
                    // wedged grain's rolls on all of them.
                    self.state[i] = State::Resting;
                    self.resting.stable[i] = step == Step::Rest;
                    self.resting.touch[i].clear();
                    self.resting.touch[i]
                        .extend(self.bed.last_contact_grains(self.resting.stable[i]));
                }
                Step::Fell(_) | Step::Rolled(_) => {
                    moved_any = true;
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
                        self.candidates.push(i);
                    }
                    // Resting grains it touched before or touches now: their test depends
                    // on their contacts alone. Visited later in this sweep if they come
                    // after it in the order, else in the next. (After a move in lockstep,
                    // none but those resting on it: it touches nothing new.)
                    if lockstep && !carries {
                        continue;
                    }
                    // One query covers the grains around both places, each once.
                    let new = self.bed.grain(i).pose();
                    let h = self.bed.cell();
                    self.bed.for_each_in(
                        old.x.min(new.x) - h,
                        old.y.min(new.y) - h,
                        old.x.max(new.x) + h,
                        old.y.max(new.y) + h,
                        |j| self.around.push(j),
                    );
                    for j in self.around.drain(..) {
                        if self.state[j] != State::Resting {
                            continue;
                        }
                        let kj = (height_key(self.bed.grain(j).pose().y), j as u32);
                        let later = kj > (key, i as u32);
                        // After a move in lockstep nothing else touches it: every resting
                        // grain its test could involve but those resting on it was found
                        // out of reach or clear of the fall by its tangent line.
                        if (later && self.sweep_of.queued[j] == s)
                            || (!later && self.sweep_of.marked[j] == s)
                            || !(self.resting.touch[j].contains(&(i as u32))
                                || !lockstep
                                    && self.bed.gap_before_move(i, j) <= self.closable
                                    && if self.resting.stable[j] {
                                        // A new contact matters to a stable grain only
                                        // when it supports it.
                                        self.bed.grain(j).supported_by(self.bed.grain(i), self.tol)
                                    } else {
                                        self.bed.grain(j).touches(self.bed.grain(i), self.tol)
                                    })
                        {
                            continue;
                        }
                        if later {
                            self.sweep_of.queued[j] = s;
                            self.queue.push(Reverse(kj));
                        } else {
                            self.sweep_of.marked[j] = s;
                            self.dirty.push(j);
                        }
                    }
                }
            }
        }
        self.moves += falling;
        Ok(moved_any)
    }

    /// Stage C: the grains that fell a full delta join the group if they are clear of
    /// everything outside it; touching grains join together or not at all.
    fn join(&mut self, s: u64) {
        // C. Grains that fell a full delta join the group if they are clear of everything
        // outside it; touching grains join together or not at all.
        for &i in &self.candidates {
            self.cand.is_candidate[i] = true;
            self.cand.rejected[i] = false;
        }
        self.edges.clear();
        for &i in &self.candidates {
            let first = self.edges.len();
            self.cand.evaluated[i] = s;
            let (cf, cm) = clearances(
                self.bed,
                i,
                &self.m,
                &mut self.bounds,
                &self.state,
                |j, lb| {
                    if !self.cand.is_candidate[j] {
                        return false;
                    }
                    // Pairs of candidates: exact gaps only where they decide a rejection.
                    if lb >= self.m.keep {
                        self.edges.push((j as u32, lb));
                        return true;
                    }
                    let first = |k: usize| (height_key(self.bed.grain(k).pose().y), k);
                    let gap = if s == 0 && first(i) < first(j) {
                        // Before the first sweep nothing says that near candidates fall together:
                        // they do when the gap of the first visited (i), lowered by up to delta
                        // against the other, stays above the tolerance (above its tangent line).
                        // In that sweep each of the two moves through those relative positions.
                        let (g, u) = self.bed.grain(i).gap_dir(self.bed.grain(j));
                        if g - self.delta * u.y.max(0.0) <= self.tol + GAP_SLACK {
                            self.cand.rejected[i] = true;
                            self.cand.rejected[j] = true;
                        }
                        g
                    } else {
                        self.bed.grain(i).gap(self.bed.grain(j))
                    };
                    self.edges.push((j as u32, gap));
                    true
                },
            );
            self.span[i] = (first, self.edges.len());
            self.cand.clear[i] = cf.min(cm);
            self.cand.clear_fixed[i] = cf;
            if self.cand.clear[i] < self.m.keep {
                self.cand.rejected[i] = true;
            }
        }
        // Rejection spreads along pairs closer than the joining margin (the pair relation
        // is symmetric: each candidate lists the others near it).
        self.spread.clear();
        self.spread.extend(
            self.candidates
                .iter()
                .copied()
                .filter(|&i| self.cand.rejected[i]),
        );
        while let Some(r) = self.spread.pop() {
            let (a, b) = self.span[r];
            for &(q, gap) in &self.edges[a..b] {
                let q = q as usize;
                if gap < self.m.keep && !self.cand.rejected[q] {
                    self.cand.rejected[q] = true;
                    self.spread.push(q);
                }
            }
        }
        // Every candidate's clearance counts the rejected candidates near it too (for a
        // rejected one, this is what keeps it from being evaluated again too soon).
        for &i in &self.candidates {
            let (a, b) = self.span[i];
            for &(q, gap) in &self.edges[a..b] {
                if self.cand.rejected[q as usize] {
                    self.cand.clear[i] = self.cand.clear[i].min(gap);
                }
            }
        }
        // Grains joining before the first sweep were not tested, but their test in it would
        // give a full fall (that is what joining says): a virtual test at one clock reading,
        // before every visit of the first sweep, from which their streaks begin.
        if s == 0 {
            self.now += 1;
        }
        for &i in &self.candidates {
            self.cand.is_candidate[i] = false;
            if self.cand.rejected[i] {
                // Most grains refused before the first sweep lacked only the evidence of a
                // sweep: they come up again at its end.
                if s == 0 {
                    continue;
                }
                self.cand.rejections[i] = (self.cand.rejections[i] + 1).min(MAX_BACKOFF);
                self.cand.retry[i] = retry_after(s, self.cand.rejections[i]);
                continue;
            }
            self.cand.rejections[i] = 0;
            if s == 0 {
                self.streak[i] = self.now;
                self.tested_at[i] = self.now;
            }
            let pose = self.bed.grain(i).pose();
            self.bed.detach(i);
            self.state[i] = State::Falling;
            self.group.members += 1;
            self.group.pose[i] = pose;
            self.group.since[i] = s + 1;
            self.group.frame_y[i] = pose.y + self.delta * (s + 1) as f64;
            self.group.grid.insert(i, pose.x, self.group.frame_y[i]);
            self.kept.members[i].clear();
            self.group.schedule(
                i,
                s + 1 + self.m.sleep(self.cand.clear_fixed[i], self.cand.clear[i]),
            );
        }
        self.candidates.clear();
        std::mem::swap(&mut self.awake, &mut self.next_awake);
        self.awake.retain(|&i| self.state[i] == State::Awake);
        self.next_awake.clear();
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
pub fn pmdm_fast<G: Grain>(bed: &mut Bed<G>, delta: f64, cap: u64) -> Result<(u64, u64)> {
    let mut e = FastPmdm::new(bed, delta);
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
                &mut e.bounds,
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
