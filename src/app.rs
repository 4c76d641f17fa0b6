//! Jobs the command line runs: they validate, compute, and write their outputs atomically.

use crate::engine::{DepositParams, ShapeVisitor, deposit, dispatch};
use crate::error::Result;
use crate::grain::Grain;
use crate::observables::{WINDOW_MARGIN, measure};
use crate::render::{RenderOptions, svg};
use crate::shape::ShapeSpec;
use crate::snapshot::{Snapshot, ensure_dir, write_atomic};
use std::path::Path;
use std::time::Instant;

struct DepositJob<'a> {
    params: &'a DepositParams,
}

impl ShapeVisitor for DepositJob<'_> {
    type Output = Result<Snapshot>;
    fn visit<G: Grain>(self, spec: &ShapeSpec, kind: G::Kind) -> Result<Snapshot> {
        let mut bed = deposit::<G>(spec, kind, self.params)?;
        let obs = measure(&mut bed, WINDOW_MARGIN);
        Ok(Snapshot::from_bed(&bed, self.params, obs))
    }
}

/// Builds a sequential deposit in memory.
pub fn deposit_snapshot(spec: &ShapeSpec, params: &DepositParams) -> Result<Snapshot> {
    params.validate()?;
    dispatch(spec, DepositJob { params })
}

/// `archtap deposit`: builds the initial packing and writes `out/snapshot.json` and
/// `out/snapshot.svg`. Returns the one-line summary.
pub fn run_deposit(spec: &ShapeSpec, params: &DepositParams, out: &Path) -> Result<String> {
    params.validate()?;
    ensure_dir(out)?;
    let t = Instant::now();
    let snap = deposit_snapshot(spec, params)?;
    let secs = t.elapsed().as_secs_f64();
    write_atomic(&out.join("snapshot.json"), snap.to_json().as_bytes())?;
    write_atomic(
        &out.join("snapshot.svg"),
        svg(&snap, &RenderOptions::default()).as_bytes(),
    )?;
    Ok(summary_line("deposit", &snap, secs))
}

/// One line: shape, grains, width, phi, z and time.
pub fn summary_line(what: &str, snap: &Snapshot, secs: f64) -> String {
    let base = snap.grains.iter().filter(|g| g.fixed).count();
    let o = &snap.observables;
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    format!(
        "{what}: {} grains of {} ({base} in the base), width {:.3}, phi {} (bulk {}), z {}, {:.2} s",
        snap.grains.len(),
        snap.shape,
        snap.die.width,
        f(o.phi),
        f(o.phi_bulk),
        f(o.z),
        secs
    )
}
