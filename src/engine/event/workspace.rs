//! The fast engine's buffers, owned by its caller.

use super::tracking::{WHEEL, WHEEL_SLOT};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The buffers one fast deposition fills and empties again, and the wheel of its scheduled
/// checks. A caller that deposits many times (a run's taps) keeps one and passes it to each
/// deposition, which then allocates none of them; results do not depend on what a workspace
/// held before (each deposition starts by clearing it).
#[derive(Debug, Default)]
pub struct Workspace {
    /// The sweep's order: the grains visited from its start, sorted, and those a move
    /// queues later in it (resting grains it touched, higher up), merged in by height.
    pub(super) order: Vec<(u64, u32)>,
    pub(super) queue: BinaryHeap<Reverse<(u64, u32)>>,
    /// Grains that may join the group of free fallers at the sweep's end.
    pub(super) candidates: Vec<usize>,
    /// Members due for a check, and whether the check was scheduled.
    pub(super) check: Vec<(usize, bool)>,
    /// Candidates' pair gaps, `span[i]` locating grain i's.
    pub(super) edges: Vec<(u32, f64)>,
    pub(super) spread: Vec<usize>,
    pub(super) bounds: Vec<(f64, u32)>,
    pub(super) touched: Vec<(usize, f64)>,
    pub(super) around: Vec<usize>,
    /// The wheel's slots, their room kept between depositions (empty while one runs).
    wheel: Vec<Vec<(u64, u32)>>,
}

impl Workspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Empties every buffer, keeping its room.
    pub(super) fn clear(&mut self) {
        self.order.clear();
        self.queue.clear();
        self.candidates.clear();
        self.check.clear();
        self.edges.clear();
        self.spread.clear();
        self.bounds.clear();
        self.touched.clear();
        self.around.clear();
    }

    /// An empty wheel of [`WHEEL`] slots: the one kept from the last deposition, else a new
    /// one.
    pub(super) fn take_wheel(&mut self) -> Vec<Vec<(u64, u32)>> {
        let mut wheel = std::mem::take(&mut self.wheel);
        if wheel.len() == WHEEL {
            wheel.iter_mut().for_each(Vec::clear);
        } else {
            wheel = (0..WHEEL).map(|_| Vec::with_capacity(WHEEL_SLOT)).collect();
        }
        wheel
    }

    /// Keeps `wheel` for the next deposition.
    pub(super) fn keep_wheel(&mut self, wheel: Vec<Vec<(u64, u32)>>) {
        self.wheel = wheel;
    }
}
