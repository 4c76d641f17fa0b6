//! The paper's figures (and ours) from finished runs: SVG with plotters, each with its data
//! as CSV beside it, and `README.md` with the table of the paper's findings.
//!
//! - `data.rs`: the finished runs as curves of steady values against A (seeds pooled);
//! - `paper.rs`: one function per figure of the paper (fig1 to fig8);
//! - `findings.rs`: the paper's ten findings, each judged from the data;
//! - `sides.rs`: the figures over the number of sides;
//! - `readme.rs`: the README that lists the figures and the findings.

mod data;
mod findings;
mod paper;
mod readme;
mod sides;

pub use data::{
    CurveKey, Curves, DISK, MAIN_DISPERSION, PENTAGON, Point, Val, WIDE_DISPERSION, check_pools,
    curves,
};
pub use findings::findings;
pub use readme::write_readme;
pub use sides::{has_sides, render_sides, sides_account};

use crate::error::Result;
use crate::names;
use crate::output::Summary;
use crate::plot::print_size;
use crate::run::{RunSpec, read_spec};
use crate::shape::{Family, ShapeClass};
use crate::snapshot::{ensure_dir, write_atomic};
use std::path::{Path, PathBuf};

/// A finished run found on disk.
#[derive(Clone, Debug)]
pub struct Finished {
    /// Its directory.
    pub dir: PathBuf,
    /// Its specification.
    pub spec: RunSpec,
    /// Its summary.
    pub summary: Summary,
    /// Its shape's family and number of sides (from the summary, or for a summary written
    /// before it recorded the family, from the shape its specification names).
    pub class: ShapeClass,
}

/// A run directory below the root that [`collect`] left out, and why.
#[derive(Clone, Debug)]
pub struct Skipped {
    /// Its directory.
    pub dir: PathBuf,
    /// Why: in progress (and who writes it), unfinished, or unreadable.
    pub why: String,
}

/// Every finished run below `root` (directories holding run.json and summary.json), and the
/// run directories left out: runs in progress (another process holds their lock), unfinished
/// runs and runs whose files do not read.
pub fn collect(root: &Path) -> (Vec<Finished>, Vec<Skipped>) {
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        if d.join(names::RUN).exists() {
            match read_finished(&d) {
                Ok(f) => out.push(f),
                Err(why) => skipped.push(Skipped {
                    dir: d.clone(),
                    why,
                }),
            }
        }
        if let Ok(rd) = std::fs::read_dir(&d) {
            let mut subs: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_dir())
                .collect();
            subs.sort();
            stack.extend(subs.into_iter().rev());
        }
    }
    out.sort_by(|a, b| a.dir.cmp(&b.dir));
    skipped.sort_by(|a, b| a.dir.cmp(&b.dir));
    (out, skipped)
}

fn read_finished(d: &Path) -> std::result::Result<Finished, String> {
    if let Some(holder) = crate::lock::holder(d) {
        return Err(format!("in progress, written by {holder}"));
    }
    if !crate::run::is_complete(d) {
        return Err("unfinished (archtap tap --resume DIR continues it)".into());
    }
    let spec = read_spec(d).map_err(|e| e.to_string())?;
    let path = d.join(names::SUMMARY);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut summary =
        serde_json::from_str::<Summary>(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    crate::run::restat(&mut summary, &spec, d).map_err(|e| e.to_string())?;
    let class = run_class(d, &summary)?;
    Ok(Finished {
        dir: d.to_path_buf(),
        spec,
        summary,
        class,
    })
}

/// A finished run's shape class: from its summary's `shape_kind`, checked against its
/// `sides`; for a summary written before the family was recorded, from the run's final
/// snapshot, which records an outline's vertices (the shape file the run was made from
/// may be gone, moved or edited).
fn run_class(d: &Path, summary: &Summary) -> std::result::Result<ShapeClass, String> {
    match (summary.shape_kind, summary.sides) {
        (Some(f), sides) => ShapeClass::of(f, sides).ok_or_else(|| {
            format!(
                "{}: 'shape_kind' is \"{}\" but 'sides' is {}",
                d.join(names::SUMMARY).display(),
                f.name(),
                sides.map_or("null (a disk)".into(), |n| n.to_string())
            )
        }),
        (None, None) => Ok(ShapeClass::Disk),
        (None, Some(_)) => {
            /// The shape fields of a snapshot, the grains skipped.
            #[derive(serde::Deserialize)]
            struct Head {
                #[serde(default)]
                shape_kind: Option<Family>,
                sides: Option<u32>,
                #[serde(default)]
                shape_vertices: Option<serde::de::IgnoredAny>,
            }
            let path = d.join(names::FINAL);
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let head: Head =
                serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok(ShapeClass::recorded(
                head.shape_kind,
                head.sides,
                head.shape_vertices.is_some(),
            ))
        }
    }
}

/// What one figure wrote.
pub struct Written {
    /// File name of the SVG.
    pub svg: String,
    /// File name of its CSV.
    pub csv: String,
    /// One-line description.
    pub what: String,
}

pub(super) struct Out<'a> {
    dir: &'a Path,
    written: Vec<Written>,
}

