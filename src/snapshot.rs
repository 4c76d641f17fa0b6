//! The snapshot format `archtap.snapshot.v1` (a contract: other tools read it).
//!
//! One JSON object:
//! - `schema`: `"archtap.snapshot.v1"`; `shape`: the shape's name; `shape_kind`: its family
//!   (`"disk"`, `"regular"`, `"outline"`; absent from snapshots written before it was
//!   recorded); `sides`: the number of sides, or `null` for disks; `shape_vertices`: an
//!   outline's unit vertices (absent for disks and regular polygons);
//! - `die`: `{"width": W, "floor": 0.0}` (diameters);
//! - `params`: the deposit parameters the bed was built with (see [`DepositParams`]);
//! - `grains`: per grain `{"id", "x", "y", "angle", "radius" (circumradius), "fixed" (base),
//!   "vertices" ([[x, y], ...] counter-clockwise, world frame; empty for disks; derived
//!   from the pose when read without them),
//!   "supports" (ids of supporting grains), "wall_supports" (`"left"`, `"right"`, `"floor"`)}`;
//! - `observables`: see [`Observables`] (`phi`, `phi_bulk`, `window`, `z`, `arches`, ...);
//! - `arches`: each arch as a list of grain ids; `taps`: taps applied since the deposit.
//!
//! Later versions add fields and keep these; readers ignore fields they do not know.
//! Files are written atomically (a temporary file in the same directory, then a rename).

use crate::bed::{Bed, Owner};
use crate::engine::DepositParams;
use crate::error::{Error, Result};
use crate::geom::Pose;
use crate::grain::{Boundary, Grain};
use crate::names;
use crate::observables::Observables;
use crate::shape::{Family, ShapeClass, ShapeSpec};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The schema tag of this version.
pub const SCHEMA: &str = "archtap.snapshot.v1";

/// The die of a snapshot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Die {
    /// Wall-to-wall width W (diameters).
    pub width: f64,
    /// Height of the floor (always 0).
    pub floor: f64,
}

/// One grain of a snapshot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GrainRecord {
    /// Index in `grains` (base grains first).
    pub id: usize,
    /// Centre x (diameters).
    pub x: f64,
    /// Centre y (diameters).
    pub y: f64,
    /// Orientation (radians).
    pub angle: f64,
    /// Circumradius (diameters).
    pub radius: f64,
    /// True for base grains.
    pub fixed: bool,
    /// Vertices, counter-clockwise, world frame; empty for disks.
    #[serde(default)]
    pub vertices: Vec<[f64; 2]>,
    /// Ids of the grains supporting this one.
    #[serde(default)]
    pub supports: Vec<usize>,
    /// Walls or floor supporting this one.
    #[serde(default)]
    pub wall_supports: Vec<String>,
}

use crate::tolerances::VERTEX_SLACK;

/// A whole snapshot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// Shape name.
    pub shape: String,
    /// The shape's family (`"disk"`, `"regular"`, `"outline"`); absent from snapshots written
    /// before it was recorded, which `sides` and `shape_vertices` tell apart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape_kind: Option<Family>,
    /// Number of sides (an outline's vertices), `None` for disks.
    pub sides: Option<u32>,
    /// The unit outline of a shape from a shape file (circumradius 1 about the centroid,
    /// counter-clockwise; absent for disks and regular polygons).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape_vertices: Option<Vec<[f64; 2]>>,
    /// The die.
    pub die: Die,
    /// Deposit parameters.
    #[serde(default)]
    pub params: DepositParams,
    /// Taps applied since the sequential deposit (0 for a deposit); tap k of a run uses the
    /// random stream keyed by k, so a run continued from a snapshot continues the numbering.
    #[serde(default)]
    pub taps: u64,
    /// Grains, by id.
    pub grains: Vec<GrainRecord>,
    /// Observables of this configuration.
    #[serde(default)]
    pub observables: Observables,
    /// Arches: each a list of grain ids (components of the mutual-stability graph).
    #[serde(default)]
    pub arches: Vec<Vec<usize>>,
}

fn wall_name(o: Owner) -> Option<&'static str> {
    match o {
        Owner::Left => Some("left"),
        Owner::Right => Some("right"),
        Owner::Floor => Some("floor"),
        Owner::Grain(_) => None,
    }
}

