//! The resting-grain memo, one rule for both engines: a grain found at rest is found so
//! again, with the same supports, while its test's inputs are unchanged.
//!
//! A grain's elementary step reads its contacts alone (`Bed::step`): whether one
//! constrains it, whether support points straddle its centre, which pivot a roll would take
//! and what blocks it at once. Of a **stable** grain's contacts only those that give support
//! points count (a contact that constrains gives support), so its test can change only when
//! a grain that gave it support moves or a grain comes to give it support; a **wedged**
//! grain's test reads all its contacts, so it can change when a grain that touched it moves
//! or a grain comes to touch it. Contacts are functions of the two poses (the contact rule
//! included), so grains that did not move change nothing.
//!
//! [`RestMemo`] keeps, per grain found at rest, what its test read ([`RestMemo::record`]),
//! and says whether another grain's move may change it ([`RestMemo::may_change`]). The fast
//! engine asks when a grain moves, for the resting grains around it (`engine/event`); the
//! plain sweep asks when it picks a resting grain, for the grains near it that moved since
//! (`engine/tap/sweep.rs`).

use crate::bed::Bed;
use crate::grain::Grain;
use smallvec::SmallVec;

/// What the test of each grain found at rest read: the grains it touched (for a stable
/// grain, those that gave it support points), and whether it was stable.
pub(crate) struct RestMemo {
    touch: Vec<SmallVec<[u32; 6]>>,
    stable: Vec<bool>,
}

impl RestMemo {
    /// A memo of `n` grains, none recorded.
    pub(crate) fn new(n: usize) -> Self {
        RestMemo {
            touch: vec![SmallVec::new(); n],
            stable: vec![false; n],
        }
    }

    /// Records the test the bed's last step made of grain `j`, which found it at rest:
    /// stable (`Step::Rest`) or wedged.
    pub(crate) fn record<G: Grain>(&mut self, bed: &Bed<G>, j: usize, stable: bool) {
        self.stable[j] = stable;
        self.touch[j].clear();
        self.touch[j].extend(bed.last_contact_grains(stable));
    }

    /// Whether grain `k` was among what grain `j`'s last test read.
    #[inline]
    pub(crate) fn touched(&self, j: usize, k: usize) -> bool {
        self.touch[j].contains(&(k as u32))
    }

    /// Whether grain `k`, where it is now, touches grain `j` as `j`'s test would count it:
    /// gives it support (`j` stable) or touches it (`j` wedged); `tol` the contact tolerance.
    #[inline]
    pub(crate) fn counts_now<G: Grain>(&self, bed: &Bed<G>, j: usize, k: usize) -> bool {
        let (gj, gk) = (bed.grain(j), bed.grain(k));
        if self.stable[j] {
            gj.supported_by(gk, bed.tol())
        } else {
            gj.touches(gk, bed.tol())
        }
    }

    /// Whether a move of grain `k` to where it is now may change grain `j`'s test: `k` was
    /// among what the test read, or counts now.
    #[inline]
    pub(crate) fn may_change<G: Grain>(&self, bed: &Bed<G>, j: usize, k: usize) -> bool {
        self.touched(j, k) || self.counts_now(bed, j, k)
    }
}
