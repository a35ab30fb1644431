//! Banded linear algebra for the outer Newton solve: a reverse Cuthill-McKee (RCM) ordering of
//! the node graph, so that the Jacobian of a chain-like mooring system becomes banded, and a
//! banded LU factorisation with partial pivoting (the algorithm of LAPACK `dgbtf2` / `dgbtrs`)
//! whose cost grows linearly with the number of unknowns for a fixed bandwidth.
//!
//! Typical use: order the nodes with [`reverse_cuthill_mckee`], number the unknowns node by
//! node in that order, measure the pattern with [`bandwidths`], assemble with
//! [`BandedMatrix::add`], [`factor`](BandedMatrix::factor) once and
//! [`solve`](BandedMatrix::solve) / [`solve_transpose`](BandedMatrix::solve_transpose) as many
//! right-hand sides as needed. [`clear`](BandedMatrix::clear) resets the values (not the
//! shape) for the next Newton iteration, so nothing is allocated after [`BandedMatrix::new`].
//!
//! ```
//! use msqs::banded::{bandwidths, reverse_cuthill_mckee, BandedMatrix};
//!
//! // A chain 0 - 2 - 1 - 3 numbered badly; RCM makes it tridiagonal.
//! let adjacency = vec![vec![2], vec![2, 3], vec![0, 1], vec![1]];
//! let order = reverse_cuthill_mckee(&adjacency);
//! let mut position = vec![0; order.len()];
//! for (k, &v) in order.iter().enumerate() {
//!     position[v] = k;
//! }
//! let edges = [(0, 2), (2, 1), (1, 3)];
//! let pattern = edges
//!     .iter()
//!     .flat_map(|&(a, b)| [(position[a], position[b]), (position[b], position[a])]);
//! let (kl, ku) = bandwidths(pattern);
//! assert_eq!((kl, ku), (1, 1));
//!
//! // Solve [[2, 1], [1, 3]] x = [3, 4].
//! let mut a = BandedMatrix::new(2, 1, 1);
//! for (i, j, v) in [(0, 0, 2.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 3.0)] {
//!     a.add(i, j, v).unwrap();
//! }
//! a.factor().unwrap();
//! let mut x = [3.0, 4.0];
//! a.solve(&mut x).unwrap();
//! assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 1.0).abs() < 1e-15);
//! ```

use std::fmt;

/// Reverse Cuthill-McKee ordering of an undirected graph given as adjacency lists.
///
/// `adjacency[v]` lists the neighbours of vertex `v`. The lists should be symmetric; they are
/// symmetrised anyway (an edge listed in either direction counts), and self-loops and
/// duplicate entries are ignored. Returns `order`, a permutation of `0..adjacency.len()` with
/// `order[k]` = the vertex placed `k`-th; numbering the unknowns in this order keeps the
/// pattern of a matrix with this graph close to the diagonal (for a path it is tridiagonal,
/// for a `w`-wide grid the bandwidth is about `w`).
///
/// Algorithm: the graph is copied into compressed sparse rows with sorted, de-duplicated
/// neighbour lists. Components are processed in the order of their smallest vertex. In each
/// component the start vertex is a pseudo-peripheral vertex found by the George-Liu
/// iteration: begin at a vertex of minimum degree, build its breadth-first level structure,
/// move to the minimum-degree vertex of the last level, and repeat while the eccentricity
/// grows. From that start, Cuthill-McKee numbers the vertices breadth-first, appending the
/// not-yet-numbered neighbours of each vertex in order of increasing degree. The concatenated
/// order is finally reversed (which never increases the profile). All ties are broken by the
/// smaller vertex index, so the result is deterministic.
///
/// Complexity: O(E log Δ) to build the graph (E edges, Δ the largest degree) plus
/// O(I·(V + E)) for the searches, where I is the number of George-Liu iterations (a handful
/// in practice, at most the diameter plus two); memory O(V + E).
///
/// # Panics
///
/// If a neighbour index is not below `adjacency.len()`.
pub fn reverse_cuthill_mckee(adjacency: &[Vec<usize>]) -> Vec<usize> {
    let graph = Graph::new(adjacency);
    let n = graph.vertex_count();
    let mut order = Vec::with_capacity(n);
    let mut numbered = vec![false; n];
    let mut level = vec![usize::MAX; n];
    let mut queue = Vec::with_capacity(n);

    for seed in 0..n {
        if numbered[seed] {
            continue;
        }
        let root = graph.pseudo_peripheral(seed, &mut level, &mut queue);

        // Cuthill-McKee: breadth-first from `root`, each vertex's new neighbours by degree.
        let start = order.len();
        order.push(root);
        numbered[root] = true;
        let mut head = start;
        while head < order.len() {
            let v = order[head];
            head += 1;
            let first_new = order.len();
            for &w in graph.neighbours(v) {
                if !numbered[w] {
                    numbered[w] = true;
                    order.push(w);
                }
            }
            order[first_new..].sort_unstable_by_key(|&w| (graph.degree(w), w));
        }
    }
    order.reverse();
    order
}

/// The inverse of a permutation: `position[order[k]] = k`. With `order` from
/// [`reverse_cuthill_mckee`], `position[v]` is the new index of vertex `v`. O(n).
///
/// # Panics
///
/// If `order` holds an index not below `order.len()`.
pub fn inverse_permutation(order: &[usize]) -> Vec<usize> {
    let mut position = vec![usize::MAX; order.len()];
    for (k, &v) in order.iter().enumerate() {
        position[v] = k;
    }
    position
}

/// The half-bandwidths `(lower, upper)` of a matrix pattern given as `(row, col)` pairs:
/// `lower` = max(row − col) over entries below the diagonal, `upper` = max(col − row) over
/// entries above it, 0 if there are none (so an empty or diagonal pattern gives `(0, 0)`).
/// These are the `kl` and `ku` to pass to [`BandedMatrix::new`]. O(number of entries).
pub fn bandwidths(entries: impl IntoIterator<Item = (usize, usize)>) -> (usize, usize) {
    entries
        .into_iter()
        .fold((0, 0), |(lower, upper), (row, col)| {
            if row >= col {
                (lower.max(row - col), upper)
            } else {
                (lower, upper.max(col - row))
            }
        })
}

/// An undirected graph in compressed sparse rows, neighbour lists sorted and de-duplicated.
struct Graph {
    offsets: Vec<usize>,
    targets: Vec<usize>,
}

impl Graph {
    fn new(adjacency: &[Vec<usize>]) -> Self {
        let n = adjacency.len();
        let mut counts = vec![0usize; n + 1];
        for (v, list) in adjacency.iter().enumerate() {
            for &w in list {
                assert!(
                    w < n,
                    "reverse_cuthill_mckee: vertex {v} lists neighbour {w}, but there are only {n} vertices"
                );
                if w != v {
                    counts[v + 1] += 1;
                    counts[w + 1] += 1;
                }
            }
        }
        for v in 0..n {
            counts[v + 1] += counts[v];
        }
        let mut fill = counts.clone();
        let mut raw = vec![0usize; counts[n]];
        for (v, list) in adjacency.iter().enumerate() {
            for &w in list {
                if w != v {
                    raw[fill[v]] = w;
                    fill[v] += 1;
                    raw[fill[w]] = v;
                    fill[w] += 1;
                }
            }
        }
        // Sort and de-duplicate each row, compacting in place.
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        let mut write = 0;
        for v in 0..n {
            let row = &mut raw[counts[v]..counts[v + 1]];
            row.sort_unstable();
            let mut previous = usize::MAX;
            for k in counts[v]..counts[v + 1] {
                let w = raw[k];
                if w != previous {
                    raw[write] = w;
                    write += 1;
                    previous = w;
                }
            }
            offsets.push(write);
        }
        raw.truncate(write);
        Graph {
            offsets,
            targets: raw,
        }
    }

    fn vertex_count(&self) -> usize {
        self.offsets.len() - 1
    }

    fn neighbours(&self, v: usize) -> &[usize] {
        &self.targets[self.offsets[v]..self.offsets[v + 1]]
    }

    fn degree(&self, v: usize) -> usize {
        self.offsets[v + 1] - self.offsets[v]
    }

