//! Per-configuration observables (model.md, "Observables").
//!
//! - **phi**: area of grains inside the window over the window's area, clipped exactly. The
//!   window spans the die's full width, from `margin` above the highest point of the base to
//!   `margin` below the free surface (default margin 3 diameters); the free surface is the
//!   mean, over columns 1 diameter wide, of the highest grain point in each column.
//!   `phi_bulk` uses the same definition with no margins. `phi_inner` is phi in the same
//!   window narrowed by a wall margin (default 3 diameters) at each wall, so that wall
//!   layers (ordering against a flat wall, grains ratcheting away from it) can be told from
//!   the bulk.
//! - **z**: mean number of grains touching a mobile grain whose centre lies in the window
//!   (base grains count, walls do not, a face contact counts once); `mean_supports` the mean
//!   number of recorded supports of the same grains (walls included).
//! - **arches**: see [`crate::arches`]; counted over the whole bed, with each arch's span,
//!   height and grains per unit span ([`crate::arches::ArchShape`]).

use crate::arches::{
    ArchShape, arch_shapes, arch_stats, find_arches, grain_supports, mean_geometry,
};
use crate::bed::Bed;
use crate::grain::Grain;
use serde::{Deserialize, Serialize};

/// Default distance (diameters) between the window and the base's top and the free surface.
pub const WINDOW_MARGIN: f64 = 3.0;

/// Default distance (diameters) the inner window of `phi_inner` keeps from each wall.
pub const WALL_MARGIN: f64 = 3.0;
/// Largest wall margin accepted (diameters).
pub const MAX_WALL_MARGIN: f64 = 1000.0;

/// Width (diameters) of the columns over which the free surface is averaged.
pub const SURFACE_COLUMN: f64 = 1.0;

/// How far (diameters) a grain's top must lie below every column it spans for the free
/// surface to skip it: more than the rounding of a point on one of its edges.
pub const SURFACE_SKIP_SLACK: f64 = 1e-12;

/// An axis-aligned rectangle (diameters).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// Left edge.
    pub x0: f64,
    /// Bottom edge.
    pub y0: f64,
    /// Right edge.
    pub x1: f64,
    /// Top edge.
    pub y1: f64,
}

impl Window {
    /// Area (square diameters); zero when empty.
    pub fn area(&self) -> f64 {
        ((self.x1 - self.x0) * (self.y1 - self.y0)).max(0.0)
    }
}

/// The observables of one configuration.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Observables {
    /// Packing fraction in the window; `None` when the bed is too shallow for a window.
    pub phi: Option<f64>,
    /// Packing fraction of the whole bed between the base's top and the free surface.
    pub phi_bulk: Option<f64>,
    /// Packing fraction in the window narrowed by the wall margin at each wall; `None`
    /// when either window is empty.
    #[serde(default)]
    pub phi_inner: Option<f64>,
    /// The window phi and z are measured in.
    pub window: Option<Window>,
    /// Height of the free surface (diameters).
    pub free_surface: f64,
    /// Highest point of the base (diameters).
    pub base_top: f64,
    /// Mean number of grain contacts of the mobile grains centred in the window.
    pub z: Option<f64>,
    /// Mean number of supports (grains and walls) of the same grains.
    pub mean_supports: Option<f64>,
    /// How many mobile grains are centred in the window.
    pub window_grains: usize,
    /// Number of arches over the whole bed.
    pub arches: usize,
    /// Fraction of the mobile grains in arches.
    pub arch_fraction: f64,
    /// Mean arch size (grains); `None` without arches.
    pub mean_arch_size: Option<f64>,
    /// Largest arch size (0 without arches).
    pub max_arch_size: usize,
    /// Arch size -> number of arches of that size.
    pub arch_sizes: std::collections::BTreeMap<usize, usize>,
    /// Mean arch span (diameters); `None` without arches (or from an older snapshot).
    #[serde(default)]
    pub mean_arch_span: Option<f64>,
    /// Mean arch height (diameters); `None` without arches.
    #[serde(default)]
    pub mean_arch_height: Option<f64>,
    /// Mean number of grains per unit span of an arch (per diameter); `None` without arches.
    #[serde(default)]
    pub grains_per_span: Option<f64>,
    /// Every arch's size, span and height, in the order of their smallest grain id.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub arch_shapes: Vec<ArchShape>,
}

