//! Contacts: tangent directions, the contact of two polygons (point or face), the shortcut
//! that decides support without building it, and the contact with a boundary.

use super::sat::{Witness, gap_after_sat, sat_features, sat_up_to, touching_gap};
use super::{Shape, common_sides};
use crate::contact::{Boundary, Cone, Contact};
use crate::geom::{Vec2, closest_on_segment, cross, perp, window_atan2};
use crate::support::gives_support;

/// Directions from `p` along the boundary of `s`: towards both neighbours when `p` is (within
/// `tol` of) a vertex, both ways along the edge otherwise.
pub fn tangent_dirs(s: &Shape, p: Vec2, tol: f64) -> [Vec2; 2] {
    by_sides!(s.n(), tangent_dirs_of(s, p, tol))
}

/// [`tangent_dirs`] by the scan of every vertex and edge (what the windows must give).
#[cfg(test)]
pub fn tangent_dirs_scanned(s: &Shape, p: Vec2, tol: f64) -> [Vec2; 2] {
    tangent_dirs_in::<0>(s, p, tol, false)
}

/// The index of least `d2` among `ks`, the lowest among equals (a scan in index order
/// keeps its first minimum); 0 when `ks` is empty.
#[inline(always)]
fn nearest_of(ks: impl Iterator<Item = usize>, d2: impl Fn(usize) -> f64) -> usize {
    let (k, _) = ks.fold((usize::MAX, f64::INFINITY), |b, k| {
        let d = d2(k);
        if d < b.1 || d == b.1 && k < b.0 {
            (k, d)
        } else {
            b
        }
    });
    if k == usize::MAX { 0 } else { k }
}

/// [`tangent_dirs`] for a polygon of `N` sides (see [`Shape::sides`]).
#[inline(always)]
pub(super) fn tangent_dirs_of<const N: usize>(s: &Shape, p: Vec2, tol: f64) -> [Vec2; 2] {
    tangent_dirs_in::<N>(s, p, tol, true)
}

/// [`tangent_dirs_of`], with the windows of many-sided polygons or (`windowed` false) not.
#[inline(always)]
fn tangent_dirs_in<const N: usize>(s: &Shape, p: Vec2, tol: f64, windowed: bool) -> [Vec2; 2] {
    let n = s.sides::<N>();
    let v = |k: usize| s.vert_of::<N>(k);
    // Many-sided, and the point outside half the inradius: only the vertices and edges
    // nearest its polar angle can be nearest it (in index order, as the whole scan).
    let rel = p - s.c;
    let near = (windowed && N == 0 && s.windowed() && rel.norm() > 0.5 * s.a)
        .then(|| window_atan2(rel.y, rel.x));
    let vertex_d2 = |k: usize| (v(k) - p).norm_squared();
    let edge_d2 = |k: usize| {
        let (a, b, _) = s.edge_of::<N>(k);
        (p - closest_on_segment(p, a, b)).norm_squared()
    };
    // Nearest vertex by squared distance (the same vertex whenever it lies within `tol`:
    // no two do), then its distance.
    let kv = match near {
        Some(phi) => nearest_of(s.indices_near_angle(phi, 3, false), vertex_d2),
        None => nearest_of(0..n, vertex_d2),
    };
    if (v(kv) - p).norm() <= tol {
        let prev = v((kv + n - 1) % n);
        let next = v((kv + 1) % n);
        let w = v(kv);
        return [(prev - w).normalize(), (next - w).normalize()];
    }
    let ke = match near {
        Some(phi) => nearest_of(s.indices_near_angle(phi, 3, true), edge_d2),
        None => nearest_of(0..n, edge_d2),
    };
    let (a, b, _) = s.edge_of::<N>(ke);
    let e = (b - a).normalize();
    [e, -e]
}

/// The contact between A and B when their gap is at most `tol`.
///
/// Face contact: the touching points spread along the tangent by more than `tol` (faces
/// parallel to within about `tol` / side length); its points are the ends of the shared
/// segment and its normal the separating face's. Point contact otherwise; its cone is spanned
/// by B's boundary directions and the reversed boundary directions of A at the point, and its
/// normal is the reversed cone axis (for a vertex on an edge: the edge's normal; for vertex on
/// vertex: the bisector of the blocked cone, our documented choice).
pub fn contact(a: &Shape, b: &Shape, tol: f64) -> Option<Contact> {
    let (g, m) = touching_gap(a, b, tol)?;
    Some(by_sides!(common_sides(a, b), contact_at(a, b, tol, g, m)))
}

