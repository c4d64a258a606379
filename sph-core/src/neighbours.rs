//! Neighbour search: a dense cell grid built by counting sort, and a flat
//! (CSR) list of interacting pairs with their kernel values cached.
//!
//! The grid has cells of edge ≥ R/2 (R = κh), so the neighbours of a particle
//! lie in the 5^D cells around its own ([`CELLS_PER_SUPPORT`]): in 2D the
//! stencil covers 6.25R² for the πR² of the support, where cells of edge R
//! would cover 9R², and 30 % fewer candidates are tested (measured: the
//! candidate test was two thirds of the search). Cells are numbered row-major and
//! filled by a counting sort, which also yields the permutation that sorts the
//! particles by cell ([`CellGrid::order`]): applied to the particle arrays, it
//! puts neighbours close together in memory. Axes may be periodic: a
//! neighbouring cell across the period is visited with the image shift of its
//! period, so each pair carries its minimum-image separation r_ij and no pass
//! downstream ever needs to know about periodicity.
//!
//! The pair list is rebuilt at every rate evaluation; each pair stores
//! r_ij = r_i − r_j, W_ij and ∇_i W_ij, so that the passes of an evaluation
//! (renormalization, rates, shifting, boundaries) can share one kernel
//! evaluation. A pass may instead form its pairs on the fly
//! ([`PairStream`]), in the same order, and the list then holds only the
//! particles others read ([`NeighbourList::build_where`]): at 64 pairs a
//! particle, forming them in each of two passes costs less than writing 40
//! bytes a pair to memory once and reading them back twice (the timings
//! are in the README).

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
    /// A periodic axis is shorter than the stencil of
    /// 2 [`CELLS_PER_SUPPORT`] + 1 cells of edge R/[`CELLS_PER_SUPPORT`]
    /// (2.5R), so a particle would meet the same neighbour through two images.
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
/// 4–10 particles, so 64 is only exceeded by a particle flying off.
const MAX_CELLS_PER_PARTICLE: usize = 64;

/// Cells per kernel support R along each axis: the stencil reaches this many
/// cells on either side of a particle's own.
pub const CELLS_PER_SUPPORT: usize = 2;

/// Cells of the stencil along each axis.
const STENCIL_WIDTH: usize = 2 * CELLS_PER_SUPPORT + 1;

/// A dense cell grid over the particles' bounding box (or the period, on
/// periodic axes), filled by counting sort.
#[derive(Debug, Clone)]
pub struct CellGrid<const D: usize> {
    lower: Vector<D>,
    cell_size: Vector<D>,
    dims: Vec<usize>,
    strides: Vec<usize>,
    periodic: Vec<bool>,
    period: Vector<D>,
    /// `cell_start[c]..cell_start[c + 1]` indexes `order` for cell c.
    cell_start: Vec<u32>,
    cell_of: Vec<u32>,
    /// Particle slots in cell order.
    order: Vec<u32>,
    scratch: Vec<u32>,
}

impl<const D: usize> Default for CellGrid<D> {
    fn default() -> Self {
        Self {
            lower: Vector::zeros(),
            cell_size: Vector::zeros(),
            dims: Vec::new(),
            strides: Vec::new(),
            periodic: Vec::new(),
            period: Vector::zeros(),
            cell_start: Vec::new(),
            cell_of: Vec::new(),
            order: Vec::new(),
            scratch: Vec::new(),
        }
    }
}

