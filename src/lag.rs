//! The lag law of random picks (`archtap lag`; model.md, PMDM order).
//!
//! Under Manna and Khakhar's random picks a sweep makes N picks with replacement among the N
//! mobile grains, so a grain falling freely moves `delta` at each of its picks: after `S`
//! sweeps it has fallen `delta K` with `K` binomial (N S picks, probability 1 / N), mean `S`
//! and variance `S (1 - 1 / N)`. Grains falling together therefore drift apart: over a mean
//! fall `H = S delta` their fall distances spread by `sqrt(H delta (1 - 1 / N))`, about
//! `sqrt(H delta)`. Under the height order every free grain moves exactly once a sweep and
//! the spread is 0 (lockstep).
//!
//! The measurement: a bed (a tapped one, as a tap leaves it) is raised by `y <- expand y` far
//! enough that its grains cannot meet within the falls measured, then its PMDM deposition
//! is run for `S = ceil(H / delta)` sweeps from the same start for each fall height `H`. The
//! grains still falling freely (fall distance a whole number of steps, touching nothing) give
//! the mean fall and its spread.

use crate::bed::Bed;
use crate::engine::tap::{Engine, Picks, Workspace, expand, pmdm_ordered};
use crate::error::{Error, Result};
use crate::grain::Grain;
use crate::plot::{Line, Marker, PALETTE, PlotSpec, SeriesSpec, svg};
use std::fmt::Write as _;

/// Smallest expansion accepted: the grains must be far apart for the falls measured.
pub const MIN_EXPAND: f64 = 2.0;
/// Largest expansion accepted.
pub const MAX_EXPAND: f64 = 1000.0;
/// Fall distances within this many steps of a whole number of steps count as free falls.
const WHOLE_STEPS: f64 = 1e-6;

/// One measured fall height at one step.
#[derive(Clone, Debug, PartialEq)]
pub struct LagRow {
    /// PMDM order (`random` or `height`).
    pub order: &'static str,
    /// Step (diameters).
    pub delta: f64,
    /// Sweeps run.
    pub sweeps: u64,
    /// Grains still falling freely, of `mobile`.
    pub free: usize,
    /// Mobile grains.
    pub mobile: usize,
    /// Mean fall of the free grains (diameters).
    pub fall: f64,
    /// Standard deviation of their falls (diameters).
    pub spread: f64,
    /// The binomial law's spread `sqrt(fall delta (1 - 1 / mobile))` (0 under height order).
    pub law: f64,
}

/// Header of `lag.csv`.
pub const CSV_HEADER: &str = "order,delta,sweeps,free,mobile,fall,spread,law,spread_over_law";

impl LagRow {
    /// The row of `lag.csv`.
    pub fn csv(&self) -> String {
        let ratio = if self.law > 0.0 {
            (self.spread / self.law).to_string()
        } else {
            String::new()
        };
        format!(
            "{},{},{},{},{},{},{},{},{ratio}",
            self.order,
            self.delta,
            self.sweeps,
            self.free,
            self.mobile,
            self.fall,
            self.spread,
            self.law
        )
    }
}

/// Checks the measurement's parameters (errors name `--expand`, `--deltas`, `--heights`).
pub fn validate(expand_by: f64, deltas: &[f64], heights: &[f64]) -> Result<()> {
    if !(MIN_EXPAND..=MAX_EXPAND).contains(&expand_by) {
        return Err(Error::param(
            "expand",
            expand_by,
            format!("a number in [{MIN_EXPAND}, {MAX_EXPAND}]"),
        ));
    }
    let (lo, hi) = (crate::engine::tap::MIN_DELTA, crate::engine::tap::MAX_DELTA);
    if deltas.is_empty() || deltas.iter().any(|d| !(lo..=hi).contains(d)) {
        return Err(Error::param(
            "deltas",
            format!("{deltas:?}"),
            format!("steps in [{lo:e}, {hi}] diameters, at least one"),
        ));
    }
    if heights.is_empty() || heights.iter().any(|h| !(*h > 0.0 && *h <= 100.0)) {
        return Err(Error::param(
            "heights",
            format!("{heights:?}"),
            "fall heights in (0, 100] diameters, at least one",
        ));
    }
    Ok(())
}

