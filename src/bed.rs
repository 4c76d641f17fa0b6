//! A bed: the die, its grains, and the elementary moves every deposition is made of.
//!
//! Moves follow `shared/docs/model.md` ("Contacts, support points, rolling"):
//! - a grain that no contact constrains **falls** straight down to its first contact;
//! - a constrained grain whose support points straddle its centre's x is **stable**;
//! - otherwise it **rolls** about its lowest constraining contact (the paper's rule), or about
//!   the next one if that roll is blocked at once, until a new contact forms or the pivot
//!   contact releases it. Walls are frictionless: never a pivot.
//!
//! Every move stops [`STOP_SHORT`] contact tolerances short of its time of impact, so no
//! move ever creates an overlap.

use crate::error::{Error, Result};
use crate::geom::{Pose, Sense, Vec2, perp, v2};
use crate::grain::{Boundary, Contact, ContactPoints, Grain};
use crate::grid::Grid;
use crate::shape::ShapeSpec;
use smallvec::{SmallVec, smallvec};
use std::f64::consts::{FRAC_PI_2, TAU};

/// Fraction of the contact tolerance by which a move stops short of its time of impact, so
/// that the gap it leaves lies in (0, contact_tol].
pub const STOP_SHORT: f64 = 0.25;

/// Margin (diameters) by which a gap's lower bound must exceed a move's reach before the
/// move's time-of-impact test with that grain is skipped: far above rounding.
const GAP_SLACK: f64 = 1e-9;

/// Length (diameters) of the trial move [`Bed::is_at_rest`] makes and undoes.
const PROBE_MOVE: f64 = 1e-12;

/// Cap on the moves one grain may make in one sequential settle.
pub const MAX_SETTLE_MOVES: usize = 200_000;

/// The owners of a resting grain's support points (at most two: one on each side of its
/// centre, or one face or point under it), kept inline.
pub type Supports = SmallVec<[Owner; 2]>;

/// A body a grain can touch or rest on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Owner {
    /// Another grain, by id.
    Grain(usize),
    /// The left wall (x = 0).
    Left,
    /// The right wall (x = W).
    Right,
    /// The floor (y = 0).
    Floor,
}

impl Owner {
    fn boundary(self, width: f64) -> Option<Boundary> {
        match self {
            Owner::Grain(_) => None,
            Owner::Left => Some(Boundary::LeftWall),
            Owner::Right => Some(Boundary::RightWall(width)),
            Owner::Floor => Some(Boundary::Floor),
        }
    }
}

/// What one call of [`Bed::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// The grain is stable; its supports were recorded.
    Rest,
    /// It fell by this distance (diameters).
    Fell(f64),
    /// It rolled; its centre travelled this arc length (diameters).
    Rolled(f64),
    /// Constrained, not stable, and every roll blocked at once: it stays where it is and its
    /// constraining contacts are recorded as supports.
    Wedged,
}

impl Step {
    /// True for the outcomes in which the grain moved.
    pub fn moved(self) -> bool {
        matches!(self, Step::Fell(_) | Step::Rolled(_))
    }
}

/// The die with its grains (base grains first).
#[derive(Clone, Debug)]
pub struct Bed<G: Grain> {
    /// The grain shape of this bed.
    pub spec: ShapeSpec,
    /// Shared shape data.
    pub kind: G::Kind,
    grains: Vec<G>,
    fixed: Vec<bool>,
    supports: Vec<Supports>,
    width: f64,
    tol: f64,
    grid: Grid,
    clock: u64,
    /// Per grain, the clock of its last change of pose.
    moved_at: Vec<u64>,
    cache: QueryCache,
}

