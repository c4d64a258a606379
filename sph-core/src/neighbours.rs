//! Neighbour search: a dense cell grid built by counting sort, and a flat
//! (CSR) list of interacting pairs with their kernel values cached.
//!
//! The grid's cells are narrow along axis 0 (edge ≥ R/16, R = κh) and R/2
//! along the other axes ([`CELLS_PER_SUPPORT_ALONG_ROWS`],
//! [`CELLS_PER_SUPPORT_ACROSS_ROWS`]). Cells are numbered with axis 0
//! fastest, so a row of cells along axis 0 is one contiguous run of the
//! sorted particles, and a particle's stencil is trimmed to its support: the
//! rows whose band lies within R of it, each scanned only over the cells that
//! meet the chord of the support across that band
//! (`CellGrid::for_each_stencil_run`). In 2D that tests about 1.37 candidates
//! per neighbour, against 1.99 for the full 5 × 5 stencil of cells R/2 wide
//! (6.25R² for the support's πR²) and 2.86 for 3 × 3 cells of edge R.
//! Cells are filled by a counting sort, which also yields the permutation
//! that sorts the particles by cell ([`CellGrid::order`]): applied to the
//! particle arrays, it puts neighbours close together in memory. Axes may be
//! periodic: a neighbouring cell across the period is visited with the image
//! shift of its period, so each pair carries its minimum-image separation
//! r_ij and no pass downstream ever needs to know about periodicity.
//!
//! The pair list is rebuilt at every rate evaluation; each pair stores
//! r_ij = r_i − r_j, W_ij and ∇_i W_ij, so that the passes of an evaluation
//! (renormalization, rates, shifting, boundaries) can share one kernel
//! evaluation. A pass may instead form its pairs on the fly
//! ([`PairStream`]), in the same order, and the list then holds only the
//! particles others read ([`NeighbourList::build_where`]): at 64 pairs a
//! particle, forming them in each of two passes costs less than writing 40
//! bytes a pair to memory once and reading them back twice (the timings
//! are in docs/PERFORMANCE.md). The second pass on the same positions may skip the
//! cell scan and form its pairs from the 4-byte neighbour indices the first
//! recorded ([`StreamMode`]).

use crate::kernel::{Kernel, ScaledKernel};
use crate::math::Vector;
use rayon::prelude::*;
use std::fmt;

/// Which axes are periodic, and their periods [lower, upper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodicity<const D: usize> {
    /// Lower end of each periodic axis (ignored for non-periodic axes).
    pub lower: Vector<D>,
    /// Upper end of each periodic axis (ignored for non-periodic axes).
    pub upper: Vector<D>,
    /// Whether each axis wraps around.
    pub periodic: [bool; D],
}

impl<const D: usize> Periodicity<D> {
    /// No periodic axis.
    pub fn none() -> Self {
        Self {
            lower: Vector::zeros(),
            upper: Vector::zeros(),
            periodic: [false; D],
        }
    }

    /// Every axis periodic over the box [lower, upper).
    pub fn all(lower: Vector<D>, upper: Vector<D>) -> Self {
        Self {
            lower,
            upper,
            periodic: [true; D],
        }
    }

    /// Maps a position back into [lower, upper) along every periodic axis.
    #[inline]
    pub fn wrap(&self, x: &mut Vector<D>) {
        for d in 0..D {
            if self.periodic[d] {
                let period = self.upper[d] - self.lower[d];
                if x[d] < self.lower[d] || x[d] >= self.upper[d] {
                    x[d] -= period * ((x[d] - self.lower[d]) / period).floor();
                    // Rounding can land exactly on `upper`; that is the lower end.
                    if x[d] >= self.upper[d] {
                        x[d] = self.lower[d];
                    }
                }
            }
        }
    }

    /// The minimum-image separation a − b.
    #[inline]
    pub fn separation(&self, a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
        let mut d = a - b;
        for k in 0..D {
            if self.periodic[k] {
                let period = self.upper[k] - self.lower[k];
                d[k] -= period * (d[k] / period).round();
            }
        }
        d
    }
}

/// Why the cell grid could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum GridError {
    /// A particle position is NaN or infinite.
    NonFinitePosition {
        /// Slot of the particle in the arrays.
        index: usize,
    },
    /// A periodic axis is shorter than [`MIN_PERIOD`] kernel supports (2.5R),
    /// so a particle could meet the same neighbour through two images.
    PeriodTooShort {
        /// The axis.
        axis: usize,
        /// Its period.
        period: f64,
        /// The kernel support R.
        radius: f64,
    },
    /// The particles spread over so many cells that the dense grid would not
    /// fit in memory (a particle has flown far away).
    TooManyCells {
        /// Cells the grid would need.
        cells: usize,
        /// Particles to place.
        particles: usize,
    },
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GridError::NonFinitePosition { index } => {
                write!(f, "particle in slot {index} has a non-finite position")
            }
            GridError::PeriodTooShort { axis, period, radius } => write!(
                f,
                "periodic axis {axis} has period {period}, less than 2.5 kernel supports (2.5 × {radius})"
            ),
            GridError::TooManyCells { cells, particles } => write!(
                f,
                "the particles spread over {cells} grid cells for {particles} particles: \
                 a particle has left the flow region"
            ),
        }
    }
}

impl std::error::Error for GridError {}

/// The most cells per particle the dense grid accepts before it reports
/// [`GridError::TooManyCells`]: a channel flow needs about one cell per
/// particle (cells of R/16 × R/2 with R = 4.5Δx hold 0.6 of one), so 256 is
/// only exceeded by a particle flying off.
const MAX_CELLS_PER_PARTICLE: usize = 256;

/// Cells per kernel support R along axis 0, the axis a stencil row runs
/// along: the narrower the cells, the closer a row's scanned span is to the
/// chord of the support it crosses (in 2D with rows R/2 high, 1.37
/// candidates per neighbour at R/16, 1.42 at R/8, 1.52 at R/4).
pub const CELLS_PER_SUPPORT_ALONG_ROWS: usize = 16;

/// Cells per kernel support R along every other axis: the rows' height.
/// Lower rows trim the stencil closer to the support (1.25 candidates per
/// neighbour with rows R/4 high and cells R/8 wide) but cost more rows
/// per particle. Measured on the cylinder at D/Δx = 20 (`bench`, 1 thread,
/// 6–8 interleaved runs of each build, the fastest, as the machine's other
/// loads only slow a run down; µs per particle-step): R/16 × R/2 2.49–2.53
/// (two rounds), R/32 × R/2 2.57, R/8 × R/2 2.57–2.62, R/8 × R/4 2.82–2.84,
/// the full stencil of cells R/2 2.67–2.78.
pub const CELLS_PER_SUPPORT_ACROSS_ROWS: usize = 2;

/// The shortest period, in kernel supports, of a periodic axis. Above 2R
/// no particle meets a neighbour through two images; 2.5R leaves the
/// trimmed stencil (at most 2R/edge + 2 cells along a row, 2R/edge + 1
/// rows) room to visit each cell of the period once.
pub const MIN_PERIOD: f64 = 2.5;