impl Snapshot {
    /// Records `bed` with its parameters and observables.
    pub fn from_bed<G: Grain>(bed: &Bed<G>, params: &DepositParams, obs: Observables) -> Self {
        let grains = (0..bed.len())
            .map(|i| {
                let g = bed.grain(i);
                let p = g.pose();
                let sup = bed.supports(i);
                GrainRecord {
                    id: i,
                    x: p.x,
                    y: p.y,
                    angle: p.angle,
                    radius: g.radius(),
                    fixed: bed.is_fixed(i),
                    vertices: g.vertices().iter().map(|v| [v.x, v.y]).collect(),
                    supports: sup
                        .iter()
                        .filter_map(|o| match o {
                            Owner::Grain(j) => Some(*j),
                            _ => None,
                        })
                        .collect(),
                    wall_supports: sup
                        .iter()
                        .filter_map(|o| wall_name(*o))
                        .map(String::from)
                        .collect(),
                }
            })
            .collect();
        Snapshot {
            schema: SCHEMA.into(),
            shape: bed.spec.name.clone(),
            shape_kind: Some(bed.spec.kind.family()),
            sides: bed.spec.sides(),
            shape_vertices: bed.spec.kind.outline().map(<[_]>::to_vec),
            die: Die {
                width: bed.width(),
                floor: 0.0,
            },
            params: params.clone(),
            taps: 0,
            arches: crate::arches::find_arches(&crate::arches::grain_supports(bed)).arches,
            grains,
            observables: obs,
        }
    }

    /// Every grain's supporting grains, as recorded.
    pub fn grain_supports(&self) -> Vec<Vec<usize>> {
        self.grains.iter().map(|g| g.supports.clone()).collect()
    }

    /// The family and number of sides of the shape this snapshot holds.
    pub fn class(&self) -> ShapeClass {
        ShapeClass::recorded(self.shape_kind, self.sides, self.shape_vertices.is_some())
    }

    /// The shape this snapshot holds.
    pub fn shape_spec(&self) -> Result<ShapeSpec> {
        ShapeSpec::from_recorded(
            &self.shape,
            self.shape_kind,
            self.sides,
            self.shape_vertices.as_deref(),
        )
    }

    /// Rebuilds the bed (poses, sizes, base flags and recorded supports).
    pub fn to_bed<G: Grain>(&self, kind: G::Kind, path: &Path) -> Result<Bed<G>> {
        let bad = |msg: String| Error::Snapshot {
            path: path.to_path_buf(),
            msg,
        };
        // The neighbour grid of the deposit this snapshot came from, unless its grains do
        // not fit it (an edited snapshot).
        let (mut grid_w, mut grid_r) = self.params.grid_extent();
        let max_r = self.grains.iter().map(|g| g.radius).fold(0.0, f64::max);
        grid_r = grid_r.max(max_r);
        if self.die.width + 2.0 > grid_w + 1.0 {
            grid_w = self.die.width + 2.0;
        }
        let mut bed = Bed::<G>::new(
            self.shape_spec()?,
            kind,
            grid_w,
            grid_r,
            self.params.contact_tol,
        );
        bed.set_width(self.die.width);
        bed.set_contact_rule(self.params.contact_rule);
        let w = self.die.width;
        for (k, g) in self.grains.iter().enumerate() {
            if g.id != k {
                return Err(bad(format!("grain at position {k} has id {}", g.id)));
            }
            // Centres first: a grain far outside would not even fit the neighbour grid.
            let top = self.params.grains as f64 * 4.0 + 100.0;
            if !(0.0..=w).contains(&g.x) || !(self.die.floor..=top).contains(&g.y) {
                return Err(bad(format!(
                    "grain {k} lies outside the die: its centre ({}, {}) must be within x in [0, {w}] and y in [{}, {top}]",
                    g.x, g.y, self.die.floor
                )));
            }
            bed.push(
                G::make(&bed.kind, g.radius, Pose::new(g.x, g.y, g.angle)),
                g.fixed,
            );
        }
        let tol = self.params.contact_tol;
        for k in 0..bed.len() {
            for b in [Boundary::Floor, Boundary::LeftWall, Boundary::RightWall(w)] {
                let depth = bed.grain(k).boundary_overlap(b);
                if depth > tol {
                    return Err(bad(format!(
                        "grain {k} crosses the {} by {depth:.3e} diameters (more than the contact tolerance {tol:e})",
                        match b {
                            Boundary::Floor => "floor",
                            Boundary::LeftWall => "left wall",
                            Boundary::RightWall(_) => "right wall",
                        }
                    )));
                }
            }
            if let Some(&(j, gap)) = bed.overlapping(k).first() {
                return Err(bad(format!(
                    "grains {k} and {j} overlap by {:.3e} diameters (more than the contact tolerance {tol:e})",
                    -gap
                )));
            }
        }
        // The vertices are derived from the pose: recorded ones that disagree with it (or run
        // clockwise) come from another tool's mistake. Absent ones are derived.
        for (k, g) in self.grains.iter().enumerate() {
            if g.vertices.is_empty() {
                continue;
            }
            let want = bed.grain(k).vertices();
            let off = if want.len() == g.vertices.len() {
                want.iter()
                    .zip(&g.vertices)
                    .map(|(w, v)| (w.x - v[0]).hypot(w.y - v[1]))
                    .fold(0.0, f64::max)
            } else {
                f64::INFINITY
            };
            if off > VERTEX_SLACK {
                return Err(bad(format!(
                    "grain {k}: its 'vertices' disagree with its pose (x, y, angle, radius) by {off:.3e} diameters; they are derived from the pose: remove them, or correct the pose"
                )));
            }
        }
        for (k, g) in self.grains.iter().enumerate() {
            let mut sup: Vec<Owner> = Vec::new();
            for &j in &g.supports {
                if j >= self.grains.len() {
                    return Err(bad(format!("grain {k} is supported by unknown grain {j}")));
                }
                sup.push(Owner::Grain(j));
            }
            for w in &g.wall_supports {
                sup.push(match w.as_str() {
                    "left" => Owner::Left,
                    "right" => Owner::Right,
                    "floor" => Owner::Floor,
                    other => return Err(bad(format!("grain {k}: unknown wall support '{other}'"))),
                });
            }
            bed.set_supports(k, sup);
        }
        Ok(bed)
    }