/// What the bed's queries remember between calls, to answer the next ones faster: scratch
/// buffers, the last contacts of each grain, and lower bounds on one grain's gaps. None of
/// it is state of the physics: a bed answers the same with it emptied (except in time).
#[derive(Clone, Debug, Default)]
struct QueryCache {
    /// Whether the memos below may answer (off: every query computes afresh, for the
    /// reference engine's independent check; the scratch buffers stay).
    memo: bool,
    contacts_buf: Vec<(Owner, Contact)>,
    near_buf: Vec<usize>,
    /// Per grain, the clock when [`Bed::contacts`] last ran for it (0: never), and what it
    /// found: a pair neither of whose grains moved since has the same contact, or none.
    contacts_at: Vec<u64>,
    last_contacts: Vec<Vec<(Owner, Contact)>>,
    /// Lower bounds on the gaps of grain `apart_of` to the neighbours its last contact
    /// query found apart (minus infinity elsewhere), listed in `apart_ids`: the moves that
    /// follow skip time-of-impact tests with grains the move cannot reach.
    apart: Vec<f64>,
    apart_ids: Vec<u32>,
    apart_of: usize,
    /// The grain whose own move was the last change of pose, when its contact query came
    /// just before it: `apart` then bounds its gaps before that move.
    apart_before: usize,
}

impl<G: Grain> Bed<G> {
    /// An empty die `width` wide (diameters) for grains of circumradius at most `max_radius`,
    /// with contact tolerance `tol` (diameters).
    pub fn new(spec: ShapeSpec, kind: G::Kind, width: f64, max_radius: f64, tol: f64) -> Self {
        Bed {
            spec,
            kind,
            grains: Vec::new(),
            fixed: Vec::new(),
            supports: Vec::new(),
            width,
            tol,
            grid: Grid::new(width, 2.0 * max_radius + 2.0 * tol),
            clock: 0,
            moved_at: Vec::new(),
            cache: QueryCache {
                memo: true,
                apart_of: usize::MAX,
                apart_before: usize::MAX,
                ..QueryCache::default()
            },
        }
    }

    /// Adds a grain; returns its id.
    pub fn push(&mut self, g: G, fixed: bool) -> usize {
        let id = self.grains.len();
        let p = g.pose();
        debug_assert!(g.radius() * 2.0 + 2.0 * self.tol <= self.grid.cell() + 1e-12);
        self.grid.insert(id, p.x, p.y);
        self.grains.push(g);
        self.fixed.push(fixed);
        self.supports.push(Supports::new());
        self.clock += 1;
        self.moved_at.push(self.clock);
        self.cache.contacts_at.push(0);
        self.cache.last_contacts.push(Vec::new());
        self.cache.apart.push(f64::NEG_INFINITY);
        id
    }

    /// Die width W (diameters).
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Sets the die width (used once the base is complete).
    pub fn set_width(&mut self, w: f64) {
        self.width = w;
        // Wall contacts change with it.
        self.cache.contacts_at.fill(0);
    }

    /// Turns the query memos on (the default) or off. Off, every contact query and every
    /// move's time of impact is computed afresh from the poses, as the model states it: the
    /// reference engine runs so, so that comparing it with the fast engine also checks that
    /// the memos change nothing. The answers are the same either way (memos are exact).
    pub fn set_memo(&mut self, on: bool) {
        self.cache.memo = on;
        self.cache.contacts_at.fill(0);
        for j in self.cache.apart_ids.drain(..) {
            self.cache.apart[j as usize] = f64::NEG_INFINITY;
        }
        self.cache.apart_of = usize::MAX;
        self.cache.apart_before = usize::MAX;
    }

    /// Contact tolerance (diameters).
    pub fn tol(&self) -> f64 {
        self.tol
    }

    /// All grains, by id.
    pub fn grains(&self) -> &[G] {
        &self.grains
    }

    /// Grain `i`.
    pub fn grain(&self, i: usize) -> &G {
        &self.grains[i]
    }

    /// True for base grains (they never move).
    pub fn is_fixed(&self, i: usize) -> bool {
        self.fixed[i]
    }

    /// Number of grains, base included.
    pub fn len(&self) -> usize {
        self.grains.len()
    }

    /// True when the bed holds no grain.
    pub fn is_empty(&self) -> bool {
        self.grains.is_empty()
    }

    /// Supports recorded for grain `i` when it last came to rest (empty while it moves).
    pub fn supports(&self, i: usize) -> &[Owner] {
        &self.supports[i]
    }

