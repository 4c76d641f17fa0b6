//! Steady-state statistics of a tap series.
//!
//! - The steady value is the mean of the last `K` taps (the paper: K = 1000 of 5000).
//! - Its standard error accounts for correlation between taps through the integrated
//!   autocorrelation time tau (Sokal's automatic window: the smallest M with M >= 5 tau(M)):
//!   se = sqrt(2 tau var / n). Batch means (20 batches) are reported beside it.
//! - The 95% interval uses Student's t with n / (2 tau) - 1 degrees of freedom.
//! - Where the series becomes steady: MSER-5 (White, Simulation 69, 323, 1997), the
//!   truncation d (a multiple of 5, within the first half) minimising the squared standard
//!   error of the remaining batch means of 5, var / (m - d).
//! - The window is flagged when it starts before that point, or when Geweke's comparison of
//!   its first 10% and last 50% gives |z| > 3 (a drift).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Default number of final taps averaged (the paper's 1000).
pub const DEFAULT_LAST: usize = 1000;
/// Number of batches of the batch-means error.
pub const BATCHES: usize = 20;
/// Sokal's window constant c: the window M is the smallest with M >= c tau(M).
pub const SOKAL_C: f64 = 5.0;
/// Largest |z| of Geweke's test that counts as steady.
pub const GEWEKE_Z: f64 = 3.0;
/// Two values of a series closer than this (relative to their size, at least 1) count as
/// one configuration's. A bed that returns to its configuration reproduces phi to rounding
/// (about 1e-14), and one creeping towards a fixed point (grains settling back into their
/// pockets by 1e-5 diameters) changes it by 1e-7; a rearrangement of grains changes it by
/// 1e-4 or more (steady states fluctuate by 1e-3 to 1e-2).
pub const SAME_VALUE: f64 = 1e-6;
/// A window is frozen when it holds at most one distinct value per this many taps (a fixed
/// point of the tap, or a short cycle), or one value in all: no steady-state ensemble.
pub const FROZEN_TAPS_PER_VALUE: usize = 20;

/// Number of distinct values of `x`, values within [`SAME_VALUE`] of their neighbour in
/// sorted order counted as one.
pub fn distinct_values(x: &[f64]) -> usize {
    let mut v: Vec<f64> = x.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return 0;
    }
    v.sort_by(f64::total_cmp);
    1 + v
        .windows(2)
        .filter(|w| w[1] - w[0] > SAME_VALUE * w[0].abs().max(1.0))
        .count()
}

/// True when a window of `n` values holding `distinct` distinct ones is frozen (see
/// [`FROZEN_TAPS_PER_VALUE`]).
pub fn is_frozen(distinct: usize, n: usize) -> bool {
    n >= 2 && (distinct <= 1 || distinct * FROZEN_TAPS_PER_VALUE <= n)
}

/// Steady-state statistics of one observable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteadyStats {
    /// Values in the whole series.
    pub n_total: usize,
    /// Values averaged (the last K, or all when fewer).
    pub n: usize,
    /// Index (from 0) of the first averaged value.
    pub first: usize,
    /// Mean of the averaged values.
    pub mean: f64,
    /// Their standard deviation.
    pub std: f64,
    /// Standard error of the mean from the integrated autocorrelation time.
    pub se: f64,
    /// Standard error of the mean from batch means (`None` for fewer than 2 per batch).
    pub se_batch: Option<f64>,
    /// Integrated autocorrelation time (in taps; 0.5 for uncorrelated values).
    pub tau_int: f64,
    /// 95% confidence interval of the mean.
    pub ci95: [f64; 2],
    /// Earliest index from which the series looks steady (`None`: never).
    pub steady_from: Option<usize>,
    /// True when the averaged window looks steady.
    pub steady: bool,
    /// Why the window is not to be trusted, if it is not.
    pub warning: Option<String>,
    /// Distinct values in the averaged window (within [`SAME_VALUE`]).
    #[serde(default)]
    pub distinct: usize,
    /// True when the window does not fluctuate (see [`is_frozen`]): then it is no steady
    /// state, and `se` and `ci95` are no statistical error. For a run, every column carries
    /// the verdict of its phi column (see [`steady_stats_judged`]).
    #[serde(default)]
    pub frozen: bool,
}

