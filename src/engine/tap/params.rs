//! A tap's parameters: the amplitude, the PMDM step and order, the agitation's model, with
//! their defaults, ranges and labels; and what one tap did.

use crate::error::{Error, Result};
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
    /// of tap t being grain `floor(u N)` with u keyed by (seed, [`crate::rng::Stream::Pick`], t, s, k), as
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
                "x_noise_width",
                self.x_noise_width,
                "a number in (0, 10]",
            ));
        }
        if let Some(g) = self.wall_gap
            && !(g.is_finite() && g > 0.0 && g <= MAX_WALL_GAP)
        {
            return Err(Error::param(
                "wall_gap",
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
                "amplitude",
                self.amplitude,
                format!("a number in (1, {MAX_AMPLITUDE}]"),
            ));
        }
        if !(self.delta.is_finite() && (MIN_DELTA..=MAX_DELTA).contains(&self.delta)) {
            return Err(Error::param(
                "delta",
                self.delta,
                format!("a number in [{MIN_DELTA:e}, {MAX_DELTA}]"),
            ));
        }
        if !(self.step_noise.is_finite() && (0.0..1.0).contains(&self.step_noise)) {
            return Err(Error::param(
                "step_noise",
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