/// [`contact`], with a lower bound on the gap: the circumcircles' distance when they are
/// apart, else the largest separation along the edge normals when it is at most `skin`
/// (the exact gap when they touch), else some lower bound above `skin`. The contact is
/// [`contact`]'s (the same decisions in the same operations).
pub fn contact_bounded(a: &Shape, b: &Shape, tol: f64, skin: f64) -> (Option<Contact>, f64) {
    let dist = (a.c - b.c).norm();
    if dist > a.r + b.r + tol {
        return (None, dist - a.r - b.r);
    }
    let r = sat_features(a, b, skin.max(tol));
    let (sep, m) = (r.sep, r.axis);
    if sep > tol {
        return (None, sep);
    }
    let g = gap_after_sat(a, b, sep, r.witness);
    if g > tol {
        return (None, g);
    }
    (
        Some(by_sides!(common_sides(a, b), contact_at(a, b, tol, g, m))),
        g,
    )
}

/// The contact of A with B, touching with gap `g` along the separating axis `m`; `N` as in
/// [`Shape::sides`], for both.
#[inline(always)]
pub(super) fn contact_at<const N: usize>(
    a: &Shape,
    b: &Shape,
    tol: f64,
    g: f64,
    m: Vec2,
) -> Contact {
    contact_scanning::<N>(a, b, tol, g, m, N == 0 && a.windowed())
}

/// [`contact_at`]; with `windowed` (many-sided polygons) each polygon's vertices are taken
/// only where they can lie within the other's circumcircle ([`Shape::for_vertices_near`]),
/// in index order, which gives the full loop's contact bit for bit (`tests`).
#[inline(always)]
pub(super) fn contact_scanning<const N: usize>(
    a: &Shape,
    b: &Shape,
    tol: f64,
    g: f64,
    m: Vec2,
    windowed: bool,
) -> Contact {
    let t = perp(m);
    let mut lo = (f64::INFINITY, Vec2::zeros());
    let mut hi = (f64::NEG_INFINITY, Vec2::zeros());
    let mut found = false;
    for (p, q) in [(a, b), (b, a)] {
        let mut vertex = |w: Vec2| {
            if (w - q.c).norm() > q.r + tol {
                return;
            }
            if q.within::<N>(w, tol) {
                found = true;
                let s = t.dot(&w);
                if s < lo.0 {
                    lo = (s, w);
                }
                if s > hi.0 {
                    hi = (s, w);
                }
            }
        };
        if windowed {
            // Many-sided: only the vertices that can lie within Q's circumcircle, in index
            // order as the full loop meets them (ties keep the first).
            let mut ks: smallvec::SmallVec<[usize; 32]> = smallvec::SmallVec::new();
            p.for_vertices_near(q.c, q.r + tol, |k| ks.push(k));
            ks.sort_unstable();
            for k in ks {
                vertex(p.vert(k));
            }
        } else {
            for k in 0..p.sides::<N>() {
                vertex(p.vert_of::<N>(k));
            }
        }
    }
    if !found {
        // The closest features of touching polygons always include a vertex; reaching here
        // means the overlap is deep. Report the separating axis at the midpoint of the centres.
        return Contact::point(0.5 * (a.c + b.c), m, g);
    }
    if hi.0 - lo.0 > tol {
        return Contact::face(lo.1, hi.1, m, g);
    }
    let at = 0.5 * (lo.1 + hi.1);
    let [b0, b1] = tangent_dirs_of::<N>(b, at, tol);
    let [a0, a1] = tangent_dirs_of::<N>(a, at, tol);
    let cone = Cone::spanning(&[b0, b1, -a0, -a1], m);
    Contact::in_cone(at, cone, g)
}

/// Slack of [`contact_supports`]'s shortcut: how far (diameters) the witness vertex must lie
/// from the witness edge's ends beyond what the tolerance needs, and how far below the
/// horizontal (in `m_y`) the separating axis must point. Far above rounding (1e-14 at
/// coordinates of 100 diameters), far below any grain's side.
pub(super) const SUPPORT_SLACK: f64 = 1e-6;