    /// Reads and checks a snapshot file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            what: "cannot read snapshot",
            path: path.to_path_buf(),
            source: e,
        })?;
        let s: Snapshot = serde_json::from_str(&text).map_err(|e| {
            let what = if text.starts_with("tap,") {
                "it is a series (series.csv), not a snapshot: archtap stats reads series".to_string()
            } else if !text.trim_start().starts_with('{') {
                "it is not a JSON snapshot (archtap.snapshot.v1: snapshot.json, final.json, snapshots/tap-*.json)".to_string()
            } else {
                format!(
                    "it is not a valid archtap.snapshot.v1 snapshot ({e}{})",
                    where_in(&text, e.line(), e.column())
                )
            };
            Error::Snapshot {
                path: path.to_path_buf(),
                msg: what,
            }
        })?;
        s.check(path)?;
        // The geometry too (inside the die, no overlap beyond the tolerance, supports that
        // exist), before anything is written from it.
        let derived = crate::engine::dispatch(
            &s.shape_spec()?,
            Validate {
                snap: &s,
                path: path.to_path_buf(),
            },
        )?;
        // A polygon's vertices left out by the tool that wrote it are derived, so that what
        // reads the snapshot (render, export) sees every outline.
        let mut s = s;
        for (k, vs) in derived {
            s.grains[k].vertices = vs;
        }
        Ok(s)
    }

    fn check(&self, path: &Path) -> Result<()> {
        let bad = |msg: String| Error::Snapshot {
            path: path.to_path_buf(),
            msg,
        };
        if self.schema != SCHEMA {
            return Err(bad(format!(
                "schema is '{}', expected '{SCHEMA}'",
                self.schema
            )));
        }
        let spec = self.shape_spec().map_err(|e| bad(e.to_string()))?;
        // A catalogue name must name the shape recorded beside it (a "hexagon" of 5 sides is
        // another tool's slip, not a hexagon).
        if let Some(known) = ShapeSpec::built_in(&self.shape)
            && known.class() != spec.class()
        {
            return Err(bad(format!(
                "'shape' is \"{}\" but 'sides' and 'shape_kind' record {}: the catalogue's {} is {}",
                self.shape,
                spec.class().describe(),
                self.shape,
                known.class().describe(),
            )));
        }
        // (A snapshot without `params`, from before they were kept, reads the defaults.)
        if self.params.grains != self.grains.len() && self.params != DepositParams::default() {
            return Err(bad(format!(
                "'params.grains' is {} but the snapshot holds {} grains (it counts the base)",
                self.params.grains,
                self.grains.len()
            )));
        }
        if !(self.die.width.is_finite() && self.die.width >= 2.0) {
            return Err(bad(format!(
                "die width {} must be a number >= 2",
                self.die.width
            )));
        }
        if !self.grains.iter().any(|g| !g.fixed) {
            return Err(bad("it holds no mobile grain".into()));
        }
        for g in &self.grains {
            let ok = [g.x, g.y, g.angle, g.radius].iter().all(|v| v.is_finite()) && g.radius > 0.0;
            if !ok {
                return Err(bad(format!(
                    "grain {} has a non-finite pose or a radius <= 0",
                    g.id
                )));
            }
            // Every mobile grain of a snapshot rests on something.
            if !g.fixed && g.supports.is_empty() && g.wall_supports.is_empty() {
                return Err(bad(format!(
                    "grain {}: no 'supports' and no 'wall_supports' (every mobile grain of a snapshot rests on at least one)",
                    g.id
                )));
            }
        }
        self.params
            .validate()
            .map_err(|e| bad(format!("params: {e}")))
    }

    /// Serialises to JSON with one grain per line: the top-level fields and the elements of
    /// the top-level arrays (grains, arches) each on a line of their own, everything inside a
    /// grain on its line without spaces. The fields are those of the pretty form, in its
    /// order; only the white space differs (a 256-gon's vertices no longer take 512 lines).
    pub fn to_json(&self) -> String {
        let mut out = Vec::new();
        let mut ser = serde_json::Serializer::with_formatter(&mut out, Shallow::default());
        serde::Serialize::serialize(self, &mut ser).expect("snapshots serialise");
        out.push(b'\n');
        String::from_utf8(out).expect("JSON is UTF-8")
    }
}

