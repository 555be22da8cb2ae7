//! Neighbour search: a cell list builds a Verlet list with a skin, rebuilt when some particle has
//! moved more than half the skin since the last build (then no pair within range can have been
//! missed).
//!
//! The list is stored twice over the same pairs:
//! - a *half* list (each pair once, in the row of its lower index: `half_index[half_start[i]..]`
//!   holds the j > i), which the force loops walk to evaluate each pair once (Newton's third law).
//!   The build finds each pair once too, from whichever particle comes first in cell order,
//!   searching only the forward half of the cells around it;
//! - a *full* list (each pair in both rows, [`FullRows`]), whose row i holds first the partners
//!   j < i in ascending order, then i's own half row in its order: for passes that need each
//!   particle's whole neighbourhood without scattering (the observables, at output rows only, so
//!   it is made from the half list when asked for, not at every build). The threaded pair passes
//!   keep the serial pass's order by blocks of rows instead (`row_blocks.rs`).
//!
//! Hand-written rather than taken from a crate: the list must be the CSR layout the force loops
//! and the implicit solver read directly, and its range must follow the effects that are on.

use crate::sim::team;
use nalgebra::Vector3;

/// A Verlet list in compressed rows (see the module comment for the two layouts).
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    /// Half rows: the partners j > i of i are `half_index[half_start[i]..half_start[i + 1]]`.
    pub half_start: Vec<u32>,
    /// Half-row partner indices; entry k is pair k.
    pub half_index: Vec<u32>,
    /// Surface gap (m) within which pairs interact; the list holds gaps below range + skin.
    pub range_m: f64,
    /// The skin (m).
    pub skin_m: f64,
    /// Positions at the last build.
    reference_m: Vec<Vector3<f64>>,
    /// Number of builds so far.
    pub builds: u64,
    /// The cell grid of the last build, kept for its memory.
    grid: Grid,
    /// Whether builds and checks may run in parallel on the calling thread's team (`team.rs`;
    /// the simulator sets it per step; off by default).
    pub parallel: bool,
}

/// Particles of a row processed per parallel task (below this the overhead dominates).
const ROWS_PER_TASK: usize = 256;

impl NeighbourList {
    /// An empty list for pairs whose surface gap is below `range_m` (plus `skin_m`).
    pub fn new(range_m: f64, skin_m: f64) -> Self {
        NeighbourList { range_m, skin_m, ..Default::default() }
    }

    /// The partners j > i of particle i (half row; entry `half_start[i] + m` is pair number
    /// `half_start[i] + m`).
    #[inline]
    pub fn half_row(&self, i: usize) -> &[u32] {
        &self.half_index[self.half_start[i] as usize..self.half_start[i + 1] as usize]
    }

    /// Number of pairs.
    pub fn pairs(&self) -> usize {
        self.half_index.len()
    }

    /// Whether some particle moved more than skin/2 since the last build (or it was never built).
    pub fn needs_rebuild(&self, position_m: &[Vector3<f64>]) -> bool {
        if self.reference_m.len() != position_m.len() {
            return true;
        }
        let limit2 = 0.25 * self.skin_m * self.skin_m;
        // Whether any particle of a chunk moved too far, without a branch per particle (the
        // answer is almost always no, so stopping at the first one saved little).
        let moved = |(xs, x0s): (&[Vector3<f64>], &[Vector3<f64>])| {
            xs.iter().zip(x0s).fold(false, |far, (x, x0)| far | ((x - x0).norm_squared() > limit2))
        };
        const CHUNK: usize = 256;
        if self.parallel && position_m.len() >= 8192 {
            let n = position_m.len();
            let part = |c: usize| c * CHUNK..((c + 1) * CHUNK).min(n);
            let chunk = |c: usize| moved((&position_m[part(c)], &self.reference_m[part(c)]));
            team::map(n.div_ceil(CHUNK), chunk).into_iter().any(|m| m)
        } else {
            position_m.chunks(CHUNK).zip(self.reference_m.chunks(CHUNK)).any(moved)
        }
    }