    /// Breadth-first level structure from `root` within its component: `queue` receives the
    /// vertices in visiting order, `level[v]` their distance from `root` (all other entries of
    /// `level` must be `usize::MAX` on entry). Returns the eccentricity of `root`.
    fn levels(&self, root: usize, level: &mut [usize], queue: &mut Vec<usize>) -> usize {
        queue.clear();
        queue.push(root);
        level[root] = 0;
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head];
            head += 1;
            for &w in self.neighbours(v) {
                if level[w] == usize::MAX {
                    level[w] = level[v] + 1;
                    queue.push(w);
                }
            }
        }
        level[*queue.last().expect("the root is always visited")]
    }

    /// Undo [`Graph::levels`]: reset `level` of the vertices in `queue` to `usize::MAX`.
    fn reset(level: &mut [usize], queue: &[usize]) {
        for &v in queue {
            level[v] = usize::MAX;
        }
    }

    /// The smallest-degree vertex (ties: smallest index) among `candidates`.
    fn min_degree(&self, candidates: &[usize]) -> usize {
        *candidates
            .iter()
            .min_by_key(|&&v| (self.degree(v), v))
            .expect("at least one candidate")
    }

    /// A pseudo-peripheral vertex of the component containing `seed` (George-Liu).
    fn pseudo_peripheral(&self, seed: usize, level: &mut [usize], queue: &mut Vec<usize>) -> usize {
        self.levels(seed, level, queue);
        let mut root = self.min_degree(queue);
        Self::reset(level, queue);
        let mut height = self.levels(root, level, queue);
        loop {
            // The last level sits at the end of the visiting order.
            let last_start = queue.partition_point(|&v| level[v] < height);
            let candidate = self.min_degree(&queue[last_start..]);
            Self::reset(level, queue);
            let candidate_height = self.levels(candidate, level, queue);
            if candidate_height > height {
                root = candidate;
                height = candidate_height;
            } else {
                Self::reset(level, queue);
                return root;
            }
        }
    }
}

/// A pivot below this fraction of the largest magnitude in its column of A (before
/// elimination) is treated as zero by [`BandedMatrix::factor`].
pub const RELATIVE_PIVOT_TOLERANCE: f64 = 1e-14;

/// Errors of [`BandedMatrix`].
#[derive(Debug, Clone, PartialEq)]
pub enum BandedError {
    /// Elimination step `column` found no acceptable pivot: `pivot` is the largest-magnitude
    /// candidate (0, tiny, or non-finite); or column `column` of A holds the non-finite
    /// entry `pivot`. See [`BandedMatrix::factor`].
    Singular { column: usize, pivot: f64 },
    /// `add` at an entry outside the band (or outside the matrix).
    OutsideBand { row: usize, col: usize },
    /// `solve` or `solve_transpose` before a successful `factor`.
    NotFactored,
    /// A right-hand side of length `got` for a matrix of order `expected`.
    DimensionMismatch { expected: usize, got: usize },
    /// `solve_window` on a window `lo..hi` that is not a union of diagonal blocks of A (a row
    /// interchange of the factorisation crosses its edge).
    NotABlock { lo: usize, hi: usize },
}

impl fmt::Display for BandedError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BandedError::Singular { column, pivot } => {
                write!(
                    f,
                    "banded matrix is singular at column {column} (pivot {pivot:e})"
                )
            }
            BandedError::OutsideBand { row, col } => {
                write!(f, "entry ({row}, {col}) is outside the band of the matrix")
            }
            BandedError::NotFactored => write!(f, "banded matrix is not factored"),
            BandedError::DimensionMismatch { expected, got } => {
                write!(f, "right-hand side has length {got}, expected {expected}")
            }
            BandedError::NotABlock { lo, hi } => {
                write!(f, "rows {lo}..{hi} are not a diagonal block of the matrix")
            }
        }
    }
}

impl std::error::Error for BandedError {}

#[cold]
#[inline(never)]
fn added_to_factored() -> ! {
    panic!("BandedMatrix::add on a factored matrix; call clear() before assembling again")
}

/// A square `n`×`n` matrix with `kl` sub-diagonals and `ku` super-diagonals, stored like
/// LAPACK `dgbtrf` expects: column-major, `ldab = 2·kl + ku + 1` values per column, entry
/// (i, j) at `data[j·ldab + kl + ku + i − j]`. The first `kl` values of each column are room
/// for the fill-in that row interchanges create in U (whose upper bandwidth grows to
/// `kl + ku`). Memory: `n·(2·kl + ku + 1)` values plus `n` pivot indices, `n` column
/// scales and `n` reciprocal pivots, all allocated in [`BandedMatrix::new`].
///
/// Lifecycle: assemble with [`add`](Self::add), [`factor`](Self::factor) in place, then
/// [`solve`](Self::solve) / [`solve_transpose`](Self::solve_transpose) any number of
/// right-hand sides; [`clear`](Self::clear) before assembling the next matrix.
#[derive(Debug, Clone)]
pub struct BandedMatrix {
    n: usize,
    kl: usize,
    ku: usize,
    /// Values per stored column: 2·kl + ku + 1.
    ldab: usize,
    data: Vec<f64>,
    /// Row interchanged with row j at elimination step j.
    pivots: Vec<usize>,
    /// Largest magnitude of each column of A, for the relative pivot test.
    column_scale: Vec<f64>,
    /// 1 / U(j, j), for the back substitution of [`solve`](Self::solve).
    inverse_diagonal: Vec<f64>,
    /// Whether every 1 / U(j, j) is a normal number, so that multiplying by it is dividing by
    /// U(j, j) to rounding (not so for pivots beyond 2^1022 or below 2^-1024 in magnitude).
    reciprocals_normal: bool,
    factored: bool,
}

impl BandedMatrix {
    /// An all-zero `n`×`n` matrix with `kl` sub- and `ku` super-diagonals (each clamped to
    /// `n − 1`, so `new(n, n - 1, n - 1)` is a dense matrix). O(n·(2·kl + ku + 1)).
    #[inline]
    pub fn new(n: usize, kl: usize, ku: usize) -> Self {
        if n == 0 {
            // The empty matrix (a placeholder while a matrix is moved out): nothing to allocate.
            return BandedMatrix {
                n: 0,
                kl: 0,
                ku: 0,
                ldab: 1,
                data: Vec::new(),
                pivots: Vec::new(),
                column_scale: Vec::new(),
                inverse_diagonal: Vec::new(),
                reciprocals_normal: true,
                factored: false,
            };
        }
        Self::allocate(n, kl, ku)
    }

    fn allocate(n: usize, kl: usize, ku: usize) -> Self {
        let kl = kl.min(n.saturating_sub(1));
        let ku = ku.min(n.saturating_sub(1));
        let ldab = 2 * kl + ku + 1;
        let size = n
            .checked_mul(ldab)
            .expect("BandedMatrix::new: storage size overflows usize");
        BandedMatrix {
            n,
            kl,
            ku,
            ldab,
            data: vec![0.0; size],
            pivots: (0..n).collect(),
            column_scale: vec![0.0; n],
            inverse_diagonal: vec![0.0; n],
            reciprocals_normal: true,
            factored: false,
        }
    }

    /// The order of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The number of sub-diagonals (after clamping to n − 1).
    pub fn kl(&self) -> usize {
        self.kl
    }

    /// The number of super-diagonals (after clamping to n − 1).
    pub fn ku(&self) -> usize {
        self.ku
    }

    /// Whether the matrix holds its LU factors (after a successful [`factor`](Self::factor)).
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Zero all entries, keep the shape, and mark the matrix unfactored. O(n·(2·kl + ku + 1)),
    /// no allocation.
    pub fn clear(&mut self) {
        self.data.fill(0.0);
        self.factored = false;
    }

    /// Storage index of (row, col); requires `col <= row + kl + ku` and `row <= col + kl`.
    #[inline]
    fn index(&self, row: usize, col: usize) -> usize {
        col * self.ldab + (self.kl + self.ku + row - col)
    }

