//! Building beds: the die's base (stage a) and sequential deposition (stage b).

mod base;
pub mod event;
pub mod freefall;
mod params;
mod sequential;
pub mod tap;

pub use base::build_base;
pub use params::{DepositParams, MAX_GRAINS, MAX_WIDTH};
pub use sequential::{deposit, fill_sequentially};
pub use tap::{TapParams, TapStats, tap};

use crate::grain::{Disk, Grain, Polygon, PolygonKind};
use crate::shape::ShapeSpec;

/// Code generic over the grain type, run for the type a [`ShapeSpec`] names.
pub trait ShapeVisitor {
    /// What the visit returns.
    type Output;
    /// Runs with the concrete grain type `G` and its shared data.
    fn visit<G: Grain>(self, spec: &ShapeSpec, kind: G::Kind) -> Self::Output;
}

/// Calls `v.visit::<G>` with the grain type of `spec`: [`Disk`] or [`Polygon`].
pub fn dispatch<V: ShapeVisitor>(spec: &ShapeSpec, v: V) -> V::Output {
    match spec.sides {
        None => v.visit::<Disk>(spec, ()),
        Some(n) => {
            let kind = PolygonKind::new(n.max(3)).expect("n >= 3");
            v.visit::<Polygon>(spec, kind)
        }
    }
}
