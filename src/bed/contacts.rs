//! The contact queries of a bed: which bodies touch a grain, with the memos that answer
//! them faster (the contacts of pairs that did not move, the gap bounds a roll carries
//! through its hand-overs), every answer the same as a fresh query's.

use super::state::{Bed, Owner};
use crate::grain::{Contact, Grain};
use crate::tolerances::GAP_SLACK;

impl<G: Grain> Bed<G> {
    /// Grains that may touch grain `i` now (centres in adjacent cells).
    pub(super) fn neighbours(&mut self, i: usize) -> Vec<usize> {
        let p = self.grains[i].pose();
        let h = self.grid.cell();
        self.near(p.x - h, p.y - h, p.x + h, p.y + h, i)
    }

    /// Every contact of grain `i` (grains and boundaries within the tolerance).
    pub fn contacts(&mut self, i: usize) -> Vec<(Owner, Contact)> {
        self.contacts_after(i, None)
    }

    /// [`Bed::contacts`] of grain `i` after its own move by [`Bed::step`] in which no point
    /// of it travelled farther than `reach` (diameters), when the contact query came just
    /// before that move: a neighbour whose gap was bounded then by more than `reach` and
    /// the tolerance is not touching now, and its bound less `reach` is kept without a
    /// contact test. The contacts are the same as [`Bed::contacts`] finds.
    pub(super) fn contacts_after(&mut self, i: usize, reach: Option<f64>) -> Vec<(Owner, Contact)> {
        let mut out = std::mem::take(&mut self.cache.contacts_buf);
        out.clear();
        let near = self.neighbours(i);
        let carried = self.carried_bounds(i, reach, &near);
        for j in self.cache.apart_ids.drain(..) {
            self.cache.apart[j as usize] = f64::NEG_INFINITY;
        }
        self.cache.apart_of = i;
        self.cache.apart_before = usize::MAX;
        let g = &self.grains[i];
        // Contacts are functions of the two poses: while grain i has not moved since the
        // last call, a neighbour that has not moved either has the contact found then.
        let then = self.cache.contacts_at[i];
        let still = self.cache.memo && then != 0 && self.moved_at[i] <= then;
        let last = &self.cache.last_contacts[i];
        let skip = self.tol + GAP_SLACK;
        for (k, &j) in near.iter().enumerate() {
            if let Some(&lb) = carried.get(k)
                && lb > skip
            {
                self.cache.apart[j] = lb;
                self.cache.apart_ids.push(j as u32);
                continue;
            }
            if still && self.moved_at[j] <= then {
                if let Some(c) = last.iter().find(|(o, _)| *o == Owner::Grain(j)) {
                    out.push(*c);
                }
                continue;
            }
            match g.contact_bounded(&self.grains[j], self.tol) {
                (Some(mut c), _) => {
                    self.apply_rule(g, &self.grains[j], &mut c);
                    out.push((Owner::Grain(j), c))
                }
                (None, lb) => {
                    self.cache.apart[j] = lb;
                    self.cache.apart_ids.push(j as u32);
                }
            }
        }
        self.cache.near_buf = near;
        self.cache.carried_buf = carried;
        if still {
            out.extend(last.iter().filter(|(o, _)| !matches!(o, Owner::Grain(_))));
        } else {
            let (centre, r) = (g.pose().centre(), g.radius());
            for o in [Owner::Floor, Owner::Left, Owner::Right] {
                let b = o.boundary(self.width).unwrap();
                // Its circle out of reach: no contact.
                if b.distance(centre) - r > self.tol + GAP_SLACK {
                    continue;
                }
                if let Some(c) = g.contact_boundary(b, self.tol) {
                    out.push((o, c));
                }
            }
        }
        self.cache.contacts_at[i] = self.clock;
        let keep = &mut self.cache.last_contacts[i];
        keep.clear();
        keep.extend_from_slice(&out);
        out
    }

    /// The gap bounds of grain `i` to the neighbours `near` that [`Bed::contacts_after`] may
    /// keep, by position in `near`: those of the contact query just before the grain's own
    /// move, less `reach`; none without `reach`, with the memos off, or when that query did
    /// not come just before the move. Read before the query clears them.
    fn carried_bounds(&mut self, i: usize, reach: Option<f64>, near: &[usize]) -> Vec<f64> {
        let mut carried = std::mem::take(&mut self.cache.carried_buf);
        carried.clear();
        if let Some(d) = reach
            && self.cache.memo
            && self.cache.apart_before == i
        {
            carried.extend(near.iter().map(|&j| self.cache.apart[j] - d));
        }
        carried
    }
}
