use crate::engine::tap::TapModel;
use crate::engine::{DepositParams, TapParams};
use crate::error::{Error, Result};
use crate::observables::{MAX_WALL_MARGIN, WALL_MARGIN};
use crate::shape::{Family, ShapeSpec};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One stretch of a schedule: `taps` taps at `amplitude`, or (`amplitude: None`) `taps`
/// repetitions of the sequential limit (all mobile grains raised far above the pile in order
/// of height, then deposited one at a time, lowest first).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Tap amplitude A > 1, or `None` for the sequential limit.
    pub amplitude: Option<f64>,
    /// Taps in this segment (>= 1).
    pub taps: u64,
}

impl Segment {
    /// The constant protocol: `taps` taps at `a`.
    pub fn constant(a: f64, taps: u64) -> Vec<Segment> {
        vec![Segment {
            amplitude: Some(a),
            taps,
        }]
    }

    /// A quench: `t1` taps at `a1`, then `t2` at `a2`.
    pub fn quench(a1: f64, t1: u64, a2: f64, t2: u64) -> Vec<Segment> {
        vec![
            Segment {
                amplitude: Some(a1),
                taps: t1,
            },
            Segment {
                amplitude: Some(a2),
                taps: t2,
            },
        ]
    }

    /// [`Segment::anneal`], refusing a step that is not positive or a top amplitude below
    /// the first (the error names the flag).
    pub fn anneal_checked(from: f64, to: f64, step: f64, taps: u64) -> Result<Vec<Segment>> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::param("step", step, "a number > 0"));
        }
        if to.is_nan() || to < from {
            return Err(Error::param(
                "to_amplitude",
                to,
                "a number >= 'from_amplitude'",
            ));
        }
        Ok(Segment::anneal(from, to, step, taps))
    }

    /// Annealing: `taps` taps at each amplitude of [`anneal_amplitudes`].
    pub fn anneal(from: f64, to: f64, step: f64, taps: u64) -> Vec<Segment> {
        anneal_amplitudes(from, to, step)
            .into_iter()
            .map(|a| Segment {
                amplitude: Some(a),
                taps,
            })
            .collect()
    }

    /// The sequential limit, repeated `taps` times.
    pub fn seqlimit(taps: u64) -> Vec<Segment> {
        vec![Segment {
            amplitude: None,
            taps,
        }]
    }
}

/// Everything a run needs (written to `run.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Protocol name (`constant`, `anneal`, `quench`, `seqlimit`), for people and figures.
    pub protocol: String,
    /// Shape as given to `--shape` (ignored when `from` is set).
    pub shape: String,
    /// Parameters of the starting sequential deposit.
    pub deposit: DepositParams,
    /// PMDM step (diameters).
    pub delta: f64,
    /// PMDM sweep cap (0: automatic).
    pub max_sweeps: u64,
    /// PMDM step noise (0: the model's plain PMDM); see [`TapParams::step_noise`].
    #[serde(default)]
    pub step_noise: f64,
    /// Deposition engine; see [`crate::engine::tap::Engine`].
    #[serde(default)]
    pub engine: crate::engine::tap::Engine,
    /// The tap's sources of randomness (PMDM order, horizontal noise, wall gap); see
    /// [`TapModel`]. Absent from older `run.json` files, which were run under the paper's
    /// protocol as written ([`TapModel::as_written`]).
    #[serde(default = "TapModel::as_written")]
    pub model: TapModel,
    /// Distance (diameters) kept clear of each wall by the inner window of `phi_inner`
    /// (default [`WALL_MARGIN`]).
    #[serde(default = "default_wall_margin")]
    pub window_margin: f64,
    /// The taps, in order.
    pub schedule: Vec<Segment>,
    /// Start from this snapshot instead of a fresh deposit.
    pub from: Option<PathBuf>,
    /// Final taps of each segment averaged in the summary.
    pub last: usize,
    /// Taps (counted from 1 within this run) after which a snapshot is written.
    pub snapshot_at: Vec<u64>,
    /// Checkpoint every this many taps (0: never).
    pub checkpoint_every: u64,
    /// Seed of the taps' random streams (`None`: the bed's deposit seed, as every run made
    /// before it existed). Lets one bed (`from`) be tapped under several streams.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tap_seed: Option<u64>,
}

