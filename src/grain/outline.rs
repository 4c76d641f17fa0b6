//! A convex outline from a shape file's vertex list, validated and normalised as the catalogue
//! defines a grain's size.
//!
//! Normal form: counter-clockwise, centred on its area centroid, scaled so that the farthest
//! vertex lies at distance 1 from the centroid. A grain of radius `r` then has the outline
//! scaled by `r`: its circumscribed circle about the centroid has diameter `2 r`, so that a
//! grain of radius 0.5 is one mean diameter across, as a regular polygon's circumcircle and a
//! disk are.

use crate::geom::{Vec2, cross, polygon_area, v2};

/// Least turn (as a fraction of the outline's size squared) of three consecutive vertices:
/// below it they are taken as collinear (a degenerate vertex). Far above rounding of
/// coordinates of order 1, far below any shape a user means.
const COLLINEAR_FRACTION: f64 = 1e-9;

/// Most vertices an outline may have. An outline takes none of the windowed kernels of
/// many-sided regular polygons, so a pair test visits every vertex: 200 outlines of 256
/// vertices deposit 180 times slower than `polygon:256` (measured); more than 64 vertices are
/// refused rather than left to run for days (`polygon:N` takes up to 4096 sides).
pub const MAX_VERTICES: usize = 64;

/// Why a vertex list is not a grain outline: the message, and the vertex (from 1, as a user
/// counts the entries of the list) it concerns, if one.
#[derive(Clone, Debug, PartialEq)]
pub struct OutlineError {
    /// The vertex concerned (from 1), if one.
    pub vertex: Option<usize>,
    /// What is wrong.
    pub msg: String,
}

impl std::fmt::Display for OutlineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.vertex {
            Some(k) => write!(f, "vertex {k}: {}", self.msg),
            None => f.write_str(&self.msg),
        }
    }
}

/// Validates `raw` (clockwise or counter-clockwise, any position and size) and returns it in
/// normal form (see the module's text). Refused: fewer than 3 or more than [`MAX_VERTICES`]
/// vertices, a coordinate that is not finite, two equal consecutive vertices, three
/// collinear consecutive vertices, a reflex vertex (not convex), an outline winding more
/// than once.
pub fn normalise(raw: &[[f64; 2]]) -> Result<Vec<Vec2>, OutlineError> {
    let whole = |msg: String| OutlineError { vertex: None, msg };
    let at = |k: usize, msg: String| OutlineError {
        vertex: Some(k + 1),
        msg,
    };
    let n = raw.len();
    if !(3..=MAX_VERTICES).contains(&n) {
        return Err(whole(format!(
            "{n} vertices: an outline needs 3 to {MAX_VERTICES} (more cost too much: docs/shapes.md)"
        )));
    }
    if let Some(k) = raw
        .iter()
        .position(|p| !p[0].is_finite() || !p[1].is_finite())
    {
        return Err(at(k, "a coordinate is not a finite number".into()));
    }
    let mut v: Vec<Vec2> = raw.iter().map(|p| v2(p[0], p[1])).collect();
    let size = v
        .iter()
        .flat_map(|p| v.iter().map(move |q| (p - q).norm()))
        .fold(0.0, f64::max);
    for k in 0..n {
        if v[k] == v[(k + 1) % n] {
            return Err(at(k, format!("equal to vertex {}", (k + 1) % n + 1)));
        }
    }
    let area = polygon_area_signed(&v);
    if area.abs() <= COLLINEAR_FRACTION * size * size {
        return Err(whole("the vertices enclose no area".into()));
    }
    if area < 0.0 {
        v.reverse();
    }
    // Index map back to the file's numbering after a reversal.
    let file_index = |k: usize| if area < 0.0 { n - 1 - k } else { k };
    let mut winding = 0.0;
    for k in 0..n {
        let (a, b, c) = (v[(k + n - 1) % n], v[k], v[(k + 1) % n]);
        let turn = cross(b - a, c - b);
        if turn.abs() <= COLLINEAR_FRACTION * size * size {
            return Err(at(
                file_index(k),
                "lies on the line of its two neighbours (remove it)".into(),
            ));
        }
        if turn < 0.0 {
            return Err(at(
                file_index(k),
                "the outline turns back there: it is not convex".into(),
            ));
        }
        winding += (b - a).angle(&(c - b));
    }
    if winding > std::f64::consts::TAU + 1e-6 {
        return Err(whole(
            "the outline winds round more than once: it is not a simple convex polygon".into(),
        ));
    }
    let centroid = centroid(&v);
    let rmax = v.iter().map(|p| (p - centroid).norm()).fold(0.0, f64::max);
    Ok(v.iter().map(|p| (p - centroid) / rmax).collect())
}

