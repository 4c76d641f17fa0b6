//! Building beds: the die's base (stage a) and sequential deposition (stage b).

mod base;
pub mod event;
pub mod freefall;
mod params;
mod rest;
mod sequential;
pub mod tap;

pub use base::build_base;
pub use params::{DepositParams, MAX_GRAINS, MAX_WIDTH};
pub use sequential::{deposit, fill_sequentially};
pub use tap::{TapParams, TapStats, Workspace, tap, tap_in};

use crate::grain::{Disk, Grain, Polygon, PolygonKind};
use crate::shape::{ShapeKind, ShapeSpec};

/// Code generic over the grain type, run for the type a [`ShapeSpec`] names.
pub trait ShapeVisitor {
    /// What the visit returns.
    type Output;
    /// Runs with the concrete grain type `G` and its shared data.
    fn visit<G: Grain>(self, spec: &ShapeSpec, kind: G::Kind) -> Self::Output;
}

/// Calls `v.visit::<G>` with the grain type of `spec`: [`Disk`] or [`Polygon`].
pub fn dispatch<V: ShapeVisitor>(spec: &ShapeSpec, v: V) -> V::Output {
    match polygon_kind(spec) {
        None => v.visit::<Disk>(spec, ()),
        Some(kind) => v.visit::<Polygon>(spec, kind),
    }
}

/// The polygon kind of `spec`: its outline from a shape file, or the regular polygon of its
/// number of sides; `None` for a disk.
pub fn polygon_kind(spec: &ShapeSpec) -> Option<PolygonKind> {
    match &spec.kind {
        ShapeKind::Disk => None,
        ShapeKind::Regular { sides } => Some(PolygonKind::new((*sides).max(3)).expect("n >= 3")),
        ShapeKind::Outline { vertices } => {
            let unit: Vec<crate::geom::Vec2> = vertices
                .iter()
                .map(|p| crate::geom::v2(p[0], p[1]))
                .collect();
            Some(PolygonKind::from_unit(&unit))
        }
    }
}
