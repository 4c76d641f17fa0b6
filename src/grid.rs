//! A uniform neighbour grid over the die, keyed by grain centres.
//!
//! Cells are square with side at least the largest grain diameter plus the contact
//! tolerance, so two touching grains sit in the same or adjacent cells. Rows are added as
//! the bed grows upwards; centres below the floor or outside the walls are clamped into the
//! edge cells.

/// Grain ids binned by the cell of their centre.
///
/// Each row keeps its grains in one array, sorted by column and, within a cell, by id, with
/// the offset of every cell's first grain: a query walks one contiguous run of ids per row
/// (its loop's end is one branch per row, not one per cell, and mispredicted branches were
/// a large part of a tap's time).
#[derive(Clone, Debug)]
pub struct Grid {
    cell: f64,
    cols: usize,
    /// The last column's index, as the cell queries clamp to it.
    last_col: i32,
    /// Per row, its grains' ids in the canonical order (column, then id).
    ids: Vec<Vec<u32>>,
    /// Per row, `cols + 1` offsets into its ids: cell `(r, c)` holds
    /// `ids[r][at[r (cols + 1) + c]..at[r (cols + 1) + c + 1]]`.
    at: Vec<u32>,
    /// Per cell, the move clock of the last move into or out of it.
    stamps: Vec<u64>,
    /// Per cell, the newest stamp of the cells around it and itself (the rows and columns
    /// held), kept as cells are stamped: what [`Grid::newest_stamp_at`] answers.
    near_stamps: Vec<u64>,
}

impl Grid {
    /// An empty grid over a die `width` wide with cells of side `cell` (diameters).
    pub fn new(width: f64, cell: f64) -> Self {
        let cols = ((width / cell).ceil() as usize).max(1);
        Grid {
            cell,
            cols,
            last_col: (cols - 1).min(i32::MAX as usize) as i32,
            ids: Vec::new(),
            at: Vec::new(),
            stamps: Vec::new(),
            near_stamps: Vec::new(),
        }
    }

    /// Cell side (diameters).
    pub fn cell(&self) -> f64 {
        self.cell
    }

    // Casting a float to an integer truncates towards zero and saturates (NaN gives 0):
    // the floor for the non-negative values that matter, without a libm call. Through i32,
    // whose conversion is cheaper than usize's; the clamps give the same
    // cells (negative quotients the first, huge ones the last).
    #[inline]
    fn col(&self, x: f64) -> usize {
        ((x / self.cell) as i32).clamp(0, self.last_col) as usize
    }

    #[inline]
    fn row(&self, y: f64) -> usize {
        let r = y / self.cell;
        if r.is_finite() && r >= 1.0 {
            (r as i32).min(1 << 24) as usize
        } else {
            0
        }
    }

    #[inline]
    fn index(&self, x: f64, y: f64) -> usize {
        self.row(y) * self.cols + self.col(x)
    }

    /// Rows held.
    #[inline]
    fn rows(&self) -> usize {
        self.ids.len()
    }

    /// Where the ids of cells `c0` to `c1` of row `r` (a row held) lie in its array.
    #[inline]
    fn span(&self, r: usize, c0: usize, c1: usize) -> std::ops::Range<usize> {
        let base = r * (self.cols + 1);
        self.at[base + c0] as usize..self.at[base + c1 + 1] as usize
    }

    /// The ids of cells `c0` to `c1` of row `r` (a row held), in the canonical order.
    #[inline]
    fn cells_of(&self, r: usize, c0: usize, c1: usize) -> &[u32] {
        &self.ids[r][self.span(r, c0, c1)]
    }

    /// Shifts the offsets of the cells after `(r, c)` by one grain more or less.
    fn shift_after(&mut self, r: usize, c: usize, more: bool) {
        let base = r * (self.cols + 1);
        for a in &mut self.at[base + c + 1..base + self.cols + 1] {
            if more {
                *a += 1;
            } else {
                *a -= 1;
            }
        }
    }

    /// True when the centres `(x0, y0)` and `(x1, y1)` fall in the same cell.
    pub fn same_cell(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
        self.index(x0, y0) == self.index(x1, y1)
    }