/// Measures the spread of free falls of `bed` raised by `expand` (in `[MIN_EXPAND,
/// MAX_EXPAND]`), for each step of `deltas` and mean fall of `heights` (diameters), under
/// random picks keyed by `seed` (tap 1) and, as the reference, under the height order.
pub fn lag_law<G: Grain>(
    bed: &Bed<G>,
    expand_by: f64,
    deltas: &[f64],
    heights: &[f64],
    seed: u64,
) -> Result<Vec<LagRow>> {
    validate(expand_by, deltas, heights)?;
    let mut raised = bed.clone();
    expand(&mut raised, expand_by);
    let mobile: Vec<usize> = (0..raised.len()).filter(|&i| !raised.is_fixed(i)).collect();
    let y0: Vec<f64> = (0..raised.len())
        .map(|i| raised.grain(i).pose().y)
        .collect();
    let mut rows = Vec::new();
    let mut ws = Workspace::new();
    for &delta in deltas {
        for &h in heights {
            let sweeps = (h / delta).ceil() as u64;
            for (order, picks) in [("random", Some(Picks { seed, tap: 1 })), ("height", None)] {
                let mut b = raised.clone();
                // Cut off after `sweeps`: a deposition still going is what is measured.
                match pmdm_ordered(&mut b, delta, sweeps, None, Engine::Fast, picks, &mut ws) {
                    Ok(_) | Err(Error::SweepCap { .. }) => {}
                    Err(e) => return Err(e),
                }
                let tol = b.tol();
                let falls: Vec<f64> = mobile
                    .iter()
                    .filter_map(|&i| {
                        let d = y0[i] - b.grain(i).pose().y;
                        let k = d / delta;
                        ((k - k.round()).abs() <= WHOLE_STEPS && b.min_gap(i) > tol).then_some(d)
                    })
                    .collect();
                let n = falls.len();
                let fall = if n > 0 {
                    falls.iter().sum::<f64>() / n as f64
                } else {
                    f64::NAN
                };
                let spread = if n >= 2 {
                    (falls.iter().map(|d| (d - fall).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
                } else {
                    f64::NAN
                };
                let law = if order == "random" {
                    (fall * delta * (1.0 - 1.0 / mobile.len() as f64)).sqrt()
                } else {
                    0.0
                };
                rows.push(LagRow {
                    order,
                    delta,
                    sweeps,
                    free: n,
                    mobile: mobile.len(),
                    fall,
                    spread,
                    law,
                });
            }
        }
    }
    Ok(rows)
}

/// `lag.svg`: the measured spread against the law's `sqrt(H delta (1 - 1 / N))`, one series
/// per step under random picks, the height order's zeros, and the line y = x.
pub fn plot(rows: &[LagRow]) -> String {
    let mut deltas: Vec<f64> = rows.iter().map(|r| r.delta).collect();
    deltas.sort_by(f64::total_cmp);
    deltas.dedup();
    let mut series = Vec::new();
    let top = rows
        .iter()
        .filter(|r| r.order == "random")
        .map(|r| r.law.max(r.spread))
        .fold(0.0, f64::max);
    series.push(SeriesSpec {
        label: "y = x: sqrt(H δ (1 − 1/N))".into(),
        points: vec![(0.0, 0.0, 0.0), (top, top, 0.0)],
        marker: Marker::None,
        filled: false,
        line: Line::Dashed,
        color: PALETTE[6],
    });
    for (k, d) in deltas.iter().enumerate() {
        let pts = |order: &str| -> Vec<(f64, f64, f64)> {
            rows.iter()
                .filter(|r| r.order == order && r.delta == *d && r.spread.is_finite())
                .map(|r| {
                    let x = (r.fall * r.delta * (1.0 - 1.0 / r.mobile as f64)).sqrt();
                    (x, r.spread, 0.0)
                })
                .collect()
        };
        series.push(SeriesSpec {
            label: format!("random picks, δ = {d}"),
            points: pts("random"),
            marker: Marker::Circle,
            filled: true,
            line: Line::Solid,
            color: PALETTE[k % 6],
        });
        series.push(SeriesSpec {
            label: if k == 0 {
                "height order (every δ)".into()
            } else {
                String::new()
            },
            points: pts("height"),
            marker: Marker::Polygon(4),
            filled: false,
            line: Line::None,
            color: PALETTE[k % 6],
        });
    }
    svg(&PlotSpec {
        title: String::new(),
        x_label: "sqrt(H δ (1 − 1/N)) (diameters)".into(),
        y_label: "spread of free falls (diameters)".into(),
        log_y: false,
        series,
        size: (480, 420),
        annotations: Vec::new(),
        x_infinity: None,
        y_nonnegative: false,
    })
}

/// `lag.csv`: the header and one row per measurement.
pub fn csv(rows: &[LagRow]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for r in rows {
        let _ = writeln!(s, "{}", r.csv());
    }
    s
}