impl Out<'_> {
    fn put(&mut self, stem: &str, what: &str, svg_text: &str, csv: &str) -> Result<()> {
        write_atomic(
            &self.dir.join(format!("{stem}.svg")),
            print_size(svg_text).as_bytes(),
        )?;
        write_atomic(&self.dir.join(format!("{stem}.csv")), csv.as_bytes())?;
        self.written.push(Written {
            svg: format!("{stem}.svg"),
            csv: format!("{stem}.csv"),
            what: what.into(),
        });
        Ok(())
    }
}

pub(super) fn dispersion_label(d: i64) -> String {
    format!("{}", d as f64 / 1000.0)
}

/// Renders every figure the runs allow into `out`; returns what was written.
pub fn render(runs: &[Finished], out: &Path) -> Result<Vec<Written>> {
    check_pools(runs)?;
    ensure_dir(out)?;
    // A rendering killed in the middle of a write leaves a temporary file.
    crate::snapshot::remove_stale_temps(out);
    let cv = curves(runs);
    let mut o = Out {
        dir: out,
        written: Vec::new(),
    };
    let pent = data::curve(&cv, PENTAGON, MAIN_DISPERSION);
    paper::fig1(&mut o, &pent)?;
    paper::fig2(&mut o, &pent)?;
    paper::fig3(&mut o, runs, &cv)?;
    paper::fig4(&mut o, &cv)?;
    paper::fig5(&mut o, runs)?;
    paper::fig6(&mut o, &cv)?;
    paper::fig7(&mut o, runs, &cv)?;
    paper::fig8(&mut o, &cv)?;
    if o.written.is_empty() {
        return Err(crate::error::Error::param(
            "from",
            format!("a directory of {} finished runs", runs.len()),
            "a directory holding finished runs a figure can be drawn from (constant-amplitude sweeps, protocols)",
        ));
    }
    Ok(o.written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(kind: Option<Family>, sides: Option<u32>) -> Summary {
        let text = serde_json::json!({
            "schema": "archtap.summary.v1", "shape": "kite", "sides": sides,
            "amplitude": 1.5, "taps": 2, "last": 1, "columns": {}, "n_s": {},
            "protocol": "constant", "segments": []
        });
        let mut s: Summary = serde_json::from_value(text).unwrap();
        s.shape_kind = kind;
        s
    }

    #[test]
    fn a_run_s_class_is_read_from_its_summary_or_for_an_old_one_from_its_final_snapshot() {
        let d = tempfile::tempdir().unwrap();
        let write = |v: serde_json::Value| {
            std::fs::write(d.path().join(names::FINAL), v.to_string()).unwrap()
        };
        // Recorded: taken as it is, the final snapshot not read.
        let c = run_class(d.path(), &summary(Some(Family::Outline), Some(5)));
        assert_eq!(c, Ok(ShapeClass::Outline(5)));
        assert_eq!(
            run_class(d.path(), &summary(Some(Family::Regular), Some(5))),
            Ok(ShapeClass::Regular(5))
        );
        // Old, of an outline from a shape file that may be gone: its final snapshot records
        // the outline, so a five-vertex kite is not the paper's pentagon.
        write(
            serde_json::json!({"sides": 5, "shape_vertices": [[1, 0], [0, 1], [-1, 0], [0, -1], [0.5, -0.9]]}),
        );
        assert_eq!(
            run_class(d.path(), &summary(None, Some(5))),
            Ok(ShapeClass::Outline(5))
        );
        write(serde_json::json!({"sides": 5}));
        assert_eq!(
            run_class(d.path(), &summary(None, Some(5))),
            Ok(ShapeClass::Regular(5))
        );
        assert_eq!(
            run_class(d.path(), &summary(None, None)),
            Ok(ShapeClass::Disk)
        );
        // A family that contradicts the sides is refused, naming the field.
        for (kind, sides) in [
            (Family::Disk, Some(5)),
            (Family::Regular, None),
            (Family::Outline, None),
        ] {
            let e = run_class(d.path(), &summary(Some(kind), sides)).unwrap_err();
            assert!(
                e.contains("'shape_kind'") && e.contains("summary.json"),
                "{e}"
            );
        }
    }
}
