//! Stages c and d: a tap (expansion, wall shake) and the pseudo-dynamics deposition (PMDM).
//!
//! After Manna & Khakhar (Phys. Rev. E 58, R5241, 1998) as used for disks by Pugnaloni,
//! Valluzzi & Valluzzi (Phys. Rev. E 73, 051302, 2006) and for pentagons by Vidales,
//! Pugnaloni & Ippolito (arXiv:0710.1612).

use crate::bed::{Bed, STOP_SHORT, Step};
use crate::error::{Error, Result};
use crate::geom::{Pose, v2};
use crate::grain::{Boundary, Grain};
use crate::rng::{Stream, stream};
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Parameters of tapping. Lengths in mean diameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TapParams {
    /// Expansion factor A > 1: y <- A y for every mobile grain (default 1.5).
    pub amplitude: f64,
    /// PMDM step: the longest fall, and the arc length of a roll, of one move (default 0.01).
    pub delta: f64,
    /// Sweep cap of one deposition; 0 = automatic (50 sweeps per delta of the bed's height
    /// after expansion, plus 10 000). Reaching it is an error, never a hang.
    pub max_sweeps: u64,
    /// Step noise f in [0, 1): each elementary move is at most delta (1 - f u) with u
    /// uniform on [0, 1) keyed by (seed, tap, sweep, grain). 0 (default) is the model's PMDM,
    /// in which every grain falls delta per sweep.
    #[serde(default)]
    pub step_noise: f64,
    /// Deposition engine (default: fast).
    #[serde(default)]
    pub engine: Engine,
}

/// How the PMDM is computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The plain sweep: every grain tested every sweep (resting grains only when a grain
    /// that could touch them moved, which gives the same result).
    Reference,
    /// As the reference, but grains falling freely together are moved as a rigid group
    /// that is not visited, and only grains near a change are tested (see
    /// [`crate::engine::event`]). Gives the reference's configurations (identical on every
    /// seeded run tested). With step noise the reference sweep is used. The default.
    #[default]
    Fast,
}

impl Default for TapParams {
    fn default() -> Self {
        TapParams {
            amplitude: 1.5,
            delta: 0.01,
            max_sweeps: 0,
            step_noise: 0.0,
            engine: Engine::Fast,
        }
    }
}

/// Largest amplitude accepted.
pub const MAX_AMPLITUDE: f64 = 100.0;

impl TapParams {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        if !(self.amplitude.is_finite() && self.amplitude > 1.0 && self.amplitude <= MAX_AMPLITUDE)
        {
            return Err(Error::param(
                "--amplitude",
                self.amplitude,
                format!("a number in (1, {MAX_AMPLITUDE}]"),
            ));
        }
        if !(self.delta.is_finite() && self.delta > 0.0 && self.delta <= 10.0) {
            return Err(Error::param("--delta", self.delta, "a number in (0, 10]"));
        }
        if !(self.step_noise.is_finite() && (0.0..1.0).contains(&self.step_noise)) {
            return Err(Error::param(
                "--step-noise",
                self.step_noise,
                "a number in [0, 1)",
            ));
        }
        Ok(())
    }
}

/// What one tap did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TapStats {
    /// Straight-up lifts that removed overlaps created by the expansion.
    pub lifts: u64,
    /// Wall-shake moves accepted.
    pub shake_accepted: u64,
    /// Wall-shake moves tried (one per grain touching a wall).
    pub shake_tried: u64,
    /// PMDM sweeps, the last one moving nothing.
    pub sweeps: u64,
    /// Elementary PMDM moves (falls and rolls).
    pub moves: u64,
}

/// Ids of the mobile grains sorted by centre height (ties by id).
fn by_height<G: Grain>(bed: &Bed<G>, order: &mut Vec<usize>) {
    if order.is_empty() {
        order.extend((0..bed.len()).filter(|&i| !bed.is_fixed(i)));
    }
    // Nearly sorted from one sweep to the next: the adaptive sort is close to linear.
    order.sort_by(|&a, &b| {
        bed.grain(a)
            .pose()
            .y
            .total_cmp(&bed.grain(b).pose().y)
            .then(a.cmp(&b))
    });
}

/// Stage c.1: y <- A y for every mobile grain, then, visiting grains in increasing height,
/// lifts any grain overlapping an already visited one (or the base) straight up until it
/// clears. Returns the number of lifts.
pub fn expand<G: Grain>(bed: &mut Bed<G>, amplitude: f64) -> u64 {
    let tol = bed.tol();
    for i in 0..bed.len() {
        if !bed.is_fixed(i) {
            let p = bed.grain(i).pose();
            bed.set_pose(i, Pose::new(p.x, p.y * amplitude, p.angle));
        }
    }
    let mut order = Vec::new();
    by_height(bed, &mut order);
    let mut visited: Vec<bool> = (0..bed.len()).map(|i| bed.is_fixed(i)).collect();
    let mut lifts = 0;
    for &i in &order {
        loop {
            let worst = bed
                .overlapping(i)
                .into_iter()
                .filter(|&(j, _)| visited[j])
                .map(|(j, _)| j)
                .min();
            let Some(j) = worst else { break };
            let lift = clearing_lift(bed.grain(i), bed.grain(j), tol);
            let p = bed.grain(i).pose();
            bed.set_pose(i, p.translated(v2(0.0, lift + STOP_SHORT * tol)));
            lifts += 1;
        }
        visited[i] = true;
    }
    lifts
}