/// A JSON formatter that lays out the outer [`SHALLOW_DEPTH`] levels of nesting as
/// `serde_json`'s pretty printer does (two spaces per level) and writes everything deeper
/// compactly, on the line of the value that holds it.
#[derive(Default)]
struct Shallow {
    depth: usize,
    has_value: bool,
}

/// Levels of nesting [`Shallow`] lays out over lines: the snapshot's fields (1) and the
/// elements of its arrays and objects (2).
const SHALLOW_DEPTH: usize = 2;

impl Shallow {
    fn line<W: ?Sized + std::io::Write>(&self, w: &mut W, depth: usize) -> std::io::Result<()> {
        w.write_all(b"\n")?;
        for _ in 0..depth {
            w.write_all(b"  ")?;
        }
        Ok(())
    }

    /// Opens an array or an object (`bracket`).
    fn open<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        bracket: &[u8],
    ) -> std::io::Result<()> {
        self.depth += 1;
        self.has_value = false;
        w.write_all(bracket)
    }

    /// Closes an array or an object (`bracket`), on a line of its own at the laid-out levels.
    fn close<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        bracket: &[u8],
    ) -> std::io::Result<()> {
        self.depth -= 1;
        if self.depth < SHALLOW_DEPTH && self.has_value {
            self.line(w, self.depth)?;
        }
        w.write_all(bracket)
    }

    /// Starts an element of an array or a key of an object.
    fn item<W: ?Sized + std::io::Write>(&mut self, w: &mut W, first: bool) -> std::io::Result<()> {
        if !first {
            w.write_all(b",")?;
        }
        if self.depth <= SHALLOW_DEPTH {
            self.line(w, self.depth)?;
        }
        Ok(())
    }
}

impl serde_json::ser::Formatter for Shallow {
    fn begin_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.open(w, b"[")
    }

    fn end_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.close(w, b"]")
    }

    fn begin_array_value<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.item(w, first)
    }

    fn end_array_value<W: ?Sized + std::io::Write>(&mut self, _w: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }

    fn begin_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.open(w, b"{")
    }

    fn end_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.close(w, b"}")
    }

    fn begin_object_key<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.item(w, first)
    }

    fn begin_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        w.write_all(if self.depth <= SHALLOW_DEPTH {
            b": "
        } else {
            b":"
        })
    }

    fn end_object_value<W: ?Sized + std::io::Write>(&mut self, _w: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

/// Where a JSON error at `line`, `column` (from 1) lies in a snapshot's text: the grain (the
/// last `"id"` before it) and the field (the last key before it), and a word on numbers that
/// JSON cannot hold (NaN, infinities) when one stands there.
fn where_in(text: &str, line: usize, column: usize) -> String {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let at = (start + column.saturating_sub(1)).min(text.len());
    let Some(before) = text.get(..at) else {
        return String::new();
    };
    let mut out = String::new();
    let in_grains = before.find("\"grains\"").is_some();
    if in_grains && let Some(i) = before.rfind("\"id\"") {
        let id: String = before[i + 4..]
            .chars()
            .skip_while(|c| !c.is_ascii_digit())
            .take_while(char::is_ascii_digit)
            .collect();
        if !id.is_empty() {
            out.push_str(&format!("; in grain {id}"));
        }
    }
    if let Some(q) = before.rfind("\":") {
        let key_start = before[..q].rfind('"').map_or(0, |k| k + 1);
        out.push_str(&format!(", field '{}'", &before[key_start..q]));
    }
    let rest = text.get(at.saturating_sub(1)..).unwrap_or("");
    let rest = rest.trim_start_matches([' ', ':']);
    if ["NaN", "nan", "inf", "-inf", "Infinity", "-Infinity"]
        .iter()
        .any(|w| rest.starts_with(w))
    {
        out.push_str(": not a finite number (JSON holds none)");
    }
    out
}

/// Builds a snapshot's bed only to check its geometry.
struct Validate<'a> {
    snap: &'a Snapshot,
    path: std::path::PathBuf,
}