/// Slack, in cell edges, of the trimmed stencil's bounds: round-off in a
/// particle's cell coordinate can then never drop a cell that holds a
/// neighbour (it may add one, whose candidates fail the distance test).
const CELL_SLACK: f64 = 1e-9;

/// Cells per kernel support along axis `d`.
const fn cells_per_support(d: usize) -> usize {
    if d == 0 {
        CELLS_PER_SUPPORT_ALONG_ROWS
    } else {
        CELLS_PER_SUPPORT_ACROSS_ROWS
    }
}

/// A dense cell grid over the particles' bounding box (or the period, on
/// periodic axes), filled by counting sort.
#[derive(Debug, Clone)]
pub struct CellGrid<const D: usize> {
    lower: Vector<D>,
    cell_size: Vector<D>,
    /// The kernel support R the grid was built for.
    radius: f64,
    /// Rows of the stencil on either side of a particle's own along each
    /// axis but 0: ⌈R / edge⌉.
    reach: [usize; D],
    dims: [usize; D],
    strides: [usize; D],
    periodic: [bool; D],
    period: Vector<D>,
    /// `cell_start[c]..cell_start[c + 1]` indexes `order` for cell c.
    cell_start: Vec<u32>,
    cell_of: Vec<u32>,
    /// Particle slots in cell order.
    order: Vec<u32>,
    /// Whether the particle arrays are in cell order, so that `order` is
    /// the identity ([`CellGrid::mark_sorted`]).
    sorted: bool,
    scratch: Vec<u32>,
}

impl<const D: usize> Default for CellGrid<D> {
    fn default() -> Self {
        Self {
            lower: Vector::zeros(),
            cell_size: Vector::zeros(),
            radius: 0.0,
            reach: [0; D],
            dims: [0; D],
            strides: [0; D],
            periodic: [false; D],
            period: Vector::zeros(),
            cell_start: Vec::new(),
            cell_of: Vec::new(),
            order: Vec::new(),
            sorted: false,
            scratch: Vec::new(),
        }
    }
}

impl<const D: usize> CellGrid<D> {
    /// Rebuilds the grid for `positions` and the kernel support `radius`,
    /// with cells of edge at least `radius` / [`CELLS_PER_SUPPORT_ALONG_ROWS`]
    /// along axis 0 and `radius` / [`CELLS_PER_SUPPORT_ACROSS_ROWS`] along the others.
    pub fn build(
        &mut self,
        positions: &[Vector<D>],
        radius: f64,
        periodicity: &Periodicity<D>,
    ) -> Result<(), GridError> {
        self.layout(positions, radius, periodicity)?;
        self.sorted = false;
        self.cell_of.clear();
        self.cell_of.resize(positions.len(), 0);
        let lower = self.lower;
        let cell_size = self.cell_size;
        let dims = &self.dims;
        let strides = &self.strides;
        self.cell_of
            .par_iter_mut()
            .zip(positions.par_iter())
            .for_each(|(c, x)| {
                let mut flat = 0;
                for d in 0..D {
                    let k = ((x[d] - lower[d]) / cell_size[d]).floor();
                    let k = (k.max(0.0) as usize).min(dims[d] - 1);
                    flat += k * strides[d];
                }
                *c = flat as u32;
            });
        self.counting_sort();
        Ok(())
    }

    fn layout(
        &mut self,
        positions: &[Vector<D>],
        radius: f64,
        periodicity: &Periodicity<D>,
    ) -> Result<(), GridError> {
        let (lo, hi) = bounds(positions).ok_or_else(|| GridError::NonFinitePosition {
            index: positions
                .par_iter()
                .position_first(|x| !x.iter().all(|v| v.is_finite()))
                .expect("a position that is not finite"),
        })?;
        self.radius = radius;
        for d in 0..D {
            let per_support = cells_per_support(d) as f64;
            if periodicity.periodic[d] {
                let period = periodicity.upper[d] - periodicity.lower[d];
                if period < MIN_PERIOD * radius {
                    return Err(GridError::PeriodTooShort {
                        axis: d,
                        period,
                        radius,
                    });
                }
                let n = (period * per_support / radius).floor() as usize;
                self.lower[d] = periodicity.lower[d];
                self.cell_size[d] = period / n as f64;
                self.period[d] = period;
                self.dims[d] = n;
                self.periodic[d] = true;
            } else {
                let (a, b) = if positions.is_empty() {
                    (0.0, 0.0)
                } else {
                    (lo[d], hi[d])
                };
                let edge = radius / per_support;
                let n = ((b - a) / edge).floor() as usize + 1;
                self.lower[d] = a;
                self.cell_size[d] = edge;
                self.period[d] = 0.0;
                self.dims[d] = n;
                self.periodic[d] = false;
            }
            self.reach[d] = (radius / self.cell_size[d]).ceil() as usize;
        }
        let cells: usize = self.dims.iter().product();
        if cells > MAX_CELLS_PER_PARTICLE * positions.len().max(1024) {
            return Err(GridError::TooManyCells {
                cells,
                particles: positions.len(),
            });
        }
        // Axis 0 varies fastest.
        let mut stride = 1;
        for d in 0..D {
            self.strides[d] = stride;
            stride *= self.dims[d];
        }
        Ok(())
    }

