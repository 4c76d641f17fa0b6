//! The `Grain` trait: what the engine needs to know about a grain shape, and the contact types
//! every shape reports.
//!
//! Conventions (every implementation follows them):
//! - world frame, lengths in mean diameters, angles in radians, counter-clockwise positive;
//! - a contact's `normal` is a unit vector pointing **from the other body into this grain**;
//! - a gap is a signed distance: positive apart, zero touching, negative overlapping;
//! - a time of impact is the distance (translation) or the angle (rotation) at which the moving
//!   grain first touches a body it is not touching now; contacts that exist now are the
//!   engine's to judge, through their [`Cone`]. A time of impact of 0 (blocked at once) is
//!   answered only for a body the grain touches now (within the contact tolerance): the
//!   engines' resting-grain memo (`engine/rest.rs`) relies on a resting grain's step reading
//!   its contacts alone.

mod disk;
pub mod outline;
mod polygon;

pub use disk::Disk;
pub use polygon::{Polygon, PolygonKind};

pub use crate::contact::{Boundary, CONE_ANGLE_TOL, Cone, Contact, ContactPoints, STILL_SPEED};
use crate::geom::{Pose, Sense, Vec2};
use crate::kernels::polygon::{FlushBounds, FlushPair, Landing};
use crate::support::gives_support;