impl crate::engine::ShapeVisitor for Validate<'_> {
    /// The vertices of the polygon grains that were recorded without them, derived from
    /// their poses.
    type Output = Result<Vec<(usize, Vec<[f64; 2]>)>>;
    fn visit<G: Grain>(self, _: &ShapeSpec, kind: G::Kind) -> Self::Output {
        let bed = self.snap.to_bed::<G>(kind, &self.path)?;
        Ok(self
            .snap
            .grains
            .iter()
            .enumerate()
            .filter(|(_, g)| g.vertices.is_empty())
            .map(|(k, _)| {
                let vs = bed.grain(k).vertices();
                (k, vs.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>())
            })
            .filter(|(_, vs)| !vs.is_empty())
            .collect())
    }
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename. On any
/// failure the temporary file is removed and `path` keeps its previous content.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let err = |e: std::io::Error| Error::Write {
        path: path.to_path_buf(),
        source: e,
    };
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| crate::fault::write_all(&mut f, &name, bytes))
        .and_then(|()| std::fs::rename(&tmp, path));
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e)
    })
}

/// Removes the temporary files that [`write_atomic`] leaves in `dir` (and in its
/// `snapshots` folder) when a process is killed in the middle of a write.
pub fn remove_stale_temps(dir: &Path) {
    for d in [dir.to_path_buf(), dir.join(names::SNAPSHOTS)] {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.contains(".tmp-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Creates the output directory `dir` (and its parents) if needed.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    // A path through a regular file is a wrong --out (exit 2); anything else that stops the
    // directory being made (permission, space) is the machine's failure (exit 1).
    if let Some(file) = dir.ancestors().find(|a| a.is_file()) {
        return Err(Error::param(
            "out",
            dir.display(),
            format!("a directory path ({} is a file)", file.display()),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_path_buf(),
        source: e,
    })?;
    // Probe that it is writable before any long computation.
    let probe = dir.join(format!(".archtap-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| Error::Write {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

#[cfg(test)]
mod layout_tests {
    use super::*;
    use crate::engine::{DepositParams, deposit};
    use crate::grain::{Polygon, PolygonKind};
    use crate::shape::ShapeSpec;

    #[test]
    fn a_snapshot_is_written_one_grain_per_line_with_the_pretty_form_s_fields() {
        let params = DepositParams {
            grains: 40,
            width: 5.0,
            ..Default::default()
        };
        let spec = ShapeSpec::polygon(7).unwrap();
        let mut bed = deposit::<Polygon>(&spec, PolygonKind::new(7).unwrap(), &params).unwrap();
        let obs = crate::observables::measure(&mut bed, 3.0, 3.0);
        let snap = Snapshot::from_bed(&bed, &params, obs);
        let text = snap.to_json();
        let grain_lines: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("    {\"id\":"))
            .collect();
        assert_eq!(grain_lines.len(), snap.grains.len());
        for (k, l) in grain_lines.iter().enumerate() {
            let g: serde_json::Value = serde_json::from_str(l.trim_end_matches(',')).unwrap();
            assert_eq!(g["id"], k, "grain {k} on its own line, whole");
            assert_eq!(g["vertices"].as_array().unwrap().len(), 7);
        }
        // The same fields in the same order: laid out again, the pretty form to the byte.
        let back: Snapshot = serde_json::from_str(&text).unwrap();
        assert_eq!(
            serde_json::to_string_pretty(&back).unwrap(),
            serde_json::to_string_pretty(&snap).unwrap()
        );
        assert!(text.ends_with("}\n") && text.starts_with("{\n  \"schema\": "));
        assert!(text.len() * 3 < serde_json::to_string_pretty(&snap).unwrap().len() * 2);
    }
}
