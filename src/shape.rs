//! The shape catalogue: `shapes/*.toml`, one small file per shape.
//!
//! A shape file holds `name`, `kind` (`"disk"` or `"polygon"`), for a polygon either `sides`
//! (a regular polygon, >= 3) or `vertices` (any convex outline, `[[x, y], ...]` in either
//! orientation and at any position and size: it is centred on its centroid and scaled to the
//! mean diameter, [`crate::grain::outline`]), and an optional `description`. The catalogue shipped in `shapes/` is built into the binary;
//! `--shape NAME` also finds files named `NAME.toml` in the directories listed in the
//! environment variable `ARCHTAP_SHAPES` (colon separated) and in `./shapes`.
//! `--shape polygon:N` and `--shape PATH/TO/FILE.toml` work too.

use crate::error::{Error, Result};
use serde::Deserialize;
use std::path::Path;

/// A grain shape of one simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeSpec {
    /// The name written into snapshots (`"pentagon"`, `"disk"`, `"polygon:13"`, ...).
    pub name: String,
    /// Number of sides (vertices of an outline); `None` for a disk.
    pub sides: Option<u32>,
    /// An outline from a shape file, in the normal form of [`crate::grain::outline`]
    /// (unit circumradius about the centroid, counter-clockwise); `None` for a disk or a
    /// regular polygon.
    pub vertices: Option<Vec<[f64; 2]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ShapeFile {
    name: String,
    kind: String,
    sides: Option<u32>,
    vertices: Option<Vec<[f64; 2]>>,
    /// Accepted for people reading the file; not used by the program.
    #[allow(dead_code)]
    description: Option<String>,
}

/// The catalogue shipped with archtap (the files of `shapes/`).
const BUILT_IN: &[(&str, &str)] = &[
    ("disk", include_str!("../shapes/disk.toml")),
    ("triangle", include_str!("../shapes/triangle.toml")),
    ("square", include_str!("../shapes/square.toml")),
    ("pentagon", include_str!("../shapes/pentagon.toml")),
    ("hexagon", include_str!("../shapes/hexagon.toml")),
    ("heptagon", include_str!("../shapes/heptagon.toml")),
    ("octagon", include_str!("../shapes/octagon.toml")),
    ("nonagon", include_str!("../shapes/nonagon.toml")),
    ("decagon", include_str!("../shapes/decagon.toml")),
    ("dodecagon", include_str!("../shapes/dodecagon.toml")),
    ("rectangle", include_str!("../shapes/rectangle.toml")),
    ("rhombus", include_str!("../shapes/rhombus.toml")),
    (
        "isosceles-triangle",
        include_str!("../shapes/isosceles-triangle.toml"),
    ),
    (
        "irregular-pentagon",
        include_str!("../shapes/irregular-pentagon.toml"),
    ),
];

impl ShapeSpec {
    /// A disk.
    pub fn disk() -> Self {
        ShapeSpec {
            name: "disk".into(),
            sides: None,
            vertices: None,
        }
    }

    /// A regular polygon with `n` sides (named by the catalogue when it has one), `n` in
    /// `[3, MAX_SIDES]`.
    pub fn polygon(n: u32) -> Result<Self> {
        if !(3..=MAX_SIDES).contains(&n) {
            return Err(Error::param("sides", n, SIDES_RANGE));
        }
        let name = BUILT_IN
            .iter()
            .filter_map(|(_, text)| parse(text, "built-in").ok())
            .find(|s| s.sides == Some(n) && s.vertices.is_none())
            .map_or_else(|| format!("polygon:{n}"), |s| s.name);
        Ok(ShapeSpec {
            name,
            sides: Some(n),
            vertices: None,
        })
    }

    /// The built-in catalogue's shape of this name, if it has one.
    pub fn built_in(name: &str) -> Option<Self> {
        BUILT_IN
            .iter()
            .find(|(n, _)| *n == name)
            .and_then(|(n, text)| parse(text, n).ok())
    }