    /// Stable counting sort of the particle slots by cell.
    fn counting_sort(&mut self) {
        let cells: usize = self.dims.iter().product();
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.clear();
        self.order.resize(self.cell_of.len(), 0);
        let next = &mut self.scratch;
        next.clear();
        next.extend_from_slice(&self.cell_start);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut next[c as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// The particle slots in cell order: the permutation that sorts particles by cell.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Records that the particle arrays were permuted by [`CellGrid::order`],
    /// so that slot k now holds the k-th particle in cell order.
    pub fn mark_sorted(&mut self) {
        let Self {
            order,
            cell_of,
            scratch,
            ..
        } = self;
        scratch.clear();
        scratch.extend(order.iter().map(|&i| cell_of[i as usize]));
        std::mem::swap(cell_of, scratch);
        for (k, slot) in order.iter_mut().enumerate() {
            *slot = k as u32;
        }
        self.sorted = true;
    }

    /// Calls `visit(range, shift)` for the cells within the support R of a
    /// particle at `x` in cell `cell`, with the range of `order` they hold
    /// and their periodic image offset, in the order of the cells (axis 0
    /// fastest).
    ///
    /// A row of cells along axis 0 is visited if its band (along the other
    /// axes) lies within R of `x`, at gap g; along axis 0 only its cells that
    /// meet the chord [x₀ − c, x₀ + c], c = √(R² − g²), and those form one
    /// contiguous run of `order` (two or three where it wraps a period, one
    /// per image). Every particle within R of `x` is in a visited cell.
    /// `rows` is scratch space ([`CellGrid::stencil_rows`]).
    #[inline]
    fn for_each_stencil_run(
        &self,
        x: &Vector<D>,
        cell: u32,
        rows: &mut Vec<StencilRow<D>>,
        mut visit: impl FnMut(std::ops::Range<usize>, &Vector<D>),
    ) {
        self.stencil_rows(x, cell, rows);
        for row in rows.iter_mut() {
            self.visit_row_span(row.start, row.first, row.last, &mut row.shift, &mut visit);
        }
    }

    /// The rows of the stencil of a particle at `x` in cell `cell` that
    /// meet its support, each with its span of cells along axis 0 (those
    /// that meet the chord), written to `rows`. All are found before any is
    /// scanned, so that the square roots of their chords overlap instead of
    /// each waiting for the scan of the row before (perf: the chord's square
    /// root and division were the stencil's hottest instructions).
    #[inline(always)]
    fn stencil_rows(&self, x: &Vector<D>, cell: u32, rows: &mut Vec<StencilRow<D>>) {
        rows.clear();
        let coord: [usize; D] = std::array::from_fn(|d| (cell as usize / self.strides[d]) % self.dims[d]);
        // Where x lies in its cell, in cell edges (clamped: a particle the
        // grid clamped into an end cell is searched from that cell).
        let within: [f64; D] = std::array::from_fn(|d| {
            ((x[d] - self.lower[d]) / self.cell_size[d] - coord[d] as f64).clamp(0.0, 1.0)
        });
        let r2 = self.radius * self.radius;
        // The row's offset along each axis but 0, counted like an odometer
        // (axis 1 fastest); `offset[0]` is unused.
        let mut offset: [isize; D] = std::array::from_fn(|d| -(self.reach[d] as isize));
        loop {
            if let Some(mut row) = self.row_within_support(&coord, &within, &offset, r2) {
                let half_chord = (r2 - row.gap_squared).sqrt() / self.cell_size[0] + CELL_SLACK;
                let centre = coord[0] as f64 + within[0];
                row.first = floor_to_isize(centre - half_chord);
                row.last = floor_to_isize(centre + half_chord);
                rows.push(row);
            }
            let mut d = 1;
            loop {
                if d == D {
                    return;
                }
                offset[d] += 1;
                if offset[d] <= self.reach[d] as isize {
                    break;
                }
                offset[d] = -(self.reach[d] as isize);
                d += 1;
            }
        }
    }

    /// The row of cells `offset` away from cell `coord` along each axis but
    /// 0, seen from the point `within` that cell; none if its band is R or
    /// more away or it lies past a non-periodic end.
    #[inline(always)]
    fn row_within_support(
        &self,
        coord: &[usize; D],
        within: &[f64; D],
        offset: &[isize; D],
        r2: f64,
    ) -> Option<StencilRow<D>> {
        let mut row = StencilRow {
            start: 0,
            first: 0,
            last: 0,
            shift: Vector::zeros(),
            gap_squared: 0.0,
        };
        for d in 1..D {
            let gap = band_gap(offset[d], within[d]) * self.cell_size[d];
            row.gap_squared += gap * gap;
            if row.gap_squared >= r2 {
                return None;
            }
            let (k, image) = self.neighbour_cell(d, coord[d], offset[d])?;
            row.start += k * self.strides[d];
            row.shift[d] = image;
        }
        Some(row)
    }

    /// Visits the cells `first..=last` along axis 0 of the row starting at
    /// flat index `row`: clipped to the grid, or on a periodic axis split
    /// into the runs of each image, left to right.
    #[inline(always)]
    fn visit_row_span(
        &self,
        row: usize,
        first: isize,
        last: isize,
        shift: &mut Vector<D>,
        visit: &mut impl FnMut(std::ops::Range<usize>, &Vector<D>),
    ) {
        let n = self.dims[0] as isize;
        let mut run = |a: isize, b: isize, image: f64| {
            if a <= b {
                let start = self.cell_start[row + a as usize] as usize;
                let end = self.cell_start[row + b as usize + 1] as usize;
                if start < end {
                    shift[0] = image;
                    visit(start..end, shift);
                }
            }
        };
        if self.periodic[0] {
            let period = self.period[0];
            run(first.max(-n) + n, last.min(-1) + n, -period);
            run(first.max(0), last.min(n - 1), 0.0);
            run(first.max(n) - n, last.min(2 * n - 1) - n, period);
        } else {
            run(first.max(0), last.min(n - 1), 0.0);
        }
    }

    /// The cell `offset` (at most a period) away from cell coordinate `k` along
    /// axis `d`, with the periodic image offset to add to its positions; none
    /// past a non-periodic end.
    #[inline(always)]
    fn neighbour_cell(&self, d: usize, k: usize, offset: isize) -> Option<(usize, f64)> {
        let k = k as isize + offset;
        let n = self.dims[d] as isize;
        if (0..n).contains(&k) {
            Some((k as usize, 0.0))
        } else if !self.periodic[d] {
            None
        } else if k < 0 {
            Some(((k + n) as usize, -self.period[d]))
        } else {
            Some(((k - n) as usize, self.period[d]))
        }
    }
}

/// The componentwise least and greatest of `positions` (±∞ for none), in
/// parallel (min and max are exact in any order); None if any is not finite.
fn bounds<const D: usize>(positions: &[Vector<D>]) -> Option<(Vector<D>, Vector<D>)> {
    let empty = || {
        (
            Vector::<D>::repeat(f64::INFINITY),
            Vector::<D>::repeat(f64::NEG_INFINITY),
            true,
        )
    };
    let (lo, hi, finite) = positions
        .par_iter()
        .fold(empty, |(lo, hi, finite), x| {
            (lo.inf(x), hi.sup(x), finite && x.iter().all(|v| v.is_finite()))
        })
        .reduce(empty, |(a, b, f), (c, d, g)| (a.inf(&c), b.sup(&d), f && g));
    finite.then_some((lo, hi))
}

/// ⌊v⌋ for |v| < 2^52, without the call to libm that `f64::floor`
/// compiles to on x86-64 without SSE4.1 (a third of the stencil's set-up).
#[inline(always)]
fn floor_to_isize(v: f64) -> isize {
    let toward_zero = v as isize;
    toward_zero - ((toward_zero as f64) > v) as isize
}

/// A row of cells along axis 0 in a particle's stencil.
#[derive(Debug, Clone, Copy)]
struct StencilRow<const D: usize> {
    /// Flat index of the row's cell at axis-0 coordinate 0.
    start: usize,
    /// The row's first and last cells (axis-0 coordinates, unclipped) that
    /// meet the support's chord.
    first: isize,
    last: isize,
    /// Periodic image offset of the row's cells (axis 0's set per run).
    shift: Vector<D>,
    /// Squared gap between the row's band and the particle.
    gap_squared: f64,
}

/// The gap, in cell edges, between a point `within` ∈ [0, 1] of its cell
/// and the cell `offset` cells away along the same axis (0 for its own),
/// less [`CELL_SLACK`].
#[inline(always)]
fn band_gap(offset: isize, within: f64) -> f64 {
    let gap = match offset {
        0 => 0.0,
        o if o > 0 => o as f64 - within,
        o => (-o - 1) as f64 + within,
    };
    (gap - CELL_SLACK).max(0.0)
}

/// One interacting pair (i, j) as seen from particle i.
///
/// 40 bytes in 2D: the passes stream through the pairs, so only what they
/// cannot recompute cheaply is stored (|r_ij| and ∇_i W_ij = r_ij (dW/dr)/r
/// follow from r_ij and the stored factor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair<const D: usize> {
    /// Slot of the neighbour j.
    pub j: u32,
    /// W_ij.
    pub w: f64,
    /// (dW/dr)/r at |r_ij|, so that ∇_i W_ij = r_ij · this.
    pub gradient_factor: f64,
    /// r_ij = r_i − r_j (minimum image).
    pub r_ij: Vector<D>,
}

impl<const D: usize> Pair<D> {
    /// ∇_i W_ij.
    #[inline(always)]
    pub fn grad_w(&self) -> Vector<D> {
        self.r_ij * self.gradient_factor
    }

