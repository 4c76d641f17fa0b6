//! The die and its grains: poses, fixed flags, recorded supports, the grid, and the queries
//! that read them (neighbours, contacts, gaps). The moves live in `moves.rs`.

use crate::geom::{Pose, Vec2, v2};
use crate::grain::{Boundary, Contact, Grain};
use crate::grid::Grid;
use crate::shape::ShapeSpec;
use crate::support::ContactRule;
use smallvec::SmallVec;

/// An order key for heights (diameters): ascending keys are ascending `f64::total_cmp`.
#[inline]
fn height_key(y: f64) -> u64 {
    let b = y.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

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
    /// The boundary this owner is, in a die `width` wide; `None` for a grain.
    pub fn boundary(self, width: f64) -> Option<Boundary> {
        match self {
            Owner::Grain(_) => None,
            Owner::Left => Some(Boundary::LeftWall),
            Owner::Right => Some(Boundary::RightWall(width)),
            Owner::Floor => Some(Boundary::Floor),
        }
    }
}

/// The die with its grains (base grains first).
#[derive(Clone, Debug)]
pub struct Bed<G: Grain> {
    /// The grain shape of this bed.
    pub spec: ShapeSpec,
    /// Shared shape data.
    pub kind: G::Kind,
    pub(super) grains: Vec<G>,
    pub(super) fixed: Vec<bool>,
    pub(super) supports: Vec<Supports>,
    pub(super) width: f64,
    pub(super) tol: f64,
    /// Which contacts block a move (default [`ContactRule::Travel`]).
    pub(super) rule: ContactRule,
    pub(super) grid: Grid,
    pub(super) clock: u64,
    /// Per grain, the clock of its last change of pose.
    pub(super) moved_at: Vec<u64>,
    /// Whether rolls go part by part where flush landings in closed form apply
    /// ([`Bed::set_part_by_part`]; off by default).
    pub(super) part_by_part: bool,
    pub(super) cache: QueryCache,
}

/// What the bed's queries remember between calls, to answer the next ones faster: scratch
/// buffers, the last contacts of each grain, and lower bounds on one grain's gaps. None of
/// it is state of the physics: a bed answers the same with it emptied (except in time).
#[derive(Clone, Debug, Default)]
pub(super) struct QueryCache {
    /// Whether moves mark the cells they leave and enter (see [`Bed::moved_near_cell_since`]):
    /// on only while a plain PMDM sweep asks ([`Bed::set_stamping`]).
    pub(super) stamping: bool,
    /// Whether the memos below may answer (off: every query computes afresh, for the
    /// reference engine's independent check; the scratch buffers stay).
    pub(super) memo: bool,
    pub(super) contacts_buf: Vec<(Owner, Contact)>,
    pub(super) near_buf: Vec<usize>,
    pub(super) circles_buf: Vec<(f64, u32)>,
    /// Per grain, the clock when [`Bed::contacts`] last ran for it (0: never), and what it
    /// found: a pair neither of whose grains moved since has the same contact, or none.
    pub(super) contacts_at: Vec<u64>,
    pub(super) last_contacts: Vec<Vec<(Owner, Contact)>>,
    /// Lower bounds on the gaps of grain `apart_of` to the neighbours its last contact
    /// query found apart (minus infinity elsewhere), listed in `apart_ids`: the moves that
    /// follow skip time-of-impact tests with grains the move cannot reach.
    pub(super) apart: Vec<f64>,
    pub(super) apart_ids: Vec<u32>,
    /// Scratch for [`Bed::contacts_after`]: the carried bounds, by position in its
    /// neighbour list.
    pub(super) carried_buf: Vec<f64>,
    pub(super) apart_of: usize,
    /// The grain whose own move was the last change of pose, when its contact query came
    /// just before it: `apart` then bounds its gaps before that move.
    pub(super) apart_before: usize,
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
            rule: ContactRule::default(),
            grid: Grid::new(width, 2.0 * max_radius + 2.0 * tol),
            clock: 0,
            moved_at: Vec::new(),
            part_by_part: false,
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