/// A grain shape with its size and pose, as the engine drives it.
///
/// Implementations: [`Disk`] and [`Polygon`] (regular n-gons and outlines). Every method is exact (closed
/// form); `tol` is the contact tolerance (diameters, default 1e-9).
///
/// A new shape implements the 23 required methods (`docs/shapes.md` walks through them).
/// The provided ones are defined from them: `area` and `area_in_band` from `area_in_rect`;
/// `gap_below`, `touches`, `supported_by` and `contact_bounded` from `gap` and `contact`;
/// `fall_blocked_by` and `roll_blocked_by` (the travel rule) from `cast_passing` and
/// `rotate_toi_passing`; `release_angle_at` and `release_angle_capped` from
/// `release_angle`; `side_profile` is `None` (a curved side). A shape overrides one to
/// answer the same faster or in closed form (the disks and polygons do), and
/// `tests/properties.rs` checks those overrides against their definitions. One exception,
/// stated where it is made: `Polygon` answers the travel rule's two blocking questions with
/// its contact's cone (`true`), whose answer differs from the definition only by stops
/// shorter than 1e-7 diameters (`docs/grazing.md`).
pub trait Grain: Clone + std::fmt::Debug + Send + Sync + 'static {
    /// What is shared by every grain of one simulation (the number of sides, tables).
    type Kind: Clone + std::fmt::Debug + Send + Sync;

    /// A grain of this kind with circumradius `radius` (diameters) at `pose`.
    fn make(kind: &Self::Kind, radius: f64, pose: Pose) -> Self;

    /// Current pose.
    fn pose(&self) -> Pose;
    /// Moves the grain to `pose` (the orientation is reduced modulo the shape's symmetry).
    fn set_pose(&mut self, pose: Pose);
    /// Circumradius (diameters).
    fn radius(&self) -> f64;
    /// Area (square diameters). Defined as [`Grain::area_in_rect`] over a rectangle holding
    /// the grain with room on every side (its extents grown by its radius: a rectangle edge
    /// at a tangency of a curved side costs a closed form like the disk's up to 2e-9 of the
    /// area, measured); the disks and polygons answer it in closed form.
    fn area(&self) -> f64 {
        let ((x0, x1), (y0, y1), pad) = (self.x_extent(), self.y_extent(), self.radius());
        self.area_in_rect(x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    }
    /// World-frame vertices (diameters), counter-clockwise; empty for a disk. Borrowed
    /// when the grain stores them, built when it computes them as asked (many-sided
    /// polygons): not for hot loops.
    fn vertices(&self) -> std::borrow::Cow<'_, [Vec2]>;
    /// Lowest and highest y of the grain.
    fn y_extent(&self) -> (f64, f64);
    /// Leftmost and rightmost x of the grain.
    fn x_extent(&self) -> (f64, f64);
    /// Area of the grain inside the horizontal band `y0 <= y <= y1`, exactly. Defined as
    /// [`Grain::area_in_rect`] over the grain's x extent with room (as [`Grain::area`]); the disks and polygons answer the
    /// same from a band formula (`tests/properties.rs` checks them against the definition).
    fn area_in_band(&self, y0: f64, y1: f64) -> f64 {
        let ((x0, x1), pad) = (self.x_extent(), self.radius());
        self.area_in_rect(x0 - pad, y0, x1 + pad, y1)
    }
    /// Area of the grain inside the rectangle `[x0, x1] x [y0, y1]`, exactly.
    fn area_in_rect(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> f64;
    /// Highest y of the grain over the vertical slab `x0 <= x <= x1`, if it reaches the slab.
    fn top_in_slab(&self, x0: f64, x1: f64) -> Option<f64>;
    /// The grain's side facing right (`right`) or left: its extreme x that way and the lowest
    /// and highest y of its boundary points within `width` (diameters) of that x, when the
    /// boundary there is straight up to `width` (a vertex or a vertical edge); `None` for a
    /// curved side (the default), whose touching stretch has no height. Used by the sliding
    /// certificates of the plain sweep (`engine/freefall.rs`).
    fn side_profile(&self, right: bool, width: f64) -> Option<(f64, f64, f64)> {
        let _ = (right, width);
        None
    }

    /// Signed gap to `other` (exact).
    fn gap(&self, other: &Self) -> f64;
    /// [`Grain::gap`] when it is below `limit` (diameters), else `None`; shapes skip the
    /// exact computation for pairs their bounds put farther apart.
    fn gap_below(&self, other: &Self, limit: f64) -> Option<f64> {
        let g = self.gap(other);
        (g < limit).then_some(g)
    }
    /// The gap to `other` when they do not overlap, and the unit direction from `other`'s
    /// closest point to this grain's: translating this grain along a unit `v` changes the
    /// gap at the rate `u . v` at first, and (both being convex) the gap after a translation
    /// `t v` is at least `gap + t u . v`.
    fn gap_dir(&self, other: &Self) -> (f64, Vec2);
    /// A lower bound on the gap to `other` (diameters) and a unit `u` such that translating
    /// this grain by `t v` leaves the gap at least `bound + t u . v`, for the free-fall
    /// certificates' tangent lines: [`Grain::gap_dir`] by default; shapes may answer a
    /// cheaper, lower line.
    fn gap_line(&self, other: &Self) -> (f64, Vec2) {
        self.gap_dir(other)
    }
    /// The contact with `other` when their gap is at most `tol`.
    fn contact(&self, other: &Self, tol: f64) -> Option<Contact>;
    /// True exactly when [`Grain::contact`] with the same arguments is `Some`, without
    /// building the contact.
    fn touches(&self, other: &Self, tol: f64) -> bool {
        self.contact(other, tol).is_some()
    }
    /// True exactly when [`Grain::contact`] with the same arguments is a contact that
    /// supports this grain ([`crate::support::gives_support`]); shapes may decide it without building
    /// the contact.
    fn supported_by(&self, other: &Self, tol: f64) -> bool {
        self.contact(other, tol).is_some_and(|c| gives_support(&c))
    }
    /// [`Grain::contact`], with a lower bound (diameters) on the gap, at least `tol` when
    /// there is no contact. Shapes return what their test met on the way (a circumcircle
    /// distance, a separating axis); the default returns `tol`.
    fn contact_bounded(&self, other: &Self, tol: f64) -> (Option<Contact>, f64) {
        match self.contact(other, tol) {
            Some(c) => (Some(c), f64::NEG_INFINITY),
            None => (None, tol),
        }
    }
    /// The contact with a boundary when within `tol` of it.
    fn contact_boundary(&self, b: Boundary, tol: f64) -> Option<Contact>;
    /// Penetration into a boundary (positive when the grain crosses it).
    fn boundary_overlap(&self, b: Boundary) -> f64;

    /// Distance in `[0, max]` this grain can translate along the unit `dir` before touching
    /// `other`; `None` if it does not within `max`. Contacts present now are ignored.
    fn cast(&self, other: &Self, dir: Vec2, max: f64, tol: f64) -> Option<f64>;
    /// The same against a boundary.
    fn cast_boundary(&self, b: Boundary, dir: Vec2, max: f64, tol: f64) -> Option<f64>;

    /// An upper bound on how far any point of the grain moves in a roll that carries its
    /// centre along an arc of length 1: `1 + R / a`, with `R` the circumradius and `a` the
    /// least distance from the centre to a pivot ([`Grain::pivot`]). A roll is limited to a
    /// centre arc of `delta`, so no point moves more than `reach delta` in one move.
    fn roll_reach(&self) -> f64;
    /// The point a roll on a contact at `at` with `other` (`None`: the floor) turns about: the
    /// contact point for a polygon, the supporter's centre for a disk.
    fn pivot(&self, at: Vec2, other: Option<&Self>) -> Vec2;
    /// Angle in `[0, max]` this grain can turn about `pivot` in `sense` before touching
    /// `other`; `None` if it does not. Contacts present now are ignored.
    fn rotate_toi(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: &Self,
        max: f64,
        tol: f64,
    ) -> Option<f64>;
    /// The same against a boundary.
    fn rotate_toi_boundary(
        &self,
        pivot: Vec2,
        sense: Sense,
        b: Boundary,
        max: f64,
        tol: f64,
    ) -> Option<f64>;
    /// Under [`crate::support::ContactRule::Travel`]: whether the contact `ct` with `other` (as
    /// [`Grain::contact`] reports it), which constrains by its cone (the only case the bed
    /// asks about), blocks a straight fall, that is whether the fall continued by `tol`
    /// (diameters) would make the two overlap. Defined (the default) from
    /// [`Grain::cast_passing`]: a time of impact within `tol`. Shapes whose gaps change
    /// linearly along a translation, where the cone's answer is exact, may answer `true`
    /// without the cast (the polygons do).
    fn fall_blocked_by(&self, other: &Self, ct: &Contact, tol: f64) -> bool {
        let _ = ct;
        self.cast_passing(other, crate::geom::v2(0.0, -1.0), tol, tol)
            .is_some()
    }
    /// [`Grain::cast`] under [`crate::support::ContactRule::Travel`]: the distance
    /// (diameters, at most `max`) to the first overlap with `other` also when the two touch
    /// now, a tangency (the move overlapping by at most [`crate::support::graze_depth`] where
    /// it passes deepest) not being a hit. No default: a shape states how a move passes what
    /// it touches. For shapes whose contacts the cone settles exactly (the polygons), the
    /// pairs touching now block the move or never meet it, and this is [`Grain::cast`].
    fn cast_passing(&self, other: &Self, dir: Vec2, max: f64, tol: f64) -> Option<f64>;
    /// Under [`crate::support::ContactRule::Travel`]: whether the contact with `other`, which
    /// blocks the roll about `pivot` in `sense` by its cone, stops it: turning on by
    /// `tol / lever` radians (`lever` the farthest any point is from the pivot) would make
    /// the two overlap. Defined (the default) from [`Grain::rotate_toi_passing`]; shapes
    /// whose cone answers exactly may answer `true` without it (the polygons do).
    fn roll_blocked_by(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: &Self,
        tol: f64,
        lever: f64,
    ) -> bool {
        self.rotate_toi_passing(pivot, sense, other, tol / lever, tol)
            .is_some()
    }
    /// [`Grain::rotate_toi`] under [`crate::support::ContactRule::Travel`], also when the two
    /// touch now, a tangency not being a hit (as [`Grain::cast_passing`]). No default, as
    /// for [`Grain::cast_passing`]; for the polygons it is [`Grain::rotate_toi`].
    fn rotate_toi_passing(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: &Self,
        max: f64,
        tol: f64,
    ) -> Option<f64>;
    /// Angle of rotation about `pivot` in `sense` after which the contact with `other`
    /// (`None`: the floor) no longer blocks a straight fall: the release. Infinite when turning
    /// never releases it.
    fn release_angle(&self, pivot: Vec2, sense: Sense, other: Option<&Self>, tol: f64) -> f64;
    /// [`Grain::release_angle`] given the contact with `other` that [`Grain::contact`]
    /// reports now (`None` for the floor), which saves computing it again.
    fn release_angle_at(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: Option<(&Self, &Contact)>,
        tol: f64,
    ) -> f64 {
        self.release_angle(pivot, sense, other.map(|(o, _)| o), tol)
    }
    /// `release_angle_at(..).min(cap)`, the same value bit for bit (radians); shapes may
    /// skip the exact release when it surely lies beyond `cap` (a PMDM step's angle).
    fn release_angle_capped(
        &self,
        pivot: Vec2,
        sense: Sense,
        other: Option<(&Self, &Contact)>,
        tol: f64,
        cap: f64,
    ) -> f64 {
        self.release_angle_at(pivot, sense, other, tol).min(cap)
    }
    /// The flush state of this grain lying on `other` along their face contact with ends
    /// `face`, for rolls through flush landings in closed form
    /// ([`crate::kernels::polygon::next_landing`]); `None` (the default: every shape but
    /// regular polygons of at least [`crate::kernels::polygon::FLUSH_MIN_SIDES`] sides, both)
    /// leaves rolls to be made part by part.
    fn flush_pair(&self, _other: &Self, _face: (Vec2, Vec2)) -> Option<FlushPair> {
        None
    }
    /// The next part of a roll of this grain, at `pose` (its orientation kept unwrapped since
    /// `flush_pair`), on `other` from the flush state `pair`
    /// ([`crate::kernels::polygon::next_landing`]; `bounds` and `stable` as there).
    fn flush_landing(
        &self,
        _pose: Pose,
        _other: &Self,
        _pair: FlushPair,
        _bounds: FlushBounds,
        _stable: Option<&dyn Fn(f64, Vec2, Vec2, Vec2) -> bool>,
    ) -> Landing {
        Landing::Stop
    }
}