    /// |r_ij|².
    #[inline(always)]
    pub fn distance_squared(&self) -> f64 {
        self.r_ij.norm_squared()
    }

    /// |r_ij|.
    #[inline(always)]
    pub fn distance(&self) -> f64 {
        self.distance_squared().sqrt()
    }
}

/// A neighbour candidate within R of particle i, before its kernel values.
#[derive(Debug, Clone, Copy)]
struct Candidate<const D: usize> {
    j: u32,
    r_ij: Vector<D>,
}

impl<const D: usize> Default for Candidate<D> {
    fn default() -> Self {
        Self {
            j: 0,
            r_ij: Vector::zeros(),
        }
    }
}

/// The pairs of [`BLOCK`] consecutive particles, filled by one task.
#[derive(Debug, Clone, Default)]
struct Block<const D: usize> {
    /// First particle slot of the block.
    first: usize,
    /// `starts[k]..starts[k + 1]` indexes the pairs of particle `first + k`.
    starts: Vec<u32>,
    /// Whether the pairs of particle `first + k` are stored (see
    /// [`NeighbourList::build_where`]).
    held: Vec<bool>,
    pairs: Vec<Pair<D>>,
    former: PairFormer<D>,
}

/// Forms the pairs of one particle at a time: the particles of its stencil
/// within R packed first, then their kernel values, in cell order.
///
/// The scan packs without a branch (the slot advances only for those within
/// R; about a quarter of the trimmed stencil's candidates lie outside the
/// support, and a branch on them mispredicts), then evaluates the kernel on
/// the packed ones only.
#[derive(Debug, Clone, Default)]
struct PairFormer<const D: usize> {
    /// Every particle of the stencil, those within R packed first.
    candidates: Vec<Candidate<D>>,
    /// W and (dW/dr)/r of the packed candidates, one array each.
    kernel_values: KernelValues,
    /// The stencil's rows ([`CellGrid::for_each_stencil_run`]).
    rows: Vec<StencilRow<D>>,
}

impl<const D: usize> PairFormer<D> {
    /// Appends the pairs of particle `i` to `out`.
    #[inline(always)]
    fn append<K: Kernel>(
        &mut self,
        grid: &CellGrid<D>,
        positions: &[Vector<D>],
        kernel: &ScaledKernel<K, D>,
        i: usize,
        out: &mut Vec<Pair<D>>,
    ) {
        let r2 = kernel.radius_squared();
        let Self { candidates, rows, .. } = self;
        let x_i = positions[i];
        let mut n = 0;
        grid.for_each_stencil_run(&x_i, grid.cell_of[i], rows, |range, shift| {
            if candidates.len() < n + range.len() {
                candidates.resize(n + range.len(), Candidate::default());
            }
            let centre = Centre {
                i,
                x_i,
                shift: *shift,
                r2,
            };
            n = if grid.sorted {
                // Slot k holds the k-th particle in cell order: no lookup.
                let slots = (range.start as u32..range.end as u32).zip(&positions[range]);
                centre.pack(slots, candidates, n)
            } else {
                let slots = grid.order[range].iter().map(|&j| (j, &positions[j as usize]));
                centre.pack(slots, candidates, n)
            };
        });
        self.emit(n, kernel, out);
    }

    /// Appends to `out` the pairs of particle `i` recorded by an earlier
    /// pass on the same positions: its neighbours `js` in their order, with
    /// their image codes `images` (empty without a periodic axis,
    /// [`PairRecord`]). r_ij is computed as the scan computes it, so the
    /// pairs are those the scan would form, bit for bit.
    #[inline(always)]
    fn replay<K: Kernel>(
        &mut self,
        shifts: &ImageShifts<D>,
        positions: &[Vector<D>],
        kernel: &ScaledKernel<K, D>,
        i: usize,
        (js, images): (&[u32], &[u8]),
        out: &mut Vec<Pair<D>>,
    ) {
        if self.candidates.len() < js.len() {
            self.candidates.resize(js.len(), Candidate::default());
        }
        let x_i = positions[i];
        let slots = self.candidates.iter_mut().zip(js);
        if images.is_empty() {
            let shift = Vector::<D>::zeros();
            for (c, &j) in slots {
                *c = Candidate {
                    j,
                    r_ij: x_i - (positions[j as usize] + shift),
                };
            }
        } else {
            for ((c, &j), &code) in slots.zip(images) {
                *c = Candidate {
                    j,
                    r_ij: x_i - (positions[j as usize] + shifts.of(code)),
                };
            }
        }
        self.emit(js.len(), kernel, out);
    }

    /// Evaluates the kernel on the first `n` candidates and appends their pairs to `out`.
    #[inline(always)]
    fn emit<K: Kernel>(&mut self, n: usize, kernel: &ScaledKernel<K, D>, out: &mut Vec<Pair<D>>) {
        let Self {
            candidates,
            kernel_values,
            ..
        } = self;
        kernel_values.evaluate(&candidates[..n], kernel);
        let values = kernel_values.value.iter().zip(&kernel_values.gradient_factor);
        out.extend(
            candidates[..n]
                .iter()
                .zip(values)
                .map(|(c, (&w, &gradient_factor))| Pair {
                    j: c.j,
                    w,
                    gradient_factor,
                    r_ij: c.r_ij,
                }),
        );
    }
}

/// The periodic image shifts a pair can carry, by code: each axis's shift
/// is −P, 0 or +P (code digit 0, 1, 2 in base 3, axis 0 the lowest), 0 on
/// an axis that is not periodic: exactly the values the scan adds
/// ([`CellGrid::for_each_stencil_run`]).
#[derive(Debug, Clone, Copy)]
struct ImageShifts<const D: usize> {
    period: Vector<D>,
    periodic: [bool; D],
}

impl<const D: usize> ImageShifts<D> {
    fn of_grid(grid: &CellGrid<D>) -> Self {
        Self {
            period: grid.period,
            periodic: grid.periodic,
        }
    }

