//! Stages c and d: a tap (expansion, wall shake) and the pseudo-dynamics deposition (PMDM).
//!
//! After Manna & Khakhar (Phys. Rev. E 58, R5241, 1998) as used for disks by Pugnaloni,
//! Valluzzi & Valluzzi (Phys. Rev. E 73, 051302, 2006) and for pentagons by Vidales,
//! Pugnaloni & Ippolito (arXiv:0710.1612).

use super::freefall::FreeFalls;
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
    /// PMDM step: the longest fall, and the arc length of a roll, of one move (diameters, in
    /// [`MIN_DELTA`, `MAX_DELTA`]; default [`DEFAULT_DELTA`], 0.04).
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
    /// Where a tap's randomness comes from: the PMDM's order, the horizontal noise, the
    /// wall gap (defaults: the paper's protocol as written; see [`TapModel`]).
    #[serde(default)]
    pub model: TapModel,
}

/// The order in which a PMDM sweep visits the grains.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PmdmOrder {
    /// Every mobile grain once per sweep, in increasing centre height (ties by id). Free
    /// grains then fall in lockstep, exactly `delta` per sweep.
    Height,
    /// N picks with replacement per sweep (N the number of mobile grains), pick k of sweep s
    /// of tap t being grain `floor(u N)` with u keyed by (seed, [`Stream::Pick`], t, s, k), as
    /// in Manna & Khakhar's pseudo-dynamics. A grain moves 0, 1, 2, ... times per sweep.
    /// The deposition ends after a sweep that moved nothing once every grain is checked to
    /// be at rest. The default (chosen at 1000 grains by the criterion of
    /// `figures/protocols/README.md`): grains falling together drift apart by about
    /// sqrt(H delta) over a fall of height H, which is how the amplitude changes arching.
    #[default]
    Random,
}

/// Which grains get a horizontal random move after the expansion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum XNoise {
    /// The paper's wall shake only, as written: grains touching a wall try a move of
    /// U[0, A - 1] towards the die's centre. The default. Under the height-order PMDM disk
    /// beds then reach a fixed point of the tap.
    #[default]
    Wall,
    /// The wall shake, then every mobile grain one try at a move of
    /// U[-w (A - 1), w (A - 1)] (w = [`TapModel::x_noise_width`]), in increasing id, kept only
    /// if it overlaps nothing (the former default `height+all(0.5)`, [`TapModel::height_all`]).
    All,
}

/// The sources of randomness of a tap (model.md, "A tap" and "PMDM"). Each is a documented
/// parameter. The default is Manna and Khakhar's random picks with the paper's wall shake
/// (`random+wall`, with [`DEFAULT_DELTA`]); [`TapModel::as_written`] is the paper's protocol
/// as written under the height order, [`TapModel::height_all`] the former default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TapModel {
    /// Order of the PMDM's visits (default: random).
    pub pmdm_order: PmdmOrder,
    /// Horizontal noise after the expansion (default: wall).
    pub x_noise: XNoise,
    /// Width factor w of the all-grain noise, U[-w (A - 1), w (A - 1)] diameters
    /// (default 0.5, a move spread as wide as the wall shake's).
    pub x_noise_width: f64,
    /// A grain whose distance to a wall is at most this many diameters touches it for the
    /// wall shake (default `None`: the contact tolerance).
    pub wall_gap: Option<f64>,
}

/// Default width factor of the all-grain horizontal noise.
pub const X_NOISE_WIDTH: f64 = 0.5;
/// The default PMDM step (diameters): under random picks the rate at which grains falling
/// together drift apart, chosen by the delta scan at 1000 grains
/// (`figures/protocols/mk-delta/README.md`); under the height order a step length, whose
/// convergence `docs/converge.md` measures (0.01 there).
pub const DEFAULT_DELTA: f64 = 0.04;
/// Largest wall gap accepted (diameters).
pub const MAX_WALL_GAP: f64 = 1.0;

impl Default for TapModel {
    fn default() -> Self {
        TapModel {
            pmdm_order: PmdmOrder::Random,
            x_noise: XNoise::Wall,
            x_noise_width: X_NOISE_WIDTH,
            wall_gap: None,
        }
    }
}

impl TapModel {
    /// The paper's protocol as written (`height+wall`): height-order PMDM, wall shake only.
    /// The model of every run made before the tap model existed (a `run.json` without
    /// `model`).
    pub fn as_written() -> Self {
        TapModel {
            pmdm_order: PmdmOrder::Height,
            x_noise: XNoise::Wall,
            ..TapModel::default()
        }
    }