    /// Accumulate `value` into entry (row, col): `A[row][col] += value`. O(1).
    ///
    /// Errors with [`BandedError::OutsideBand`] if `col > row + ku`, `row > col + kl`, or an
    /// index is not below `n`; nothing is changed then. Non-finite values are accepted here
    /// and reported by [`factor`](Self::factor).
    ///
    /// # Panics
    ///
    /// If the matrix is factored (its storage holds the LU factors): call
    /// [`clear`](Self::clear) first.
    #[inline]
    pub fn add(&mut self, row: usize, col: usize, value: f64) -> Result<(), BandedError> {
        if self.factored {
            added_to_factored();
        }
        // In the band: row <= col + kl and col <= row + ku, i.e. the offset from the top
        // super-diagonal, row + ku - col, lies in 0..=kl + ku (and wraps around otherwise).
        if row < self.n && col < self.n {
            let offset = (row + self.ku).wrapping_sub(col);
            if offset <= self.kl + self.ku {
                self.data[col * self.ldab + self.kl + offset] += value;
                return Ok(());
            }
        }
        Err(BandedError::OutsideBand { row, col })
    }

    /// Entry (row, col) of A, 0 outside the band. O(1).
    ///
    /// After [`factor`](Self::factor) this is a diagnostic view of the factor storage
    /// instead: U(row, col) for `row <= col <= row + kl + ku`, the multiplier of elimination
    /// step `col` stored in row `row` for `col < row <= col + kl` (LAPACK layout, before the
    /// later row interchanges), 0 elsewhere.
    ///
    /// # Panics
    ///
    /// If `row` or `col` is not below `n`.
    pub fn get(&self, row: usize, col: usize) -> f64 {
        assert!(
            row < self.n && col < self.n,
            "BandedMatrix::get({row}, {col}) on a {n}x{n} matrix",
            n = self.n
        );
        let upper = if self.factored {
            self.kl + self.ku
        } else {
            self.ku
        };
        if row <= col + self.kl && col <= row + upper {
            self.data[self.index(row, col)]
        } else {
            0.0
        }
    }

    /// LU factorisation with partial pivoting, in place: P·A = L·U with L unit lower
    /// triangular with at most `kl` sub-diagonals and U upper triangular with at most
    /// `kl + ku` super-diagonals (LAPACK `dgbtf2`, right-looking, unblocked). At step j the
    /// pivot is the largest-magnitude entry among rows j..=j+kl of the updated column j; its
    /// row is swapped with row j over columns j..=ju (ju = the last column U can reach so
    /// far), the multipliers are divided by the pivot, and the rank-1 update is applied to
    /// the (kl)×(ju − j) trailing block. Calling `factor` again on a factored matrix does
    /// nothing.
    ///
    /// Singularity test: step j fails with [`BandedError::Singular`]` { column: j, pivot }` if
    /// the chosen pivot is 0, non-finite, or smaller in magnitude than
    /// [`RELATIVE_PIVOT_TOLERANCE`] (1e-14) times the largest magnitude in column j of the
    /// original A. Every candidate in the updated column j is a combination of original column
    /// j entries, so a pivot that small means column j is, to within that relative distance,
    /// a combination of the earlier columns. The test is invariant to scaling the matrix or
    /// any column (changing the unit of an unknown), not to scaling rows. Before eliminating,
    /// a non-finite entry of A is reported as `Singular { column, pivot: the entry }` for the
    /// first column holding one.
    ///
    /// On any error the matrix is left cleared (all zero, unfactored), since elimination has
    /// overwritten it; reassemble before factoring again.
    ///
    /// Complexity: O(n·kl·(kl + ku)) operations, no allocation.
    pub fn factor(&mut self) -> Result<(), BandedError> {
        if self.factored {
            return Ok(());
        }
        let result = self.factor_in_place();
        match result {
            Ok(()) => self.factored = true,
            Err(_) => self.clear(),
        }
        result
    }

    fn factor_in_place(&mut self) -> Result<(), BandedError> {
        self.scan_columns()?;
        self.reciprocals_normal = true;
        // Elimination, with the common small lower bandwidths compiled for their fixed size
        // (the multipliers and each column's update then live in registers, unrolled).
        match self.kl {
            0 => self.eliminate::<0>(),
            1 => self.eliminate::<1>(),
            2 => self.eliminate::<2>(),
            3 => self.eliminate::<3>(),
            4 => self.eliminate::<4>(),
            5 => self.eliminate::<5>(),
            6 => self.eliminate::<6>(),
            7 => self.eliminate::<7>(),
            8 => self.eliminate::<8>(),
            _ => {
                let mut ju = 0;
                (0..self.n).try_for_each(|j| self.step(j, &mut ju))
            }
        }
    }

    /// The column scales of A (the fill-in rows 0..kl are still zero), and the first
    /// non-finite entry, column by column.
    fn scan_columns(&mut self) -> Result<(), BandedError> {
        let kl = self.kl;
        for (j, (column, scale)) in self
            .data
            .chunks_exact(self.ldab)
            .zip(self.column_scale.iter_mut())
            .enumerate()
        {
            let column = &column[kl..];
            // Branch-free over the column, four lanes so that it vectorises (a NaN magnitude
            // never compares greater; `finite` catches it and the infinities).
            let mut lanes = [0.0f64; 4];
            let mut finite = [true; 4];
            let chunks = column.chunks_exact(4);
            let rest = chunks.remainder();
            for chunk in chunks {
                for k in 0..4 {
                    let magnitude = chunk[k].abs();
                    lanes[k] = if magnitude > lanes[k] {
                        magnitude
                    } else {
                        lanes[k]
                    };
                    finite[k] &= magnitude <= f64::MAX;
                }
            }
            for (k, v) in rest.iter().enumerate() {
                let magnitude = v.abs();
                lanes[k] = if magnitude > lanes[k] {
                    magnitude
                } else {
                    lanes[k]
                };
                finite[k] &= magnitude <= f64::MAX;
            }
            let largest = lanes.iter().fold(0.0f64, |m, &x| if x > m { x } else { m });
            let finite = finite.iter().all(|&f| f);
            if !finite {
                let value = *column
                    .iter()
                    .find(|v| !v.is_finite())
                    .expect("a non-finite entry");
                return Err(BandedError::Singular {
                    column: j,
                    pivot: value,
                });
            }
            *scale = largest;
        }
        Ok(())
    }

    /// All elimination steps for `kl == KL`: the fixed-size step wherever a full set of KL
    /// multipliers exists, the general one for the last KL columns.
    fn eliminate<const KL: usize>(&mut self) -> Result<(), BandedError> {
        debug_assert_eq!(self.kl, KL);
        let n = self.n;
        let full = n.saturating_sub(KL);
        let mut ju = 0;
        for j in 0..full {
            self.step_fixed::<KL>(j, &mut ju)?;
        }
        for j in full..n {
            self.step(j, &mut ju)?;
        }
        Ok(())
    }

    /// Elimination step `j` when rows j..=j+KL all exist (j + KL < n), `KL == kl`: the same
    /// arithmetic, in the same order, as [`step`](Self::step).
    #[inline(always)]
    fn step_fixed<const KL: usize>(&mut self, j: usize, ju: &mut usize) -> Result<(), BandedError> {
        let (n, ku, ldab) = (self.n, self.ku, self.ldab);
        let kv = KL + ku;
        let diagonal = j * ldab + kv;
        let (left, right) = self.data.split_at_mut((j + 1) * ldab);
        // Column j from the diagonal down: exactly KL entries below it in storage.
        let (head, below) = left.split_at_mut(diagonal + 1);
        let below: &mut [f64; KL] = below.try_into().expect("KL entries below the diagonal");
        let d = head[diagonal];

        // Pivot: largest magnitude among rows j..=j+KL of column j (a NaN is taken).
        let mut jp = 0;
        let mut largest = d.abs();
        for (r, value) in below.iter().enumerate() {
            let magnitude = value.abs();
            if magnitude > largest || magnitude.is_nan() {
                largest = magnitude;
                jp = r + 1;
            }
        }
        let pivot = if jp == 0 { d } else { below[jp - 1] };
        if pivot == 0.0
            || !pivot.is_finite()
            || largest < RELATIVE_PIVOT_TOLERANCE * self.column_scale[j]
        {
            return Err(BandedError::Singular { column: j, pivot });
        }
        self.pivots[j] = j + jp;
        self.inverse_diagonal[j] = 1.0 / pivot;
        self.reciprocals_normal &= self.inverse_diagonal[j].is_normal();
        *ju = (*ju).max((j + ku + jp).min(n - 1));

        // Swap rows j and j + jp over columns j..=ju.
        if jp != 0 {
            std::mem::swap(&mut head[diagonal], &mut below[jp - 1]);
            for c in j + 1..=*ju {
                let k = (c - j - 1) * ldab + kv + j - c;
                right.swap(k, k + jp);
            }
        }

        if KL > 0 {
            for m in below.iter_mut() {
                *m /= pivot;
            }
            let multipliers = *below;
            // Rank-1 update of rows j+1..=j+KL, columns j+1..=ju; row j of column c sits at
            // (c - j - 1) (ldab - 1) + kv - 1 in `right` (which starts at column j + 1).
            let mut k = kv - 1;
            for _ in j + 1..=*ju {
                let u = right[k];
                if u != 0.0 {
                    let rows: &mut [f64; KL] = (&mut right[k + 1..k + 1 + KL])
                        .try_into()
                        .expect("KL rows below row j");
                    for (a, &m) in rows.iter_mut().zip(&multipliers) {
                        *a -= m * u;
                    }
                }
                k += ldab - 1;
            }
        }
        Ok(())
    }

