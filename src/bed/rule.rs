//! The contact rule, decided here and nowhere else: which touching bodies block a move
//! ([`ContactRule`]; `docs/grazing.md`).
//!
//! - `Cone`: a contact blocks every move its cone blocks, and a move's time of impact is
//!   taken against the bodies it does not touch now ([`Grain::cast`], [`Grain::rotate_toi`]).
//! - `Travel` (the default): a constraining contact blocks a move only when continuing the
//!   move by one contact tolerance would overlap ([`Grain::fall_blocked_by`],
//!   [`Grain::roll_blocked_by`]), and a time of impact counts the bodies touched now too, a
//!   grazing pass being no hit ([`Grain::cast_passing`], [`Grain::rotate_toi_passing`]).
//!
//! Walls and the floor are flat: their contacts block as their cones do under both rules.
//! The bed's moves ask these four questions and never match on the rule themselves.

use crate::geom::{Sense, Vec2};
use crate::grain::{Contact, Grain};
use crate::support::ContactRule;

/// Whether the contact `ct` of `g` with grain `o`, which constrains a straight fall by its
/// cone, holds the fall (`tol`: the contact tolerance, diameters).
#[inline]
pub(super) fn holds_fall<G: Grain>(
    rule: ContactRule,
    g: &G,
    o: &G,
    ct: &Contact,
    tol: f64,
) -> bool {
    match rule {
        ContactRule::Cone => true,
        ContactRule::Travel => g.fall_blocked_by(o, ct, tol),
    }
}

/// Whether a contact of `g` with grain `o` whose cone blocks the roll about `pivot` in
/// `sense` stops it (`lever`: the farthest any point of `g` lies from the pivot).
#[inline]
pub(super) fn holds_roll<G: Grain>(
    rule: ContactRule,
    g: &G,
    pivot: Vec2,
    sense: Sense,
    o: &G,
    tol: f64,
    lever: f64,
) -> bool {
    match rule {
        ContactRule::Cone => true,
        ContactRule::Travel => g.roll_blocked_by(pivot, sense, o, tol, lever),
    }
}

/// The distance (diameters, at most `max`) `g` translates along the unit `dir` before it
/// meets grain `o`, as the rule counts a meeting.
#[inline]
pub(super) fn cast<G: Grain>(
    rule: ContactRule,
    g: &G,
    o: &G,
    dir: Vec2,
    max: f64,
    tol: f64,
) -> Option<f64> {
    match rule {
        ContactRule::Cone => g.cast(o, dir, max, tol),
        ContactRule::Travel => g.cast_passing(o, dir, max, tol),
    }
}

/// The angle (radians, at most `max`) `g` turns about `pivot` in `sense` before it meets
/// grain `o`, as the rule counts a meeting.
#[inline]
pub(super) fn rotate_toi<G: Grain>(
    rule: ContactRule,
    g: &G,
    pivot: Vec2,
    sense: Sense,
    o: &G,
    max: f64,
    tol: f64,
) -> Option<f64> {
    match rule {
        ContactRule::Cone => g.rotate_toi(pivot, sense, o, max, tol),
        ContactRule::Travel => g.rotate_toi_passing(pivot, sense, o, max, tol),
    }
}