fn frozen_warning(distinct: usize, n: usize) -> String {
    format!(
        "frozen: {distinct} distinct configuration{} in {n} taps, no steady-state ensemble",
        if distinct == 1 { "" } else { "s" }
    )
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn variance(x: &[f64], m: f64) -> f64 {
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64
}

/// Integrated autocorrelation time with Sokal's automatic window.
pub fn tau_int(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 2 {
        return 0.5;
    }
    let m = mean(x);
    let var = variance(x, m);
    if var <= 0.0 {
        return 0.5;
    }
    let mut tau = 0.5;
    for t in 1..n / 2 {
        let c: f64 =
            (0..n - t).map(|k| (x[k] - m) * (x[k + t] - m)).sum::<f64>() / (n as f64 * var);
        tau += c;
        if t as f64 >= SOKAL_C * tau {
            break;
        }
    }
    tau.max(0.5)
}

/// Standard error of the mean of `x` from the integrated autocorrelation time.
pub fn se_iat(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let var = variance(x, mean(x));
    (2.0 * tau_int(x) * var / x.len() as f64).sqrt()
}

/// Standard error of the mean from `BATCHES` batch means.
pub fn se_batch(x: &[f64]) -> Option<f64> {
    let b = x.len() / BATCHES;
    if b < 2 {
        return None;
    }
    let means: Vec<f64> = (0..BATCHES).map(|k| mean(&x[k * b..(k + 1) * b])).collect();
    let m = mean(&means);
    let var = means.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (BATCHES - 1) as f64;
    Some((var / BATCHES as f64).sqrt())
}

/// Geweke's z between the first 10% and the last 50% of `x` (0 when too short or flat).
pub fn geweke_z(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 20 {
        return 0.0;
    }
    let (a, b) = (&x[..n / 10], &x[n / 2..]);
    let s = (se_iat(a).powi(2) + se_iat(b).powi(2)).sqrt();
    if s <= 0.0 {
        return if (mean(a) - mean(b)).abs() > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
    }
    (mean(a) - mean(b)) / s
}

/// MSER-5 truncation point of `x` (an index; `None` for fewer than 10 values).
pub fn mser5(x: &[f64]) -> Option<usize> {
    let m = x.len() / 5;
    if m < 2 {
        return None;
    }
    let b: Vec<f64> = (0..m).map(|k| mean(&x[5 * k..5 * k + 5])).collect();
    // Suffix sums of the batch means and their squares.
    let (mut s1, mut s2) = (vec![0.0; m + 1], vec![0.0; m + 1]);
    for k in (0..m).rev() {
        s1[k] = s1[k + 1] + b[k];
        s2[k] = s2[k + 1] + b[k] * b[k];
    }
    let mut best = (f64::INFINITY, 0);
    for d in 0..=m / 2 {
        let len = (m - d) as f64;
        let mu = s1[d] / len;
        let var = (s2[d] / len - mu * mu).max(0.0);
        let crit = var / len;
        if crit < best.0 {
            best = (crit, d);
        }
    }
    Some(5 * best.1)
}

/// Steady-state statistics of the last `last` values of `x`, frozen as judged by its own
/// distinct values; `None` for an empty series.
pub fn steady_stats(x: &[f64], last: usize) -> Option<SteadyStats> {
    steady_stats_judged(x, last, None)
}

/// [`steady_stats`] with the freeze verdict `frozen` given (`Some((frozen, distinct))`,
/// judged from another column of the same run, as a frozen bed freezes every observable and
/// a fluctuating one may still hold a constant column), or judged from `x` (`None`).
pub fn steady_stats_judged(
    x: &[f64],
    last: usize,
    verdict: Option<(bool, usize)>,
) -> Option<SteadyStats> {
    if x.is_empty() {
        return None;
    }
    let n_total = x.len();
    let n = last.clamp(1, n_total);
    let first = n_total - n;
    let w = &x[first..];
    let m = mean(w);
    let std = variance(w, m).sqrt();
    let tau = tau_int(w);
    let se = if n > 1 {
        (2.0 * tau * std * std / n as f64).sqrt()
    } else {
        0.0
    };
    let dof = (n as f64 / (2.0 * tau) - 1.0).max(1.0);
    let t = StudentsT::new(0.0, 1.0, dof).map_or(1.96, |d| d.inverse_cdf(0.975));
    let steady_from = mser5(x);
    let z = geweke_z(w);
    let mut warning = None;
    if z.abs() > GEWEKE_Z {
        warning = Some(format!("the averaged window drifts (Geweke z = {z:.2})"));
    } else if let Some(s) = steady_from
        && s > first
    {
        warning = Some(format!(
            "the averaged window starts at index {first}, before the series looks steady (from index {s})"
        ));
    }
    if n < last && warning.is_none() {
        warning = Some(format!("only {n} values, fewer than the {last} asked for"));
    }
    let own = distinct_values(w);
    let (frozen, configurations) = verdict.unwrap_or((is_frozen(own, n), own));
    if frozen {
        warning = Some(frozen_warning(configurations, n));
    }
    let distinct = own;
    Some(SteadyStats {
        n_total,
        n,
        first,
        mean: m,
        std,
        se,
        se_batch: se_batch(w),
        tau_int: tau,
        ci95: [m - t * se, m + t * se],
        steady_from,
        steady: !frozen && z.abs() <= GEWEKE_Z && steady_from.is_none_or(|s| s <= first),
        warning,
        distinct,
        frozen,
    })
}

/// Mean of independent estimates (one per seed) and its standard error from their spread,
/// `sd / sqrt(n)`; the error is 0 for fewer than two values.
pub fn mean_over_seeds(values: &[f64]) -> (f64, f64) {
    let n = values.len().max(1) as f64;
    let m = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (m, 0.0);
    }
    let var = values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// A straight line `y = intercept + slope x` fitted by weighted least squares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    /// Value at x = 0.
    pub intercept: f64,
    /// Its standard error.
    pub intercept_err: f64,
    /// Slope.
    pub slope: f64,
    /// Its standard error.
    pub slope_err: f64,
    /// Chi-square per degree of freedom (1 for a line through exactly two points).
    pub chi2_dof: f64,
    /// Points fitted.
    pub points: usize,
}

