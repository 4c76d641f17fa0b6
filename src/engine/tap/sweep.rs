//! Stage d, the plain PMDM driver: sweeps in height order or of random picks, with step
//! noise, the memo of grains found at rest and the free-fall certificates; the fast
//! engine of height order is `engine/event`.

use super::params::Engine;
use crate::bed::{Bed, Step};
use crate::engine::event::Workspace;
use crate::engine::freefall::FreeFalls;
use crate::engine::rest::RestMemo;
use crate::error::{Error, Result};
use crate::grain::Grain;
use crate::rng::Stream;

/// Ids of the mobile grains sorted by centre height (ties by id).
pub(super) fn by_height<G: Grain>(bed: &Bed<G>, order: &mut Vec<usize>) {
    if order.is_empty() {
        order.extend((0..bed.len()).filter(|&i| !bed.is_fixed(i)));
    }
    bed.sort_by_visit(order);
}

/// Stage d: the PMDM. Sweeps repeat until one moves no grain; in each, the mobile grains are
/// visited in increasing centre height and each makes at most one move (a fall of at most
/// `delta`, or a roll of arc length `delta`), stopping exactly at the first new contact or at
/// release. Supports are recorded at rest; a resting grain is tested again every sweep.
///
/// A grain found at rest is re-tested only after something moved in the cells its contacts
/// come from: its test is a function of those poses alone, so skipping it changes nothing.
/// Returns (sweeps, moves).
pub fn pmdm<G: Grain>(bed: &mut Bed<G>, delta: f64, max_sweeps: u64) -> Result<(u64, u64)> {
    pmdm_with(bed, delta, max_sweeps, None, Engine::Reference)
}

/// Step noise of one deposition: its fraction f and the key of its draws.
#[derive(Clone, Copy, Debug)]
pub struct StepNoise {
    /// Fraction f in [0, 1).
    pub fraction: f64,
    /// Seed of the run.
    pub seed: u64,
    /// Tap number.
    pub tap: u64,
}

/// The PMDM with optional step noise (see [`super::TapParams::step_noise`]), in height order.
pub fn pmdm_with<G: Grain>(
    bed: &mut Bed<G>,
    delta: f64,
    max_sweeps: u64,
    noise: Option<StepNoise>,
    engine: Engine,
) -> Result<(u64, u64)> {
    pmdm_ordered(
        bed,
        delta,
        max_sweeps,
        noise,
        engine,
        None,
        &mut Workspace::new(),
    )
}

/// Key of the random picks of one random-order deposition: pick k of sweep s is keyed by
/// `(seed, Pick, tap, s, k)`.
#[derive(Clone, Copy, Debug)]
pub struct Picks {
    /// Seed of the run.
    pub seed: u64,
    /// Tap number.
    pub tap: u64,
}

/// The PMDM in height order (`picks: None`) or with random picks ([`super::PmdmOrder::Random`]).
/// The fast engine applies to height order without step noise, with the caller's buffers
/// `ws`; otherwise the plain sweep runs, whatever `engine` says.
pub fn pmdm_ordered<G: Grain>(
    bed: &mut Bed<G>,
    delta: f64,
    max_sweeps: u64,
    noise: Option<StepNoise>,
    engine: Engine,
    picks: Option<Picks>,
    ws: &mut Workspace,
) -> Result<(u64, u64)> {
    let cap = if max_sweeps > 0 {
        max_sweeps
    } else {
        // The float-to-integer cast saturates; the sum must not wrap.
        10_000u64.saturating_add((50.0 * bed.top() / delta).ceil() as u64)
    };
    let noisy = noise.is_some_and(|n| n.fraction > 0.0);
    if engine == Engine::Fast && !noisy && picks.is_none() {
        return crate::engine::event::pmdm_fast(bed, delta, cap, ws);
    }
    // The reference engine runs as the model states it, without the memos (the bed's query
    // memos, the skipping of grains found at rest): comparing it with the fast engine then
    // checks those too. The plain sweep behind random picks and step noise keeps them.
    let independent = engine == Engine::Reference;
    let mut rest = RestCache::new(bed.len());
    rest.enabled = !independent;
    rest.falls.enabled = !independent;
    if independent {
        bed.set_memo(false);
    }
    // The grains found at rest are skipped while no move near them marks the cells.
    bed.set_stamping(rest.enabled);
    let result = (|| -> Result<(u64, u64)> {
        let mut order = Vec::new();
        let mut moves = 0u64;
        let limit_of = |sweep: u64, i: usize| match noise {
            Some(n) if n.fraction > 0.0 => {
                let u = crate::rng::keyed_uniform(n.seed, Stream::Step, n.tap, sweep, i as u64);
                delta * (1.0 - n.fraction * u)
            }
            _ => delta,
        };
        let mobile: Vec<usize> = (0..bed.len()).filter(|&i| !bed.is_fixed(i)).collect();
        let mut picked: Vec<u32> = Vec::with_capacity(mobile.len());
        for sweep in 1..=cap {
            let mut moved_any = false;
            match picks {
                None => {
                    by_height(bed, &mut order);
                    for &i in &order {
                        if rest.visit(bed, i, limit_of(sweep, i))? {
                            moved_any = true;
                            moves += 1;
                        }
                    }
                    if !moved_any {
                        return Ok((sweep, moves));
                    }
                }
                Some(k) => {
                    let m = mobile.len();
                    let key = crate::rng::keyed_prefix(k.seed, Stream::Pick, k.tap, sweep);
                    // The sweep's picks drawn first, in one tight loop (the draws do not
                    // depend on the moves), then visited in their order.
                    picked.clear();
                    picked.extend((0..m as u64).map(|pick| {
                        let u = crate::rng::keyed_uniform_after(key, pick);
                        mobile[((u * m as f64) as usize).min(m - 1)] as u32
                    }));
                    for &i in &picked {
                        let i = i as usize;
                        if rest.visit(bed, i, limit_of(sweep, i))? {
                            moved_any = true;
                            moves += 1;
                        }
                    }
                    // A sweep of picks that moved nothing may have missed a grain that can move:
                    // the deposition ends only when every grain is checked to be at rest (and
                    // its supports recorded).
                    if !moved_any && rest.all_at_rest(bed, &mobile, delta)? {
                        return Ok((sweep, moves));
                    }
                }
            }
        }
        Err(Error::SweepCap { sweeps: cap })
    })();
    if independent {
        bed.set_memo(true);
    }
    bed.set_stamping(false);
    result
}

