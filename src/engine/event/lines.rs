//! The lines the fast engine keeps in place of exact gaps: tangent lines of a falling
//! grain's gaps, and the bounds a member's checks found (`docs/engine.md`).

use smallvec::SmallVec;

/// The tangent line of a falling grain's gap to grain `j`, measured when the grain's centre
/// was at height `y`, in its streak of full falls that began at visit `streak`, and `j` had
/// last moved at clock `j_moved`: the gap is at least `gap - u_y (y - y')` at any lower
/// height `y'` of the same streak while `j` stays put.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tangent {
    pub(super) j: u32,
    pub(super) gap: f64,
    pub(super) u_y: f64,
    pub(super) y: f64,
    pub(super) streak: u64,
    pub(super) j_moved: u64,
}

/// How a grain outside the group moves, as a member's check sees it: at rest, falling with
/// the member (it fell a full delta at its last visit), or moving otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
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
pub(super) struct Line {
    pub(super) j: u32,
    pub(super) kind: Kind,
    pub(super) stamp: u64,
    pub(super) gap: f64,
    pub(super) rate: f64,
    pub(super) sweep: u64,
}

/// The tangent lines the engine keeps in place of exact gaps: per grain, those of its gaps
/// to grains it falls past (see `tangent_clear`); per member, the bounds its checks found
/// on its gaps to grains outside the group.
pub(super) struct KeptLines {
    pub(super) tangents: Vec<SmallVec<[Tangent; 2]>>,
    pub(super) members: Vec<SmallVec<[Line; 4]>>,
}

impl KeptLines {
    pub(super) fn new(n: usize) -> Self {
        KeptLines {
            tangents: vec![SmallVec::new(); n],
            members: vec![SmallVec::new(); n],
        }
    }
}