/// Height of the free surface: mean over columns of the highest grain point.
pub fn free_surface<G: Grain>(bed: &Bed<G>) -> f64 {
    let w = bed.width();
    let cols = (w / SURFACE_COLUMN).ceil().max(1.0) as usize;
    let mut top = vec![f64::NEG_INFINITY; cols];
    // The highest grains first (the last deposited, as a rule): a grain whose top lies below
    // every column it spans has found, by more than the rounding of a point on one of its
    // edges, cannot raise one (a maximum, so the order changes nothing).
    for g in bed.grains().iter().rev() {
        let (x0, x1) = g.x_extent();
        let k0 = ((x0 / SURFACE_COLUMN).floor().max(0.0) as usize).min(cols - 1);
        let k1 = ((x1 / SURFACE_COLUMN).floor().max(0.0) as usize).min(cols - 1);
        let hi = g.y_extent().1;
        if top[k0..=k1].iter().all(|&t| hi + SURFACE_SKIP_SLACK <= t) {
            continue;
        }
        for (k, t) in top.iter_mut().enumerate().take(k1 + 1).skip(k0) {
            let a = k as f64 * SURFACE_COLUMN;
            let b = (a + SURFACE_COLUMN).min(w);
            if let Some(y) = g.top_in_slab(a, b) {
                *t = t.max(y);
            }
        }
    }
    let found: Vec<f64> = top.into_iter().filter(|t| t.is_finite()).collect();
    if found.is_empty() {
        0.0
    } else {
        found.iter().sum::<f64>() / found.len() as f64
    }
}

/// Total area of the grains that `reaches` keeps, each counted by `area` (its part inside
/// the region the two describe), in id order.
fn covered<G: Grain>(bed: &Bed<G>, reaches: impl Fn(&G) -> bool, area: impl Fn(&G) -> f64) -> f64 {
    bed.grains().iter().filter(|g| reaches(g)).map(area).sum()
}

/// Area fraction of the band `y0 <= y <= y1` across the die covered by grains.
fn band_fraction<G: Grain>(bed: &Bed<G>, y0: f64, y1: f64) -> Option<f64> {
    if y1 <= y0 {
        return None;
    }
    let area = covered(
        bed,
        |g| {
            let (lo, hi) = g.y_extent();
            hi > y0 && lo < y1
        },
        |g| g.area_in_band(y0, y1),
    );
    Some(area / (bed.width() * (y1 - y0)))
}

/// Area fraction of the rectangle `win` covered by grains, each clipped to it exactly
/// ([`Grain::area_in_rect`]). With `win` spanning the die it equals [`band_fraction`] to
/// rounding; phi keeps the band's computation, bit for bit as before the inner window.
fn window_fraction<G: Grain>(bed: &Bed<G>, win: &Window) -> Option<f64> {
    if win.y1 <= win.y0 || win.x1 <= win.x0 {
        return None;
    }
    let area = covered(
        bed,
        |g| {
            let (lo, hi) = g.y_extent();
            let (l, r) = g.x_extent();
            hi > win.y0 && lo < win.y1 && r > win.x0 && l < win.x1
        },
        |g| g.area_in_rect(win.x0, win.y0, win.x1, win.y1),
    );
    Some(area / win.area())
}

/// Measures every observable of `bed` with the window `margin` (diameters) in from the base's
/// top and the free surface, and `phi_inner` in that window kept `wall_margin` (diameters)
/// clear of each wall.
pub fn measure<G: Grain>(bed: &mut Bed<G>, margin: f64, wall_margin: f64) -> Observables {
    let base_top = (0..bed.len())
        .filter(|&i| bed.is_fixed(i))
        .map(|i| bed.grain(i).y_extent().1)
        .fold(0.0, f64::max);
    let surface = free_surface(bed);
    let win = Window {
        x0: 0.0,
        y0: base_top + margin,
        x1: bed.width(),
        y1: surface - margin,
    };
    let phi = band_fraction(bed, win.y0, win.y1);
    let phi_bulk = band_fraction(bed, base_top, surface);
    let inner = Window {
        x0: wall_margin,
        x1: bed.width() - wall_margin,
        ..win
    };
    let phi_inner = window_fraction(bed, &inner);
    let inside: Vec<usize> = (0..bed.len())
        .filter(|&i| !bed.is_fixed(i))
        .filter(|&i| {
            let y = bed.grain(i).pose().y;
            y >= win.y0 && y <= win.y1
        })
        .collect();
    let (z, mean_supports) = if inside.is_empty() {
        (None, None)
    } else {
        let n = inside.len() as f64;
        let contacts: usize = inside.iter().map(|&i| bed.grain_contact_count(i)).sum();
        let supports: usize = inside.iter().map(|&i| bed.supports(i).len()).sum();
        (Some(contacts as f64 / n), Some(supports as f64 / n))
    };
    let mobile = (0..bed.len()).filter(|&i| !bed.is_fixed(i)).count();
    let set = find_arches(&grain_supports(bed));
    let arch = arch_stats(&set, mobile);
    let shapes = arch_shapes(bed, &set);
    let (mean_arch_span, mean_arch_height, grains_per_span) = mean_geometry(&shapes);
    Observables {
        mean_arch_span,
        mean_arch_height,
        grains_per_span,
        arch_shapes: shapes,
        arches: arch.arches,
        arch_fraction: arch.arch_fraction,
        mean_arch_size: arch.mean_arch_size,
        max_arch_size: arch.max_arch_size,
        arch_sizes: arch.arch_sizes,
        phi,
        phi_bulk,
        phi_inner,
        window: phi.map(|_| win),
        free_surface: surface,
        base_top,
        z,
        mean_supports,
        window_grains: inside.len(),
    }
}
