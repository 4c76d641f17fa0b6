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
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A grain shape of one simulation: its name and its kind.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeSpec {
    /// The name written into snapshots (`"pentagon"`, `"disk"`, `"polygon:13"`, ...).
    pub name: String,
    /// The shape's family and what defines it within the family.
    pub kind: ShapeKind,
}

/// One kind per shape family, with what defines a shape within it.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeKind {
    /// A disk (its circumcircle is the grain).
    Disk,
    /// A regular polygon of `sides` sides, in `[3, MAX_SIDES]`.
    Regular {
        /// Number of sides.
        sides: u32,
    },
    /// A convex outline from a shape file, in the normal form of [`crate::grain::outline`]
    /// (unit circumradius about the centroid, counter-clockwise).
    Outline {
        /// The unit outline's vertices (circumradii).
        vertices: Vec<[f64; 2]>,
    },
}

/// A shape's family, as run files record it (`shape_kind`: `"disk"`, `"regular"` or
/// `"outline"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// Disks.
    Disk,
    /// Regular polygons.
    Regular,
    /// Convex outlines from shape files.
    Outline,
}

/// What figures and run checks key a shape by besides its name: its family and its number
/// of sides (an outline's vertices). Small, ordered and copyable, unlike [`ShapeKind`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ShapeClass {
    /// A disk.
    Disk,
    /// A regular polygon of this many sides.
    Regular(u32),
    /// An outline of this many vertices.
    Outline(u32),
}

impl Family {
    /// The name files record (`"disk"`, `"regular"`, `"outline"`).
    pub fn name(self) -> &'static str {
        match self {
            Family::Disk => "disk",
            Family::Regular => "regular",
            Family::Outline => "outline",
        }
    }
}

impl ShapeClass {
    /// Number of sides (vertices), `None` for a disk.
    pub fn sides(self) -> Option<u32> {
        match self {
            ShapeClass::Disk => None,
            ShapeClass::Regular(n) | ShapeClass::Outline(n) => Some(n),
        }
    }

    /// In words: "a disk", "a regular polygon of 5 sides", "an outline of 4 vertices".
    pub fn describe(self) -> String {
        match self {
            ShapeClass::Disk => "a disk".into(),
            ShapeClass::Regular(n) => format!("a regular polygon of {n} sides"),
            ShapeClass::Outline(n) => format!("an outline of {n} vertices"),
        }
    }

    /// The family.
    pub fn family(self) -> Family {
        match self {
            ShapeClass::Disk => Family::Disk,
            ShapeClass::Regular(_) => Family::Regular,
            ShapeClass::Outline(_) => Family::Outline,
        }
    }

    /// The class a file records as `shape_kind` (absent in files written before kinds were
    /// recorded) beside `sides`. Without a recorded family, `sides` alone tells a disk from a
    /// polygon, and `outline` (whether the file, or for a summary the run's final snapshot,
    /// records an outline's vertices) tells an outline from a regular polygon.
    /// A recorded family that contradicts `sides` is taken as recorded, its count of sides
    /// as 0 (callers that must refuse it check [`ShapeClass::of`] first).
    pub fn recorded(family: Option<Family>, sides: Option<u32>, outline: bool) -> Self {
        let family = family.unwrap_or(match (sides, outline) {
            (None, _) => Family::Disk,
            (Some(_), false) => Family::Regular,
            (Some(_), true) => Family::Outline,
        });
        Self::of(family, sides).unwrap_or(match family {
            Family::Disk => ShapeClass::Disk,
            Family::Regular => ShapeClass::Regular(0),
            Family::Outline => ShapeClass::Outline(0),
        })
    }

    /// The class of `family` with `sides`, `None` when the two contradict each other (a
    /// disk with sides, a polygon without).
    pub fn of(family: Family, sides: Option<u32>) -> Option<Self> {
        match (family, sides) {
            (Family::Disk, None) => Some(ShapeClass::Disk),
            (Family::Regular, Some(n)) => Some(ShapeClass::Regular(n)),
            (Family::Outline, Some(n)) => Some(ShapeClass::Outline(n)),
            _ => None,
        }
    }
}

impl ShapeKind {
    /// Number of sides (an outline's vertices), `None` for a disk.
    pub fn sides(&self) -> Option<u32> {
        self.class().sides()
    }

    /// The family and number of sides.
    pub fn class(&self) -> ShapeClass {
        match self {
            ShapeKind::Disk => ShapeClass::Disk,
            ShapeKind::Regular { sides } => ShapeClass::Regular(*sides),
            ShapeKind::Outline { vertices } => ShapeClass::Outline(vertices.len() as u32),
        }
    }

    /// The family.
    pub fn family(&self) -> Family {
        self.class().family()
    }

