//! Stage b: sequential deposition (model.md, "Initial fill").

use super::base::{build_base, draw_radius};
use super::params::DepositParams;
use crate::bed::Bed;
use crate::error::{Error, Result};
use crate::geom::Pose;
use crate::grain::Grain;
use crate::rng::{Stream, stream};
use crate::shape::ShapeSpec;
use rand::RngExt;
use std::f64::consts::TAU;

/// Height (diameters) above the pile's top at which a grain's lowest point is released.
pub const RELEASE_CLEARANCE: f64 = 0.5;

/// Builds the paper's initial packing: the base, then `grains - base` grains released one at
/// a time at a random x inside the walls and a random orientation, each moving by steepest
/// descent until stable.
pub fn deposit<G: Grain>(spec: &ShapeSpec, kind: G::Kind, p: &DepositParams) -> Result<Bed<G>> {
    p.validate()?;
    let (grid_w, grid_r) = p.grid_extent();
    let mut bed = Bed::<G>::new(spec.clone(), kind, grid_w, grid_r, p.contact_tol);
    bed.set_contact_rule(p.contact_rule);
    let base = build_base(&mut bed, p);
    if p.grains <= base {
        return Err(Error::param(
            "grains",
            p.grains,
            format!(
                "more than the {base} grains the base of a die {} wide needs",
                p.width
            ),
        ));
    }
    fill_sequentially(&mut bed, p, p.grains - base)?;
    Ok(bed)
}

/// Releases `count` new grains one at a time and settles each (sequential deposition).
pub fn fill_sequentially<G: Grain>(
    bed: &mut Bed<G>,
    p: &DepositParams,
    count: usize,
) -> Result<()> {
    let mut rng = stream(p.seed, Stream::Fill, 0);
    let w = bed.width();
    let mut top = bed.top();
    for _ in 0..count {
        let r = draw_radius(&mut rng, p.dispersion);
        let x = r + rng.random::<f64>() * (w - 2.0 * r).max(0.0);
        let angle = rng.random::<f64>() * TAU;
        let g = G::make(
            &bed.kind,
            r,
            Pose::new(x, top + r + RELEASE_CLEARANCE, angle),
        );
        let id = bed.push(g, false);
        bed.settle(id)?;
        top = top.max(bed.grain(id).y_extent().1);
    }
    Ok(())
}