    /// Whether any axis is periodic (otherwise every shift is zero and no code is kept).
    fn any(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// The code of the shift that the scan added to x_j for the pair r_ij.
    #[inline(always)]
    fn code(&self, x_i: &Vector<D>, x_j: &Vector<D>, r_ij: &Vector<D>) -> u8 {
        let mut code = 0;
        let mut place = 1;
        for d in 0..D {
            let digit = if !self.periodic[d] {
                1
            } else {
                // x_i − x_j − r_ij is the shift, to round-off.
                let shift = x_i[d] - x_j[d] - r_ij[d];
                1 + (shift > 0.5 * self.period[d]) as u8 - (shift < -0.5 * self.period[d]) as u8
            };
            code += digit * place;
            place *= 3;
        }
        code
    }

    /// The shift of `code`.
    #[inline(always)]
    fn of(&self, code: u8) -> Vector<D> {
        let mut rest = code;
        Vector::<D>::from_fn(|d, _| {
            let digit = rest % 3;
            rest /= 3;
            match digit {
                0 => -self.period[d],
                2 => self.period[d],
                _ => 0.0,
            }
        })
    }
}

/// The neighbours of one task's particles as a pass formed them
/// ([`StreamMode::ScanAndRecord`]), for the next pass on the same positions
/// ([`StreamMode::Replay`]): 4 bytes a pair (5 with a periodic axis) instead of
/// the pair's 40.
#[derive(Debug, Clone, Default)]
struct PairRecord {
    /// `starts[k]..starts[k + 1]` indexes the neighbours of the task's k-th particle.
    starts: Vec<u32>,
    /// Whether the task's k-th particle was recorded.
    held: Vec<bool>,
    neighbours: Vec<u32>,
    /// The image code of each neighbour ([`ImageShifts`]); empty without a periodic axis.
    images: Vec<u8>,
}

impl PairRecord {
    fn clear(&mut self) {
        self.starts.clear();
        self.starts.push(0);
        self.held.clear();
        self.neighbours.clear();
        self.images.clear();
    }

    /// Records the `pairs` of particle `i`, or that it has none (`pairs` = none).
    fn push<const D: usize>(
        &mut self,
        shifts: &ImageShifts<D>,
        positions: &[Vector<D>],
        i: usize,
        pairs: Option<&[Pair<D>]>,
    ) {
        if let Some(pairs) = pairs {
            self.neighbours.extend(pairs.iter().map(|p| p.j));
            if shifts.any() {
                let x_i = &positions[i];
                self.images.extend(
                    pairs
                        .iter()
                        .map(|p| shifts.code(x_i, &positions[p.j as usize], &p.r_ij)),
                );
            }
        }
        self.held.push(pairs.is_some());
        self.starts.push(self.neighbours.len() as u32);
    }

    /// The neighbours and image codes of the task's k-th particle.
    ///
    /// # Panics
    ///
    /// If it was not recorded.
    fn of(&self, k: usize) -> (&[u32], &[u8]) {
        assert!(
            self.held.get(k).copied().unwrap_or(false),
            "particle {k} of its task was not recorded by the pass before (StreamMode::Replay)"
        );
        let range = self.starts[k] as usize..self.starts[k + 1] as usize;
        let images = if self.images.is_empty() {
            &self.images[..]
        } else {
            &self.images[range.clone()]
        };
        (&self.neighbours[range], images)
    }
}

/// Particle i seen from one run of its stencil, whose positions take `shift`.
struct Centre<const D: usize> {
    i: usize,
    x_i: Vector<D>,
    shift: Vector<D>,
    /// R².
    r2: f64,
}

impl<const D: usize> Centre<D> {
    /// Writes every `(j, x_j)` of `slots` to `candidates` from index `n` on,
    /// advancing past those within R of i (other than i itself), and
    /// returns the new count.
    #[inline(always)]
    fn pack<'a>(
        &self,
        slots: impl Iterator<Item = (u32, &'a Vector<D>)>,
        candidates: &mut [Candidate<D>],
        mut n: usize,
    ) -> usize {
        for (j, x_j) in slots {
            let r_ij = self.x_i - (x_j + self.shift);
            candidates[n] = Candidate { j, r_ij };
            // `&`, not `&&`: both tests evaluated, so no branch.
            n += ((r_ij.norm_squared() < self.r2) & (j as usize != self.i)) as usize;
        }
        n
    }
}

/// The kernel values of one particle's packed candidates as plain arrays of
/// f64, so that their loop compiles to vector instructions.
#[derive(Debug, Clone, Default)]
struct KernelValues {
    distance: Vec<f64>,
    value: Vec<f64>,
    gradient_factor: Vec<f64>,
}

impl KernelValues {
    /// Evaluates the kernel at the distances of `candidates`.
    #[inline(always)]
    fn evaluate<K: Kernel, const D: usize>(
        &mut self,
        candidates: &[Candidate<D>],
        kernel: &ScaledKernel<K, D>,
    ) {
        let n = candidates.len();
        self.distance.clear();
        self.distance.extend(candidates.iter().map(|c| c.r_ij.norm()));
        self.value.resize(n, 0.0);
        self.gradient_factor.resize(n, 0.0);
        for ((r, w), g) in self
            .distance
            .iter()
            .zip(&mut self.value)
            .zip(&mut self.gradient_factor)
        {
            (*w, *g) = kernel.value_and_gradient_factor(*r);
        }
    }
}

/// The neighbours of every particle within R (excluding itself).
///
/// Particles are processed in blocks, each filled by one task in a single
/// scan of the cells, so that the list is the same on any number of threads
/// and no counting pass is needed.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList<const D: usize> {
    blocks: Vec<Block<D>>,
    len: usize,
}

/// Particles per parallel task.
const BLOCK: usize = 256;

impl<const D: usize> NeighbourList<D> {
    /// Rebuilds the list for `positions` from a grid built on the same
    /// positions ([`CellGrid::build`]).
    pub fn build<K: Kernel>(
        &mut self,
        grid: &CellGrid<D>,
        positions: &[Vector<D>],
        kernel: &ScaledKernel<K, D>,
    ) {
        self.build_where(grid, positions, kernel, |_| true);
    }

    /// As [`NeighbourList::build`], storing the pairs only of the particles
    /// where `hold(i)`: [`NeighbourList::of`] panics for the others (whose
    /// pairs a [`PairStream`] forms instead), so that a pass cannot read an
    /// empty list where pairs exist.
    pub fn build_where<K: Kernel>(
        &mut self,
        grid: &CellGrid<D>,
        positions: &[Vector<D>],
        kernel: &ScaledKernel<K, D>,
        hold: impl Fn(usize) -> bool + Sync,
    ) {
        let n = positions.len();
        self.len = n;
        self.blocks.resize_with(n.div_ceil(BLOCK), Block::default);
        self.blocks.par_iter_mut().enumerate().for_each(|(b, block)| {
            block.first = b * BLOCK;
            block.fill(grid, positions, kernel, (block.first + BLOCK).min(n), &hold);
        });
    }

    /// The list for `positions` on its own grid: for analysis outside a run.
    pub fn for_positions<K: Kernel>(
        positions: &[Vector<D>],
        kernel: &ScaledKernel<K, D>,
        periodicity: &Periodicity<D>,
    ) -> Result<Self, GridError> {
        let mut grid = CellGrid::default();
        grid.build(positions, kernel.radius(), periodicity)?;
        let mut list = Self::default();
        list.build(&grid, positions, kernel);
        Ok(list)
    }