    /// Replaces the recorded supports of grain `i` (used when loading a snapshot).
    pub fn set_supports(&mut self, i: usize, s: Vec<Owner>) {
        self.supports[i] = Supports::from_vec(s);
    }

    /// Moves grain `i` to `pose`, keeping the neighbour grid current.
    pub fn set_pose(&mut self, i: usize, pose: Pose) {
        let old = self.grains[i].pose();
        self.grains[i].set_pose(pose);
        self.moved(i);
        self.grid
            .relocate(i, (old.x, old.y), (pose.x, pose.y), self.clock);
    }

    /// Takes grain `i` out of the neighbour grid: no query sees it until [`Bed::attach`].
    /// Used by the fast PMDM for grains falling with a rigid free-falling group, which
    /// nothing in the grid can touch (their clearance is kept above every move's reach).
    pub fn detach(&mut self, i: usize) {
        let p = self.grains[i].pose();
        self.grid.remove(i, p.x, p.y);
    }

    /// Puts detached grain `i` back into the neighbour grid at `pose`.
    pub fn attach(&mut self, i: usize, pose: Pose) {
        self.grains[i].set_pose(pose);
        self.moved(i);
        self.grid.insert(i, pose.x, pose.y);
    }

    /// Sets the pose of detached grain `i` (the grid is not touched).
    pub fn set_detached_pose(&mut self, i: usize, pose: Pose) {
        self.grains[i].set_pose(pose);
        self.moved(i);
    }

    /// Bookkeeping after grain `i` changed pose: the move clock advances and stamps it.
    fn moved(&mut self, i: usize) {
        self.clock += 1;
        self.moved_at[i] = self.clock;
        // Any move may close a gap bounded before it.
        self.cache.apart_before = if self.cache.apart_of == i {
            i
        } else {
            usize::MAX
        };
        self.cache.apart_of = usize::MAX;
    }

    /// Writes into `out`, nearest first, every grain `j` in the grid whose circumcircle
    /// comes within `radius` of grain `i`'s, with that circle distance: a lower bound on
    /// their gap (diameters). Grain `i` itself need not be in the grid. Returns the gap of
    /// grain `i` to the floor. Walls are not considered.
    pub fn near_bounds(&self, i: usize, radius: f64, out: &mut Vec<(f64, u32)>) -> f64 {
        let g = &self.grains[i];
        self.near_circles(i, g.pose().centre(), radius, out);
        -g.boundary_overlap(Boundary::Floor)
    }

    /// [`Bed::near_bounds`] for grain `i` centred at `c` (whatever its pose says), without
    /// the floor.
    pub fn near_circles(&self, i: usize, c: Vec2, radius: f64, out: &mut Vec<(f64, u32)>) {
        out.clear();
        let ri = self.grains[i].radius();
        let reach = radius + self.grid.cell();
        self.grid
            .for_each_in(c.x - reach, c.y - reach, c.x + reach, c.y + reach, |j| {
                if j == i {
                    return;
                }
                let o = &self.grains[j];
                let d2 = (o.pose().centre() - c).norm_squared();
                let far = radius + ri + o.radius();
                // Most grains of the box are out of reach: no square root for them.
                if d2 < far * far * (1.0 + 1e-12) {
                    let lb = d2.sqrt() - ri - o.radius();
                    if lb < radius {
                        out.push((lb, j as u32));
                    }
                }
            });
        out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }

    /// Calls `f(j)` for every grain in the grid whose centre's cell meets the rectangle
    /// `[x0, x1] x [y0, y1]` (diameters), each once.
    pub fn for_each_in(&self, x0: f64, y0: f64, x1: f64, y1: f64, f: impl FnMut(usize)) {
        self.grid.for_each_in(x0, y0, x1, y1, f);
    }

    /// A lower bound on the gap between grains `i` and `j` before the last change of pose,
    /// when that was a move of grain `i` by [`Bed::step`] (minus infinity otherwise, and for
    /// the grains its contact query did not find apart). The gap now is at least this less
    /// the farthest any point of grain `i` travelled in that move.
    pub fn gap_before_move(&self, i: usize, j: usize) -> f64 {
        if self.cache.apart_before == i {
            self.cache.apart[j]
        } else {
            f64::NEG_INFINITY
        }
    }

