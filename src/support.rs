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
//! Which contacts **block** a move is the bed's contact rule ([`ContactRule`]): by the cone of
//! the contact alone (`cone`, the model as first written), or only when continuing the move by
//! one contact tolerance of travel would make the two bodies overlap (`travel`, the default),
//! so that a body the move slides past, whose gap would not become negative, never blocks it.
//!
//! The polygon kernels answer rule 1 for a pair without building the contact when a
//! separating axis settles it (`kernels::polygon::contact_supports`); `tests/properties.rs`
//! checks that shortcut against this rule.

use crate::contact::Contact;
use smallvec::{SmallVec, smallvec};

/// Which contacts block a move (model.md, "Contacts, support points, rolling").
///
/// Under both rules two bodies *touch* when their gap is at most the contact tolerance. They
/// differ in which touching bodies *block* a fall or a roll:
/// - `Cone`: every contact whose cone of blocked directions holds the move's direction at
///   the contact point (beyond `CONE_ANGLE_TOL`). A disk passing another tangentially is
///   within the tolerance over a stretch of about `sqrt(2 tol r)` (3e-5 diameters for the
///   default tolerance) with its normal tilted up by as much, so it can stop that far short
///   of its true first contact and rest on side contacts (issue 23).
/// - `Travel` (default): such a contact blocks only when the move, continued by one contact
///   tolerance of travel (an angle of `tol / lever` for a roll), would make the bodies
///   overlap; the others are left to the move's time of impact, in which a tangency (the
///   move overlapping by at most [`graze_depth`] at its deepest) is not a hit. For polygons the two rules
///   coincide (flat contacts' gaps change linearly along a move); they differ for disks.
///
/// Runs and snapshots written before the rule existed name no rule and are read as `Cone`,
/// the rule they were made with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactRule {
    /// A contact blocks every move its cone blocks.
    Cone,
    /// A contact blocks a move only when continuing it by one tolerance would overlap.
    #[default]
    Travel,
}

impl ContactRule {
    /// The rule of runs and snapshots that name none: `Cone`.
    pub fn unnamed() -> ContactRule {
        ContactRule::Cone
    }

    /// The name used in `run.json` and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ContactRule::Cone => "cone",
            ContactRule::Travel => "travel",
        }
    }
}

pub use crate::tolerances::{GRAZE_FRACTION, graze_depth};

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