    /// Rebuild from the positions and radii.
    pub fn build(&mut self, position_m: &[Vector3<f64>], radius_m: &[f64], two_d: bool) {
        let n = position_m.len();
        self.builds += 1;
        self.reference_m.clear();
        self.reference_m.extend_from_slice(position_m);
        self.half_start.clear();
        self.half_index.clear();
        if n == 0 {
            self.half_start.push(0);
            return;
        }
        let r_max = radius_m.iter().cloned().fold(0.0, f64::max);
        let reach = self.range_m + self.skin_m;
        let mut grid = std::mem::take(&mut self.grid);
        grid.rebuild(position_m, 2.0 * r_max + reach, two_d);
        // The candidates' centres and radii in cell order, so that the distance checks read
        // memory in sequence (the grid's runs index this copy directly).
        let packed: Vec<[f64; 4]> = grid
            .sorted_index
            .iter()
            .map(|&j| {
                let (x, r) = (position_m[j as usize], radius_m[j as usize]);
                [x.x, x.y, x.z, r]
            })
            .collect();
        // Each pair once, from whichever of the two comes first in cell order (the forward half
        // of its stencil: visiting all 27 cells and keeping j > i checked every pair twice), as
        // (lower index, higher index) in the order found. Branch-free: every candidate is
        // written at the end, which advances only when it is near (in no pattern a predictor
        // can learn).
        // `found[..*len]` holds the pairs so far; the slots beyond are scratch, grown only
        // (resizing to each run's end and truncating wrote every candidate's slot twice).
        let forward_pairs = |s: usize, found: &mut Vec<[u32; 2]>, len: &mut usize| {
            let i = grid.sorted_index[s];
            let [xi, yi, zi, ri] = packed[s];
            let xi = Vector3::new(xi, yi, zi);
            grid.for_each_forward_run(s, xi, |run| {
                if found.len() < *len + run.len() {
                    found.resize((2 * found.len()).max(*len + run.len()), [0, 0]);
                }
                for (&j, &[px, py, pz, rj]) in grid.sorted_index[run.clone()].iter().zip(&packed[run]) {
                    let lim = ri + rj + reach;
                    let near = (xi - Vector3::new(px, py, pz)).norm_squared() < lim * lim;
                    found[*len] = [i.min(j), i.max(j)];
                    *len += near as usize;
                }
            });
        };
        let rows_found = |rows: std::ops::Range<usize>| {
            let (mut found, mut len) = (vec![[0, 0]; 8 * rows.len()], 0);
            for s in rows {
                forward_pairs(s, &mut found, &mut len);
            }
            found.truncate(len);
            found
        };
        let found: Vec<[u32; 2]> = if self.parallel && n >= 2 * ROWS_PER_TASK {
            let parts: Vec<Vec<[u32; 2]>> = team::map(n.div_ceil(ROWS_PER_TASK), |c| {
                rows_found(c * ROWS_PER_TASK..((c + 1) * ROWS_PER_TASK).min(n))
            });
            parts.concat()
        } else {
            rows_found(0..n)
        };
        // Half rows: each pair in the row of its lower index, in the order found.
        self.half_start.resize(n + 1, 0);
        for &[lo, _] in &found {
            self.half_start[lo as usize + 1] += 1;
        }
        for i in 0..n {
            self.half_start[i + 1] += self.half_start[i];
        }
        self.half_index.resize(found.len(), 0);
        let mut fill: Vec<u32> = self.half_start[..n].to_vec();
        for &[lo, hi] in &found {
            let f = &mut fill[lo as usize];
            self.half_index[*f as usize] = hi;
            *f += 1;
        }
        self.grid = grid;
    }

    /// The full rows of the last build (each pair in both rows), made from the half list.
    pub fn full_rows(&self) -> FullRows {
        let n = self.half_start.len().saturating_sub(1);
        // How many partners below each particle has (its full row's first part).
        let mut below = vec![0u32; n];
        for &j in &self.half_index {
            below[j as usize] += 1;
        }
        // Partners below (filled in ascending order of the partner), then the half row.
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        let mut total = 0u32;
        for (i, &b) in below.iter().enumerate() {
            total += b + self.half_start[i + 1] - self.half_start[i];
            start.push(total);
        }
        let mut index = vec![0; 2 * self.pairs()];
        let mut fill: Vec<u32> = start[..n].to_vec();
        for (i, &b) in below.iter().enumerate() {
            let own = (start[i] + b) as usize;
            for (m, &j) in self.half_row(i).iter().enumerate() {
                let f = &mut fill[j as usize];
                index[*f as usize] = i as u32;
                *f += 1;
                index[own + m] = j;
            }
        }
        FullRows { start, index }
    }
}

/// Each pair of a [`NeighbourList`] in both its rows ([`NeighbourList::full_rows`]).
#[derive(Debug, Clone, Default)]
pub struct FullRows {
    /// The neighbours of i are `index[start[i]..start[i + 1]]`; length n + 1.
    start: Vec<u32>,
    /// Partners j < i ascending, then the half row of i.
    index: Vec<u32>,
}