    /// Distance (diameters) between the circumcircles of grains `i` and `j`: a lower bound on
    /// their gap.
    pub fn circle_gap(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (&self.grains[i], &self.grains[j]);
        (a.pose().centre() - b.pose().centre()).norm() - a.radius() - b.radius()
    }

    /// Side of the neighbour grid's cells (diameters): at least the largest grain diameter
    /// plus twice the contact tolerance.
    pub fn cell(&self) -> f64 {
        self.grid.cell()
    }

    /// The move clock: incremented by every change of pose.
    pub fn clock(&self) -> u64 {
        self.clock
    }

    /// The move clock's reading at grain `i`'s last change of pose.
    pub fn moved_at(&self, i: usize) -> u64 {
        self.moved_at[i]
    }

    /// True when some grain moved near grain `i` (within the cells its contacts come from)
    /// after the clock read `since`.
    pub fn moved_near_since(&self, i: usize, since: u64) -> bool {
        let p = self.grains[i].pose();
        self.grid.newest_stamp_near(p.x, p.y) > since
    }

    /// Ids of the grains whose centres lie in cells meeting the rectangle.
    /// In the grid's canonical order (cells row by row, ids ascending within a cell), so that
    /// results never depend on history (a bed restored from a snapshot behaves the same).
    fn near(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, skip: usize) -> Vec<usize> {
        let mut out = std::mem::take(&mut self.cache.near_buf);
        out.clear();
        self.grid.for_each_in(x0, y0, x1, y1, |j| {
            if j != skip {
                out.push(j)
            }
        });
        out
    }

    /// Grains that may touch grain `i` now (centres in adjacent cells).
    fn neighbours(&mut self, i: usize) -> Vec<usize> {
        let p = self.grains[i].pose();
        let h = self.grid.cell();
        self.near(p.x - h, p.y - h, p.x + h, p.y + h, i)
    }

    /// Every contact of grain `i` (grains and boundaries within the tolerance).
    pub fn contacts(&mut self, i: usize) -> Vec<(Owner, Contact)> {
        let mut out = std::mem::take(&mut self.cache.contacts_buf);
        out.clear();
        let near = self.neighbours(i);
        for j in self.cache.apart_ids.drain(..) {
            self.cache.apart[j as usize] = f64::NEG_INFINITY;
        }
        self.cache.apart_of = i;
        self.cache.apart_before = usize::MAX;
        let g = &self.grains[i];
        // Contacts are functions of the two poses: while grain i has not moved since the
        // last call, a neighbour that has not moved either has the contact found then.
        let then = self.cache.contacts_at[i];
        let still = self.cache.memo && then != 0 && self.moved_at[i] <= then;
        let last = &self.cache.last_contacts[i];
        for &j in &near {
            if still && self.moved_at[j] <= then {
                if let Some(c) = last.iter().find(|(o, _)| *o == Owner::Grain(j)) {
                    out.push(*c);
                }
                continue;
            }
            match g.contact_bounded(&self.grains[j], self.tol) {
                (Some(c), _) => out.push((Owner::Grain(j), c)),
                (None, lb) => {
                    self.cache.apart[j] = lb;
                    self.cache.apart_ids.push(j as u32);
                }
            }
        }
        self.cache.near_buf = near;
        if still {
            out.extend(last.iter().filter(|(o, _)| !matches!(o, Owner::Grain(_))));
        } else {
            let (centre, r) = (g.pose().centre(), g.radius());
            for o in [Owner::Floor, Owner::Left, Owner::Right] {
                let b = o.boundary(self.width).unwrap();
                // Its circle out of reach: no contact.
                if b.distance(centre) - r > self.tol + GAP_SLACK {
                    continue;
                }
                if let Some(c) = g.contact_boundary(b, self.tol) {
                    out.push((o, c));
                }
            }
        }
        self.cache.contacts_at[i] = self.clock;
        let keep = &mut self.cache.last_contacts[i];
        keep.clear();
        keep.extend_from_slice(&out);
        out
    }