    /// Adds grain `id` with centre `(x, y)`.
    pub fn insert(&mut self, id: usize, x: f64, y: f64) {
        let (r, c) = (self.row(y), self.col(x));
        if r >= self.rows() {
            // Whole rows only. The first new row sees the stamps of the row below it.
            let (top, cols) = (self.rows(), self.cols);
            self.ids.resize_with(r + 1, Vec::new);
            self.at.resize((r + 1) * (cols + 1), 0);
            self.stamps.resize((r + 1) * cols, 0);
            self.near_stamps.resize((r + 1) * cols, 0);
            if top > 0 {
                for c in 0..cols {
                    let below = &self.stamps[(top - 1) * cols..top * cols];
                    let t = below[c.saturating_sub(1)..=(c + 1).min(cols - 1)]
                        .iter()
                        .copied()
                        .max()
                        .unwrap_or(0);
                    self.near_stamps[top * cols + c] = t;
                }
            }
        }
        // Ids stay sorted within a cell: iteration order is canonical, whatever the history.
        let cell = self.span(r, c, c);
        let pos = cell.start + self.ids[r][cell].partition_point(|&j| j < id as u32);
        self.ids[r].insert(pos, id as u32);
        self.shift_after(r, c, true);
    }

    /// Removes grain `id` whose centre was `(x, y)`.
    pub fn remove(&mut self, id: usize, x: f64, y: f64) {
        let (r, c) = (self.row(y), self.col(x));
        if r >= self.rows() {
            return;
        }
        let cell = self.span(r, c, c);
        if let Ok(pos) = self.ids[r][cell.clone()].binary_search(&(id as u32)) {
            self.ids[r].remove(cell.start + pos);
            self.shift_after(r, c, false);
        }
    }

    /// Moves grain `id` from centre `from` to centre `to`, stamping both cells with `clock`
    /// when given.
    pub fn relocate(&mut self, id: usize, from: (f64, f64), to: (f64, f64), clock: Option<u64>) {
        let (a, b) = (self.index(from.0, from.1), self.index(to.0, to.1));
        if a != b {
            self.remove(id, from.0, from.1);
            self.insert(id, to.0, to.1);
        }
        if let Some(clock) = clock {
            self.stamp(a, clock);
            if b != a {
                self.stamp(b, clock);
            }
        }
    }

    /// Stamps cell `k` (if held) with `clock`, the newest reading yet.
    fn stamp(&mut self, k: usize, clock: u64) {
        let Some(s) = self.stamps.get_mut(k) else {
            return;
        };
        *s = clock;
        let (rows, cols) = (self.rows(), self.cols);
        let (r, c) = (k / cols, k % cols);
        for rr in r.saturating_sub(1)..=(r + 1).min(rows - 1) {
            for cc in c.saturating_sub(1)..=(c + 1).min(cols - 1) {
                self.near_stamps[rr * cols + cc] = clock;
            }
        }
    }

    /// The index of the cell held that holds `(x, y)` (points above the top row: the top
    /// row's), if any row is held. Stays the cell's while rows are added.
    pub fn cell_index(&self, x: f64, y: f64) -> Option<usize> {
        let rows = self.rows();
        (rows > 0).then(|| self.row(y).min(rows - 1) * self.cols + self.col(x))
    }

    /// The newest stamp of the cells around (and including) cell `k` ([`Grid::cell_index`]).
    #[inline]
    pub fn newest_stamp_at(&self, k: usize) -> u64 {
        self.near_stamps[k]
    }

    /// Calls `f` with every grain whose centre cell meets the rectangle `[x0, x1] x [y0, y1]`
    /// (rows upwards, then columns, then ids).
    pub fn for_each_in(&self, x0: f64, y0: f64, x1: f64, y1: f64, mut f: impl FnMut(usize)) {
        self.all_in(x0, y0, x1, y1, |j| {
            f(j);
            true
        });
    }