impl<const D: usize> CellGrid<D> {
    /// Rebuilds the grid for `positions` with cells of edge at least
    /// `radius` / [`CELLS_PER_SUPPORT`].
    pub fn build(
        &mut self,
        positions: &[Vector<D>],
        radius: f64,
        periodicity: &Periodicity<D>,
    ) -> Result<(), GridError> {
        self.layout(positions, radius, periodicity)?;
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
        if let Some(index) = positions.iter().position(|x| !x.iter().all(|v| v.is_finite())) {
            return Err(GridError::NonFinitePosition { index });
        }
        let mut lo = Vector::<D>::repeat(f64::INFINITY);
        let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
        for x in positions {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        self.dims.clear();
        self.periodic.clear();
        for d in 0..D {
            if periodicity.periodic[d] {
                let period = periodicity.upper[d] - periodicity.lower[d];
                let n = (period * CELLS_PER_SUPPORT as f64 / radius).floor() as usize;
                if n < STENCIL_WIDTH {
                    return Err(GridError::PeriodTooShort {
                        axis: d,
                        period,
                        radius,
                    });
                }
                self.lower[d] = periodicity.lower[d];
                self.cell_size[d] = period / n as f64;
                self.period[d] = period;
                self.dims.push(n);
                self.periodic.push(true);
            } else {
                let (a, b) = if positions.is_empty() {
                    (0.0, 0.0)
                } else {
                    (lo[d], hi[d])
                };
                let edge = radius / CELLS_PER_SUPPORT as f64;
                let n = ((b - a) / edge).floor() as usize + 1;
                self.lower[d] = a;
                self.cell_size[d] = edge;
                self.period[d] = 0.0;
                self.dims.push(n);
                self.periodic.push(false);
            }
        }
        let cells: usize = self.dims.iter().product();
        if cells > MAX_CELLS_PER_PARTICLE * positions.len().max(1024) {
            return Err(GridError::TooManyCells {
                cells,
                particles: positions.len(),
            });
        }
        // Axis 0 varies fastest.
        self.strides.clear();
        let mut stride = 1;
        for d in 0..D {
            self.strides.push(stride);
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
    }

    /// Calls `visit(range, shift)` for the cells around `cell` (including
    /// it), with the range of `order` they hold and their periodic image
    /// offset. Cells that follow each other along axis 0 with the same offset
    /// are one contiguous run of `order` and are visited as one range (a
    /// stencil row is one range unless it wraps a period), in the order of
    /// the cells: axis 0 fastest.
    #[inline]
    fn for_each_stencil_run(&self, cell: u32, mut visit: impl FnMut(std::ops::Range<usize>, &Vector<D>)) {
        let coord: [usize; D] = std::array::from_fn(|d| (cell as usize / self.strides[d]) % self.dims[d]);
        'row: for o in 0..STENCIL_WIDTH.pow(D as u32 - 1) {
            let mut row = 0;
            let mut shift = Vector::<D>::zeros();
            let mut code = o;
            for d in 1..D {
                let offset = (code % STENCIL_WIDTH) as isize - CELLS_PER_SUPPORT as isize;
                code /= STENCIL_WIDTH;
                match self.neighbour_cell(d, coord[d], offset) {
                    Some((k, image)) => {
                        row += k * self.strides[d];
                        shift[d] = image;
                    }
                    None => continue 'row,
                }
            }
            let mut run: Option<(usize, usize, f64)> = None;
            let reach = CELLS_PER_SUPPORT as isize;
            for offset in -reach..=reach {
                let Some((k, image)) = self.neighbour_cell(0, coord[0], offset) else {
                    continue;
                };
                let (first, last) = (self.cell_start[row + k], self.cell_start[row + k + 1]);
                run = match run {
                    Some((a, b, s)) if b == first as usize && s == image => Some((a, last as usize, s)),
                    Some((a, b, s)) => {
                        shift[0] = s;
                        visit(a..b, &shift);
                        Some((first as usize, last as usize, image))
                    }
                    None => Some((first as usize, last as usize, image)),
                };
            }
            if let Some((a, b, s)) = run {
                shift[0] = s;
                visit(a..b, &shift);
            }
        }
    }

    /// The cell `offset` (at most [`CELLS_PER_SUPPORT`]) away from cell coordinate `k` along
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
    distance_squared: f64,
}

impl<const D: usize> Default for Candidate<D> {
    fn default() -> Self {
        Self {
            j: 0,
            r_ij: Vector::zeros(),
            distance_squared: 0.0,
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
/// R; about half of a 5^D stencil lies outside the support, and a branch on
/// them mispredicts), then evaluates the kernel on the packed ones only.
#[derive(Debug, Clone, Default)]
struct PairFormer<const D: usize> {
    /// Every particle of the stencil, those within R packed first.
    candidates: Vec<Candidate<D>>,
    /// W and (dW/dr)/r of the packed candidates, one array each.
    kernel_values: KernelValues,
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
        let Self {
            candidates,
            kernel_values,
        } = self;
        let x_i = positions[i];
        let mut n = 0;
        grid.for_each_stencil_run(grid.cell_of[i], |range, shift| {
            let slots = &grid.order[range];
            if candidates.len() < n + slots.len() {
                candidates.resize(n + slots.len(), Candidate::default());
            }
            for &j in slots {
                let r_ij = x_i - (positions[j as usize] + shift);
                let distance_squared = r_ij.norm_squared();
                candidates[n] = Candidate {
                    j,
                    r_ij,
                    distance_squared,
                };
                // `&`, not `&&`: both tests evaluated, so no branch.
                n += ((distance_squared < r2) & (j as usize != i)) as usize;
            }
        });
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
        self.distance
            .extend(candidates.iter().map(|c| c.distance_squared.sqrt()));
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
    /// positions with cells of edge ≥ R/[`CELLS_PER_SUPPORT`].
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
        self.stream
            .for_each_into_two(self.grid, positions, self.kernel, first, second, wanted, visit);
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
    /// One former and pair buffer per task of [`BLOCK`] particles, kept
    /// between passes so that no pass allocates once they have grown.
    tasks: Vec<(PairFormer<D>, Vec<Pair<D>>)>,
}

impl<const D: usize> PairStream<D> {
    /// Calls `visit(i, pairs of i, &mut first[i], &mut second[i])` for every
    /// particle `i` where `wanted(i)`, with a grid built on the same
    /// `positions` with cells of edge ≥ R/[`CELLS_PER_SUPPORT`]; both outputs
    /// have one entry per particle (through [`FormedPairs`], a [`PairSource`]).
    #[allow(clippy::too_many_arguments)]
    pub fn for_each_into_two<K: Kernel, A: Send, B: Send>(
        &mut self,
        grid: &CellGrid<D>,
        positions: &[Vector<D>],
        kernel: &ScaledKernel<K, D>,
        first: &mut [A],
        second: &mut [B],
        wanted: impl Fn(usize) -> bool + Sync,
        visit: impl Fn(usize, &[Pair<D>], &mut A, &mut B) + Sync,
    ) {
        assert_eq!(first.len(), positions.len(), "one output per particle");
        assert_eq!(second.len(), positions.len(), "one output per particle");
        self.tasks
            .resize_with(positions.len().div_ceil(BLOCK), Default::default);
        first
            .par_chunks_mut(BLOCK)
            .zip(second.par_chunks_mut(BLOCK))
            .zip(self.tasks.par_iter_mut())
            .enumerate()
            .for_each(|(b, ((a_chunk, b_chunk), (former, pairs)))| {
                for (k, (a, s)) in a_chunk.iter_mut().zip(b_chunk.iter_mut()).enumerate() {
                    let i = b * BLOCK + k;
                    if wanted(i) {
                        pairs.clear();
                        former.append(grid, positions, kernel, i, pairs);
                        visit(i, pairs, a, s);
                    }
                }
            });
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

    fn check_against_brute_force<const D: usize>(x: &[Vector<D>], h: f64, p: &Periodicity<D>) {
        let kernel = ScaledKernel::<WendlandC2, D>::new(h);
        let mut grid = CellGrid::default();
        grid.build(x, kernel.radius(), p).unwrap();
        let mut list = NeighbourList::default();
        list.build(&grid, x, &kernel);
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

    #[test]
    fn a_stream_forms_the_stored_pairs_in_their_order() {
        let x = random_points::<2>(900, 1.0, 9);
        let all = Periodicity::all(Vector::<2>::zeros(), Vector::<2>::repeat(1.0));
        let kernel = ScaledKernel::<WendlandC2, 2>::new(0.03);
        let mut grid = CellGrid::default();
        grid.build(&x, kernel.radius(), &all).unwrap();
        let mut list = NeighbourList::default();
        list.build(&grid, &x, &kernel);
        let mut formed = vec![Vec::new(); x.len()];
        let mut stream = PairStream::default();
        let mut pairs = FormedPairs {
            grid: &grid,
            kernel: &kernel,
            stream: &mut stream,
        };
        pairs.for_each(
            &x,
            &mut formed,
            |i| i % 7 != 3,
            |_, pairs, out| *out = pairs.to_vec(),
        );
        for (i, pairs) in formed.iter().enumerate() {
            if i % 7 == 3 {
                assert!(pairs.is_empty(), "particle {i} was not wanted");
            } else {
                assert_eq!(pairs.as_slice(), list.of(i), "particle {i}");
            }
        }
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
    fn wrap_maps_into_the_period() {
        let p = Periodicity::all(Vector::<2>::zeros(), Vector::<2>::repeat(2.0));
        let mut x = Vector::<2>::new(-0.5, 4.25);
        p.wrap(&mut x);
        assert!((x - Vector::<2>::new(1.5, 0.25)).norm() < 1e-15);
    }
}