fn default_wall_margin() -> f64 {
    WALL_MARGIN
}

/// The largest number of taps one run may hold.
pub const MAX_TAPS: u64 = 100_000_000;

impl RunSpec {
    /// Constant tapping of a fresh deposit of `shape` with `deposit`'s parameters under
    /// `model`: `taps` taps at amplitude `a`, with the defaults of the command line (delta
    /// 0.01, automatic sweep cap, no step noise, the fast engine, the inner window 3 from the
    /// walls, no snapshots, no checkpoints) and the default window of averaged taps.
    pub fn constant(
        shape: &str,
        deposit: DepositParams,
        model: TapModel,
        a: f64,
        taps: u64,
    ) -> Self {
        let schedule = Segment::constant(a, taps);
        RunSpec {
            protocol: "constant".into(),
            shape: shape.into(),
            deposit,
            delta: crate::engine::tap::DEFAULT_DELTA,
            max_sweeps: 0,
            step_noise: 0.0,
            engine: crate::engine::tap::Engine::Fast,
            model,
            window_margin: WALL_MARGIN,
            last: default_last(&schedule),
            schedule,
            from: None,
            snapshot_at: Vec::new(),
            checkpoint_every: 0,
            tap_seed: None,
        }
    }

    /// True when a run made to `other` is a run made to this specification: they are equal,
    /// or differ only in the contact rule on a polygon shape, where both rules give the same
    /// moves (`crate::support::ContactRule`; `tests/tap.rs` checks it), so that runs written
    /// before the rule existed (read as `cone`) stand for runs under the default.
    pub fn same_run(&self, other: &RunSpec) -> bool {
        if self == other {
            return true;
        }
        let polygon = ShapeSpec::lookup(&self.shape).is_ok_and(|s| s.kind.family() != Family::Disk);
        let mut o = other.clone();
        o.deposit.contact_rule = self.deposit.contact_rule;
        polygon && self.shape == other.shape && *self == o
    }

    /// Total taps of the schedule.
    pub fn total_taps(&self) -> u64 {
        self.schedule.iter().map(|s| s.taps).sum()
    }

    /// Checks every parameter before anything runs.
    pub fn validate(&self) -> Result<()> {
        if self.schedule.is_empty() {
            return Err(Error::param("schedule", "empty", "at least one segment"));
        }
        for (k, s) in self.schedule.iter().enumerate() {
            if let Some(a) = s.amplitude {
                // An amplitude is named by the parameter that set it: a quench's a1 and a2,
                // an anneal's ends.
                self.tap_params(a).validate().map_err(|e| match e {
                    Error::Param {
                        param: "amplitude",
                        value,
                        valid,
                    } => Error::Param {
                        param: match (self.protocol.as_str(), k) {
                            ("quench", 0) => "a1",
                            ("quench", _) => "a2",
                            ("anneal", 0) => "from_amplitude",
                            ("anneal", _) => "to_amplitude",
                            _ => "amplitude",
                        },
                        value,
                        valid,
                    },
                    other => other,
                })?;
            }
            if s.taps == 0 || s.taps > MAX_TAPS {
                // A quench's two segments take their taps from t1 and t2.
                let param = match (self.protocol.as_str(), k) {
                    ("quench", 0) => "t1",
                    ("quench", _) => "t2",
                    _ => "taps",
                };
                return Err(Error::param(
                    param,
                    s.taps,
                    format!("an integer in [1, {MAX_TAPS}]"),
                ));
            }
        }
        self.tap_params(1.5).validate()?;
        if !(self.window_margin.is_finite()
            && (0.0..=MAX_WALL_MARGIN).contains(&self.window_margin))
        {
            return Err(Error::param(
                "window_margin",
                self.window_margin,
                format!(
                    "a number in [0, {MAX_WALL_MARGIN}] (from half the die's width on, no inner window is left and phi_inner is empty)"
                ),
            ));
        }
        if self.last == 0 {
            return Err(Error::param("last", self.last, "an integer >= 1"));
        }
        let total = self.total_taps();
        if let Some(&bad) = self.snapshot_at.iter().find(|&&t| t == 0 || t > total) {
            return Err(Error::param(
                "snapshot_at",
                bad,
                format!("taps in [1, {total}]"),
            ));
        }
        if self.from.is_none() {
            self.deposit.validate()?;
            ShapeSpec::lookup(&self.shape)?;
        }
        Ok(())
    }