    /// True when `pred` holds for every grain whose centre cell meets the rectangle (the
    /// order of [`Grid::for_each_in`], stopping at the first that fails).
    pub fn all_in(
        &self,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        mut pred: impl FnMut(usize) -> bool,
    ) -> bool {
        let rows_here = self.rows();
        if rows_here == 0 || y1 < 0.0 && y1 < y0 {
            return true;
        }
        let (c0, c1) = (self.col(x0), self.col(x1));
        let r0 = self.row(y0);
        let r1 = self.row(y1).min(rows_here - 1);
        for r in r0..=r1 {
            for &j in self.cells_of(r, c0, c1) {
                if !pred(j as usize) {
                    return false;
                }
            }
        }
        true
    }

    /// The rows held, from the highest down: for each, the height (diameters) below which
    /// the centres binned in it lie (to the rounding of `y / cell`), and their ids.
    pub fn rows_from_top(&self) -> impl Iterator<Item = (f64, &[u32])> {
        self.ids
            .iter()
            .enumerate()
            .rev()
            .map(|(r, ids)| ((r + 1) as f64 * self.cell, ids.as_slice()))
    }

    /// True when grain `id` is binned in the cell of centre `(x, y)` (a consistency check).
    pub fn holds(&self, id: usize, x: f64, y: f64) -> bool {
        let (r, c) = (self.row(y), self.col(x));
        r < self.rows() && self.cells_of(r, c, c).contains(&(id as u32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Every query gives the grains of a naive model (centres binned by quotient, listed by
    /// row, column and id), in that order, through inserts, removals and moves within a
    /// cell, across cells and rows, onto the grid's edges and off its clamped sides.
    #[test]
    fn queries_list_the_cells_grains_in_canonical_order() {
        let mut g = Grid::new(10.0, 1.05);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut at: Vec<Option<(f64, f64)>> = vec![None; 60];
        let cell_of = |g: &Grid, (x, y): (f64, f64)| (g.row(y), g.col(x));
        let mut clock = 0;
        for step in 0..4000 {
            let id = rng.random_range(0..at.len());
            // Mostly small moves (within a cell or to the next), some far, some outside.
            let far = rng.random::<f64>() < 0.2;
            let to = match at[id] {
                Some((x, y)) if !far => (
                    x + rng.random_range(-0.6..0.6),
                    (y + rng.random_range(-0.6..0.6)).max(-0.5),
                ),
                _ => (rng.random_range(-1.0..11.0), rng.random_range(-1.0..12.0)),
            };
            clock += 1;
            match at[id] {
                None => g.insert(id, to.0, to.1),
                Some(from) if rng.random::<f64>() < 0.1 => {
                    g.remove(id, from.0, from.1);
                    at[id] = None;
                    continue;
                }
                // Some moves leave no mark.
                Some(from) => g.relocate(id, from, to, (clock % 3 != 0).then_some(clock)),
            }
            at[id] = Some(to);
            if step % 20 != 0 {
                continue;
            }
            let (x0, y0) = (rng.random_range(-2.0..11.0), rng.random_range(-2.0..12.0));
            let (x1, y1) = (
                x0 + rng.random_range(0.0..4.0),
                y0 + rng.random_range(0.0..4.0),
            );
            let (r0, r1) = (g.row(y0), g.row(y1).min(g.rows().saturating_sub(1)));
            let (c0, c1) = (g.col(x0), g.col(x1));
            let mut want: Vec<(usize, usize, usize)> = at
                .iter()
                .enumerate()
                .filter_map(|(j, p)| {
                    let (r, c) = cell_of(&g, (*p)?);
                    (g.rows() > 0 && (r0..=r1).contains(&r) && (c0..=c1).contains(&c))
                        .then_some((r, c, j))
                })
                .collect();
            want.sort_unstable();
            let want: Vec<usize> = want.into_iter().map(|(_, _, j)| j).collect();
            let mut got = Vec::new();
            g.for_each_in(x0, y0, x1, y1, |j| got.push(j));
            assert_eq!(
                got, want,
                "query [{x0}, {x1}] x [{y0}, {y1}] at step {step}"
            );
            // The same grains stop the early-exit walk, in the same order.
            let mut seen = Vec::new();
            let all = g.all_in(x0, y0, x1, y1, |j| {
                seen.push(j);
                seen.len() < 3
            });
            assert_eq!(all, want.len() < 3);
            assert_eq!(seen, want[..want.len().min(3)]);
            for (j, p) in at.iter().enumerate() {
                if let Some((x, y)) = *p {
                    assert!(g.holds(j, x, y), "grain {j} not in its cell at step {step}");
                }
            }
            // The newest stamp around a point is the newest of the (up to) nine cells'.
            if g.rows() > 0 {
                let (r, c) = (g.row(y0).min(g.rows() - 1), g.col(x0));
                let want = newest_by_scan(&g, r, c);
                assert_eq!(
                    newest_stamp_near(&g, x0, y0),
                    want,
                    "at ({x0}, {y0}), step {step}"
                );
            }
        }
    }

    /// The newest stamp around the cell of `(x, y)`, as the plain sweep asks it.
    fn newest_stamp_near(g: &Grid, x: f64, y: f64) -> u64 {
        g.cell_index(x, y).map_or(0, |k| g.newest_stamp_at(k))
    }

    /// The newest stamp around each cell, brute force: the nine cells' raw stamps.
    fn newest_by_scan(g: &Grid, r: usize, c: usize) -> u64 {
        let mut want = 0;
        for rr in r.saturating_sub(1)..=(r + 1).min(g.rows() - 1) {
            for cc in c.saturating_sub(1)..=(c + 1).min(g.cols - 1) {
                want = want.max(g.stamps[rr * g.cols + cc]);
            }
        }
        want
    }

    /// A bed that grows upwards row by row, its lower rows stamped before the rows above
    /// exist: every cell's newest stamp around it stays the scan's, the new rows' included.
    #[test]
    fn near_stamps_follow_new_rows() {
        let mut g = Grid::new(10.0, 1.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut at: Vec<(f64, f64)> = (0..12)
            .map(|k| (0.4 + 0.8 * k as f64, 0.5 + (k % 2) as f64))
            .collect();
        for (id, p) in at.iter().enumerate() {
            g.insert(id, p.0, p.1);
        }
        for clock in 1..400u64 {
            let id = rng.random_range(0..at.len());
            let from = at[id];
            // Mostly sideways moves low down; every tenth one climbs by most of a cell.
            let to = if clock % 10 == 0 {
                (from.0, from.1 + 0.9)
            } else {
                (
                    (from.0 + rng.random_range(-0.5..0.5)).clamp(0.0, 9.9),
                    from.1,
                )
            };
            g.relocate(id, from, to, (clock % 4 != 0).then_some(clock));
            at[id] = to;
            for r in 0..g.rows() {
                for c in 0..g.cols {
                    let (x, y) = ((c as f64 + 0.5) * g.cell, (r as f64 + 0.5) * g.cell);
                    assert_eq!(
                        newest_stamp_near(&g, x, y),
                        newest_by_scan(&g, r, c),
                        "cell ({r}, {c}) after move {clock}"
                    );
                }
            }
        }
        assert!(g.rows() > 4, "the bed grew by {} rows only", g.rows());
    }

    /// The cell indices are those of the quotient cast to usize (the grid's first
    /// definition), for negative, tiny, integral, huge and non-finite coordinates.
    #[test]
    fn cells_are_the_quotients_floors() {
        let g = Grid::new(40.0, 1.05 + 2e-9);
        let old_col = |x: f64| ((x / g.cell) as usize).min(g.cols - 1);
        let old_row = |y: f64| {
            let r = y / g.cell;
            if r.is_finite() && r >= 1.0 {
                (r as usize).min(1 << 24)
            } else {
                0
            }
        };
        let mut xs = vec![
            0.0,
            -0.0,
            -1e-300,
            -0.5,
            -3e9,
            1e-300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            3e9 * g.cell,
        ];
        for k in 0..60 {
            let at = k as f64 * g.cell;
            xs.extend([at, f64::from_bits(at.to_bits().saturating_sub(1)), at + 0.3]);
        }
        for x in xs {
            assert_eq!(g.col(x), old_col(x), "column of {x}");
            assert_eq!(g.row(x), old_row(x), "row of {x}");
        }
    }
}