/// Fits `y = a + b x` to points `(x, y, err)` with weights `1 / err^2` (a point whose error
/// is at most [`FIT_ERR_FLOOR`] takes the smallest error of the others). The parameters' errors come from the weights and,
/// when the scatter exceeds the errors (chi-square per degree of freedom above 1), are scaled
/// up by its square root. `None` for fewer than two points, non-finite values, or points
/// that all share one x.
pub fn fit_line(pts: &[(f64, f64, f64)]) -> Option<LineFit> {
    if pts.len() < 2
        || pts
            .iter()
            .any(|&(x, y, e)| !x.is_finite() || !y.is_finite() || !e.is_finite())
    {
        return None;
    }
    // A point given no error (one frozen run, say) is weighted like the best-measured
    // point, not infinitely; with no errors at all the fit is unweighted.
    let least = pts
        .iter()
        .map(|p| p.2.abs())
        .filter(|&e| e > FIT_ERR_FLOOR)
        .fold(f64::INFINITY, f64::min);
    let floor = if least.is_finite() { least } else { 1.0 };
    let w = |e: f64| {
        let e = e.abs();
        1.0 / if e > FIT_ERR_FLOOR { e } else { floor }.powi(2)
    };
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, e) in pts {
        let wi = w(e);
        s += wi;
        sx += wi * x;
        sy += wi * y;
        sxx += wi * x * x;
        sxy += wi * x * y;
    }
    let det = s * sxx - sx * sx;
    if det <= 1e-12 * s * sxx.max(f64::MIN_POSITIVE) {
        return None;
    }
    let slope = (s * sxy - sx * sy) / det;
    let intercept = (sxx * sy - sx * sxy) / det;
    let chi2: f64 = pts
        .iter()
        .map(|&(x, y, e)| w(e) * (y - intercept - slope * x).powi(2))
        .sum();
    let dof = pts.len() as f64 - 2.0;
    let chi2_dof = if dof > 0.0 { chi2 / dof } else { 1.0 };
    let scale = chi2_dof.max(1.0).sqrt();
    Some(LineFit {
        intercept,
        intercept_err: (sxx / det).sqrt() * scale,
        slope,
        slope_err: (s / det).sqrt() * scale,
        chi2_dof,
        points: pts.len(),
    })
}

