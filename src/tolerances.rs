//! Every tolerance and slack of the engine, in one place, each with its unit and why.
//!
//! Two kinds:
//! - **Fractions of the contact tolerance** `tol` (a run's `contact_tol`, diameters, default
//!   [`DEFAULT_CONTACT_TOL`], in `[MIN_CONTACT_TOL, MAX_CONTACT_TOL]`): what the contact
//!   model itself decides (where a move stops, how deep a pass may graze). They scale with
//!   `tol`.
//! - **Rounding guards**, absolute (diameters or radians): they keep a comparison of two
//!   computed numbers on the safe side of the rounding of coordinates (about 1e-14 at 100
//!   diameters, 1e-13 after many translations) and of the kernels' closed forms. Rounding does
//!   not scale with `tol`, so neither do they: each is at least a hundred times the rounding
//!   it guards against and at most the default tolerance.
//!
//! The exact kernels' own slacks are private to the algorithm that needs them and are stated
//! beside it: `kernels/polygon` (separating-axis culls, angular windows, root brackets), the
//! disks' root bracket (`grain/disk.rs`) and the cone bisector's (`contact.rs`).

/// Default contact tolerance (diameters): two bodies touch when their gap is at most this.
pub const DEFAULT_CONTACT_TOL: f64 = 1e-9;

/// Smallest contact tolerance accepted (diameters): far above the rounding of coordinates
/// (about 1e-14 at 100 diameters), below which two bodies resting on each other need not
/// be found touching and a grain may never come to rest.
pub const MIN_CONTACT_TOL: f64 = 1e-12;

/// Largest contact tolerance accepted (diameters).
pub const MAX_CONTACT_TOL: f64 = 1e-3;

/// Fraction of the contact tolerance by which a move stops short of its time of impact, so
/// that the gap it leaves to the body it meets lies in (0, tol].
pub const STOP_SHORT: f64 = 0.25;

/// How deep (a fraction of the contact tolerance) a move may overlap a body at the deepest
/// point of passing it and still slide past it under the `travel` contact rule
/// ([`graze_depth`]).
///
/// An ordered bed's slots are their grains' width only to within the gaps its moves leave
/// (each stops [`STOP_SHORT`] of the tolerance short of its time of impact, and those gaps add
/// up along a row to a few 1e-10 diameters): a disk entering a slot of its own width must pass
/// its side neighbours that much too close, or it stops above the pocket resting on side
/// contacts tilted by the grazing alone (issue 38). Three quarters of the tolerance pass every
/// such slot seen in monodisperse deposits of up to twenty rows, and leave a quarter of the
/// tolerance before an overlap counts (`tests/grazing.rs`).
pub const GRAZE_FRACTION: f64 = 0.75;

/// The deepest overlap (diameters) a passing may make under the `travel` rule:
/// [`GRAZE_FRACTION`] of the contact tolerance `tol`.
#[inline]
pub fn graze_depth(tol: f64) -> f64 {
    GRAZE_FRACTION * tol
}

/// Rounding guard (diameters) on gap bounds: a bound must exceed what it is compared with
/// (a move's reach, a member's margin, a visit's limit) by this before a test is skipped on
/// its strength, so that the rounding of the gaps, times of impact and repeated translations
/// it rests on (1e-13 at 100 diameters) never lets a skipped pair come closer than claimed.
/// One value for the bed's culls, the fast engine's margins and the free-fall certificates.
pub const GAP_SLACK: f64 = 1e-9;

/// Length (diameters) of the trial move `Bed::is_at_rest` makes and undoes: far above the
/// rounding of a pose, no longer than the smallest tolerance a run accepts.
pub const PROBE_MOVE: f64 = 1e-12;

/// Width (diameters) within which a polygon's vertices count as lying on its extreme
/// vertical side (`Grain::side_profile`): far above the rounding of vertex coordinates
/// (1e-14 at 100 diameters), far below the default contact tolerance.
pub const SIDE_WIDTH: f64 = 1e-11;

/// How far (diameters) a recorded vertex may lie from the one its grain's pose gives when a
/// snapshot is read: far above the rounding of JSON's shortest round-trip printing (exact)
/// and of the vertex construction, far below any real disagreement.
pub const VERTEX_SLACK: f64 = 1e-9;

/// Angular tolerance (radians) of a contact's cone (`Cone::blocks`): a motion within this of
/// a cone's boundary slides along the other body and is not blocked.
pub const CONE_ANGLE_TOL: f64 = 1e-8;

/// Speed (diameters per unit of motion) below which a contact point counts as not moving:
/// in a rotation at unit angular speed, points closer than this to the pivot.
pub const STILL_SPEED: f64 = 1e-9;