    /// Which contacts block a move ([`ContactRule`]).
    pub fn contact_rule(&self) -> ContactRule {
        self.rule
    }

    /// Sets the contact rule (default [`ContactRule::Travel`]); the contacts remembered so
    /// far are forgotten.
    pub fn set_contact_rule(&mut self, rule: ContactRule) {
        self.rule = rule;
        self.cache.contacts_at.fill(0);
    }

    /// The contact `c` of grain `g` with grain `o` as the contact rule has it: under
    /// [`ContactRule::Travel`] a contact whose cone blocks a fall that the fall would slide
    /// past ([`Grain::fall_blocked_by`]) does not constrain.
    pub(super) fn apply_rule(&self, g: &G, o: &G, c: &mut Contact) {
        if c.constrains() && !super::rule::holds_fall(self.rule, g, o, c, self.tol) {
            c.slide_past();
        }
    }

    /// Sets the die width (used once the base is complete).
    pub fn set_width(&mut self, w: f64) {
        self.width = w;
        // Wall contacts change with it.
        self.cache.contacts_at.fill(0);
    }

    /// With `on`, rolls on many-sided bodies are made part by part (a contact query and a time
    /// of impact at each landing) even where the flush landings in closed form apply
    /// (`Grain::flush_pair`, regular polygons of at least
    /// [`crate::kernels::polygon::FLUSH_MIN_SIDES`] sides): the two agree to the tolerance,
    /// not bit for bit. Off by default; for comparisons.
    pub fn set_part_by_part(&mut self, on: bool) {
        self.part_by_part = on;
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

    /// Grain `i`'s place in the order every sweep visits grains in (model.md, PMDM): by
    /// centre height, lowest first, ties by id. Keys compare as `(y.total_cmp, id)`.
    #[inline]
    pub fn visit_key(&self, i: usize) -> (u64, u32) {
        (height_key(self.grains[i].pose().y), i as u32)
    }

    /// Sorts grain ids into the visiting order of [`Bed::visit_key`].
    pub fn sort_by_visit(&self, order: &mut [usize]) {
        // Nearly sorted from one sweep to the next: the adaptive sort is close to linear.
        order.sort_by_key(|&i| self.visit_key(i));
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
        self.set_pose_with(i, pose, true);
    }

    /// [`Bed::set_pose`], marking the cells left and entered with the move's clock reading
    /// (`stamp`) or not (a move that makes or breaks no contact).
    pub(super) fn set_pose_with(&mut self, i: usize, pose: Pose, stamp: bool) {
        let old = self.grains[i].pose();
        self.grains[i].set_pose(pose);
        self.moved(i);
        let clock = (stamp && self.cache.stamping).then_some(self.clock);
        self.grid
            .relocate(i, (old.x, old.y), (pose.x, pose.y), clock);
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

    /// Turns the cells' marks on or off ([`Bed::moved_near_cell_since`]; off by default): on,
    /// every move but the unmarked falls of [`Bed::fall_by`] marks the cells it leaves and
    /// enters with its clock reading. Only a caller that asks [`Bed::moved_near_cell_since`]
    /// needs them (the plain PMDM sweep, for the moves it makes while on); each cell marked
    /// costs a move nine writes (the newest mark around each of the nine cells near it).
    pub fn set_stamping(&mut self, on: bool) {
        self.cache.stamping = on;
    }

    /// Runs `f` with the cells' marks off: for a debug check that makes a move and undoes
    /// it, which should leave no mark.
    pub fn unstamped<R>(&mut self, f: impl FnOnce(&mut Self) -> R) -> R {
        let was = std::mem::replace(&mut self.cache.stamping, false);
        let r = f(self);
        self.cache.stamping = was;
        r
    }

    /// The cell of grain `i`'s centre, as [`Bed::moved_near_cell_since`] takes it: for a
    /// caller that asks about a grain that stays put many times.
    pub fn cell_of(&self, i: usize) -> Option<usize> {
        let p = self.grains[i].pose();
        self.grid.cell_index(p.x, p.y)
    }

    /// True when some grain moved near a grain whose centre lies in cell `cell`
    /// ([`Bed::cell_of`]; within the cells its contacts come from) after the clock read
    /// `since`, by a move that can make or break a contact (every move but the falls of
    /// [`Bed::fall_by`] with `mark` off), made while the marks were on ([`Bed::set_stamping`]).
    /// Without a cell (an empty grid) the answer is yes: the grain must be looked at.
    #[inline]
    pub fn moved_near_cell_since(&self, cell: Option<usize>, since: u64) -> bool {
        cell.is_none_or(|k| self.grid.newest_stamp_at(k) > since)
    }

    /// Ids of the grains whose centres lie in cells meeting the rectangle.
    /// In the grid's canonical order (cells row by row, ids ascending within a cell), so that
    /// results never depend on history (a bed restored from a snapshot behaves the same).
    pub(super) fn near(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, skip: usize) -> Vec<usize> {
        let mut out = std::mem::take(&mut self.cache.near_buf);
        out.clear();
        self.grid.for_each_in(x0, y0, x1, y1, |j| {
            if j != skip {
                out.push(j)
            }
        });
        out
    }

    /// The contacts the last [`Bed::step`] found (before its move).
    pub fn last_step_contacts(&self) -> &[(Owner, Contact)] {
        &self.cache.contacts_buf
    }

    /// The grains among the contacts the last [`Bed::step`] found; with
    /// `supporting`, only those whose contacts give support points ([`crate::support::gives_support`]).
    pub fn last_contact_grains(&self, supporting: bool) -> impl Iterator<Item = u32> + '_ {
        self.cache
            .contacts_buf
            .iter()
            .filter_map(move |(o, ct)| match o {
                Owner::Grain(j) if !supporting || crate::support::gives_support(ct) => {
                    Some(*j as u32)
                }
                _ => None,
            })
    }

    /// True when grain `j` takes no part in a fall of grain `i` by `limit`: [`Bed::step`]'s
    /// own tests for the pair find no contact that constrains grain `i` and no impact.
    pub fn fall_clear(&self, i: usize, j: usize, limit: f64) -> bool {
        let (g, o) = (&self.grains[i], &self.grains[j]);
        if let (Some(mut c), _) = g.contact_bounded(o, self.tol) {
            self.apply_rule(g, o, &mut c);
            if c.constrains() {
                return false;
            }
        }
        super::rule::cast(self.rule, g, o, v2(0.0, -1.0), limit, self.tol).is_none()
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

    /// The floor and the two walls.
    pub(super) fn boundaries(&self) -> [Boundary; 3] {
        [
            Boundary::Floor,
            Boundary::LeftWall,
            Boundary::RightWall(self.width),
        ]
    }

    /// Smallest gap between grain `i` and anything (negative: overlap depth).
    pub fn min_gap(&self, i: usize) -> f64 {
        let g = &self.grains[i];
        let mut m = f64::INFINITY;
        self.for_each_neighbour(i, |j| m = m.min(g.gap(&self.grains[j])));
        for b in self.boundaries() {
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

    /// True when grain `i` overlaps another grain or a boundary by more than the tolerance:
    /// [`Bed::min_gap`] below `-tol`, decided without the exact gap of the pairs whose
    /// bounds keep them from overlapping that much ([`Grain::gap_below`]).
    pub fn overlaps_anything(&self, i: usize) -> bool {
        let g = &self.grains[i];
        let boundary = self
            .boundaries()
            .into_iter()
            .any(|b| -g.boundary_overlap(b) < -self.tol);
        let (p, h) = (g.pose(), self.grid.cell());
        boundary
            || !self.grid.all_in(p.x - h, p.y - h, p.x + h, p.y + h, |j| {
                j == i || g.gap_below(&self.grains[j], -self.tol).is_none()
            })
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