    /// The former default, `height+all(0.5)`: height-order PMDM, then the all-grain noise of
    /// width [`X_NOISE_WIDTH`] (the model of the figures made before random picks became
    /// the default; `--pmdm-order height --x-noise all`).
    pub fn height_all() -> Self {
        TapModel {
            pmdm_order: PmdmOrder::Height,
            x_noise: XNoise::All,
            ..TapModel::default()
        }
    }

    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        if !(self.x_noise_width.is_finite()
            && self.x_noise_width > 0.0
            && self.x_noise_width <= 10.0)
        {
            return Err(Error::param(
                "--x-noise-width",
                self.x_noise_width,
                "a number in (0, 10]",
            ));
        }
        if let Some(g) = self.wall_gap
            && !(g.is_finite() && g > 0.0 && g <= MAX_WALL_GAP)
        {
            return Err(Error::param(
                "--wall-gap",
                g,
                format!("a number in (0, {MAX_WALL_GAP}]"),
            ));
        }
        Ok(())
    }

    /// A short label, e.g. `height+wall` or `random+all(0.5)`.
    pub fn label(&self) -> String {
        let order = match self.pmdm_order {
            PmdmOrder::Height => "height",
            PmdmOrder::Random => "random",
        };
        let noise = match self.x_noise {
            XNoise::Wall => "wall".to_string(),
            XNoise::All => format!("all({})", self.x_noise_width),
        };
        let gap = self
            .wall_gap
            .map(|g| format!("+gap({g})"))
            .unwrap_or_default();
        format!("{order}+{noise}{gap}")
    }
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
            delta: DEFAULT_DELTA,
            max_sweeps: 0,
            step_noise: 0.0,
            engine: Engine::Fast,
            model: TapModel::default(),
        }
    }
}

/// Largest amplitude accepted.
pub const MAX_AMPLITUDE: f64 = 100.0;

/// Smallest PMDM step accepted (diameters). A tap's moves grow as 1 / delta (at this step,
/// ten thousand times the default's); far smaller steps move a grain by less than the
/// rounding of its coordinates, and the tap could never end.
pub const MIN_DELTA: f64 = 1e-6;

/// Largest PMDM step accepted (diameters).
pub const MAX_DELTA: f64 = 10.0;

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
        if !(self.delta.is_finite() && (MIN_DELTA..=MAX_DELTA).contains(&self.delta)) {
            return Err(Error::param(
                "--delta",
                self.delta,
                format!("a number in [{MIN_DELTA:e}, {MAX_DELTA}]"),
            ));
        }
        if !(self.step_noise.is_finite() && (0.0..1.0).contains(&self.step_noise)) {
            return Err(Error::param(
                "--step-noise",
                self.step_noise,
                "a number in [0, 1)",
            ));
        }
        self.model.validate()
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
    /// All-grain horizontal moves accepted (0 unless `x_noise` is `all`).
    #[serde(default)]
    pub noise_accepted: u64,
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
/// A grain touches a wall when it is in contact with it (gap at most the contact tolerance),
/// or, with `wall_gap` set, when its distance to the wall is at most `wall_gap`.
/// Draws come from the tap's own stream `(seed, Tap, tap)`. Returns (accepted, tried).
pub fn shake<G: Grain>(
    bed: &mut Bed<G>,
    amplitude: f64,
    wall_gap: Option<f64>,
    seed: u64,
    tap: u64,
) -> (u64, u64) {
    let mut rng = stream(seed, Stream::Tap, tap);
    let (tol, w) = (bed.tol(), bed.width());
    let (mut accepted, mut tried) = (0, 0);
    for i in 0..bed.len() {
        if bed.is_fixed(i) {
            continue;
        }
        let g = bed.grain(i);
        let touches = |b: Boundary| match wall_gap {
            None => g.contact_boundary(b, tol).is_some(),
            Some(gap) => -g.boundary_overlap(b) <= gap,
        };
        let left = touches(Boundary::LeftWall);
        let right = touches(Boundary::RightWall(w));
        if !(left || right) {
            continue;
        }
        tried += 1;
        let u = rng.random::<f64>() * (amplitude - 1.0);
        let p = g.pose();
        let towards = if p.x < 0.5 * w { 1.0 } else { -1.0 };
        bed.set_pose(i, p.translated(v2(towards * u, 0.0)));
        if bed.overlaps_anything(i) {
            bed.set_pose(i, p);
        } else {
            accepted += 1;
        }
    }
    (accepted, tried)
}