    /// The factorisation by the general step alone (what the fixed-size paths must equal).
    #[cfg(test)]
    fn factor_general(&mut self) -> Result<(), BandedError> {
        self.scan_columns()?;
        self.reciprocals_normal = true;
        let mut ju = 0;
        (0..self.n).try_for_each(|j| self.step(j, &mut ju))?;
        self.factored = true;
        Ok(())
    }

    /// Elimination step `j` of `dgbtf2`, any bandwidth: pivot search among the (at most kl)
    /// rows below the diagonal, row swap over columns j..=ju, multipliers, rank-1 update.
    fn step(&mut self, j: usize, ju: &mut usize) -> Result<(), BandedError> {
        let (n, kl, ku, ldab) = (self.n, self.kl, self.ku, self.ldab);
        let kv = kl + ku;
        let km = kl.min(n - 1 - j);
        let diagonal = j * ldab + kv;

        // Pivot: largest magnitude among rows j..=j+km of column j (a NaN is taken).
        let mut jp = 0;
        let mut largest = self.data[diagonal].abs();
        for r in 1..=km {
            let magnitude = self.data[diagonal + r].abs();
            if magnitude > largest || magnitude.is_nan() {
                largest = magnitude;
                jp = r;
            }
        }
        let pivot = self.data[diagonal + jp];
        if pivot == 0.0
            || !pivot.is_finite()
            || largest < RELATIVE_PIVOT_TOLERANCE * self.column_scale[j]
        {
            return Err(BandedError::Singular { column: j, pivot });
        }
        self.pivots[j] = j + jp;
        self.inverse_diagonal[j] = 1.0 / pivot;
        self.reciprocals_normal &= self.inverse_diagonal[j].is_normal();
        *ju = (*ju).max((j + ku + jp).min(n - 1));

        // Swap rows j and j + jp over columns j..=ju.
        if jp != 0 {
            for c in j..=*ju {
                let k = c * ldab + kv + j - c;
                self.data.swap(k, k + jp);
            }
        }

        if km > 0 {
            let (left, right) = self.data.split_at_mut((j + 1) * ldab);
            let multipliers = &mut left[diagonal + 1..=diagonal + km];
            for m in multipliers.iter_mut() {
                *m /= pivot;
            }
            let multipliers = &*multipliers;
            // Rank-1 update of rows j+1..=j+km, columns j+1..=ju.
            for c in j + 1..=*ju {
                // Row j of column c, relative to the start of `right` (column j + 1).
                let k = (c - j - 1) * ldab + kv + j - c;
                let u = right[k];
                if u != 0.0 {
                    for (a, &m) in right[k + 1..=k + km].iter_mut().zip(multipliers) {
                        *a -= m * u;
                    }
                }
            }
        }
        Ok(())
    }

    fn check_solvable(&self, rhs: &[f64]) -> Result<(), BandedError> {
        if !self.factored {
            return Err(BandedError::NotFactored);
        }
        if rhs.len() != self.n {
            return Err(BandedError::DimensionMismatch {
                expected: self.n,
                got: rhs.len(),
            });
        }
        Ok(())
    }

    /// Solve A·x = b with the factors: `rhs` holds b on entry and x on return (LAPACK
    /// `dgbtrs`, no transpose): forward substitution with L, applying the row interchanges
    /// as they come, then back substitution with U, multiplying by the reciprocals of U's
    /// diagonal that [`factor`](Self::factor) stored (dividing instead if one of them is not a
    /// normal number). O(n·(2·kl + ku)), no allocation; the factors are not changed, so any
    /// number of right-hand sides can follow.
    ///
    /// Errors with [`BandedError::NotFactored`] before a successful [`factor`](Self::factor)
    /// and [`BandedError::DimensionMismatch`] unless `rhs.len() == n`.
    pub fn solve(&self, rhs: &mut [f64]) -> Result<(), BandedError> {
        self.check_solvable(rhs)?;
        // Small bandwidths are compiled for their fixed size: the rows that a step updates
        // then stay in registers from one step to the next instead of going through memory
        // (whose sliding, overlapping loads and stores would stall). Same operations, same
        // order as the general loops.
        match self.kl {
            0 => {}
            1 => self.forward_fixed::<1>(rhs),
            2 => self.forward_fixed::<2>(rhs),
            3 => self.forward_fixed::<3>(rhs),
            4 => self.forward_fixed::<4>(rhs),
            5 => self.forward_fixed::<5>(rhs),
            6 => self.forward_fixed::<6>(rhs),
            7 => self.forward_fixed::<7>(rhs),
            8 => self.forward_fixed::<8>(rhs),
            _ => self.forward(rhs, 0),
        }
        match self.kl + self.ku {
            1 => self.backward_fixed::<1>(rhs),
            2 => self.backward_fixed::<2>(rhs),
            3 => self.backward_fixed::<3>(rhs),
            4 => self.backward_fixed::<4>(rhs),
            5 => self.backward_fixed::<5>(rhs),
            6 => self.backward_fixed::<6>(rhs),
            7 => self.backward_fixed::<7>(rhs),
            8 => self.backward_fixed::<8>(rhs),
            9 => self.backward_fixed::<9>(rhs),
            10 => self.backward_fixed::<10>(rhs),
            11 => self.backward_fixed::<11>(rhs),
            12 => self.backward_fixed::<12>(rhs),
            13 => self.backward_fixed::<13>(rhs),
            14 => self.backward_fixed::<14>(rhs),
            15 => self.backward_fixed::<15>(rhs),
            16 => self.backward_fixed::<16>(rhs),
            _ => self.backward(rhs, self.n),
        }
        Ok(())
    }

    /// [`solve`](Self::solve) for a right-hand side that is zero outside `lo..hi`, where
    /// `lo..hi` is a union of diagonal blocks of A: no entry of A joins an index inside to one
    /// outside. Then the factors are block diagonal too (a pivot candidate outside the block
    /// is an exact zero, never chosen over the block's own), the solution is zero outside the
    /// window, and only the window is touched: O((hi - lo)·(2·kl + ku)) instead of O(n·...).
    /// The caller knows the blocks from A's structure; a row interchange that crosses the
    /// window's edge is [`BandedError::NotABlock`], found before anything is solved (rhs is
    /// unchanged then).
    pub fn solve_window(&self, rhs: &mut [f64], lo: usize, hi: usize) -> Result<(), BandedError> {
        self.check_solvable(rhs)?;
        if lo >= hi || hi > self.n {
            return Err(BandedError::NotABlock { lo, hi });
        }
        if self.pivots[lo..hi].iter().any(|&p| p >= hi) {
            return Err(BandedError::NotABlock { lo, hi });
        }
        self.forward_within(rhs, lo, hi);
        self.backward_within(rhs, lo, hi);
        Ok(())
    }

    /// x <- L^-1 P x, steps `from..n - 1` (LAPACK `dgbtrs`), any kl.
    fn forward(&self, rhs: &mut [f64], from: usize) {
        self.forward_within(rhs, from, self.n);
    }

