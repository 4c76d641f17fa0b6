//! The checks the fast PMDM makes: a member's clearance and sleep, a falling grain's
//! tangent lines, and the debug-only audit.

use super::lines::{Kind, Line, Tangent};
use super::tracking::*;
use crate::bed::Bed;
use crate::geom::{Pose, fall_gap_bound, fall_gap_rate};
use crate::grain::{Boundary, Grain};
use smallvec::SmallVec;

/// True when grain `i`, falling a full delta at every visit of its streak (begun at visit
/// `streak`), can fall `delta` more without coming within the tolerance of grain `j`: from
/// the gap's tangent line along the fall, measured now or earlier in the streak while `j`
/// stayed put (`cache`, grain `i`'s lines).
pub(super) fn tangent_clear<G: Grain>(
    bed: &Bed<G>,
    i: usize,
    j: usize,
    cache: &mut SmallVec<[Tangent; 2]>,
    streak: u64,
    delta: f64,
) -> bool {
    let y = bed.grain(i).pose().y;
    let j_moved = bed.moved_at(j);
    let clear = |t: &Tangent| fall_gap_bound(t.gap, t.u_y, t.y - y + delta) > bed.tol() + GAP_SLACK;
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
pub(super) fn audit<G: Grain>(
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
pub(super) struct Outside<'a> {
    pub(super) state: &'a [State],
    pub(super) streak: &'a [u64],
    pub(super) ceiling: f64,
    /// The sweep of the check.
    pub(super) sweep: u64,
}

impl<'a> Outside<'a> {
    /// What a check at the start of sweep `s` knows.
    pub(super) fn at(state: &'a [State], streak: &'a [u64], ceiling: &Ceiling, s: u64) -> Self {
        Outside {
            state,
            streak,
            ceiling: ceiling.at(s),
            sweep: s,
        }
    }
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
pub(super) fn member_check<G: Grain>(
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
        let rate = own * fall_gap_rate(u.y) + extra;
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
pub(super) fn clearances<G: Grain>(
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