    /// Resolves what a user typed after `--shape`: a catalogue name, `polygon:N`, or a path.
    pub fn lookup(arg: &str) -> Result<Self> {
        let arg = arg.trim();
        if let Some(n) = arg.strip_prefix("polygon:") {
            let n: u32 = n
                .parse()
                .map_err(|_| Error::param("--shape polygon:N", n, SIDES_RANGE))?;
            return Self::polygon(n).map_err(|_| Error::param("--shape polygon:N", n, SIDES_RANGE));
        }
        if let Some((_, text)) = BUILT_IN.iter().find(|(name, _)| *name == arg) {
            return parse(text, arg);
        }
        let path = Path::new(arg);
        if arg.ends_with(".toml") || arg.contains('/') {
            let text = std::fs::read_to_string(path).map_err(|e| Error::ShapeFile {
                path: arg.to_string(),
                msg: e.to_string(),
            })?;
            return parse(&text, arg).and_then(|s| not_a_catalogue_name(s, arg));
        }
        for dir in search_dirs() {
            let file = dir.join(format!("{arg}.toml"));
            if let Ok(text) = std::fs::read_to_string(&file) {
                let origin = file.display().to_string();
                return parse(&text, &origin).and_then(|s| not_a_catalogue_name(s, &origin));
            }
        }
        Err(Error::UnknownShape {
            name: arg.to_string(),
            known: known_names().join(", "),
        })
    }

    /// The same shape as recorded in a snapshot (`shape` name, `sides`, and an outline's
    /// unit `vertices`, which are checked again).
    pub fn from_recorded(
        name: &str,
        sides: Option<u32>,
        vertices: Option<&[[f64; 2]]>,
    ) -> Result<Self> {
        if let Some(vs) = vertices {
            let unit = crate::grain::outline::normalise(vs).map_err(|e| {
                Error::param(
                    "shape_vertices",
                    e.to_string(),
                    "a convex outline (docs/shapes.md)",
                )
            })?;
            // Recorded in normal form (as written): kept bit for bit, so that a run resumed
            // from it goes on with the very outline it began with.
            let off = unit
                .iter()
                .zip(vs)
                .map(|(u, v)| (u.x - v[0]).abs().max((u.y - v[1]).abs()))
                .fold(0.0, f64::max);
            if off > 1e-9 {
                return Err(Error::param(
                    "shape_vertices",
                    format!("an outline {off:.1e} from its normal form"),
                    "counter-clockwise, centred on its centroid, farthest vertex at 1",
                ));
            }
            if sides != Some(unit.len() as u32) {
                return Err(Error::param(
                    "sides",
                    format!("{sides:?}"),
                    format!("{} (the number of shape_vertices)", unit.len()),
                ));
            }
            return Ok(ShapeSpec {
                name: name.to_string(),
                sides,
                vertices: Some(vs.to_vec()),
            });
        }
        match sides {
            None => Ok(ShapeSpec {
                name: name.to_string(),
                sides: None,
                vertices: None,
            }),
            Some(n) if (3..=MAX_SIDES).contains(&n) => Ok(ShapeSpec {
                name: name.to_string(),
                sides: Some(n),
                vertices: None,
            }),
            Some(n) => Err(Error::param(
                "sides",
                n,
                format!("null (disk) or {SIDES_RANGE}"),
            )),
        }
    }
}

/// A shape file's shape, refused when it takes a name of the built-in catalogue for another
/// shape (snapshots name their shape, and a catalogue name stands for the catalogue's).
fn not_a_catalogue_name(s: ShapeSpec, origin: &str) -> Result<ShapeSpec> {
    match ShapeSpec::built_in(&s.name) {
        Some(known) if known != s => Err(Error::ShapeFile {
            path: origin.to_string(),
            msg: format!(
                "name = \"{}\" is the built-in catalogue's name of another shape: choose another name",
                s.name
            ),
        }),
        _ => Ok(s),
    }
}

fn search_dirs() -> Vec<std::path::PathBuf> {
    let mut dirs: Vec<_> = std::env::var("ARCHTAP_SHAPES")
        .unwrap_or_default()
        .split(':')
        .filter(|s| !s.is_empty())
        .map(std::path::PathBuf::from)
        .collect();
    dirs.push("shapes".into());
    dirs
}

