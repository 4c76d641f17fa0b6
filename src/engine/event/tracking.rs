//! What the fast PMDM tracks between sweeps: the margins, the ceiling, the free-falling
//! group, and per grain its candidacy, its rest and the tangent lines kept for it.

use crate::bed::Bed;
use crate::geom::{Pose, lowered};
use crate::grain::Grain;
use crate::grid::Grid;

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
    pub(super) fn could_join(&self, clear: f64, then: u64, now: u64) -> bool {
        clear + self.approach * (now - then) as f64 >= self.keep
    }

    /// Sweeps after which a member must be checked again, from its clearances (at least
    /// `keep`) to resting bodies and the floor, `fixed`, which it approaches by `delta` per
    /// sweep, and to moving ones, `moving`, which approach by at most `approach`. Anything
    /// beyond the search radius may be moving.
    pub(super) fn sleep(&self, fixed: f64, moving: f64) -> u64 {
        let d = self.delta;
        sleep_for(
            ((fixed.min(self.search) - self.keep) / d)
                .min((moving.min(self.search) - self.keep) / self.approach),
        )
    }
}

/// How far (diameters) the clearance searches reach beyond [`Margins::keep`] (1/2).
pub(super) const SEARCH_BEYOND_KEEP: f64 = 0.5;

/// How far (diameters) a candidate's clearance search reaches beyond [`Margins::keep`]
/// (1/10).
pub(super) const PROBE_BEYOND_KEEP: f64 = 0.1;

/// Sweeps until the next check of a member that keeps its margin for `sweeps` more sweep
/// starts (the whole part of it; at least one).
pub(super) fn sleep_for(sweeps: f64) -> u64 {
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
pub(super) const CEILING_HEADROOM: f64 = 1.0;

/// Sweeps between the recomputations that lower the ceiling (8, the cheapest of the values
/// tried: `docs/engine.md`).
pub(super) const CEILING_EVERY: u64 = 8;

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
pub(super) struct Ceiling {
    pub(super) base: f64,
    pub(super) since: u64,
    pub(super) rise: f64,
}

impl Ceiling {
    pub(super) fn at(&self, s: u64) -> f64 {
        self.base + self.rise * (s - self.since) as f64
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum State {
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
pub(super) const MAX_BACKOFF: u32 = 8;

/// Added to the margins and subtracted from the gaps they are compared with, so that a
/// gap's rounding error never lets a member come closer than its margin.
pub(super) use crate::tolerances::GAP_SLACK;

/// The wait (sweeps) after a candidate's first refusal: 8.
pub(super) const BACKOFF_FIRST: u64 = 8;

/// The refusals in a row a member leaving the group counts as (4: it is not evaluated
/// before the next multiple of 64 sweeps; the values tried are in `docs/engine.md`).
pub(super) const LEAVER_REFUSALS: u32 = 4;

/// The first sweep after `s` at which a candidate refused `refusals` times in a row is
/// evaluated again: the next multiple of its wait, so that touching grains, which join
/// together or not at all, come up together again however their waits differ.
pub(super) fn retry_after(s: u64, refusals: u32) -> u64 {
    let wait = (BACKOFF_FIRST / 2) << refusals;
    (s / wait + 1) * wait
}

/// No visit: the grain is not falling in lockstep.
pub(super) const NEVER: u64 = u64::MAX;

/// Group bookkeeping: a member's pose was `pose` at the start of sweep `since`; its position
/// in the group's own grid is `(x, y + delta * since)`.
pub(super) struct Group {
    pub(super) grid: Grid,
    pub(super) pose: Vec<Pose>,
    pub(super) since: Vec<u64>,
    pub(super) frame_y: Vec<f64>,
    pub(super) wake: Vec<u64>,
    /// Scheduled checks `(sweep, member)`, in the slot of the sweep modulo [`WHEEL`]; an
    /// entry is stale when the member's `wake` has changed since.
    pub(super) wheel: Vec<Vec<(u64, u32)>>,
    pub(super) members: usize,
}

/// Slots of the members' schedule (a timing wheel): a check due `WHEEL` or more sweeps
/// ahead waits in its slot through the earlier turns. Most sleeps are shorter.
pub(super) const WHEEL: usize = 1024;

/// Room made in each slot of the wheel at the start (entries): most slots never grow past
/// it (a steady pentagon tap schedules about 12 000 checks).
pub(super) const WHEEL_SLOT: usize = 16;

impl Group {
    pub(super) fn schedule(&mut self, i: usize, at: u64) {
        self.wake[i] = at;
        self.wheel[at as usize % WHEEL].push((at, i as u32));
    }

    /// Moves into `out` the members due for a check at sweep `s` (every slot is taken at
    /// its sweep, so none is overdue), dropping stale entries.
    pub(super) fn due(&mut self, s: u64, out: &mut Vec<(usize, bool)>) {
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
    pub(super) fn near<G: Grain>(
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
    pub(super) fn pose_at(&mut self, i: usize, s: u64, delta: f64) -> Pose {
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

/// The sweep in which each grain was last queued, visited, or marked dirty.
pub(super) struct SweepMarks {
    pub(super) queued: Vec<u64>,
    pub(super) visited: Vec<u64>,
    pub(super) marked: Vec<u64>,
}

impl SweepMarks {
    pub(super) fn new(n: usize) -> Self {
        SweepMarks {
            queued: vec![0; n],
            visited: vec![0; n],
            marked: vec![0; n],
        }
    }
}

/// What the fast engine knows of the grains that may join the group: per grain, whether it
/// is a candidate now and whether it was refused, its clearance to everything outside the
/// group (and to resting bodies and the floor alone) when last evaluated and the sweep of
/// that evaluation, and its refusals in a row with the sweep before which it is not
/// evaluated again (twice as long after each refusal: most would be refused again, near the
/// landing front, and joining later changes no result, only the cost).
pub(super) struct Candidates {
    pub(super) is_candidate: Vec<bool>,
    pub(super) rejected: Vec<bool>,
    pub(super) clear: Vec<f64>,
    pub(super) clear_fixed: Vec<f64>,
    pub(super) evaluated: Vec<u64>,
    pub(super) rejections: Vec<u32>,
    pub(super) retry: Vec<u64>,
}

impl Candidates {
    pub(super) fn new(n: usize) -> Self {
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