    /// The parameters of a tap at amplitude `a` under this run's PMDM and tap model.
    pub fn tap_params(&self, a: f64) -> TapParams {
        TapParams {
            amplitude: a,
            delta: self.delta,
            max_sweeps: self.max_sweeps,
            step_noise: self.step_noise,
            engine: self.engine,
            model: self.model,
        }
    }

    /// The segment holding tap `t` (from 1) and its index.
    pub(super) fn segment_of(&self, t: u64) -> (usize, &Segment) {
        let mut end = 0;
        for (k, s) in self.schedule.iter().enumerate() {
            end += s.taps;
            if t <= end {
                return (k, s);
            }
        }
        let k = self.schedule.len() - 1;
        (k, &self.schedule[k])
    }
}

/// The longest window of averaged taps (the paper's: the last 1000 of 5000 taps).
pub const MAX_DEFAULT_LAST: u64 = 1000;

/// `last` taps asked for, as averaged: at most the longest segment of `schedule` (a
/// segment shorter than `last` is averaged whole).
pub fn clamp_last(last: usize, schedule: &[Segment]) -> usize {
    let longest = schedule.iter().map(|s| s.taps).max().unwrap_or(0) as usize;
    last.min(longest.max(1))
}

/// The default number of final taps averaged per segment when `--last` is not given: half
/// the taps of the shortest segment (a run's first half is left to its transient), at most
/// [`MAX_DEFAULT_LAST`], at least 1. 5000 taps average the last 1000, as the paper does; 100
/// taps average the last 50.
pub fn default_last(schedule: &[Segment]) -> usize {
    schedule
        .iter()
        .map(|s| s.taps)
        .min()
        .map_or(MAX_DEFAULT_LAST, |t| (t / 2).clamp(1, MAX_DEFAULT_LAST)) as usize
}

/// The amplitudes of the paper's annealing: `from` up to `to` in steps of `step`, then back
/// down (each rounded to 1e-9 so that 1.1 + 3 x 0.1 prints as 1.4).
pub fn anneal_amplitudes(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step + 1e-9).floor() as usize;
    let up: Vec<f64> = (0..=n)
        .map(|k| ((from + k as f64 * step) * 1e9).round() / 1e9)
        .collect();
    let mut all = up.clone();
    all.extend(up.iter().rev().skip(1));
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::tap::TapModel;
    use crate::support::ContactRule;

    fn spec(shape: &str, rule: ContactRule) -> RunSpec {
        let deposit = DepositParams {
            contact_rule: rule,
            ..Default::default()
        };
        RunSpec::constant(shape, deposit, TapModel::default(), 1.5, 10)
    }

    #[test]
    fn a_polygon_run_is_the_same_run_under_either_contact_rule_a_disk_run_is_not() {
        let (t, c) = (ContactRule::Travel, ContactRule::Cone);
        assert!(spec("pentagon", t).same_run(&spec("pentagon", c)));
        assert!(spec("polygon:7", t).same_run(&spec("polygon:7", c)));
        assert!(!spec("disk", t).same_run(&spec("disk", c)));
        assert!(spec("disk", c).same_run(&spec("disk", c)));
        let mut longer = spec("pentagon", c);
        longer.schedule[0].taps = 11;
        assert!(!spec("pentagon", t).same_run(&longer));
    }

    #[test]
    fn deposit_parameters_naming_no_contact_rule_are_read_as_cone() {
        let p: DepositParams =
            serde_json::from_str(r#"{"grains": 300, "contact_tol": 1e-9}"#).unwrap();
        assert_eq!(p.contact_rule, ContactRule::Cone);
        assert_eq!(DepositParams::default().contact_rule, ContactRule::Travel);
        let p: DepositParams = serde_json::from_str(r#"{"contact_rule": "travel"}"#).unwrap();
        assert_eq!(p.contact_rule, ContactRule::Travel);
    }
}