/// True exactly when [`contact`] of A with B reports a contact that supports A
/// ([`gives_support`]), mostly without building it.
///
/// Shortcut: the separating axis `m` (from B into A) points below the horizontal
/// (`m_y < -SUPPORT_SLACK`), the separation is within the tolerance either way, and its
/// witness is a vertex `w` of one polygon over the interior of the other's edge, clear of the
/// edge's ends by `SUPPORT_SLACK + 4 tol / sin(exterior angle)` (both sides longer than
/// 1000 tol). Then every other vertex within `tol` of the other polygon lies more than
/// `tol` from `w` along the edge, so the contact is a face on that edge (normal `m`) or a
/// point at `w` whose cone holds both directions along the edge (`w` is not within `tol` of
/// its ends, and that edge is the nearest to `w`) and the directions into `w`'s polygon,
/// which lie on one side of the edge: a half-plane, normal `m`. Either way the normal
/// presses A from above and blocks no fall, so no support. Every other case builds the
/// contact.
pub fn contact_supports(a: &Shape, b: &Shape, tol: f64) -> bool {
    let Some(r) = sat_up_to(a, b, tol) else {
        return false;
    };
    let (sep, m) = (r.sep, r.axis);
    if m.y < -SUPPORT_SLACK && sep >= -tol && r.witness.is_some_and(|w| clear_of_ends(a, b, tol, w))
    {
        return false;
    }
    let g = gap_after_sat(a, b, sep, r.witness);
    g <= tol && gives_support(&by_sides!(common_sides(a, b), contact_at(a, b, tol, g, m)))
}

/// True when the witness vertex `w` projects onto the witness edge `[e0, e1]` clear of both
/// ends by `SUPPORT_SLACK + 4 tol / s`, `s` the smaller sine of the two polygons' exterior
/// angles (a point on an edge that far from its ends is more than `3 tol` from every other
/// edge), and both polygons' sides are longer than 1000 `tol`.
pub(super) fn clear_of_ends(a: &Shape, b: &Shape, tol: f64, wit: Witness) -> bool {
    let Witness { e0, e1, vertex: w } = wit;
    // Side 0 and the angle at vertex 1 stand for every side and angle of a regular polygon
    // only: an outline from a shape file takes the full test.
    if a.spread > 0.0 || b.spread > 0.0 {
        return false;
    }
    let side2 = |s: &Shape| (s.vert(1) - s.vert(0)).norm_squared();
    let sin_ext = |s: &Shape| cross(s.normal(0), s.normal(1)).abs();
    let long = (1e3 * tol).powi(2);
    if side2(a) <= long || side2(b) <= long {
        return false;
    }
    let e = e1 - e0;
    let l2 = e.norm_squared();
    let end = (SUPPORT_SLACK + 4.0 * tol / sin_ext(a).min(sin_ext(b))) * l2.sqrt();
    let t = (w - e0).dot(&e);
    t > end && t < l2 - end
}

/// True exactly when [`contact`] reports a contact of A with B.
pub fn touches(a: &Shape, b: &Shape, tol: f64) -> bool {
    touching_gap(a, b, tol).is_some()
}

/// The contact of A with a boundary when within `tol` of it.
pub fn contact_boundary(a: &Shape, bd: Boundary, tol: f64) -> Option<Contact> {
    let (n, _) = bd.plane();
    let t = perp(n);
    let mut lo = (f64::INFINITY, Vec2::zeros());
    let mut hi = (f64::NEG_INFINITY, Vec2::zeros());
    let mut g = f64::INFINITY;
    let mut vertex = |w: Vec2| {
        let d = bd.distance(w);
        g = g.min(d);
        if d <= tol {
            let s = t.dot(&w);
            if s < lo.0 {
                lo = (s, w);
            }
            if s > hi.0 {
                hi = (s, w);
            }
        }
    };
    if a.computed() {
        // Many-sided: the vertices within the tolerance of the boundary, in index order
        // (the nearest is among them whenever it is that near).
        let (nrm, off) = bd.plane();
        a.for_vertices_within_of_line(nrm, off, tol, |k| vertex(a.vert(k)));
    } else {
        a.stored_verts().iter().for_each(|&w| vertex(w));
    }
    if g > tol {
        return None;
    }
    if hi.0 - lo.0 > tol {
        return Some(Contact::face(lo.1, hi.1, n, g));
    }
    Some(Contact::point(lo.1, n, g))
}