/// Signed shoelace area (positive counter-clockwise).
fn polygon_area_signed(v: &[Vec2]) -> f64 {
    let n = v.len();
    0.5 * (0..n).map(|k| cross(v[k], v[(k + 1) % n])).sum::<f64>()
}

/// Area centroid of a simple polygon.
fn centroid(v: &[Vec2]) -> Vec2 {
    let n = v.len();
    // About the first vertex, for accuracy far from the origin.
    let o = v[0];
    let mut c = v2(0.0, 0.0);
    let mut a2 = 0.0;
    for k in 0..n {
        let (p, q) = (v[k] - o, v[(k + 1) % n] - o);
        let w = cross(p, q);
        a2 += w;
        c += (p + q) * w;
    }
    o + c / (3.0 * a2)
}

/// Area of the normal-form outline (unit circumradius).
pub fn unit_area(unit: &[Vec2]) -> f64 {
    polygon_area(unit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn a_clockwise_rectangle_is_turned_centred_and_scaled_to_unit_circumradius() {
        let v = normalise(&[[0.0, 0.0], [0.0, 1.0], [2.0, 1.0], [2.0, 0.0]]).unwrap();
        assert!(polygon_area_signed(&v) > 0.0);
        let c = centroid(&v);
        assert_abs_diff_eq!(c.norm(), 0.0, epsilon = 1e-15);
        for p in &v {
            assert_abs_diff_eq!(p.norm(), 1.0, epsilon = 1e-15);
        }
        // 2:1 kept: the half-diagonal is 1, the sides 2/sqrt(5) and 4/sqrt(5).
        assert_abs_diff_eq!(unit_area(&v), 8.0 / 5.0, epsilon = 1e-14);
    }

    #[test]
    fn a_triangle_is_scaled_by_its_farthest_vertex_from_the_centroid() {
        let v = normalise(&[[0.0, 0.0], [4.0, 0.0], [0.0, 1.0]]).unwrap();
        let far = v.iter().map(|p| p.norm()).fold(0.0, f64::max);
        assert_abs_diff_eq!(far, 1.0, epsilon = 1e-15);
        assert_abs_diff_eq!(centroid(&v).norm(), 0.0, epsilon = 1e-15);
    }

    #[test]
    fn bad_outlines_name_the_vertex() {
        let e =
            normalise(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.2], [2.0, 2.0], [0.0, 2.0]]).unwrap_err();
        assert_eq!(e.vertex, Some(3), "{e}");
        assert!(e.msg.contains("not convex"), "{e}");
        let e = normalise(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]).unwrap_err();
        assert_eq!(e.vertex, Some(2), "{e}");
        let e = normalise(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).unwrap_err();
        assert_eq!(e.vertex, Some(2), "{e}");
        assert!(normalise(&[[0.0, 0.0], [1.0, 0.0]]).is_err());
        assert!(normalise(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_err());
        let e = normalise(&[[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]]).unwrap_err();
        assert_eq!(e.vertex, Some(2));
        // A pentagram's points, in star order: every turn is the same way, twice round.
        let star: Vec<[f64; 2]> = (0..5)
            .map(|k| {
                let a = std::f64::consts::TAU * (2 * k) as f64 / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert!(normalise(&star).is_err());
    }

    #[test]
    fn a_clockwise_list_names_its_vertices_as_the_file_does() {
        // Clockwise, with the reflex vertex third in the file.
        let e =
            normalise(&[[0.0, 0.0], [0.0, 2.0], [1.0, 1.8], [2.0, 2.0], [2.0, 0.0]]).unwrap_err();
        assert_eq!(e.vertex, Some(3), "{e}");
    }
}