/// Smallest straight-up translation that separates `a` from `b` (they overlap): cast `a`
/// down onto `b` from above both.
fn clearing_lift<G: Grain>(a: &G, b: &G, tol: f64) -> f64 {
    let h = b.y_extent().1 - a.y_extent().0 + 1.0;
    let mut above = a.clone();
    above.set_pose(a.pose().translated(v2(0.0, h)));
    match above.cast(b, v2(0.0, -1.0), h + 1.0, tol) {
        Some(t) => (h - t).max(0.0),
        None => h,
    }
}

/// Stage c.2: every mobile grain touching a wall gets one try at a move of U[0, A - 1]
/// towards the die's centre, kept only if it overlaps nothing; visited in increasing id.
/// Draws come from the tap's own stream `(seed, Tap, tap)`. Returns (accepted, tried).
pub fn shake<G: Grain>(bed: &mut Bed<G>, amplitude: f64, seed: u64, tap: u64) -> (u64, u64) {
    let mut rng = stream(seed, Stream::Tap, tap);
    let (tol, w) = (bed.tol(), bed.width());
    let (mut accepted, mut tried) = (0, 0);
    for i in 0..bed.len() {
        if bed.is_fixed(i) {
            continue;
        }
        let g = bed.grain(i);
        let left = g.contact_boundary(Boundary::LeftWall, tol).is_some();
        let right = g.contact_boundary(Boundary::RightWall(w), tol).is_some();
        if !(left || right) {
            continue;
        }
        tried += 1;
        let u = rng.random::<f64>() * (amplitude - 1.0);
        let p = g.pose();
        let towards = if p.x < 0.5 * w { 1.0 } else { -1.0 };
        bed.set_pose(i, p.translated(v2(towards * u, 0.0)));
        if bed.min_gap(i) < -tol {
            bed.set_pose(i, p);
        } else {
            accepted += 1;
        }
    }
    (accepted, tried)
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

/// The PMDM with optional step noise (see [`TapParams::step_noise`]).
pub fn pmdm_with<G: Grain>(
    bed: &mut Bed<G>,
    delta: f64,
    max_sweeps: u64,
    noise: Option<StepNoise>,
    engine: Engine,
) -> Result<(u64, u64)> {
    let cap = if max_sweeps > 0 {
        max_sweeps
    } else {
        10_000 + (50.0 * bed.top() / delta).ceil() as u64
    };
    if engine == Engine::Fast && noise.is_none_or(|n| n.fraction == 0.0) {
        return super::event::pmdm_fast(bed, delta, cap);
    }
    let n = bed.len();
    // Clock reading at which each grain was last found at rest (None: must be tested).
    let mut rested_at: Vec<Option<u64>> = vec![None; n];
    // The grains that could touch each resting grain, with their poses, when last tested.
    let mut rest_near: Vec<Vec<(u32, crate::geom::Pose)>> = vec![Vec::new(); n];
    let mut scratch = Vec::new();
    let mut order = Vec::new();
    let mut moves = 0u64;
    for sweep in 1..=cap {
        by_height(bed, &mut order);
        let mut moved_any = false;
        for &i in &order {
            if let Some(t) = rested_at[i] {
                if !bed.moved_near_since(i, t) {
                    continue;
                }
                // Something moved in the cells around: the test of a resting grain depends
                // only on its contacts, so if no grain that could touch it moved, nothing
                // changed.
                bed.near_poses(i, &mut scratch);
                if scratch == rest_near[i] {
                    rested_at[i] = Some(bed.clock());
                    continue;
                }
            }
            let limit = match noise {
                Some(n) if n.fraction > 0.0 => {
                    let u = crate::rng::keyed_uniform(
                        n.seed,
                        crate::rng::Stream::Step,
                        n.tap,
                        sweep,
                        i as u64,
                    );
                    delta * (1.0 - n.fraction * u)
                }
                _ => delta,
            };
            let before = bed.clock();
            let step = bed.step(i, Some(limit))?;
            match step {
                Step::Rest | Step::Wedged => {
                    rested_at[i] = Some(before);
                    bed.near_poses(i, &mut rest_near[i]);
                }
                Step::Fell(_) | Step::Rolled(_) => {
                    rested_at[i] = None;
                    moved_any = true;
                    moves += 1;
                }
            }
        }
        if !moved_any {
            return Ok((sweep, moves));
        }
    }
    Err(Error::SweepCap { sweeps: cap })
}

/// One whole tap: expansion with lifts, wall shake, PMDM deposition. `tap` numbers the tap
/// (from 1) and keys its random stream.
pub fn tap<G: Grain>(bed: &mut Bed<G>, p: &TapParams, seed: u64, tap: u64) -> Result<TapStats> {
    let lifts = expand(bed, p.amplitude);
    let (shake_accepted, shake_tried) = shake(bed, p.amplitude, seed, tap);
    let noise = StepNoise {
        fraction: p.step_noise,
        seed,
        tap,
    };
    let (sweeps, moves) = pmdm_with(bed, p.delta, p.max_sweeps, Some(noise), p.engine)?;
    Ok(TapStats {
        lifts,
        shake_accepted,
        shake_tried,
        sweeps,
        moves,
    })
}