/// Names of every shape the catalogue knows (built in, then user directories).
pub fn known_names() -> Vec<String> {
    let mut names: Vec<String> = BUILT_IN.iter().map(|(n, _)| n.to_string()).collect();
    for dir in search_dirs() {
        if let Ok(rd) = std::fs::read_dir(dir) {
            let mut extra: Vec<String> = rd
                .filter_map(|e| e.ok())
                .filter_map(|e| {
                    let p = e.path();
                    if p.extension()? != "toml" {
                        return None;
                    }
                    Some(p.file_stem()?.to_string_lossy().into_owned())
                })
                .filter(|n: &String| !names.contains(n))
                .collect();
            extra.sort();
            names.extend(extra);
        }
    }
    names
}

/// The most sides a polygon may have (the kernels are tested to it). The kernels compute a
/// many-sided polygon's vertices when asked for and visit only those near where two bodies
/// can meet, but a tap's cost still grows with the number of sides, mostly because a roll
/// ends at each vertex once the vertex spacing is shorter than a PMDM roll step
/// (`docs/speed.md`, "Many-sided polygons"); more sides are refused at once rather than
/// left to run for days.
pub const MAX_SIDES: u32 = 4096;

/// The valid range of a polygon's number of sides, as error messages state it.
const SIDES_RANGE: &str = "an integer in [3, 4096] (more sides cost too much: docs/speed.md)";

fn parse(text: &str, origin: &str) -> Result<ShapeSpec> {
    let bad = |msg: String| Error::ShapeFile {
        path: origin.to_string(),
        msg,
    };
    let f: ShapeFile = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
    match (f.kind.as_str(), f.sides, f.vertices) {
        ("disk", None, None) => Ok(ShapeSpec {
            name: f.name,
            sides: None,
            vertices: None,
        }),
        ("disk", _, _) => Err(bad("a disk has no 'sides' and no 'vertices'".into())),
        ("polygon", Some(_), Some(_)) => Err(bad(
            "give 'sides' (a regular polygon) or 'vertices' (any convex outline), not both".into(),
        )),
        ("polygon", None, Some(vs)) => {
            let unit = crate::grain::outline::normalise(&vs)
                .map_err(|e| bad(format!("'vertices': {e}")))?;
            Ok(ShapeSpec {
                name: f.name,
                sides: Some(unit.len() as u32),
                vertices: Some(unit.iter().map(|p| [p.x, p.y]).collect()),
            })
        }
        ("polygon", Some(n), None) if (3..=MAX_SIDES).contains(&n) => Ok(ShapeSpec {
            name: f.name,
            sides: Some(n),
            vertices: None,
        }),
        ("polygon", _, _) => Err(bad(format!(
            "'sides' must be {SIDES_RANGE} for kind = \"polygon\" (or give 'vertices')"
        ))),
        (k, _, _) => Err(bad(format!(
            "kind = \"{k}\": must be \"disk\" or \"polygon\""
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalogue_names_resolve() {
        assert_eq!(ShapeSpec::lookup("pentagon").unwrap().sides, Some(5));
        assert_eq!(ShapeSpec::lookup("disk").unwrap().sides, None);
        assert_eq!(ShapeSpec::lookup("polygon:5").unwrap().name, "pentagon");
        assert_eq!(ShapeSpec::lookup("polygon:64").unwrap().name, "polygon:64");
        for (name, _) in BUILT_IN {
            assert_eq!(&ShapeSpec::lookup(name).unwrap().name, name);
        }
    }

    #[test]
    fn unknown_shapes_list_the_catalogue() {
        let e = ShapeSpec::lookup("trapezoid").unwrap_err().to_string();
        assert!(e.contains("pentagon") && e.contains("trapezoid"), "{e}");
        assert!(ShapeSpec::lookup("polygon:2").is_err());
        assert!(ShapeSpec::lookup("polygon:x").is_err());
    }
}