    /// [`forward`](Self::forward) restricted to rows `from..to` (the multipliers into rows
    /// from `to` on are not applied: [`solve_window`](Self::solve_window)'s blocks have none).
    fn forward_within(&self, rhs: &mut [f64], from: usize, to: usize) {
        let (kl, ldab) = (self.kl, self.ldab);
        let kv = kl + self.ku;
        for j in from..to.saturating_sub(1) {
            let lm = kl.min(to - 1 - j);
            let p = self.pivots[j];
            if p != j {
                rhs.swap(j, p);
            }
            let t = rhs[j];
            if t != 0.0 {
                let diagonal = j * ldab + kv;
                let multipliers = &self.data[diagonal + 1..=diagonal + lm];
                for (b, &m) in rhs[j + 1..=j + lm].iter_mut().zip(multipliers) {
                    *b -= m * t;
                }
            }
        }
    }

    /// [`forward`](Self::forward) for `kl == KL`: the entries j..=j+KL that step j works on
    /// are carried in registers (`current`, `window`); the last KL steps are general.
    fn forward_fixed<const KL: usize>(&self, rhs: &mut [f64]) {
        let n = self.n;
        let ldab = self.ldab;
        let kv = KL + self.ku;
        if n <= KL + 1 {
            return self.forward(rhs, 0);
        }
        let mut current = rhs[0];
        let mut window: [f64; KL] = std::array::from_fn(|r| rhs[1 + r]);
        // Steps j with a full window whose next entry j + KL + 1 exists.
        for j in 0..n - KL - 1 {
            let p = self.pivots[j];
            if p != j {
                // `window` is only ever indexed by constants, so that it stays in registers.
                for (r, w) in window.iter_mut().enumerate() {
                    if p == j + 1 + r {
                        std::mem::swap(&mut current, w);
                    }
                }
            }
            rhs[j] = current;
            let t = current;
            if t != 0.0 {
                let diagonal = j * ldab + kv;
                let multipliers: &[f64; KL] = self.data[diagonal + 1..diagonal + 1 + KL]
                    .try_into()
                    .expect("KL multipliers");
                for (b, &m) in window.iter_mut().zip(multipliers) {
                    *b -= m * t;
                }
            }
            let next = rhs[j + KL + 1];
            current = window[0];
            window = std::array::from_fn(|r| if r + 1 < KL { window[r + 1] } else { next });
        }
        let j = n - KL - 1;
        rhs[j] = current;
        for (r, &w) in window.iter().enumerate() {
            rhs[j + 1 + r] = w;
        }
        self.forward(rhs, j);
    }

    /// value / U(j, j): a multiplication by the stored reciprocal (shorter than a division on
    /// the chain from one step of the back substitution to the next), unless a reciprocal is
    /// not a normal number.
    #[inline(always)]
    fn divide(&self, value: f64, j: usize) -> f64 {
        if self.reciprocals_normal {
            value * self.inverse_diagonal[j]
        } else {
            value / self.data[j * self.ldab + self.kl + self.ku]
        }
    }

    /// U x = y by column-oriented back substitution (upper bandwidth kv = kl + ku), for the
    /// rows `0..top` (the rows from `top` on are solved, and their columns applied).
    fn backward(&self, rhs: &mut [f64], top: usize) {
        self.backward_within(rhs, 0, top);
    }

    /// [`backward`](Self::backward) restricted to rows `bottom..top` (the columns' entries in
    /// rows above `bottom` are not applied: [`solve_window`](Self::solve_window)'s blocks have
    /// none).
    fn backward_within(&self, rhs: &mut [f64], bottom: usize, top: usize) {
        let ldab = self.ldab;
        let kv = self.kl + self.ku;
        for j in (bottom..top).rev() {
            let diagonal = j * ldab + kv;
            let t = self.divide(rhs[j], j);
            rhs[j] = t;
            if t != 0.0 {
                let i0 = j.saturating_sub(kv).max(bottom);
                let column = &self.data[diagonal - (j - i0)..diagonal];
                for (b, &u) in rhs[i0..j].iter_mut().zip(column) {
                    *b -= u * t;
                }
            }
        }
    }

    /// [`backward`](Self::backward) for `kl + ku == KV`: the entries j-KV..=j that step j
    /// works on are carried in registers; the first KV + 1 rows are general.
    fn backward_fixed<const KV: usize>(&self, rhs: &mut [f64]) {
        let n = self.n;
        let ldab = self.ldab;
        if n <= KV + 1 {
            return self.backward(rhs, n);
        }
        // window[k] holds entry j - 1 - k.
        let mut current = rhs[n - 1];
        let mut window: [f64; KV] = std::array::from_fn(|k| rhs[n - 2 - k]);
        for j in (KV + 1..n).rev() {
            let diagonal = j * ldab + KV;
            let t = self.divide(current, j);
            rhs[j] = t;
            if t != 0.0 {
                // column[KV - 1 - k] = U(j - 1 - k, j)
                let column: &[f64; KV] = self.data[diagonal - KV..diagonal]
                    .try_into()
                    .expect("KV entries above the diagonal");
                for (k, w) in window.iter_mut().enumerate() {
                    *w -= column[KV - 1 - k] * t;
                }
            }
            let next = rhs[j - 1 - KV];
            current = window[0];
            window = std::array::from_fn(|k| if k + 1 < KV { window[k + 1] } else { next });
        }
        rhs[KV] = current;
        for (k, &w) in window.iter().enumerate() {
            rhs[KV - 1 - k] = w;
        }
        self.backward(rhs, KV + 1);
    }