impl FullRows {
    /// The neighbours of particle i.
    #[inline]
    pub fn row(&self, i: usize) -> &[u32] {
        &self.index[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Number of entries (twice the number of pairs).
    pub fn entries(&self) -> usize {
        self.index.len()
    }
}

/// The cell table's largest size, in entries per particle: a drop that has splashed spans many
/// empty cells, and up to this the table (4 bytes a cell) is cheaper than the binary searches
/// that replace it (at 8 per particle the splashed `dry-3d` drop went over, and its list builds
/// took 2.6 times as long; at 64, 0.1 ms a build for the table against 1 ms saved).
const TABLE_CELLS_PER_PARTICLE: u64 = 64;

/// A uniform grid of cells at least `cell_m` wide, stored as the particles sorted by cell key,
/// with a table of where each cell starts while there are at most `TABLE_CELLS_PER_PARTICLE`
/// cells a particle (beyond, as when a drop has fragmented far apart, binary searches in the
/// sorted keys find the cells and empty cells cost nothing).
#[derive(Debug, Clone, Default)]
pub struct Grid {
    origin: Vector3<f64>,
    cell_m: f64,
    dims: [u64; 3],
    /// The particles sorted by cell key, then by index.
    sorted_index: Vec<u32>,
    /// The cell key of each entry of `sorted_index` (kept only when `cell_start` is empty).
    sorted_key: Vec<u64>,
    /// Each particle's cell key, by index (scratch, kept for its memory).
    keys: Vec<u64>,
    /// Where each cell's run starts in `sorted_index` (length cells + 1) when the grid has few
    /// enough cells to hold one entry per cell; empty otherwise (then runs are found by binary
    /// search in `sorted_key`).
    cell_start: Vec<u32>,
}

impl Grid {
    /// Sort the particles into cells.
    pub fn new(position_m: &[Vector3<f64>], cell_m: f64, two_d: bool) -> Self {
        Grid::with_table(position_m, cell_m, two_d, true)
    }

    /// [`Grid::new`], with the table of cell starts only if `table` (tests check both ways).
    fn with_table(position_m: &[Vector3<f64>], cell_m: f64, two_d: bool, table: bool) -> Self {
        let mut grid = Grid::default();
        grid.sort(position_m, cell_m, two_d, table);
        grid
    }

    /// Sort the particles into cells again, reusing this grid's memory (a list build every
    /// few steps allocated, faulted in and freed a table of up to `TABLE_CELLS_PER_PARTICLE` n
    /// entries each time).
    pub fn rebuild(&mut self, position_m: &[Vector3<f64>], cell_m: f64, two_d: bool) {
        self.sort(position_m, cell_m, two_d, true);
    }

    fn sort(&mut self, position_m: &[Vector3<f64>], cell_m: f64, two_d: bool, table: bool) {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for x in position_m {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        if position_m.is_empty() {
            lo = Vector3::zeros();
            hi = Vector3::zeros();
        }
        let cell = cell_m.max(1e-300);
        // At most 2^21 cells a side, so that a key fits in 63 bits; beyond that cells widen.
        let extent = (hi - lo).max();
        let cell = cell.max(extent / 2_000_000.0);
        let d = |k: usize| ((hi[k] - lo[k]) / cell).floor() as u64 + 1;
        self.origin = lo;
        self.cell_m = cell;
        self.dims = [d(0), if two_d { 1 } else { d(1) }, d(2)];
        let mut keys = std::mem::take(&mut self.keys);
        keys.clear();
        keys.extend(position_m.iter().map(|x| self.key(self.cell_of(x))));
        self.sorted_key.clear();
        let n = position_m.len();
        self.sorted_index.clear();
        self.sorted_index.resize(n, 0);
        let cells = self.dims.iter().try_fold(1u64, |a, &d| a.checked_mul(d));
        let limit = TABLE_CELLS_PER_PARTICLE * n as u64 + 4096;
        if let Some(cells) = cells.filter(|&c| table && c <= limit) {
            // A counting sort in one table t of cells + 2 entries: the counts go to t[k + 2],
            // the running sum makes t[k + 1] the start of cell k, and scattering advances
            // t[k + 1] to the start of cell k + 1, which leaves t[..=cells] the cell starts.
            // Scattering in index order keeps each cell's run ascending, the order a sort by
            // (key, index) gives.
            let cells = cells as usize;
            let t = &mut self.cell_start;
            t.clear();
            t.resize(cells + 2, 0);
            for &k in &keys {
                t[k as usize + 2] += 1;
            }
            // The running sum in a register: `t[c] += t[c - 1]` waited on each store.
            let mut sum = 0;
            for count in &mut t[2..] {
                sum += *count;
                *count = sum;
            }
            for (i, &k) in keys.iter().enumerate() {
                let f = &mut t[k as usize + 1];
                self.sorted_index[*f as usize] = i as u32;
                *f += 1;
            }
            t.truncate(cells + 1);
        } else {
            self.cell_start.clear();
            let mut sorted: Vec<(u64, u32)> = keys.iter().enumerate().map(|(i, &k)| (k, i as u32)).collect();
            sorted.sort_unstable();
            self.sorted_key.extend(sorted.iter().map(|e| e.0));
            self.sorted_index.clear();
            self.sorted_index.extend(sorted.iter().map(|e| e.1));
        }
        self.keys = keys;
    }

    #[inline]
    fn key(&self, c: [u64; 3]) -> u64 {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// The cell of a position (clamped into the grid).
    #[inline]
    pub fn cell_of(&self, x: &Vector3<f64>) -> [u64; 3] {
        let c = |k: usize| ((((x[k] - self.origin[k]) / self.cell_m).max(0.0)) as u64).min(self.dims[k] - 1);
        [c(0), c(1), c(2)]
    }

    /// Call `f(range)` for the runs of the cells around x (the cell of x and its neighbours), each
    /// a range of positions in the cell-sorted order (`sorted_index`).
    #[inline]
    fn for_each_run(&self, x: Vector3<f64>, mut f: impl FnMut(std::ops::Range<usize>)) {
        let c = self.cell_of(&x);
        let range = |k: usize| c[k].saturating_sub(1)..=(c[k] + 1).min(self.dims[k] - 1);
        let (x0, x1) = (c[0].saturating_sub(1), (c[0] + 1).min(self.dims[0] - 1));
        for cz in range(2) {
            for cy in range(1) {
                // The three cells of a row are contiguous in key order.
                f(self.row_run(x0, x1, cy, cz));
            }
        }
    }

    /// The run of the cells `x0..=x1` of row (cy, cz) in the cell-sorted order.
    #[inline]
    fn row_run(&self, x0: u64, x1: u64, cy: u64, cz: u64) -> std::ops::Range<usize> {
        let first = self.key([x0, cy, cz]);
        let last = self.key([x1, cy, cz]);
        if !self.cell_start.is_empty() {
            self.cell_start[first as usize] as usize..self.cell_start[last as usize + 1] as usize
        } else {
            let a = self.sorted_key.partition_point(|&k| k < first);
            let b = a + self.sorted_key[a..].partition_point(|&k| k <= last);
            a..b
        }
    }

    /// Call `f(range)` for the runs that follow sorted position `s` (a particle at x) in key
    /// order among the cells around it: the rest of its own row of three cells, then the four
    /// rows after it (y + 1 in its plane, and the three of the next plane). Over every s, each
    /// two particles in neighbouring cells meet exactly once.
    #[inline]
    fn for_each_forward_run(&self, s: usize, x: Vector3<f64>, mut f: impl FnMut(std::ops::Range<usize>)) {
        let [cx, cy, cz] = self.cell_of(&x);
        let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(self.dims[0] - 1));
        f(s + 1..self.row_run(x0, x1, cy, cz).end);
        if cy + 1 < self.dims[1] {
            f(self.row_run(x0, x1, cy + 1, cz));
        }
        if cz + 1 < self.dims[2] {
            for y in cy.saturating_sub(1)..=(cy + 1).min(self.dims[1] - 1) {
                f(self.row_run(x0, x1, y, cz + 1));
            }
        }
    }

    /// Call `f(i, j)` once for every two particles in the same or neighbouring cells (of the
    /// grid sorted from `position_m`), i before j in cell order: the candidates for every pair
    /// closer than the cell size, each once.
    pub fn for_each_candidate_pair(&self, position_m: &[Vector3<f64>], mut f: impl FnMut(usize, usize)) {
        for (s, &i) in self.sorted_index.iter().enumerate() {
            self.for_each_forward_run(s, position_m[i as usize], |run| {
                for &j in &self.sorted_index[run] {
                    f(i as usize, j as usize);
                }
            });
        }
    }

    /// Call `f(j)` for every particle j in the cells around x (the cell of x and its neighbours).
    #[inline]
    pub fn for_each_near(&self, x: Vector3<f64>, mut f: impl FnMut(usize)) {
        self.for_each_run(x, |run| {
            for &j in &self.sorted_index[run] {
                f(j as usize);
            }
        });
    }

    /// The particle at each position of the cell order (what [`Grid::for_each_near_sorted`]
    /// counts in).
    pub fn sorted_indices(&self) -> &[u32] {
        &self.sorted_index
    }

    /// [`Grid::for_each_near`]'s particles in its order, as positions s in the cell order (the
    /// particle is `sorted_indices()[s]`): callers that copy their data into that order read it
    /// in sequence.
    #[inline]
    pub fn for_each_near_sorted(&self, x: Vector3<f64>, mut f: impl FnMut(usize)) {
        self.for_each_run(x, |run| run.for_each(&mut f));
    }

    /// Particle order by cell (a space-filling order that keeps neighbours close in memory).
    pub fn order(&self) -> Vec<u32> {
        self.sorted_index.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn list_matches_all_pairs_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let n = 400;
        let pos: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * 10.0)
            .collect();
        let rad: Vec<f64> = (0..n).map(|_| 0.3 + 0.2 * rng.random::<f64>()).collect();
        let mut list = NeighbourList::new(0.4, 0.1);
        list.build(&pos, &rad, false);
        let full = list.full_rows();
        for i in 0..n {
            let mut want: Vec<u32> = (0..n)
                .filter(|&j| j != i && (pos[i] - pos[j]).norm() < rad[i] + rad[j] + 0.5)
                .map(|j| j as u32)
                .collect();
            let mut got = full.row(i).to_vec();
            want.sort();
            got.sort();
            assert_eq!(got, want, "row {i}");
        }
        // The half list holds each pair once, in the row of its lower index, and the full rows
        // hold the partners below in ascending order, then the half row.
        assert_eq!(full.entries(), 2 * list.pairs());
        for i in 0..n {
            let row = full.row(i);
            let below: Vec<u32> = row.iter().copied().filter(|&j| (j as usize) < i).collect();
            assert!(below.windows(2).all(|w| w[0] < w[1]), "row {i} not ascending below");
            assert_eq!(&row[below.len()..], list.half_row(i), "row {i}");
            for &j in &below {
                assert!(list.half_row(j as usize).contains(&(i as u32)), "pair ({j}, {i}) not in row {j}");
            }
        }
    }

    /// Over every sorted position, the forward runs meet each two particles of neighbouring cells
    /// exactly once (in 3D and 2D, with and without the table of cell starts).
    #[test]
    fn forward_runs_meet_each_neighbouring_pair_once() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for two_d in [false, true] {
            let pos: Vec<Vector3<f64>> = (0..300)
                .map(|_| {
                    let y = if two_d { 0.0 } else { rng.random::<f64>() };
                    Vector3::new(rng.random::<f64>(), y, rng.random::<f64>()) * 5.0
                })
                .collect();
            for table in [true, false] {
                let grid = Grid::with_table(&pos, 0.6, two_d, table);
                let mut met = std::collections::HashMap::new();
                for s in 0..pos.len() {
                    let i = grid.sorted_index[s] as usize;
                    grid.for_each_forward_run(s, pos[i], |run| {
                        for &j in &grid.sorted_index[run] {
                            *met.entry((i.min(j as usize), i.max(j as usize))).or_insert(0) += 1;
                        }
                    });
                }
                let mut want = 0;
                for (i, x) in pos.iter().enumerate() {
                    grid.for_each_near(*x, |j| {
                        if j > i {
                            want += 1;
                            assert_eq!(met.get(&(i, j)), Some(&1), "pair ({i}, {j}), 2D {two_d}");
                        }
                    });
                }
                assert!(want > 300, "{want}");
                assert_eq!(met.len(), want, "2D {two_d}, table {table}");
            }
        }
    }

    /// The counting sort with its table of cell starts and the key sort with binary search
    /// visit the same particles in the same order.
    #[test]
    fn grid_with_and_without_cell_table_agree() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let pos: Vec<Vector3<f64>> = (0..500)
            .map(|_| Vector3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * 6.0)
            .collect();
        let a = Grid::with_table(&pos, 0.7, false, true);
        let b = Grid::with_table(&pos, 0.7, false, false);
        assert!(!a.cell_start.is_empty() && b.cell_start.is_empty());
        assert_eq!(a.order(), b.order());
        for x in pos.iter().take(100) {
            let (mut va, mut vb) = (Vec::new(), Vec::new());
            a.for_each_near(*x, |j| va.push(j));
            b.for_each_near(*x, |j| vb.push(j));
            assert!(!va.is_empty());
            assert_eq!(va, vb);
        }
    }
}