    /// The neighbours of particle i, in cell order.
    ///
    /// # Panics
    ///
    /// If the list was built without the pairs of particle i
    /// ([`NeighbourList::build_where`]).
    #[inline]
    pub fn of(&self, i: usize) -> &[Pair<D>] {
        let block = &self.blocks[i / BLOCK];
        let k = i - block.first;
        assert!(
            block.held[k],
            "the pairs of particle {i} were not stored (NeighbourList::build_where)"
        );
        &block.pairs[block.starts[k] as usize..block.starts[k + 1] as usize]
    }

    /// Number of particles the list was built for.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the list covers no particle.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Total number of (directed) pairs.
    pub fn pair_count(&self) -> usize {
        self.blocks.iter().map(|b| b.pairs.len()).sum()
    }
}

impl<const D: usize> Block<D> {
    /// Forms and stores the pairs of every particle `first..end` where `hold` says so.
    fn fill<K: Kernel>(
        &mut self,
        grid: &CellGrid<D>,
        positions: &[Vector<D>],
        kernel: &ScaledKernel<K, D>,
        end: usize,
        hold: &(impl Fn(usize) -> bool + Sync),
    ) {
        let Block {
            first,
            starts,
            held,
            pairs,
            former,
        } = self;
        starts.clear();
        starts.push(0);
        held.clear();
        pairs.clear();
        for i in *first..end {
            let keep = hold(i);
            if keep {
                former.append(grid, positions, kernel, i, pairs);
            }
            held.push(keep);
            starts.push(pairs.len() as u32);
        }
    }
}

/// Where a streamed pass forms its pairs: the cell grid built on the current
/// positions, the kernel, and the stream's reusable buffers.
pub struct FormedPairs<'a, K: Kernel, const D: usize> {
    /// The grid, on the positions of the evaluation.
    pub grid: &'a CellGrid<D>,
    /// The kernel of the evaluation.
    pub kernel: &'a ScaledKernel<K, D>,
    /// The buffers the pairs are formed in.
    pub stream: &'a mut PairStream<D>,
    /// How the pairs are found: by scanning the cells, or from the
    /// neighbours the pass before recorded.
    pub mode: StreamMode,
}

/// How a [`FormedPairs`] pass finds each particle's neighbours.
///
/// The second pass of an evaluation (the rates after the renormalization)
/// runs on the positions of the first, so the first may record each
/// particle's neighbours (4 bytes a pair, 5 with a periodic axis, against
/// the pair's 40) and the second form the same pairs from them without the
/// cell scan: the stencil and the distance test of about 1.4 candidates a
/// pair, about a third of a step by perf before this existed. r_ij is
/// computed as the scan computes it, so the pairs are the same bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamMode {
    /// Scans the cells.
    Scan,
    /// Scans the cells and records each particle's neighbours for the next pass.
    ScanAndRecord,
    /// Forms the pairs from the neighbours the pass before recorded, on the
    /// same positions.
    ///
    /// # Panics
    ///
    /// If the stream's last pass did not record, or was over another number
    /// of particles, or a particle it did not record is wanted. A record
    /// serves the one pass after it.
    Replay,
}

/// Where a pass gets each particle's pairs: a stored [`NeighbourList`] or
/// pairs formed on the fly ([`FormedPairs`]), the same pairs in the same
/// order either way, so that one pass serves both and gives the same sums
/// bit for bit.
pub trait PairSource<const D: usize> {
    /// Calls `visit(i, pairs of i, &mut first[i], &mut second[i])` for every
    /// particle `i` at `positions` where `wanted(i)`; both outputs have one
    /// entry per particle.
    fn for_each_into_two<A: Send, B: Send>(
        &mut self,
        positions: &[Vector<D>],
        first: &mut [A],
        second: &mut [B],
        wanted: impl Fn(usize) -> bool + Sync,
        visit: impl Fn(usize, &[Pair<D>], &mut A, &mut B) + Sync,
    );

    /// As [`PairSource::for_each_into_two`] with one output per particle.
    fn for_each<T: Send>(
        &mut self,
        positions: &[Vector<D>],
        out: &mut [T],
        wanted: impl Fn(usize) -> bool + Sync,
        visit: impl Fn(usize, &[Pair<D>], &mut T) + Sync,
    ) {
        // A vector of () holds no memory.
        let mut nothing = vec![(); out.len()];
        self.for_each_into_two(positions, out, &mut nothing, wanted, |i, pairs, a, _| {
            visit(i, pairs, a)
        });
    }
}

impl<const D: usize> PairSource<D> for &NeighbourList<D> {
    fn for_each_into_two<A: Send, B: Send>(
        &mut self,
        positions: &[Vector<D>],
        first: &mut [A],
        second: &mut [B],
        wanted: impl Fn(usize) -> bool + Sync,
        visit: impl Fn(usize, &[Pair<D>], &mut A, &mut B) + Sync,
    ) {
        assert_eq!(first.len(), positions.len(), "one output per particle");
        assert_eq!(second.len(), positions.len(), "one output per particle");
        let list = &**self;
        first
            .par_iter_mut()
            .zip(second.par_iter_mut())
            .enumerate()
            .for_each(|(i, (a, b))| {
                if wanted(i) {
                    visit(i, list.of(i), a, b);
                }
            });
    }
}

impl<K: Kernel, const D: usize> PairSource<D> for FormedPairs<'_, K, D> {
    fn for_each_into_two<A: Send, B: Send>(
        &mut self,
        positions: &[Vector<D>],
        first: &mut [A],
        second: &mut [B],
        wanted: impl Fn(usize) -> bool + Sync,
        visit: impl Fn(usize, &[Pair<D>], &mut A, &mut B) + Sync,
    ) {
        let pass = StreamPass {
            grid: self.grid,
            kernel: self.kernel,
            mode: self.mode,
        };
        self.stream
            .for_each_into_two(pass, positions, first, second, wanted, visit);
    }
}

/// What one pass of a [`PairStream`] forms its pairs with.
struct StreamPass<'a, K: Kernel, const D: usize> {
    grid: &'a CellGrid<D>,
    kernel: &'a ScaledKernel<K, D>,
    mode: StreamMode,
}

/// One task's buffers in a [`PairStream`].
#[derive(Debug, Clone, Default)]
struct StreamTask<const D: usize> {
    former: PairFormer<D>,
    pairs: Vec<Pair<D>>,
    record: PairRecord,
}

impl<const D: usize> StreamTask<D> {
    /// Visits the wanted particles `first..first + outputs' length` with their pairs.
    fn visit<K: Kernel, A, B>(
        &mut self,
        pass: &StreamPass<'_, K, D>,
        positions: &[Vector<D>],
        (first, outputs): (usize, (&mut [A], &mut [B])),
        wanted: &impl Fn(usize) -> bool,
        visit: &impl Fn(usize, &[Pair<D>], &mut A, &mut B),
    ) {
        let Self {
            former,
            pairs,
            record,
        } = self;
        let shifts = ImageShifts::of_grid(pass.grid);
        if pass.mode == StreamMode::ScanAndRecord {
            record.clear();
        }
        for (k, (a, b)) in outputs.0.iter_mut().zip(outputs.1.iter_mut()).enumerate() {
            let i = first + k;
            if !wanted(i) {
                if pass.mode == StreamMode::ScanAndRecord {
                    record.push(&shifts, positions, i, None);
                }
                continue;
            }
            pairs.clear();
            match pass.mode {
                StreamMode::Scan => former.append(pass.grid, positions, pass.kernel, i, pairs),
                StreamMode::ScanAndRecord => {
                    former.append(pass.grid, positions, pass.kernel, i, pairs);
                    record.push(&shifts, positions, i, Some(pairs));
                }
                StreamMode::Replay => former.replay(&shifts, positions, pass.kernel, i, record.of(k), pairs),
            }
            visit(i, pairs, a, b);
        }
    }
}