    /// Solve Aᵀ·x = b with the factors: `rhs` holds b on entry and x on return (LAPACK
    /// `dgbtrs`, transpose): forward substitution with Uᵀ, then back substitution with Lᵀ,
    /// undoing the row interchanges in reverse order. O(n·(2·kl + ku)), no allocation.
    ///
    /// Errors as [`solve`](Self::solve).
    pub fn solve_transpose(&self, rhs: &mut [f64]) -> Result<(), BandedError> {
        self.check_solvable(rhs)?;
        let (n, kl, ldab) = (self.n, self.kl, self.ldab);
        let kv = kl + self.ku;

        // U^T: row-oriented forward substitution (a column of U is a row of U^T).
        for j in 0..n {
            let diagonal = j * ldab + kv;
            let i0 = j.saturating_sub(kv);
            let column = &self.data[diagonal - (j - i0)..diagonal];
            let dot: f64 = column.iter().zip(&rhs[i0..j]).map(|(u, x)| u * x).sum();
            rhs[j] = (rhs[j] - dot) / self.data[diagonal];
        }

        // L^T, then P^T: backwards over the elimination steps.
        if kl > 0 {
            for j in (0..n.saturating_sub(1)).rev() {
                let lm = kl.min(n - 1 - j);
                let diagonal = j * ldab + kv;
                let multipliers = &self.data[diagonal + 1..=diagonal + lm];
                let dot: f64 = multipliers
                    .iter()
                    .zip(&rhs[j + 1..=j + lm])
                    .map(|(m, x)| m * x)
                    .sum();
                rhs[j] -= dot;
                let p = self.pivots[j];
                if p != j {
                    rhs.swap(j, p);
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny deterministic generator (Knuth's MMIX LCG, top 53 bits).
    struct Lcg(u64);

    impl Lcg {
        fn next_u64(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            self.0
        }

        /// Uniform in [-1, 1).
        fn uniform(&mut self) -> f64 {
            ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }

        fn below(&mut self, n: usize) -> usize {
            ((self.next_u64() >> 33) % n as u64) as usize
        }

        fn shuffle(&mut self, v: &mut [usize]) {
            for i in (1..v.len()).rev() {
                let j = self.below(i + 1);
                v.swap(i, j);
            }
        }
    }

    /// Dense Gaussian elimination with partial pivoting (the reference).
    fn dense_solve(a: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
        let n = b.len();
        let mut m: Vec<Vec<f64>> = a.to_vec();
        let mut x = b.to_vec();
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| m[i][k].abs().total_cmp(&m[j][k].abs()))
                .unwrap();
            assert!(m[p][k] != 0.0, "reference: singular");
            m.swap(k, p);
            x.swap(k, p);
            let (upper, lower) = m.split_at_mut(k + 1);
            let pivot_row = &upper[k];
            let (x_upper, x_lower) = x.split_at_mut(k + 1);
            for (row, xi) in lower.iter_mut().zip(x_lower.iter_mut()) {
                let f = row[k] / pivot_row[k];
                if f != 0.0 {
                    for (a, &p) in row[k..].iter_mut().zip(&pivot_row[k..]) {
                        *a -= f * p;
                    }
                    *xi -= f * x_upper[k];
                }
            }
        }
        for k in (0..n).rev() {
            let s: f64 = (k + 1..n).map(|j| m[k][j] * x[j]).sum();
            x[k] = (x[k] - s) / m[k][k];
        }
        x
    }

    fn transpose(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = a.len();
        (0..n).map(|i| (0..n).map(|j| a[j][i]).collect()).collect()
    }

    fn inf_norm_vec(x: &[f64]) -> f64 {
        x.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    fn inf_norm_mat(a: &[Vec<f64>]) -> f64 {
        a.iter()
            .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// |A x − b| / (|A| |x|), infinity norms.
    fn relative_residual(a: &[Vec<f64>], x: &[f64], b: &[f64]) -> f64 {
        let r: Vec<f64> = a
            .iter()
            .zip(b)
            .map(|(row, bi)| row.iter().zip(x).map(|(aij, xj)| aij * xj).sum::<f64>() - bi)
            .collect();
        inf_norm_vec(&r) / (inf_norm_mat(a) * inf_norm_vec(x))
    }

    /// A random band matrix (about 10 % zeros in the band, to force pivoting now and then),
    /// returned both banded and dense.
    fn random_banded(
        n: usize,
        kl: usize,
        ku: usize,
        rng: &mut Lcg,
    ) -> (BandedMatrix, Vec<Vec<f64>>) {
        let mut banded = BandedMatrix::new(n, kl, ku);
        let mut dense = vec![vec![0.0; n]; n];
        for (i, row) in dense.iter_mut().enumerate() {
            for (j, entry) in row.iter_mut().enumerate() {
                if i > j + kl || j > i + ku {
                    continue;
                }
                let mut v = rng.uniform();
                if i == j && (kl == 0 || ku == 0) {
                    // Triangular: keep the diagonal away from zero.
                    v = v.signum() * (0.5 + 0.5 * v.abs());
                } else if rng.below(10) == 0 {
                    v = 0.0;
                }
                *entry = v;
                banded.add(i, j, v).unwrap();
            }
        }
        (banded, dense)
    }

    #[test]
    fn random_systems_match_dense_elimination() {
        let mut rng = Lcg(12345);
        let shapes = [
            (1, 0, 0),
            (2, 1, 1),
            (5, 0, 0),
            (10, 0, 3),
            (10, 3, 0),
            (7, 6, 0),
            (7, 0, 6),
            (20, 2, 3),
            (50, 4, 1),
            (40, 1, 6),
            (12, 11, 11),
            (30, 29, 29),
            (100, 7, 7),
            (200, 3, 9),
        ];
        for &(n, kl, ku) in &shapes {
            for trial in 0..3 {
                let (mut a, dense) = random_banded(n, kl, ku, &mut rng);
                for (i, row) in dense.iter().enumerate() {
                    for (j, &v) in row.iter().enumerate() {
                        assert_eq!(a.get(i, j), v);
                    }
                }
                a.factor().unwrap();
                assert!(a.is_factored());
                let dense_t = transpose(&dense);
                // Several right-hand sides with one factorisation.
                for _ in 0..3 {
                    let b: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
                    let reference = dense_solve(&dense, &b);
                    let mut x = b.clone();
                    a.solve(&mut x).unwrap();
                    let res = relative_residual(&dense, &x, &b);
                    assert!(
                        res < 1e-12,
                        "n={n} kl={kl} ku={ku} trial={trial}: residual {res:e}"
                    );
                    let diff: Vec<f64> = x.iter().zip(&reference).map(|(p, q)| p - q).collect();
                    let err = inf_norm_vec(&diff) / inf_norm_vec(&reference);
                    assert!(
                        err < 1e-8,
                        "n={n} kl={kl} ku={ku}: differs from dense by {err:e}"
                    );

                    let reference_t = dense_solve(&dense_t, &b);
                    let mut y = b.clone();
                    a.solve_transpose(&mut y).unwrap();
                    let res = relative_residual(&dense_t, &y, &b);
                    assert!(
                        res < 1e-12,
                        "n={n} kl={kl} ku={ku}: transpose residual {res:e}"
                    );
                    let diff: Vec<f64> = y.iter().zip(&reference_t).map(|(p, q)| p - q).collect();
                    let err = inf_norm_vec(&diff) / inf_norm_vec(&reference_t);
                    assert!(
                        err < 1e-8,
                        "n={n} kl={kl} ku={ku}: transpose differs by {err:e}"
                    );
                }
            }
        }
    }

    /// The fixed-size elimination and substitution paths (kl <= 8, kl + ku <= 16) do the
    /// same operations in the same order as the general ones: identical bits.
    #[test]
    fn fixed_size_paths_equal_the_general_ones() {
        let mut rng = Lcg(4242);
        for kl in 0..=9 {
            for ku in 0..=9 {
                for n in [1, 2, kl + 1, kl + 2, kl + ku + 2, 3 * (kl + ku) + 5, 40] {
                    let (mut a, _) = random_banded(n, kl, ku, &mut rng);
                    let mut reference = a.clone();
                    let fixed = a.factor();
                    let general = reference.factor_general();
                    assert_eq!(fixed.is_ok(), general.is_ok(), "n={n} kl={kl} ku={ku}");
                    if fixed.is_err() {
                        continue;
                    }
                    assert_eq!(a.pivots, reference.pivots, "n={n} kl={kl} ku={ku}");
                    let same = |x: &[f64], y: &[f64]| {
                        x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
                    };
                    assert!(same(&a.data, &reference.data), "n={n} kl={kl} ku={ku}");
                    let b: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
                    let mut x = b.clone();
                    a.solve(&mut x).unwrap();
                    let mut y = b.clone();
                    reference.forward(&mut y, 0);
                    reference.backward(&mut y, n);
                    assert!(same(&x, &y), "n={n} kl={kl} ku={ku}: {x:?} vs {y:?}");
                }
            }
        }
    }

    /// Pivots near the top of the range have subnormal reciprocals: the back substitution then
    /// divides, and stays accurate.
    #[test]
    fn huge_pivots_are_divided_by() {
        let n = 12;
        for kl in [1, 2, 9] {
            let mut a = BandedMatrix::new(n, kl, 1);
            for i in 0..n {
                a.add(i, i, 1e308).unwrap();
                if i + 1 < n {
                    a.add(i, i + 1, 2e307).unwrap();
                    a.add(i + 1, i, 3e307).unwrap();
                }
            }
            a.factor().unwrap();
            assert!(!a.reciprocals_normal);
            let mut x: Vec<f64> = (0..n)
                .map(|i| {
                    let lower = if i > 0 { 3e307 } else { 0.0 };
                    let upper = if i + 1 < n { 2e307 } else { 0.0 };
                    lower + 1e308 + upper
                })
                .collect();
            a.solve(&mut x).unwrap();
            for v in &x {
                assert!((v - 1.0).abs() < 1e-14, "kl = {kl}: {x:?}");
            }
        }
    }

    #[test]
    fn clear_and_reassemble_reuses_storage() {
        let mut rng = Lcg(7);
        let (mut a, _) = random_banded(30, 3, 2, &mut rng);
        a.factor().unwrap();
        a.factor().unwrap(); // idempotent
        a.clear();
        assert!(!a.is_factored());
        let mut dense = vec![vec![0.0; 30]; 30];
        for (i, row) in dense.iter_mut().enumerate() {
            for (j, entry) in row.iter_mut().enumerate() {
                if j + 3 >= i && j <= i + 2 {
                    let v = rng.uniform();
                    // Accumulate in two parts.
                    a.add(i, j, 0.25 * v).unwrap();
                    a.add(i, j, 0.75 * v).unwrap();
                    *entry = 0.25 * v + 0.75 * v;
                }
            }
        }
        for (i, row) in dense.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                assert_eq!(a.get(i, j), v);
            }
        }
        a.factor().unwrap();
        let b: Vec<f64> = (0..30).map(|k| k as f64).collect();
        let mut x = b.clone();
        a.solve(&mut x).unwrap();
        assert!(relative_residual(&dense, &x, &b) < 1e-12);
    }

    #[test]
    fn window_solves_equal_the_whole_solve_on_block_diagonal_matrices() {
        // Blocks of sizes 3, 1, 4, 2, 3 on the diagonal (bandwidths 2 / 2), random entries,
        // some zero diagonals so that rows are interchanged inside the blocks.
        let sizes = [3, 1, 4, 2, 3];
        let n: usize = sizes.iter().sum();
        let mut rng = Lcg(11);
        let mut a = BandedMatrix::new(n, 3, 3);
        let mut starts = Vec::new();
        let mut lo = 0;
        for &size in &sizes {
            starts.push((lo, lo + size));
            for i in lo..lo + size {
                for j in lo..lo + size {
                    let v = if i == j && i % 2 == 0 {
                        0.0
                    } else {
                        rng.uniform()
                    };
                    a.add(i, j, v + if i == j { 0.1 } else { 0.0 }).unwrap();
                }
            }
            lo += size;
        }
        a.factor().unwrap();
        for (k, &(lo, hi)) in starts.iter().enumerate() {
            let mut b = vec![0.0; n];
            for v in &mut b[lo..hi] {
                *v = rng.uniform();
            }
            let mut whole = b.clone();
            a.solve(&mut whole).unwrap();
            let mut window = b.clone();
            a.solve_window(&mut window, lo, hi).unwrap();
            for i in 0..n {
                assert!((whole[i] - window[i]).abs() <= 1e-13 * (1.0 + whole[i].abs()));
            }
            // Two neighbouring blocks as one window.
            if let Some(&(_, hi2)) = starts.get(k + 1) {
                let mut b2 = vec![0.0; n];
                for v in &mut b2[lo..hi2] {
                    *v = rng.uniform();
                }
                let mut whole = b2.clone();
                a.solve(&mut whole).unwrap();
                a.solve_window(&mut b2, lo, hi2).unwrap();
                assert!(whole
                    .iter()
                    .zip(&b2)
                    .all(|(x, y)| (x - y).abs() <= 1e-13 * (1.0 + x.abs())));
            }
        }
        let mut b = vec![1.0; n];
        assert_eq!(
            a.solve_window(&mut b, 3, 3),
            Err(BandedError::NotABlock { lo: 3, hi: 3 })
        );
        assert_eq!(
            a.solve_window(&mut b, 0, n + 1),
            Err(BandedError::NotABlock { lo: 0, hi: n + 1 })
        );
    }

    #[test]
    fn zero_diagonal_needs_pivoting() {
        // Tridiagonal, zero diagonal, ones beside it: nonsingular for even n.
        let n = 6;
        let mut a = BandedMatrix::new(n, 1, 1);
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n - 1 {
            a.add(i, i + 1, 1.0).unwrap();
            a.add(i + 1, i, 2.0).unwrap();
            dense[i][i + 1] = 1.0;
            dense[i + 1][i] = 2.0;
        }
        a.factor().unwrap();
        let x_true: Vec<f64> = (0..n).map(|k| 1.0 + k as f64).collect();
        let b: Vec<f64> = dense
            .iter()
            .map(|row| row.iter().zip(&x_true).map(|(p, q)| p * q).sum())
            .collect();
        let mut x = b.clone();
        a.solve(&mut x).unwrap();
        for (p, q) in x.iter().zip(&x_true) {
            assert!((p - q).abs() < 1e-14, "{x:?}");
        }
        let bt: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| dense[i][j] * x_true[i]).sum())
            .collect();
        let mut y = bt;
        a.solve_transpose(&mut y).unwrap();
        for (p, q) in y.iter().zip(&x_true) {
            assert!((p - q).abs() < 1e-14, "{y:?}");
        }
        // 2x2 permutation-like matrix.
        let mut a = BandedMatrix::new(2, 1, 1);
        a.add(0, 1, 3.0).unwrap();
        a.add(1, 0, 4.0).unwrap();
        a.factor().unwrap();
        let mut x = [6.0, 8.0];
        a.solve(&mut x).unwrap();
        assert_eq!(x, [2.0, 2.0]);
    }

    #[test]
    fn singular_matrices_report_the_column() {
        // Tridiagonal with column 3 zero.
        let n = 6;
        let mut a = BandedMatrix::new(n, 1, 1);
        for i in 0..n {
            for j in i.saturating_sub(1)..(i + 2).min(n) {
                if j != 3 {
                    a.add(i, j, if i == j { 4.0 } else { 1.0 }).unwrap();
                }
            }
        }
        assert_eq!(
            a.factor(),
            Err(BandedError::Singular {
                column: 3,
                pivot: 0.0
            })
        );
        assert!(!a.is_factored());
        assert_eq!(a.get(0, 0), 0.0); // cleared
        assert_eq!(a.solve(&mut [0.0; 6]), Err(BandedError::NotFactored));

        // Dense 3x3, column 2 = column 0 + column 1 (exactly or nearly cancelling pivot).
        let rows = [[1.0, 2.0, 3.0], [4.0, 5.0, 9.0], [7.0, 8.0, 15.0]];
        let mut a = BandedMatrix::new(3, 2, 2);
        for (i, row) in rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                a.add(i, j, v).unwrap();
            }
        }
        match a.factor() {
            Err(BandedError::Singular { column, pivot }) => {
                assert_eq!(column, 2);
                assert!(pivot.abs() < 1e-13, "{pivot}");
            }
            other => panic!("expected Singular, got {other:?}"),
        }

