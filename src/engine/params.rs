//! The parameters of a deposit, with their ranges and defaults.

use crate::error::{Error, Result};
use crate::support::ContactRule;

pub use crate::tolerances::{MAX_CONTACT_TOL, MIN_CONTACT_TOL};

/// Parameters of a deposit. Lengths in mean diameters.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DepositParams {
    /// Grains in all, the base included (default 1000).
    pub grains: usize,
    /// Target base width: base grains are added while the row is narrower (default 40).
    pub width: f64,
    /// Half-width x of the uniform diameter distribution on [1 - x, 1 + x] (default 0.05).
    pub dispersion: f64,
    /// Base grains are raised by a uniform offset on [0, base_roughness] (default 0.5).
    pub base_roughness: f64,
    /// Seed of every random stream (default 1).
    pub seed: u64,
    /// Two bodies touch when their gap is at most this (diameters, in [`MIN_CONTACT_TOL`,
    /// `MAX_CONTACT_TOL`]; default 1e-9).
    pub contact_tol: f64,
    /// Which touching bodies block a move (default `travel`; files that name none were
    /// written under `cone`).
    #[serde(default = "ContactRule::unnamed")]
    pub contact_rule: ContactRule,
}

impl Default for DepositParams {
    fn default() -> Self {
        DepositParams {
            grains: 1000,
            width: 40.0,
            dispersion: 0.05,
            base_roughness: 0.5,
            seed: 1,
            contact_tol: crate::tolerances::DEFAULT_CONTACT_TOL,
            contact_rule: ContactRule::default(),
        }
    }
}

/// Largest die width accepted (diameters).
pub const MAX_WIDTH: f64 = 10_000.0;
/// Largest number of grains accepted.
pub const MAX_GRAINS: usize = 10_000_000;

impl DepositParams {
    /// Checks every parameter's range; the error names the first one out of range.
    pub fn validate(&self) -> Result<()> {
        if !(self.width.is_finite() && (2.0..=MAX_WIDTH).contains(&self.width)) {
            return Err(Error::param(
                "width",
                self.width,
                format!("a number in [2, {MAX_WIDTH}]"),
            ));
        }
        if !(self.dispersion.is_finite() && (0.0..1.0).contains(&self.dispersion)) {
            return Err(Error::param(
                "dispersion",
                self.dispersion,
                "a number in [0, 1)",
            ));
        }
        if !(self.base_roughness.is_finite() && (0.0..=1.0).contains(&self.base_roughness)) {
            return Err(Error::param(
                "base_roughness",
                self.base_roughness,
                "a number in [0, 1]",
            ));
        }
        if !(self.contact_tol.is_finite()
            && (MIN_CONTACT_TOL..=MAX_CONTACT_TOL).contains(&self.contact_tol))
        {
            return Err(Error::param(
                "contact_tol",
                self.contact_tol,
                format!("a number in [{MIN_CONTACT_TOL:e}, {MAX_CONTACT_TOL:e}]"),
            ));
        }
        if self.grains < 2 || self.grains > MAX_GRAINS {
            return Err(Error::param(
                "grains",
                self.grains,
                format!("an integer in [2, {MAX_GRAINS}], more than the base needs"),
            ));
        }
        Ok(())
    }

    /// Largest circumradius a grain can have (diameters).
    pub fn max_radius(&self) -> f64 {
        0.5 * (1.0 + self.dispersion)
    }

    /// Width and largest grain radius the neighbour grid of a bed made with these
    /// parameters is built for (the target width plus one cell each side: the base may
    /// overshoot it). Every bed of a run, deposited or restored from a snapshot, must use
    /// the same grid: its cells set the order in which contacts are found, and so
    /// tie-breaks between supports.
    pub fn grid_extent(&self) -> (f64, f64) {
        (self.width + 2.0, self.max_radius())
    }
}