/// Errors at most this are no error to [`fit_line`]: such a point (a frozen run, one seed)
/// would otherwise take all the weight.
pub const FIT_ERR_FLOOR: f64 = 1e-9;

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn ar1(n: usize, rho: f64, mu: f64, seed: u64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut x = vec![0.0; n];
        let mut v = 0.0;
        for (k, xi) in x.iter_mut().enumerate() {
            // Box-Muller normal innovations of unit variance.
            let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
            let e = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            v = if k == 0 {
                e / (1.0 - rho * rho).sqrt()
            } else {
                rho * v + e
            };
            *xi = mu + v;
        }
        x
    }

    #[test]
    fn ar1_standard_error_within_20_percent() {
        for (rho, seed) in [(0.0, 1u64), (0.5, 2), (0.9, 3)] {
            let n = 100_000;
            let x = ar1(2 * n, rho, 0.7, seed);
            let s = steady_stats(&x, n).unwrap();
            let var = 1.0 / (1.0 - rho * rho);
            let truth = (var / n as f64 * (1.0 + rho) / (1.0 - rho)).sqrt();
            assert!(
                (s.se / truth - 1.0).abs() < 0.2,
                "rho {rho}: se {} truth {truth}",
                s.se
            );
            let tau_true = 0.5 * (1.0 + rho) / (1.0 - rho);
            assert!(
                (s.tau_int / tau_true - 1.0).abs() < 0.2,
                "tau {} vs {tau_true}",
                s.tau_int
            );
            assert!((s.mean - 0.7).abs() < 4.0 * truth);
            assert!(s.ci95[0] < 0.7 && 0.7 < s.ci95[1], "{:?}", s.ci95);
            assert!(s.steady, "{:?}", s.warning);
        }
    }

    #[test]
    fn a_drifting_series_is_flagged() {
        let x: Vec<f64> = ar1(5000, 0.5, 0.0, 4)
            .iter()
            .enumerate()
            .map(|(k, v)| v + 0.002 * k as f64)
            .collect();
        let s = steady_stats(&x, 1000).unwrap();
        assert!(!s.steady && s.warning.is_some());
        // A transient followed by a plateau: steady from after the transient.
        let y: Vec<f64> = ar1(5000, 0.5, 0.0, 5)
            .iter()
            .enumerate()
            .map(|(k, v)| v + 20.0 * (-(k as f64) / 100.0).exp())
            .collect();
        let s = steady_stats(&y, 1000).unwrap();
        assert!(s.steady, "{:?}", s.warning);
        assert!(s.steady_from.unwrap() > 0);
    }

    #[test]
    fn frozen_windows_are_told_from_fluctuating_ones() {
        // Rounding-level jitter around one value, as a bed that returns to its configuration
        // gives: one configuration, frozen, not steady.
        let jitter: Vec<f64> = (0..1000).map(|k| 0.8017 + 1e-7 * (k % 7) as f64).collect();
        let s = steady_stats(&jitter, 1000).unwrap();
        assert_eq!(s.distinct, 1);
        assert!(s.frozen && !s.steady);
        assert!(s.warning.unwrap().contains("frozen"));
        // A cycle of three configurations.
        let cycle: Vec<f64> = (0..600).map(|k| 0.80 + 1e-3 * (k % 3) as f64).collect();
        let s = steady_stats(&cycle, 600).unwrap();
        assert_eq!(s.distinct, 3);
        assert!(s.frozen);
        // A fluctuating series is not.
        let x = ar1(2000, 0.5, 0.8, 9);
        let s = steady_stats(&x, 1000).unwrap();
        assert!(!s.frozen && s.distinct == 1000, "{}", s.distinct);
        assert_eq!(distinct_values(&[1.0, 1.0 + 2e-6, 1.0 + 5e-7]), 2);
        assert!(!is_frozen(1, 1) && is_frozen(1, 2) && !is_frozen(2, 20) && is_frozen(5, 100));
    }

    #[test]
    fn constant_and_short_series() {
        let s = steady_stats(&[2.0; 50], 1000).unwrap();
        assert_eq!((s.mean, s.se, s.n), (2.0, 0.0, 50));
        assert!(s.frozen);
        assert!(
            steady_stats(&[2.0; 50][..1], 1000)
                .unwrap()
                .warning
                .unwrap()
                .contains("fewer")
        );
        assert!(steady_stats(&[], 10).is_none());
    }

    #[test]
    fn a_weighted_line_recovers_its_parameters_and_their_errors() {
        // Exact points: the line itself, with the errors of the weights alone.
        let pts: Vec<(f64, f64, f64)> = (0..5)
            .map(|k| (f64::from(k), 2.0 + 0.5 * f64::from(k), 0.1))
            .collect();
        let f = fit_line(&pts).unwrap();
        assert!((f.intercept - 2.0).abs() < 1e-12 && (f.slope - 0.5).abs() < 1e-12);
        // Unweighted textbook errors for x = 0..4, sigma 0.1: var(b) = sigma^2 / Sxx', Sxx' = 10.
        assert!(
            (f.slope_err - 0.1 / 10f64.sqrt()).abs() < 1e-12,
            "{}",
            f.slope_err
        );
        assert!((f.intercept_err - 0.1 * (0.2 + 4.0 / 10.0f64).sqrt()).abs() < 1e-12);
        assert!(f.chi2_dof < 1e-20);
        // Scatter beyond the errors inflates them by sqrt(chi2/dof).
        let noisy = [
            (0.0, 0.0, 0.01),
            (1.0, 1.2, 0.01),
            (2.0, 1.8, 0.01),
            (3.0, 3.1, 0.01),
        ];
        let g = fit_line(&noisy).unwrap();
        assert!(g.chi2_dof > 1.0);
        let h = fit_line(&noisy.map(|(x, y, _)| (x, y, 10.0))).unwrap();
        assert!((g.slope - h.slope).abs() < 1e-12, "same weights, same line");
        assert!(
            (g.slope_err - 0.01 / 5f64.sqrt() * g.chi2_dof.sqrt()).abs() < 1e-12,
            "{}",
            g.slope_err
        );
        // A heavy point pulls the line: weights matter.
        let w = fit_line(&[(0.0, 0.0, 1.0), (1.0, 1.0, 1.0), (2.0, 0.0, 0.001)]).unwrap();
        assert!(w.slope < 0.5);
        // A point without error weighs like the best-measured one, not infinitely.
        let z = fit_line(&[(0.0, 0.0, 0.0), (1.0, 1.0, 0.1), (2.0, 2.0, 0.1)]).unwrap();
        assert!((z.slope - 1.0).abs() < 1e-12 && z.slope_err > 0.01 && z.slope_err.is_finite());
        // Degenerate inputs.
        assert!(fit_line(&[(1.0, 1.0, 0.1)]).is_none());
        assert!(fit_line(&[(1.0, 1.0, 0.1), (1.0, 2.0, 0.1)]).is_none());
        assert!(fit_line(&[(0.0, f64::NAN, 0.1), (1.0, 2.0, 0.1)]).is_none());
    }
}