        // Nearly dependent columns: pivot ~1e-16 relative.
        let mut a = BandedMatrix::new(2, 1, 1);
        for (i, j, v) in [(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0 + 1e-16)] {
            a.add(i, j, v).unwrap();
        }
        assert!(matches!(
            a.factor(),
            Err(BandedError::Singular { column: 1, .. })
        ));

        // Non-finite entries.
        let mut a = BandedMatrix::new(3, 1, 1);
        for i in 0..3 {
            a.add(i, i, 1.0).unwrap();
        }
        a.add(2, 1, f64::NAN).unwrap();
        match a.factor() {
            Err(BandedError::Singular { column: 1, pivot }) => assert!(pivot.is_nan()),
            other => panic!("expected Singular at column 1, got {other:?}"),
        }

        // A zero 1x1 matrix, and the empty matrix.
        let mut a = BandedMatrix::new(1, 0, 0);
        assert!(matches!(
            a.factor(),
            Err(BandedError::Singular { column: 0, .. })
        ));
        let mut a = BandedMatrix::new(0, 3, 3);
        a.factor().unwrap();
        a.solve(&mut []).unwrap();
    }

    #[test]
    fn pivot_test_is_scale_invariant() {
        // A well-conditioned matrix with tiny entries, and one with badly scaled columns.
        let mut rng = Lcg(99);
        for scale in [1e-200, 1e-20, 1.0, 1e20, 1e200] {
            let n = 20;
            let (_, dense) = random_banded(n, 2, 2, &mut rng);
            let mut a = BandedMatrix::new(n, 2, 2);
            let mut scaled = dense.clone();
            for (i, row) in scaled.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v *= if j % 2 == 0 { scale } else { 1.0 };
                    if *v != 0.0 {
                        a.add(i, j, *v).unwrap();
                    }
                }
            }
            a.factor().unwrap();
            let b: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
            let mut x = b.clone();
            a.solve(&mut x).unwrap();
            // Undo the column scaling and compare with the unscaled reference.
            let unscaled: Vec<f64> = x
                .iter()
                .enumerate()
                .map(|(j, v)| if j % 2 == 0 { v * scale } else { *v })
                .collect();
            let reference = dense_solve(&dense, &b);
            let diff: Vec<f64> = unscaled
                .iter()
                .zip(&reference)
                .map(|(p, q)| p - q)
                .collect();
            let err = inf_norm_vec(&diff) / inf_norm_vec(&reference);
            assert!(err < 1e-8, "scale {scale:e}: differs by {err:e}");
        }
    }

    #[test]
    fn errors_outside_band_and_dimensions() {
        let mut a = BandedMatrix::new(5, 1, 2);
        assert_eq!(
            a.add(3, 1, 1.0),
            Err(BandedError::OutsideBand { row: 3, col: 1 })
        );
        assert_eq!(
            a.add(0, 3, 1.0),
            Err(BandedError::OutsideBand { row: 0, col: 3 })
        );
        assert_eq!(
            a.add(5, 5, 1.0),
            Err(BandedError::OutsideBand { row: 5, col: 5 })
        );
        assert_eq!(a.add(2, 1, 1.0), Ok(()));
        assert_eq!(a.add(0, 2, 1.0), Ok(()));
        assert_eq!(a.get(4, 0), 0.0);
        assert_eq!(a.get(0, 4), 0.0);
        assert_eq!(a.solve(&mut [0.0; 5]), Err(BandedError::NotFactored));
        assert_eq!(
            a.solve_transpose(&mut [0.0; 5]),
            Err(BandedError::NotFactored)
        );
        for i in 0..5 {
            a.add(i, i, 3.0).unwrap();
        }
        a.factor().unwrap();
        assert_eq!(
            a.solve(&mut [0.0; 4]),
            Err(BandedError::DimensionMismatch {
                expected: 5,
                got: 4
            })
        );
        assert_eq!(
            a.solve_transpose(&mut [0.0; 6]),
            Err(BandedError::DimensionMismatch {
                expected: 5,
                got: 6
            })
        );
        // Clamping of the bandwidths.
        let a = BandedMatrix::new(3, 10, 10);
        assert_eq!((a.n(), a.kl(), a.ku()), (3, 2, 2));
        assert!(!format!("{}", BandedError::NotFactored).is_empty());
    }

    /// Graph bandwidth of `edges` when vertex v is numbered `position[v]`.
    fn graph_bandwidth(edges: &[(usize, usize)], position: &[usize]) -> usize {
        edges
            .iter()
            .map(|&(a, b)| position[a].abs_diff(position[b]))
            .max()
            .unwrap_or(0)
    }

    fn adjacency_from_edges(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<usize>> {
        let mut adjacency = vec![Vec::new(); n];
        for &(a, b) in edges {
            adjacency[a].push(b);
            adjacency[b].push(a);
        }
        adjacency
    }

    fn assert_permutation(order: &[usize], n: usize) {
        assert_eq!(order.len(), n);
        let mut seen = vec![false; n];
        for &v in order {
            assert!(!seen[v], "vertex {v} twice");
            seen[v] = true;
        }
    }

    #[test]
    fn rcm_path_in_scrambled_order_is_tridiagonal() {
        let mut rng = Lcg(2024);
        for n in [1, 2, 3, 10, 257] {
            let mut label: Vec<usize> = (0..n).collect();
            rng.shuffle(&mut label);
            let edges: Vec<(usize, usize)> = (0..n.saturating_sub(1))
                .map(|k| (label[k], label[k + 1]))
                .collect();
            let adjacency = adjacency_from_edges(n, &edges);
            let order = reverse_cuthill_mckee(&adjacency);
            assert_permutation(&order, n);
            let position = inverse_permutation(&order);
            assert!(graph_bandwidth(&edges, &position) <= 1);
            assert_eq!(order, reverse_cuthill_mckee(&adjacency)); // deterministic
        }
    }

    #[test]
    fn rcm_grid_bandwidth_is_about_the_width() {
        let mut rng = Lcg(5);
        let (w, h) = (8, 40);
        let mut label: Vec<usize> = (0..w * h).collect();
        rng.shuffle(&mut label);
        let mut edges = Vec::new();
        for r in 0..h {
            for c in 0..w {
                if c + 1 < w {
                    edges.push((label[r * w + c], label[r * w + c + 1]));
                }
                if r + 1 < h {
                    edges.push((label[r * w + c], label[(r + 1) * w + c]));
                }
            }
        }
        let adjacency = adjacency_from_edges(w * h, &edges);
        let identity: Vec<usize> = (0..w * h).collect();
        let scrambled = graph_bandwidth(&edges, &identity);
        let order = reverse_cuthill_mckee(&adjacency);
        assert_permutation(&order, w * h);
        let bandwidth = graph_bandwidth(&edges, &inverse_permutation(&order));
        eprintln!("grid {w}x{h}: bandwidth {scrambled} scrambled, {bandwidth} after RCM");
        assert!(bandwidth >= w - 1 && bandwidth <= w + 1, "{bandwidth}");
    }

    #[test]
    fn rcm_disconnected_graph_with_loops_and_duplicates() {
        // Components: path 5-0-3, triangle 1-4-7, isolated 2 and 6, edge 8-9 listed one way.
        let adjacency = vec![
            vec![5, 3, 3, 0],
            vec![4, 7],
            vec![2],
            vec![0],
            vec![1, 7, 4],
            vec![0],
            vec![],
            vec![1, 4],
            vec![9],
            vec![],
        ];
        let order = reverse_cuthill_mckee(&adjacency);
        assert_permutation(&order, adjacency.len());
        let position = inverse_permutation(&order);
        // Each component is contiguous and the path stays tridiagonal.
        assert_eq!(graph_bandwidth(&[(5, 0), (0, 3)], &position), 1);
        assert_eq!(graph_bandwidth(&[(8, 9)], &position), 1);
        assert!(graph_bandwidth(&[(1, 4), (4, 7), (1, 7)], &position) <= 2);
        assert_eq!(order, reverse_cuthill_mckee(&adjacency));
        assert!(reverse_cuthill_mckee(&[]).is_empty());
    }

    #[test]
    fn bandwidths_of_patterns() {
        assert_eq!(bandwidths(std::iter::empty()), (0, 0));
        assert_eq!(bandwidths([(0, 0), (1, 1)]), (0, 0));
        assert_eq!(bandwidths([(3, 0), (0, 1), (2, 4), (5, 5)]), (3, 2));
    }

    /// A mooring-like chain: 1000 nodes numbered at random, 3 unknowns per node, each node
    /// coupled to its neighbours along the chain. RCM makes the Jacobian block tridiagonal,
    /// kl = ku = 5.
    #[test]
    fn chain_system_of_3000_unknowns() {
        let mut rng = Lcg(31415);
        let nodes = 1000;
        let mut label: Vec<usize> = (0..nodes).collect();
        rng.shuffle(&mut label);
        let node_edges: Vec<(usize, usize)> =
            (0..nodes - 1).map(|k| (label[k], label[k + 1])).collect();
        let position = inverse_permutation(&reverse_cuthill_mckee(&adjacency_from_edges(
            nodes,
            &node_edges,
        )));

        // Triplets of the Jacobian in the RCM numbering.
        let mut triplets = Vec::new();
        let mut block = |a: usize, b: usize, diagonal: bool, rng: &mut Lcg| {
            for p in 0..3 {
                for q in 0..3 {
                    let mut v = rng.uniform();
                    if diagonal && p == q {
                        v += 6.0;
                    }
                    triplets.push((3 * position[a] + p, 3 * position[b] + q, v));
                }
            }
        };
        for v in 0..nodes {
            block(v, v, true, &mut rng);
        }
        for &(a, b) in &node_edges {
            block(a, b, false, &mut rng);
            block(b, a, false, &mut rng);
        }
        let n = 3 * nodes;
        let (kl, ku) = bandwidths(triplets.iter().map(|&(i, j, _)| (i, j)));
        assert_eq!((kl, ku), (5, 5));

        let x_true: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
        let mut b = vec![0.0; n];
        let mut bt = vec![0.0; n];
        let mut a = BandedMatrix::new(n, kl, ku);
        for &(i, j, v) in &triplets {
            a.add(i, j, v).unwrap();
            b[i] += v * x_true[j];
            bt[j] += v * x_true[i];
        }

        let start = std::time::Instant::now();
        a.factor().unwrap();
        let factored = start.elapsed();
        let mut x = b.clone();
        a.solve(&mut x).unwrap();
        let solved = start.elapsed();
        let mut y = bt.clone();
        a.solve_transpose(&mut y).unwrap();
        let total = start.elapsed();
        eprintln!(
            "n = {n}, kl = ku = 5: factor {:.1} us, solve {:.1} us, solve_transpose {:.1} us",
            factored.as_secs_f64() * 1e6,
            (solved - factored).as_secs_f64() * 1e6,
            (total - solved).as_secs_f64() * 1e6
        );

        for (p, q) in x.iter().zip(&x_true) {
            assert!((p - q).abs() < 1e-12, "{p} vs {q}");
        }
        for (p, q) in y.iter().zip(&x_true) {
            assert!((p - q).abs() < 1e-12, "{p} vs {q}");
        }
    }
}
