//! Stage C of a fast sweep: the grains that fell a full delta join the rigid group, when
//! they are clear of everything outside it (`docs/engine.md`).

use super::FastPmdm;
use super::checks::clearances;
use super::tracking::*;
use crate::geom::fall_gap_bound;
use crate::grain::Grain;

impl<G: Grain> FastPmdm<'_, G> {
    /// Stage C: the grains that fell a full delta join the group if they are clear of
    /// everything outside it; touching grains join together or not at all.
    pub(super) fn join(&mut self, s: u64) {
        self.evaluate_candidates(s);
        self.spread_rejections();
        self.admit(s);
    }

    /// Each candidate's clearances to everything outside the group, and its gaps to the
    /// other candidates near it; a candidate too close to a non-candidate is rejected.
    fn evaluate_candidates(&mut self, s: u64) {
        for &i in &self.ws.candidates {
            self.cand.is_candidate[i] = true;
            self.cand.rejected[i] = false;
        }
        self.ws.edges.clear();
        for &i in &self.ws.candidates {
            let first = self.ws.edges.len();
            self.cand.evaluated[i] = s;
            let (cf, cm) = clearances(
                self.bed,
                i,
                &self.m,
                &mut self.ws.bounds,
                &self.state,
                |j, lb| {
                    if !self.cand.is_candidate[j] {
                        return false;
                    }
                    // Pairs of candidates: exact gaps only where they decide a rejection.
                    if lb >= self.m.keep {
                        self.ws.edges.push((j as u32, lb));
                        return true;
                    }
                    let first = |k: usize| self.bed.visit_key(k);
                    let gap = if s == 0 && first(i) < first(j) {
                        // Before the first sweep nothing says that near candidates fall together:
                        // they do when the gap of the first visited (i), lowered by up to delta
                        // against the other, stays above the tolerance (above its tangent line).
                        // In that sweep each of the two moves through those relative positions.
                        let (g, u) = self.bed.grain(i).gap_dir(self.bed.grain(j));
                        if fall_gap_bound(g, u.y, self.delta) <= self.tol + GAP_SLACK {
                            self.cand.rejected[i] = true;
                            self.cand.rejected[j] = true;
                        }
                        g
                    } else {
                        self.bed.grain(i).gap(self.bed.grain(j))
                    };
                    self.ws.edges.push((j as u32, gap));
                    true
                },
            );
            self.span[i] = (first, self.ws.edges.len());
            self.cand.clear[i] = cf.min(cm);
            self.cand.clear_fixed[i] = cf;
            if self.cand.clear[i] < self.m.keep {
                self.cand.rejected[i] = true;
            }
        }
    }

    /// Rejection spreads along pairs of candidates closer than the joining margin.
    fn spread_rejections(&mut self) {
        // The pair relation is symmetric: each candidate lists the others near it.
        self.ws.spread.clear();
        self.ws.spread.extend(
            self.ws
                .candidates
                .iter()
                .copied()
                .filter(|&i| self.cand.rejected[i]),
        );
        while let Some(r) = self.ws.spread.pop() {
            let (a, b) = self.span[r];
            for &(q, gap) in &self.ws.edges[a..b] {
                let q = q as usize;
                if gap < self.m.keep && !self.cand.rejected[q] {
                    self.cand.rejected[q] = true;
                    self.ws.spread.push(q);
                }
            }
        }
        // Every candidate's clearance counts the rejected candidates near it too (for a
        // rejected one, this is what keeps it from being evaluated again too soon).
        for &i in &self.ws.candidates {
            let (a, b) = self.span[i];
            for &(q, gap) in &self.ws.edges[a..b] {
                if self.cand.rejected[q as usize] {
                    self.cand.clear[i] = self.cand.clear[i].min(gap);
                }
            }
        }
    }

    /// The candidates not rejected join the group; the rejected ones wait before they are
    /// evaluated again. Ends the sweep: the grains that moved are the next one's awake.
    fn admit(&mut self, s: u64) {
        // Grains joining before the first sweep were not tested, but their test in it would
        // give a full fall (that is what joining says): a virtual test at one clock reading,
        // before every visit of the first sweep, from which their streaks begin.
        if s == 0 {
            self.now += 1;
        }
        for &i in &self.ws.candidates {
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
        self.ws.candidates.clear();
        std::mem::swap(&mut self.awake, &mut self.next_awake);
        self.awake.retain(|&i| self.state[i] == State::Awake);
        self.next_awake.clear();
    }
}