    /// An outline's unit vertices, `None` for a disk or a regular polygon.
    pub fn outline(&self) -> Option<&[[f64; 2]]> {
        match self {
            ShapeKind::Outline { vertices } => Some(vertices),
            _ => None,
        }
    }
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
            kind: ShapeKind::Disk,
        }
    }

    /// Number of sides (an outline's vertices), `None` for a disk.
    pub fn sides(&self) -> Option<u32> {
        self.kind.sides()
    }

    /// The family and number of sides.
    pub fn class(&self) -> ShapeClass {
        self.kind.class()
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
            .find(|s| s.kind == ShapeKind::Regular { sides: n })
            .map_or_else(|| format!("polygon:{n}"), |s| s.name);
        Ok(ShapeSpec {
            name,
            kind: ShapeKind::Regular { sides: n },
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
            let bad = || Error::param("shape", arg, format!("polygon:N with N {SIDES_RANGE}"));
            let n: u32 = n.parse().map_err(|_| bad())?;
            return Self::polygon(n).map_err(|_| bad());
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

    /// The same shape as recorded in a snapshot (`shape` name, `shape_kind` when recorded,
    /// `sides`, and an outline's unit `vertices`, which are checked again).
    pub fn from_recorded(
        name: &str,
        family: Option<Family>,
        sides: Option<u32>,
        vertices: Option<&[[f64; 2]]>,
    ) -> Result<Self> {
        let implied = ShapeClass::recorded(None, sides, vertices.is_some()).family();
        if let Some(f) = family
            && f != implied
        {
            return Err(Error::param(
                "shape_kind",
                f.name(),
                format!(
                    "\"{}\", as 'sides' and 'shape_vertices' record",
                    implied.name()
                ),
            ));
        }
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
                kind: ShapeKind::Outline {
                    vertices: vs.to_vec(),
                },
            });
        }
        match sides {
            None => Ok(ShapeSpec {
                name: name.to_string(),
                kind: ShapeKind::Disk,
            }),
            Some(n) if (3..=MAX_SIDES).contains(&n) => Ok(ShapeSpec {
                name: name.to_string(),
                kind: ShapeKind::Regular { sides: n },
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
            kind: ShapeKind::Disk,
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
                kind: ShapeKind::Outline {
                    vertices: unit.iter().map(|p| [p.x, p.y]).collect(),
                },
            })
        }
        ("polygon", Some(n), None) if (3..=MAX_SIDES).contains(&n) => Ok(ShapeSpec {
            name: f.name,
            kind: ShapeKind::Regular { sides: n },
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
        assert_eq!(
            ShapeSpec::lookup("pentagon").unwrap().kind,
            ShapeKind::Regular { sides: 5 }
        );
        assert_eq!(ShapeSpec::lookup("disk").unwrap().kind, ShapeKind::Disk);
        assert_eq!(
            ShapeSpec::lookup("irregular-pentagon").unwrap().class(),
            ShapeClass::Outline(5)
        );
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

    #[test]
    fn a_recorded_family_must_agree_with_what_the_file_records_beside_it() {
        let square = ShapeSpec::lookup("square").unwrap();
        assert_eq!(square.class(), ShapeClass::Regular(4));
        let rect = ShapeSpec::lookup("rectangle").unwrap();
        let vs = rect.kind.outline().unwrap().to_vec();
        // With and without the family, the same shapes come back.
        for fam in [None, Some(Family::Regular)] {
            let s = ShapeSpec::from_recorded("square", fam, Some(4), None).unwrap();
            assert_eq!(s, square);
        }
        for fam in [None, Some(Family::Outline)] {
            let s = ShapeSpec::from_recorded("rectangle", fam, Some(4), Some(&vs)).unwrap();
            assert_eq!(s, rect);
        }
        assert_eq!(
            ShapeSpec::from_recorded("disk", Some(Family::Disk), None, None)
                .unwrap()
                .kind,
            ShapeKind::Disk
        );
        // A family that contradicts the record is refused, naming the field and the answer.
        let e = ShapeSpec::from_recorded("square", Some(Family::Outline), Some(4), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("shape_kind") && e.contains("\"regular\""), "{e}");
        assert!(ShapeSpec::from_recorded("x", Some(Family::Disk), Some(4), None).is_err());
        assert!(ShapeSpec::from_recorded("x", Some(Family::Regular), None, None).is_err());
    }

    #[test]
    fn a_class_is_recovered_from_files_written_before_the_family_was_recorded() {
        assert_eq!(ShapeClass::recorded(None, None, false), ShapeClass::Disk);
        assert_eq!(
            ShapeClass::recorded(None, Some(5), false),
            ShapeClass::Regular(5)
        );
        assert_eq!(
            ShapeClass::recorded(None, Some(5), true),
            ShapeClass::Outline(5)
        );
        // A recorded family wins over the guess.
        assert_eq!(
            ShapeClass::recorded(Some(Family::Regular), Some(5), true),
            ShapeClass::Regular(5)
        );
        assert_eq!(ShapeClass::Outline(4).sides(), Some(4));
        assert_eq!(
            ShapeClass::of(Family::Outline, Some(4)),
            Some(ShapeClass::Outline(4))
        );
        assert_eq!(ShapeClass::of(Family::Disk, Some(5)), None);
        assert_eq!(ShapeClass::of(Family::Regular, None), None);
        // A contradicting record is taken as recorded, with no sides.
        assert_eq!(
            ShapeClass::recorded(Some(Family::Disk), Some(5), false),
            ShapeClass::Disk
        );
        assert_eq!(
            ShapeClass::recorded(Some(Family::Outline), None, false),
            ShapeClass::Outline(0)
        );
        assert_eq!(ShapeClass::Disk.family(), Family::Disk);
        assert_eq!(
            serde_json::to_string(&Family::Outline).unwrap(),
            "\"outline\""
        );
    }
}