/// Stage c.3 (with `x_noise = all`): every mobile grain, in increasing id, gets one try at
/// a horizontal move of U[-width (A - 1), width (A - 1)], kept only if it overlaps nothing
/// (grains, floor and walls) by more than the tolerance. Draws come from the tap's stream
/// `(seed, XNoise, tap)`. Returns the number of moves accepted.
pub fn x_noise_all<G: Grain>(
    bed: &mut Bed<G>,
    amplitude: f64,
    width: f64,
    seed: u64,
    tap: u64,
) -> u64 {
    let mut rng = stream(seed, Stream::XNoise, tap);
    let half = width * (amplitude - 1.0);
    let mut accepted = 0;
    for i in 0..bed.len() {
        if bed.is_fixed(i) {
            continue;
        }
        let u = (2.0 * rng.random::<f64>() - 1.0) * half;
        let p = bed.grain(i).pose();
        bed.set_pose(i, p.translated(v2(u, 0.0)));
        if bed.overlaps_anything(i) {
            bed.set_pose(i, p);
        } else {
            accepted += 1;
        }
    }
    accepted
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

/// The PMDM with optional step noise (see [`TapParams::step_noise`]), in height order.
pub fn pmdm_with<G: Grain>(
    bed: &mut Bed<G>,
    delta: f64,
    max_sweeps: u64,
    noise: Option<StepNoise>,
    engine: Engine,
) -> Result<(u64, u64)> {
    pmdm_ordered(bed, delta, max_sweeps, noise, engine, None)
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

/// The PMDM in height order (`picks: None`) or with random picks ([`PmdmOrder::Random`]).
/// The fast engine applies to height order without step noise; otherwise the plain sweep
/// runs, whatever `engine` says.
pub fn pmdm_ordered<G: Grain>(
    bed: &mut Bed<G>,
    delta: f64,
    max_sweeps: u64,
    noise: Option<StepNoise>,
    engine: Engine,
    picks: Option<Picks>,
) -> Result<(u64, u64)> {
    let cap = if max_sweeps > 0 {
        max_sweeps
    } else {
        // The float-to-integer cast saturates; the sum must not wrap.
        10_000u64.saturating_add((50.0 * bed.top() / delta).ceil() as u64)
    };
    let noisy = noise.is_some_and(|n| n.fraction > 0.0);
    if engine == Engine::Fast && !noisy && picks.is_none() {
        return super::event::pmdm_fast(bed, delta, cap);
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
            falls: FreeFalls::new(n),
        }
    }

    /// True when grain `i` was found at rest and nothing that could touch it moved since.
    fn still_at_rest<G: Grain>(&mut self, bed: &mut Bed<G>, i: usize) -> bool {
        let Some((t, cell)) = self.rested_at[i].filter(|_| self.enabled) else {
            return false;
        };
        if !bed.moved_near_cell_since(cell, t) {
            return true;
        }
        // Something moved in the cells around: if no grain that could touch it moved,
        // nothing changed.
        bed.near_poses(i, &mut self.scratch);
        if self.scratch == self.near[i] {
            self.rested_at[i] = Some((bed.clock(), cell));
            return true;
        }
        false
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

/// One whole tap: expansion with lifts, wall shake, the all-grain noise if asked for, PMDM
/// deposition in the model's order. `tap` numbers the tap
/// (from 1) and keys its random stream.
pub fn tap<G: Grain>(bed: &mut Bed<G>, p: &TapParams, seed: u64, tap: u64) -> Result<TapStats> {
    let m = &p.model;
    let lifts = expand(bed, p.amplitude);
    let (shake_accepted, shake_tried) = shake(bed, p.amplitude, m.wall_gap, seed, tap);
    let noise_accepted = match m.x_noise {
        XNoise::Wall => 0,
        XNoise::All => x_noise_all(bed, p.amplitude, m.x_noise_width, seed, tap),
    };
    let noise = StepNoise {
        fraction: p.step_noise,
        seed,
        tap,
    };
    let picks = match m.pmdm_order {
        PmdmOrder::Height => None,
        PmdmOrder::Random => Some(Picks { seed, tap }),
    };
    let (sweeps, moves) = pmdm_ordered(bed, p.delta, p.max_sweeps, Some(noise), p.engine, picks)?;
    Ok(TapStats {
        lifts,
        shake_accepted,
        shake_tried,
        noise_accepted,
        sweeps,
        moves,
    })
}