    /// The grains among the contacts the last [`Bed::step`] found; with
    /// `supporting`, only those whose contacts give support points ([`Contact::supports`]).
    pub fn last_contact_grains(&self, supporting: bool) -> impl Iterator<Item = u32> + '_ {
        self.cache
            .contacts_buf
            .iter()
            .filter_map(move |(o, ct)| match o {
                Owner::Grain(j) if !supporting || ct.supports() => Some(*j as u32),
                _ => None,
            })
    }

    /// True when grain `j` takes no part in a fall of grain `i` by `limit`: [`Bed::step`]'s
    /// own tests for the pair find no contact that constrains grain `i` and no impact.
    pub fn fall_clear(&self, i: usize, j: usize, limit: f64) -> bool {
        let (g, o) = (&self.grains[i], &self.grains[j]);
        if let (Some(c), _) = g.contact_bounded(o, self.tol)
            && c.constrains()
        {
            return false;
        }
        g.cast(o, v2(0.0, -1.0), limit, self.tol).is_none()
    }

    /// Number of grains touching grain `i` (walls and the floor not counted; a face contact
    /// counts once).
    pub fn grain_contact_count(&mut self, i: usize) -> usize {
        let cs = self.contacts(i);
        let n = cs
            .iter()
            .filter(|(o, _)| matches!(o, Owner::Grain(_)))
            .count();
        self.cache.contacts_buf = cs;
        n
    }

    /// Calls `f` with every grain that may touch grain `i` now (centres in adjacent cells),
    /// in the grid's order: the read-only twin of the buffered neighbour query.
    fn for_each_neighbour(&self, i: usize, f: impl FnMut(usize)) {
        let p = self.grains[i].pose();
        let h = self.grid.cell();
        let mut f = f;
        self.grid
            .for_each_in(p.x - h, p.y - h, p.x + h, p.y + h, |j| {
                if j != i {
                    f(j)
                }
            });
    }

    /// Smallest gap between grain `i` and anything (negative: overlap depth).
    pub fn min_gap(&self, i: usize) -> f64 {
        let g = &self.grains[i];
        let mut m = f64::INFINITY;
        self.for_each_neighbour(i, |j| m = m.min(g.gap(&self.grains[j])));
        for b in [
            Boundary::Floor,
            Boundary::LeftWall,
            Boundary::RightWall(self.width),
        ] {
            m = m.min(-g.boundary_overlap(b));
        }
        m
    }

    /// Grains near grain `i` overlapping it by more than the tolerance, and their gaps.
    pub fn overlapping(&self, i: usize) -> Vec<(usize, f64)> {
        let g = &self.grains[i];
        let mut out = Vec::new();
        self.for_each_neighbour(i, |j| {
            if let Some(d) = g.gap_below(&self.grains[j], -self.tol) {
                out.push((j, d));
            }
        });
        out
    }

    /// True when grain `i` overlaps another grain or a boundary by more than the tolerance.
    pub fn overlaps_anything(&self, i: usize) -> bool {
        self.min_gap(i) < -self.tol
    }

    /// One elementary move of mobile grain `i`: a fall, a roll, or nothing if it is stable.
    ///
    /// `limit` caps the move (PMDM: a fall of at most `delta`, a roll of arc length `delta` of
    /// its centre); `None` moves to the next event (sequential deposition).
    pub fn step(&mut self, i: usize, limit: Option<f64>) -> Result<Step> {
        debug_assert!(!self.fixed[i]);
        let contacts = self.contacts(i);
        let out = self.step_with(i, &contacts, limit);
        self.cache.contacts_buf = contacts;
        out
    }

    fn step_with(
        &mut self,
        i: usize,
        contacts: &[(Owner, Contact)],
        limit: Option<f64>,
    ) -> Result<Step> {
        let c = self.grains[i].pose().centre();
        let constrained = contacts.iter().any(|(_, ct)| ct.constrains());
        if !constrained {
            self.supports[i].clear();
            return self.fall(i, contacts, limit);
        }
        if let Some(sup) = straddling_supports(c.x, contacts, self.tol) {
            self.supports[i] = sup;
            return Ok(Step::Rest);
        }
        self.supports[i].clear();
        // Pivot candidates: constraining contacts other than walls, lowest first. A face
        // contact pivots about its end nearest the centre's x.
        let mut pivots: SmallVec<[(f64, Owner, Vec2); 4]> = contacts
            .iter()
            .filter(|(o, ct)| !matches!(o, Owner::Left | Owner::Right) && ct.constrains())
            .map(|(o, ct)| {
                let q = match ct.points() {
                    ContactPoints::Point { at, .. } => at,
                    ContactPoints::Face { a, b } => {
                        if (a.x - c.x).abs() <= (b.x - c.x).abs() {
                            a
                        } else {
                            b
                        }
                    }
                };
                (q.y, *o, q)
            })
            .collect();
        pivots.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut wedge: Option<Supports> = None;
        for &(_, owner, q) in &pivots {
            match self.roll(i, owner, q, contacts, limit) {
                Ok(arc) => return Ok(Step::Rolled(arc)),
                Err(blocker) => {
                    if wedge.is_none() {
                        wedge = Some(match blocker {
                            Some(b) if b != owner => smallvec![owner, b],
                            _ => smallvec![owner],
                        });
                    }
                }
            }
        }
        // Wedged: held by its lowest pivot and what blocks the roll about it.
        self.supports[i] = wedge.unwrap_or_default();
        Ok(Step::Wedged)
    }

    fn fall(
        &mut self,
        i: usize,
        contacts: &[(Owner, Contact)],
        limit: Option<f64>,
    ) -> Result<Step> {
        let down = v2(0.0, -1.0);
        if contacts.iter().any(|(_, ct)| ct.blocks_motion(|_| down)) {
            return Ok(Step::Wedged);
        }
        let g = &self.grains[i];
        let (x0, x1) = g.x_extent();
        let (y0, y1) = g.y_extent();
        // A grain the fall can meet has its extent within `tol` of the swept box, so its
        // centre within its radius more: half a cell.
        let reach = self.grid.cell() * 0.5;
        let max = limit.unwrap_or(f64::INFINITY);
        let near = self.near(
            x0 - reach,
            y0 - max.min(1e9) - reach,
            x1 + reach,
            y1 + reach,
            i,
        );
        let g = &self.grains[i];
        let apart = self.cache.memo && self.cache.apart_of == i;
        // The floor, unless out of the fall's reach.
        let floor_gap = Boundary::Floor.distance(g.pose().centre()) - g.radius();
        let mut best = if floor_gap > max + self.tol + GAP_SLACK {
            None
        } else {
            g.cast_boundary(Boundary::Floor, down, max, self.tol)
        };
        for &j in &near {
            let cap = best.unwrap_or(max);
            // A grain farther than the cast's length cannot be met.
            if apart && self.cache.apart[j] > cap + self.tol + GAP_SLACK {
                continue;
            }
            if let Some(t) = g.cast(&self.grains[j], down, cap, self.tol)
                && best.is_none_or(|b| t < b)
            {
                best = Some(t);
            }
        }
        self.cache.near_buf = near;
        let t = match (best, limit) {
            (Some(t), _) => stop_short(t, STOP_SHORT * self.tol),
            (None, Some(d)) => d,
            (None, None) => {
                return Err(Error::NoSettle { grain: i, moves: 0 });
            }
        };
        let p = self.grains[i].pose();
        self.set_pose(i, p.translated(v2(0.0, -t)));
        Ok(Step::Fell(t))
    }

    /// Tries a roll about the contact at `q` with `owner`; returns the centre's arc length,
    /// or, when the roll cannot start, the contact that blocks it (if any).
    fn roll(
        &mut self,
        i: usize,
        owner: Owner,
        q: Vec2,
        contacts: &[(Owner, Contact)],
        limit: Option<f64>,
    ) -> std::result::Result<f64, Option<Owner>> {
        let g = &self.grains[i];
        let c = g.pose().centre();
        let r = g.radius();
        let other = match owner {
            Owner::Grain(j) => Some(&self.grains[j]),
            _ => None,
        };
        let p = g.pivot(q, other);
        let sense = Sense::lowering(c, p).ok_or(None)?;
        let s = sense.sign();
        let vel = |x: Vec2| perp(x - p) * s;
        if let Some((o, _)) = contacts.iter().find(|(_, ct)| ct.blocks_motion(vel)) {
            return Err(Some(*o));
        }
        let arm = (c - p).norm();
        let at = match (other, contacts.iter().find(|(o, _)| *o == owner)) {
            (Some(o), Some((_, ct))) => Some((o, ct)),
            _ => None,
        };
        let step = limit.map_or(f64::INFINITY, |d| d / arm);
        let mut max = if other.is_some() && at.is_none() {
            g.release_angle(p, sense, other, self.tol).min(step)
        } else {
            g.release_angle_capped(p, sense, at, self.tol, step)
        };
        // At most the turn that brings the centre straight below the pivot: at least a
        // quarter turn while the centre is not below the pivot's level, so it matters only
        // when the rest allow more than 1.5 rad.
        if c.y < p.y || max >= 1.5 {
            let phi = (c.y - p.y).atan2(c.x - p.x);
            let cap = match sense {
                Sense::Cw => (phi + FRAC_PI_2).rem_euclid(TAU),
                Sense::Ccw => (-FRAC_PI_2 - phi).rem_euclid(TAU),
            };
            max = max.min(cap);
        }
        if max <= 0.0 {
            return Err(None);
        }
        // Swept region: the grain's box grown by the farthest any point travels.
        let lever = arm + r;
        let sweep = (max * lever).min(2.0 * lever);
        let (x0, x1) = g.x_extent();
        let (y0, y1) = g.y_extent();
        let reach = self.grid.cell() * 0.5;
        let near = self.near(
            x0 - sweep - reach,
            y0 - sweep - reach,
            x1 + sweep + reach,
            y1 + sweep + reach,
            i,
        );
        let g = &self.grains[i];
        let mut best: Option<f64> = None;
        for b in [
            Boundary::Floor,
            Boundary::LeftWall,
            Boundary::RightWall(self.width),
        ] {
            let cap = best.unwrap_or(max);
            // Out of the turn's reach.
            if b.distance(c) - r > cap * lever + self.tol + GAP_SLACK {
                continue;
            }
            if let Some(t) = g.rotate_toi_boundary(p, sense, b, cap, self.tol)
                && best.is_none_or(|x| t < x)
            {
                best = Some(t);
            }
        }
        let apart = self.cache.memo && self.cache.apart_of == i;
        for &j in &near {
            let cap = best.unwrap_or(max);
            // No point turns farther than the cap times the lever.
            if apart && self.cache.apart[j] > cap * lever + self.tol + GAP_SLACK {
                continue;
            }
            if let Some(t) = g.rotate_toi(p, sense, &self.grains[j], cap, self.tol)
                && best.is_none_or(|x| t < x)
            {
                best = Some(t);
            }
        }
        self.cache.near_buf = near;
        let theta = match best {
            Some(t) => stop_short(t, STOP_SHORT * self.tol / lever),
            None => max,
        };
        let pose = self.grains[i].pose().rotated_about(p, s * theta);
        self.set_pose(i, pose);
        Ok(theta * arm)
    }

    /// Moves grain `i` by steepest descent until it is stable (sequential deposition).
    /// Returns the number of elementary moves.
    pub fn settle(&mut self, i: usize) -> Result<usize> {
        for n in 0..MAX_SETTLE_MOVES {
            match self.step(i, None)? {
                Step::Rest | Step::Wedged => return Ok(n),
                Step::Fell(_) | Step::Rolled(_) => {}
            }
        }
        Err(Error::NoSettle {
            grain: i,
            moves: MAX_SETTLE_MOVES,
        })
    }

    /// True when grain `i` is at rest now: one more step would not move it (it is stable, or
    /// wedged with every roll blocked). Leaves the grain and its recorded supports unchanged.
    pub fn is_at_rest(&mut self, i: usize) -> bool {
        let pose = self.grains[i].pose();
        let sup = self.supports[i].clone();
        let moved = self
            .step(i, Some(PROBE_MOVE))
            .map(|s| s.moved())
            .unwrap_or(true);
        self.set_pose(i, pose);
        self.supports[i] = sup;
        !moved
    }

    /// Writes into `out` every grain whose circumcircle comes within the tolerance of grain
    /// `i`'s, with its pose: the only grains that can be in contact with it.
    pub fn near_poses(&mut self, i: usize, out: &mut Vec<(u32, Pose)>) {
        out.clear();
        let near = self.neighbours(i);
        let g = &self.grains[i];
        let c = g.pose().centre();
        for &j in &near {
            let o = &self.grains[j];
            let p = o.pose();
            if (p.centre() - c).norm() - g.radius() - o.radius() <= self.tol {
                out.push((j as u32, p));
            }
        }
        self.cache.near_buf = near;
    }

    /// True when a fall of grain `i` by `limit` cannot reach the floor and `pred` holds for
    /// every grain in the grid whose circumcircle may come within `reach` of grain `i`'s
    /// (diameters; others are skipped or not): with `reach` at least `limit` plus the contact
    /// tolerance, every grain that such a fall could meet or whose contacts it could have.
    pub fn circle_region_all(
        &self,
        i: usize,
        limit: f64,
        reach: f64,
        mut pred: impl FnMut(usize) -> bool,
    ) -> bool {
        let g = &self.grains[i];
        let y0 = g.y_extent().0;
        if y0 - limit <= 1e3 * self.tol {
            return false;
        }
        // A grain's circumradius is at most half a cell.
        let c = g.pose().centre();
        let h = g.radius() + 0.5 * self.grid.cell() + reach;
        self.grid
            .all_in(c.x - h, c.y - h, c.x + h, c.y + h, |j| j == i || pred(j))
    }

    /// The highest top of a circumcircle (centre height plus radius, diameters) over the
    /// grains in the neighbour grid (the detached ones not counted); minus infinity when
    /// there are none. Only the grid's top rows are read: a grain's radius is at most half
    /// a cell.
    pub fn top_circle(&self) -> f64 {
        let half = 0.5 * self.grid.cell();
        let mut top = f64::NEG_INFINITY;
        for (below, ids) in self.grid.rows_from_top() {
            if below + half <= top {
                break;
            }
            for &j in ids {
                let g = &self.grains[j as usize];
                top = top.max(g.pose().y + g.radius());
            }
        }
        top
    }

    /// True when the neighbour grid bins every grain in the cell of its centre.
    pub fn grid_is_consistent(&self) -> bool {
        self.grains.iter().enumerate().all(|(i, g)| {
            let p = g.pose();
            self.grid.holds(i, p.x, p.y)
        })
    }

    /// Highest point of any grain (diameters above the floor); 0 for an empty bed.
    pub fn top(&self) -> f64 {
        self.grains
            .iter()
            .map(|g| g.y_extent().1)
            .fold(0.0, f64::max)
    }
}