/// The pairs of each particle formed when it is visited and never stored:
/// for a pass that reads each particle's pairs once, so that they are read
/// back from the first-level cache instead of a list in memory (40 bytes a
/// pair, 64 pairs a particle with the quintic spline at h = 1.5Δx).
///
/// The pairs come in the order of [`NeighbourList::of`], so a sum over them
/// is bit for bit that over the stored list, on any number of threads.
#[derive(Debug, Clone, Default)]
pub struct PairStream<const D: usize> {
    /// One former, pair buffer and record per task of [`BLOCK`] particles,
    /// kept between passes so that no pass allocates once they have grown.
    tasks: Vec<StreamTask<D>>,
    /// The particle count of the last pass if it recorded, for the one replay it serves.
    recorded: Option<usize>,
}

impl<const D: usize> PairStream<D> {
    /// Calls `visit(i, pairs of i, &mut first[i], &mut second[i])` for every
    /// particle `i` where `wanted(i)`, with the pass's grid built on the same
    /// `positions` ([`CellGrid::build`]); both outputs have one entry per
    /// particle (through [`FormedPairs`], a [`PairSource`]).
    fn for_each_into_two<K: Kernel, A: Send, B: Send>(
        &mut self,
        pass: StreamPass<'_, K, D>,
        positions: &[Vector<D>],
        first: &mut [A],
        second: &mut [B],
        wanted: impl Fn(usize) -> bool + Sync,
        visit: impl Fn(usize, &[Pair<D>], &mut A, &mut B) + Sync,
    ) {
        assert_eq!(first.len(), positions.len(), "one output per particle");
        assert_eq!(second.len(), positions.len(), "one output per particle");
        let recorded = self.recorded.take();
        if pass.mode == StreamMode::Replay {
            assert_eq!(
                recorded,
                Some(positions.len()),
                "StreamMode::Replay needs the pass before, over the same particles, to have recorded"
            );
        }
        self.tasks
            .resize_with(positions.len().div_ceil(BLOCK), Default::default);
        first
            .par_chunks_mut(BLOCK)
            .zip(second.par_chunks_mut(BLOCK))
            .zip(self.tasks.par_iter_mut())
            .enumerate()
            .for_each(|(b, (outputs, task))| {
                task.visit(&pass, positions, (b * BLOCK, outputs), &wanted, &visit);
            });
        if pass.mode == StreamMode::ScanAndRecord {
            self.recorded = Some(positions.len());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::WendlandC2;
    use crate::random::SplitMix64;

    fn brute_force<const D: usize>(
        x: &[Vector<D>],
        radius: f64,
        p: &Periodicity<D>,
    ) -> Vec<Vec<(u32, Vector<D>)>> {
        (0..x.len())
            .map(|i| {
                let mut v: Vec<_> = (0..x.len())
                    .filter(|&j| j != i)
                    .map(|j| (j as u32, p.separation(&x[i], &x[j])))
                    .filter(|(_, r)| r.norm_squared() < radius * radius)
                    .collect();
                v.sort_by_key(|e| e.0);
                v
            })
            .collect()
    }

    /// Checks the list on `x` as given and on `x` sorted by cell (where the
    /// stencil reads the positions without the grid's order).
    fn check_against_brute_force<const D: usize>(x: &[Vector<D>], h: f64, p: &Periodicity<D>) {
        let kernel = ScaledKernel::<WendlandC2, D>::new(h);
        let mut grid = CellGrid::default();
        grid.build(x, kernel.radius(), p).unwrap();
        check_list_against_brute_force(x, &grid, &kernel, p);
        let sorted: Vec<Vector<D>> = grid.order().iter().map(|&k| x[k as usize]).collect();
        grid.mark_sorted();
        check_list_against_brute_force(&sorted, &grid, &kernel, p);
    }

    fn check_list_against_brute_force<const D: usize>(
        x: &[Vector<D>],
        grid: &CellGrid<D>,
        kernel: &ScaledKernel<WendlandC2, D>,
        p: &Periodicity<D>,
    ) {
        let mut list = NeighbourList::default();
        list.build(grid, x, kernel);
        let expected = brute_force(x, kernel.radius(), p);
        let mut total = 0;
        for (i, exp) in expected.iter().enumerate() {
            let mut got: Vec<_> = list.of(i).iter().map(|q| (q.j, q.r_ij)).collect();
            got.sort_by_key(|e| e.0);
            assert_eq!(got.len(), exp.len(), "particle {i}: neighbour count");
            for (g, e) in got.iter().zip(exp) {
                assert_eq!(g.0, e.0, "particle {i}: neighbour set");
                assert!(
                    (g.1 - e.1).norm() < 1e-12,
                    "particle {i}: separation {} vs {}",
                    g.1,
                    e.1
                );
            }
            total += exp.len();
        }
        assert!(total > 0, "the test set must have pairs");
    }

    fn random_points<const D: usize>(n: usize, extent: f64, seed: u64) -> Vec<Vector<D>> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|_| Vector::<D>::from_fn(|_, _| rng.uniform() * extent))
            .collect()
    }

    #[test]
    fn matches_brute_force_on_random_points() {
        let x = random_points::<2>(800, 1.0, 1);
        check_against_brute_force(&x, 0.03, &Periodicity::none());
        let x3 = random_points::<3>(600, 1.0, 2);
        check_against_brute_force(&x3, 0.06, &Periodicity::none());
    }

    #[test]
    fn matches_brute_force_on_clustered_points() {
        let mut rng = SplitMix64::new(3);
        let centres = random_points::<2>(5, 1.0, 4);
        let x: Vec<Vector<2>> = (0..1000)
            .map(|k| {
                let c = centres[k % 5];
                c + Vector::<2>::new(rng.normal(), rng.normal()) * 0.01
            })
            .collect();
        check_against_brute_force(&x, 0.01, &Periodicity::none());
    }

    #[test]
    fn matches_brute_force_with_periodic_axes() {
        let x = random_points::<2>(900, 1.0, 5);
        let all = Periodicity::all(Vector::<2>::zeros(), Vector::<2>::repeat(1.0));
        check_against_brute_force(&x, 0.04, &all);
        let mut one = all;
        one.periodic = [true, false];
        check_against_brute_force(&x, 0.04, &one);
        // Exactly the stencil's five cells across the period (R = 0.38):
        // every image visited once.
        check_against_brute_force(&x, 0.19, &all);
        let x3 = random_points::<3>(700, 1.0, 6);
        let all3 = Periodicity::all(Vector::<3>::zeros(), Vector::<3>::repeat(1.0));
        check_against_brute_force(&x3, 0.07, &all3);
    }

