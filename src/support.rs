//! The support rule (model.md, "Contacts, support points, rolling"), in one place.
//!
//! 1. A contact **gives support points** when its normal does not press the grain from above
//!    (`n_y >= -CONE_ANGLE_TOL`: side contacts and walls included) or when it blocks a
//!    straight downward move ([`gives_support`]).
//! 2. A constrained grain is **stable** when its support points straddle its centre's x: one
//!    left of it and one right of it, at least one of them on a constraining contact, or one
//!    within the tolerance of it on a constraining contact ([`straddling`]). Its supports are
//!    the owners of the chosen points, at most two.
//!
//! The polygon kernels answer rule 1 for a pair without building the contact when a
//! separating axis settles it (`kernels::polygon::contact_supports`); `tests/properties.rs`
//! checks that shortcut against this rule.

use crate::contact::Contact;
use smallvec::{SmallVec, smallvec};

/// True when contact `ct` gives support points (rule 1 above).
#[inline]
pub fn gives_support(ct: &Contact) -> bool {
    ct.normal_not_from_above() || ct.constrains()
}

/// The supports of a grain with centre x `cx` (diameters) when its support points straddle
/// it (rule 2 above), from its contacts with their owners; `None` when they do not.
///
/// On each side the point nearest `cx` is chosen, constraining contacts first; a face
/// spanning `cx` gives a single support; `tol` (diameters) is the contact tolerance.
pub fn straddling<O: Copy + PartialEq>(
    cx: f64,
    contacts: &[(O, Contact)],
    tol: f64,
) -> Option<SmallVec<[O; 2]>> {
    // (not constraining, distance from cx, owner) for each side.
    let mut left: Option<(bool, f64, O)> = None;
    let mut right: Option<(bool, f64, O)> = None;
    let mut middle: Option<O> = None;
    let better = |cur: &Option<(bool, f64, O)>, cand: (bool, f64, O)| {
        cur.is_none_or(|c| (cand.0, cand.1) < (c.0, c.1))
    };
    for (o, ct) in contacts {
        if !gives_support(ct) {
            continue;
        }
        let cons = ct.constrains();
        for p in ct.support_points() {
            let dx = p.x - cx;
            if dx.abs() <= tol {
                if cons && middle.is_none() {
                    middle = Some(*o);
                }
            } else if dx < 0.0 {
                let cand = (!cons, -dx, *o);
                if better(&left, cand) {
                    left = Some(cand);
                }
            } else {
                let cand = (!cons, dx, *o);
                if better(&right, cand) {
                    right = Some(cand);
                }
            }
        }
    }
    match (left, right, middle) {
        (Some(l), Some(r), _) => {
            // At least one side must hold the grain up.
            if l.0 && r.0 {
                return middle.map(|m| smallvec![m]);
            }
            Some(if l.2 == r.2 {
                smallvec![l.2]
            } else {
                smallvec![l.2, r.2]
            })
        }
        (_, _, Some(m)) => Some(smallvec![m]),
        _ => None,
    }
}