/// Moves stop `margin` short of a time of impact `t`; a time shorter than twice the margin is
/// halved instead, so that a grain always gets closer to a contact it is heading for.
#[inline]
fn stop_short(t: f64, margin: f64) -> f64 {
    if t > 2.0 * margin {
        t - margin
    } else {
        0.5 * t
    }
}

/// The supports of a grain with centre x `cx` when its support points straddle it.
///
/// Support points are those of contacts that do not press from above. The grain is held when
/// one lies left of `cx` and one right of it, or one lies within `tol` of `cx` on a
/// constraining contact. On each side the point nearest `cx` is chosen, constraining contacts
/// first; a face spanning `cx` gives a single support.
pub fn straddling_supports(cx: f64, contacts: &[(Owner, Contact)], tol: f64) -> Option<Supports> {
    // (not constraining, distance from cx, owner) for each side.
    let mut left: Option<(bool, f64, Owner)> = None;
    let mut right: Option<(bool, f64, Owner)> = None;
    let mut middle: Option<Owner> = None;
    let better = |cur: &Option<(bool, f64, Owner)>, cand: (bool, f64, Owner)| {
        cur.is_none_or(|c| (cand.0, cand.1) < (c.0, c.1))
    };
    for (o, ct) in contacts {
        if !ct.supports() {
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