/// What the plain sweep knows of the grains found at rest: a resting grain's test is a
/// function of the poses of the grains that can touch it, so while none of them moved it
/// needs no new test.
struct RestCache {
    /// Whether a grain found at rest may be skipped (off for the reference engine: every
    /// grain is tested at every sweep, as the model states it).
    enabled: bool,
    /// Clock reading at which each grain was last found at rest (None: must be tested), and
    /// the cell of its centre ([`Bed::cell_of`]; a grain at rest stays put).
    rested_at: Vec<Option<(u64, Option<usize>)>>,
    /// The grains that could touch each resting grain, with their poses, when last tested.
    near: Vec<Vec<(u32, crate::geom::Pose)>>,
    scratch: Vec<(u32, crate::geom::Pose)>,
    /// What each resting grain's last test read (`engine/rest.rs`).
    memo: RestMemo,
    /// The free-fall certificates (off for the reference engine).
    falls: FreeFalls,
}

impl RestCache {
    fn new(n: usize) -> Self {
        RestCache {
            enabled: true,
            rested_at: vec![None; n],
            near: vec![Vec::new(); n],
            scratch: Vec::new(),
            memo: RestMemo::new(n),
            falls: FreeFalls::new(n),
        }
    }

    /// True when grain `i` was found at rest and no move since can change its test: nothing
    /// that could touch it moved, or what moved near it neither counted in its last test nor
    /// counts now (the memo's rule, `engine/rest.rs`).
    fn still_at_rest<G: Grain>(&mut self, bed: &mut Bed<G>, i: usize) -> bool {
        let Some((t, cell)) = self.rested_at[i].filter(|_| self.enabled) else {
            return false;
        };
        if !bed.moved_near_cell_since(cell, t) {
            return true;
        }
        bed.near_poses(i, &mut self.scratch);
        if self.scratch != self.near[i] {
            let (was, now) = (&self.near[i], &self.scratch);
            let pose_in = |list: &[(u32, crate::geom::Pose)], k: u32| {
                list.iter().find(|(j, _)| *j == k).map(|(_, p)| *p)
            };
            // A grain near it now that moved (or came near) and counts; one no longer near
            // that counted in its test.
            let moved_in = now.iter().any(|&(k, p)| {
                pose_in(was, k) != Some(p) && self.memo.may_change(bed, i, k as usize)
            });
            let left = || {
                was.iter()
                    .any(|&(k, _)| pose_in(now, k).is_none() && self.memo.touched(i, k as usize))
            };
            if moved_in || left() {
                return false;
            }
            std::mem::swap(&mut self.near[i], &mut self.scratch);
            // Debug builds check the skip against the step it saves: at rest again, with
            // the same supports (a step that does not move moves nothing and marks no cell).
            #[cfg(debug_assertions)]
            {
                let before = bed.supports(i).to_vec();
                let step = bed.step(i, Some(crate::tolerances::PROBE_MOVE));
                assert!(
                    matches!(step, Ok(Step::Rest | Step::Wedged)) && bed.supports(i) == before,
                    "grain {i}, skipped as at rest, steps {step:?}"
                );
            }
        }
        self.rested_at[i] = Some((bed.clock(), cell));
        true
    }

    /// A sweep's visit of grain `i`: nothing if it is known to be at rest, else one
    /// elementary move of at most `limit`. Returns whether it moved.
    fn visit<G: Grain>(&mut self, bed: &mut Bed<G>, i: usize, limit: f64) -> Result<bool> {
        if self.still_at_rest(bed, i) {
            return Ok(false);
        }
        if self.falls.try_fall(bed, i, limit) {
            return Ok(true);
        }
        Ok(self.step(bed, i, limit)?.moved())
    }

    /// One elementary move of grain `i` of at most `limit`, remembered if it rests.
    fn step<G: Grain>(&mut self, bed: &mut Bed<G>, i: usize, limit: f64) -> Result<Step> {
        let before = bed.clock();
        let step = bed.step(i, Some(limit))?;
        if step.moved() {
            self.rested_at[i] = None;
            self.falls
                .after_move(bed, i, limit, step == Step::Fell(limit));
        } else {
            self.rested_at[i] = Some((before, bed.cell_of(i)));
            self.memo.record(bed, i, step == Step::Rest);
            bed.near_poses(i, &mut self.near[i]);
        }
        Ok(step)
    }

    /// True when every grain of `mobile` is at rest; those not known to be are tested
    /// without moving them ([`Bed::is_at_rest`]) and, at rest, have their supports recorded.
    fn all_at_rest<G: Grain>(
        &mut self,
        bed: &mut Bed<G>,
        mobile: &[usize],
        delta: f64,
    ) -> Result<bool> {
        for &i in mobile {
            if self.still_at_rest(bed, i) {
                continue;
            }
            if !bed.is_at_rest(i) {
                return Ok(false);
            }
            let step = self.step(bed, i, delta)?;
            debug_assert!(!step.moved());
        }
        Ok(true)
    }
}