    fn lattice(n: usize, dx: f64) -> Vec<Vector<2>> {
        (0..n * n)
            .map(|k| Vector::<2>::new((k % n) as f64 * dx, (k / n) as f64 * dx))
            .collect()
    }

    #[test]
    fn matches_brute_force_on_a_lattice_on_the_cell_edges() {
        // R = 4Δx: every lattice line along the rows and every other one
        // across them is a cell edge (R/16 along the rows, R/2 across), and
        // many neighbours lie exactly R/4, R/2, ... away.
        let x = lattice(30, 0.01);
        check_against_brute_force(&x, 0.02, &Periodicity::none());
        // Periodic, R = 3.99Δx: the period's 120 × 15 cells still have their
        // edges on lattice lines, and no neighbour lies at R itself, where
        // the two ways of forming a minimum image could round apart.
        let period = Periodicity::all(Vector::<2>::zeros(), Vector::<2>::repeat(0.3));
        check_against_brute_force(&x, 0.01995, &period);
    }

    #[test]
    fn the_trimmed_stencil_tests_few_more_candidates_than_neighbours() {
        // The quintic spline's support at h = 1.5Δx, R = 4.5Δx: about 64
        // neighbours, 1.37 candidates each by the module doc's estimate
        // (the full 5 × 5 stencil of cells R/2 would test 1.99).
        let dx = 0.01;
        let x = lattice(60, dx);
        let radius = 4.5 * dx;
        let mut grid = CellGrid::default();
        grid.build(&x, radius, &Periodicity::none()).unwrap();
        let (mut candidates, mut neighbours) = (0, 0);
        for (i, x_i) in x.iter().enumerate() {
            let interior = x_i.iter().all(|&c| (0.1..=0.49).contains(&c));
            if interior {
                grid.for_each_stencil_run(x_i, grid.cell_of[i], &mut Vec::new(), |range, _| {
                    candidates += range.len()
                });
                neighbours += x.iter().filter(|x_j| (*x_j - x_i).norm() < radius).count();
            }
        }
        let ratio = candidates as f64 / neighbours as f64;
        assert!((1.0..1.5).contains(&ratio), "{ratio} candidates per neighbour");
    }

    #[test]
    fn a_stream_forms_the_stored_pairs_in_their_order() {
        let x = random_points::<2>(900, 1.0, 9);
        let all = Periodicity::all(Vector::<2>::zeros(), Vector::<2>::repeat(1.0));
        let kernel = ScaledKernel::<WendlandC2, 2>::new(0.03);
        let mut grid = CellGrid::default();
        grid.build(&x, kernel.radius(), &all).unwrap();
        let mut list = NeighbourList::default();
        list.build(&grid, &x, &kernel);
        let mut stream = PairStream::default();
        // Scanned, scanned and recorded, then replayed (periodic: the
        // replay restores each pair's image shift).
        for mode in [StreamMode::Scan, StreamMode::ScanAndRecord, StreamMode::Replay] {
            let mut formed = vec![Vec::new(); x.len()];
            let mut pairs = FormedPairs {
                grid: &grid,
                kernel: &kernel,
                stream: &mut stream,
                mode,
            };
            pairs.for_each(
                &x,
                &mut formed,
                |i| i % 7 != 3,
                |_, pairs, out| *out = pairs.to_vec(),
            );
            for (i, pairs) in formed.iter().enumerate() {
                if i % 7 == 3 {
                    assert!(pairs.is_empty(), "{mode:?}: particle {i} was not wanted");
                } else {
                    assert_eq!(pairs.as_slice(), list.of(i), "{mode:?}: particle {i}");
                }
            }
        }
        let across_the_period = (0..x.len())
            .flat_map(|i| list.of(i).iter().map(move |p| (i, p)))
            .filter(|(i, p)| (x[*i] - x[p.j as usize] - p.r_ij).norm() > 0.5)
            .count();
        assert!(
            across_the_period > 100,
            "{across_the_period} pairs across the period"
        );
        assert!(list.pair_count() > 10 * x.len());
    }

    #[test]
    fn a_list_built_where_holds_the_pairs_of_those_particles_only() {
        let x = random_points::<2>(600, 1.0, 10);
        let kernel = ScaledKernel::<WendlandC2, 2>::new(0.04);
        let mut grid = CellGrid::default();
        grid.build(&x, kernel.radius(), &Periodicity::none()).unwrap();
        let (mut every, mut some) = (NeighbourList::default(), NeighbourList::default());
        every.build(&grid, &x, &kernel);
        some.build_where(&grid, &x, &kernel, |i| i % 2 == 0);
        for i in (0..x.len()).step_by(2) {
            assert_eq!(some.of(i), every.of(i), "particle {i}");
        }
        let read = std::panic::catch_unwind(|| some.of(1).len());
        assert!(
            read.is_err(),
            "a particle whose pairs were not stored must not read as alone"
        );
    }

    #[test]
    fn order_sorts_particles_by_cell() {
        let x = random_points::<2>(500, 1.0, 7);
        let mut grid = CellGrid::default();
        grid.build(&x, 0.1, &Periodicity::none()).unwrap();
        let cells: Vec<u32> = grid.order().iter().map(|&i| grid.cell_of[i as usize]).collect();
        assert!(cells.windows(2).all(|w| w[0] <= w[1]));
        let mut seen: Vec<u32> = grid.order().to_vec();
        seen.sort();
        assert_eq!(seen, (0..500).collect::<Vec<u32>>());
    }

    #[test]
    fn short_period_and_runaway_particles_are_reported() {
        let x = random_points::<2>(100, 1.0, 8);
        let p = Periodicity::all(Vector::<2>::zeros(), Vector::<2>::repeat(1.0));
        let err = CellGrid::default().build(&x, 0.45, &p).unwrap_err();
        assert!(matches!(err, GridError::PeriodTooShort { axis: 0, .. }));
        let mut far = x.clone();
        far[3] = Vector::<2>::new(1e9, 0.0);
        let err = CellGrid::default()
            .build(&far, 0.01, &Periodicity::none())
            .unwrap_err();
        assert!(matches!(err, GridError::TooManyCells { .. }));
        far[3] = Vector::<2>::new(f64::NAN, 0.0);
        let err = CellGrid::default()
            .build(&far, 0.01, &Periodicity::none())
            .unwrap_err();
        assert_eq!(err, GridError::NonFinitePosition { index: 3 });
    }

    #[test]
    fn floor_to_isize_is_floor() {
        for v in [
            -2.5,
            -2.0,
            -1e-300,
            -0.0,
            0.0,
            0.3,
            1.0,
            7.999_999_999,
            1e15 + 0.5,
        ] {
            assert_eq!(floor_to_isize(v), v.floor() as isize, "⌊{v}⌋");
        }
    }

    #[test]
    fn wrap_maps_into_the_period() {
        let p = Periodicity::all(Vector::<2>::zeros(), Vector::<2>::repeat(2.0));
        let mut x = Vector::<2>::new(-0.5, 4.25);
        p.wrap(&mut x);
        assert!((x - Vector::<2>::new(1.5, 0.25)).norm() < 1e-15);
    }
}
