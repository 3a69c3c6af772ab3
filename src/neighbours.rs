//! Neighbour search on a uniform cell grid (cell size ≥ kernel support), with particles
//! sorted by cell so that the neighbours of a particle are contiguous in memory.
//!
//! Build: bounding box → cell index per particle → stable counting sort (cost linear in the
//! particle count, parallel over chunks) → the permutation is applied to every particle array (see
//! [`crate::particles::Particles::permute`]) → `cell_start` (CSR offsets). In 2D, cells are
//! numbered row by row (`c = cz·nx + cx`), so the three cells of a neighbouring row are one
//! contiguous range of particles.
//!
//! The cell size is the kernel support plus a `margin` (10 % of the support): a list stays
//! complete while no particle is more than `margin / 2` outside the box of the cell it was
//! sorted into ([`CellGrid::excess`]), so the time loop keeps it over many steps (the
//! predictor–corrector's mid-step, the shifting pass and the probes included) and rebuilds it
//! only when that could fail within the coming step (`Simulation::advance`).
//!
//! Periodicity: a dimension may be periodic over `[lo, hi)`; the grid then spans it exactly
//! with an integer number of cells, neighbour cells wrap, and relative positions use the
//! minimum image.

use crate::particles::Particles;

/// Smallest number of particles per parallel task in the rebuild.
const MIN_CHUNK: usize = 4096;

/// Raw pointer for the disjoint writes of the parallel scatter.
#[derive(Clone, Copy)]
struct SyncPtr(*mut u32);
unsafe impl Send for SyncPtr {}
unsafe impl Sync for SyncPtr {}
impl SyncPtr {
    /// Pointer to element `i` (a method, so closures capture the `Send` wrapper whole).
    #[inline(always)]
    fn at(self, i: usize) -> *mut u32 {
        self.0.wrapping_add(i)
    }
}

/// The cell list.
#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize> {
    /// Lower corner of cell (0, …) (m).
    pub origin: [f64; D],
    /// Cell edge length per dimension (m), ≥ `reach`.
    pub cell: [f64; D],
    /// Number of cells per dimension.
    pub dims: [usize; D],
    /// Search radius the grid guarantees (m): support + margin.
    pub reach: f64,
    /// Periodic extent `(lo, length)` per dimension, if periodic.
    pub periodic: [Option<(f64, f64)>; D],
    /// `cell_start[c]..cell_start[c+1]` are the particles of cell `c`.
    pub cell_start: Vec<u32>,
    /// `1 / dims` per dimension, for [`CellGrid::excess`].
    inv_dims: [f64; D],
    counts: Vec<u32>,
    perm: Vec<u32>,
}

impl<const D: usize> CellGrid<D> {
    /// A grid whose cells are at least `reach` (m) wide, with optional periodic dimensions.
    pub fn new(reach: f64, periodic: [Option<(f64, f64)>; D]) -> Self {
        CellGrid {
            origin: [0.0; D],
            cell: [reach; D],
            dims: [1; D],
            reach,
            periodic,
            cell_start: vec![0, 0],
            inv_dims: [1.0; D],
            counts: Vec::new(),
            perm: Vec::new(),
        }
    }

    /// Bytes of heap memory held by the cell list (offsets, per-chunk counts, permutation; the
    /// reorder borrows the particles' `drho` array as its scratch).
    pub fn heap_bytes(&self) -> usize {
        (self.cell_start.capacity() + self.counts.capacity() + self.perm.capacity()) * 4
    }

    /// Total number of cells.
    pub fn n_cells(&self) -> usize {
        self.dims.iter().product()
    }

    /// How far (m) the point `x` lies outside the box of cell `cell`: the largest excess over
    /// the dimensions (0 inside; periodic dimensions by the minimum image).
    ///
    /// A list is complete for every search of radius ≤ `reach − margin` around a particle
    /// while no particle is more than `margin / 2` outside the cell it was sorted into: for
    /// `b` to sit two or more cells from `a` along some dimension, `|x_a − x_b| ≥ cell −
    /// e_a − e_b ≥ reach − margin` there. So the list may be kept between steps while every
    /// excess stays within `margin / 2` (`Simulation::advance`).
    #[inline(always)]
    pub fn excess(&self, x: [f64; D], cell: usize) -> f64 {
        // In `u32`/`i64` and `f64`: the unsigned 64-bit conversions of the baseline x86-64
        // target are instruction sequences, and an integer division costs more than this
        // whole check (`(rem + ½)/n` is at least `½/n` from an integer, far beyond the
        // quotient's rounding).
        let mut rem = cell as u32;
        let mut e: f64 = 0.0;
        for d in 0..D {
            let n = self.dims[d] as u32;
            let c = if d + 1 < D {
                let q = ((rem as f64 + 0.5) * self.inv_dims[d]) as u32;
                let c = rem - q * n;
                rem = q;
                c
            } else {
                rem
            };
            let half = 0.5 * self.cell[d];
            let mut off = x[d] - (self.origin[d] + c as f64 * self.cell[d] + half);
            if let Some((_, len)) = self.periodic[d] {
                off -= len * (off / len).round();
            }
            let out = off.abs() - half;
            if out > e {
                e = out;
            }
        }
        e
    }

    /// Wraps a coordinate into the periodic range of dimension `d` (identity if not periodic).
    #[inline(always)]
    pub fn wrap(&self, d: usize, x: f64) -> f64 {
        match self.periodic[d] {
            Some((lo, len)) => {
                let mut y = x - lo;
                y -= len * (y / len).floor();
                if y >= len {
                    y -= len;
                }
                lo + y
            }
            None => x,
        }
    }

    /// Relative position `a − b` (minimum image in periodic dimensions).
    #[inline(always)]
    pub fn relative(&self, a: [f64; D], b: [f64; D]) -> [f64; D] {
        let mut r = [0.0; D];
        for d in 0..D {
            r[d] = a[d] - b[d];
            if let Some((_, len)) = self.periodic[d] {
                r[d] -= len * (r[d] / len).round();
            }
        }
        r
    }

    #[inline(always)]
    fn cell_coord(&self, d: usize, x: f64) -> usize {
        // `as usize` truncates towards zero and saturates (negative and NaN to 0): for
        // `c ≥ 0` that is `floor`, and below 0 the clamp to cell 0 is the same, without a
        // call to `floor` (no SSE4.1 rounding instruction in the baseline x86-64 target).
        let c = (x - self.origin[d]) / self.cell[d];
        (c as usize).min(self.dims[d] - 1)
    }

    /// Linear cell index of a point (clamped to the grid).
    #[inline(always)]
    pub fn cell_of(&self, x: [f64; D]) -> usize {
        let mut c = 0;
        for d in (0..D).rev() {
            c = c * self.dims[d] + self.cell_coord(d, x[d]);
        }
        c
    }

    /// Rebuilds the grid around the current particle positions and reorders the particles by
    /// cell (stable, so the order is deterministic). Periodic coordinates must be wrapped.
    ///
    /// Parallel and allocation-free once the buffers have grown: the bounding box is a
    /// parallel min/max, the cell keys a parallel map, and the stable counting sort runs on
    /// `T` contiguous chunks (one histogram row per chunk, offsets cell-major then
    /// chunk-minor, scatter per chunk). A stable sort by key has one result, so the order does
    /// not depend on `T` (the thread count).
    pub fn rebuild(&mut self, p: &mut Particles<D>) {
        use rayon::prelude::*;
        let n = p.len();
        // Bounding box.
        for d in 0..D {
            match self.periodic[d] {
                Some((lo, len)) => {
                    let nc = ((len / self.reach).floor() as usize).max(1);
                    self.dims[d] = nc;
                    self.cell[d] = len / nc as f64;
                    self.origin[d] = lo;
                }
                None => {
                    let (mut lo, mut hi) = p.pos[d]
                        .par_iter()
                        .with_min_len(MIN_CHUNK)
                        .fold(|| (f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)))
                        .reduce(
                            || (f64::INFINITY, f64::NEG_INFINITY),
                            |a, b| (a.0.min(b.0), a.1.max(b.1)),
                        );
                    if !lo.is_finite() || !hi.is_finite() {
                        lo = 0.0;
                        hi = 0.0;
                    }
                    self.cell[d] = self.reach;
                    self.origin[d] = lo - 0.5 * self.reach;
                    self.dims[d] = (((hi - self.origin[d]) / self.reach).floor() as usize + 1).max(1);
                }
            }
        }
        let nc = self.n_cells();
        self.inv_dims = std::array::from_fn(|d| 1.0 / self.dims[d] as f64);
        // Cell key per particle.
        p.cell.resize(n, 0);
        {
            let (pos, cell) = (&p.pos, &mut p.cell);
            let grid = &*self;
            cell.par_iter_mut()
                .with_min_len(MIN_CHUNK)
                .enumerate()
                .for_each(|(i, c)| {
                    *c = grid.cell_of(std::array::from_fn(|d| pos[d][i])) as u32;
                });
        }
        // Stable counting sort on `t` chunks.
        let t = rayon::current_num_threads().min(n / MIN_CHUNK).max(1);
        let chunk = n.div_ceil(t).max(1);
        let keys = &p.cell;
        self.counts.clear();
        self.counts.resize(t * nc, 0);
        self.counts.par_chunks_mut(nc).enumerate().for_each(|(c, hist)| {
            for &k in &keys[(c * chunk).min(n)..((c + 1) * chunk).min(n)] {
                hist[k as usize] += 1;
            }
        });
        self.cell_start.clear();
        self.cell_start.resize(nc + 1, 0);
        let mut run = 0u32;
        for cell in 0..nc {
            self.cell_start[cell] = run;
            for c in 0..t {
                let slot = &mut self.counts[c * nc + cell];
                let h = *slot;
                *slot = run;
                run += h;
            }
        }
        self.cell_start[nc] = run;
        self.perm.clear();
        self.perm.resize(n, 0);
        let out = SyncPtr(self.perm.as_mut_ptr());
        self.counts.par_chunks_mut(nc).enumerate().for_each(|(c, offset)| {
            for i in (c * chunk).min(n)..((c + 1) * chunk).min(n) {
                let k = keys[i] as usize;
                // SAFETY: the offsets of the chunks and cells partition 0..n, so every slot
                // is written exactly once, by one chunk.
                unsafe { *out.at(offset[k] as usize) = i as u32 };
                offset[k] += 1;
            }
        });
        // Reorder every array; the cell keys, sorted, are rewritten from `cell_start`.
        p.permute(&self.perm);
        for c in 0..nc {
            let (s, e) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
            p.cell[s..e].fill(c as u32);
        }
    }

    /// The permutation applied at the last rebuild: new index `i` was old index `perm()[i]`.
    pub fn last_permutation(&self) -> &[u32] {
        &self.perm
    }

    /// The contiguous ranges `s..e` of particles in the cells around cell `cell` (3 cells
    /// along dimension 0 per row of the other dimensions, wrapped in periodic dimensions), in
    /// increasing cell order: the order every neighbour sum uses. Writes the ranges to `out`
    /// and returns their number (at most two per row, `3^(D−1)` rows, `D ≤ 3`). `out` is the
    /// caller's, not a returned array: returning it cost a 288-byte copy per particle.
    #[inline(always)]
    fn ranges(&self, cell: usize, out: &mut [(u32, u32); MAX_RANGES]) -> usize {
        let mut count = 0;
        // Decompose the cell index.
        let mut cc = [0usize; D];
        let mut rem = cell;
        for d in 0..D {
            cc[d] = rem % self.dims[d];
            rem /= self.dims[d];
        }
        // Iterate over the 3^(D-1) rows; along dimension 0 take the contiguous range.
        let rows = 3usize.pow(D as u32 - 1);
        for row in 0..rows {
            let mut base = 0usize;
            let mut stride = 1usize;
            let mut ok = true;
            let mut code = row;
            let mut offs = [0usize; D];
            for d in 1..D {
                let o = (code % 3) as isize - 1;
                code /= 3;
                let c = cc[d] as isize + o;
                let n = self.dims[d] as isize;
                let c = if self.periodic[d].is_some() {
                    if n < 3 && o != 0 {
                        ok = false;
                    }
                    c.rem_euclid(n)
                } else if c < 0 || c >= n {
                    ok = false;
                    0
                } else {
                    c
                };
                offs[d] = c as usize;
            }
            if !ok {
                continue;
            }
            for d in 1..D {
                stride *= self.dims[d - 1];
                base += offs[d] * stride;
            }
            let nx = self.dims[0];
            let cx = cc[0];
            let mut visit = |c0: usize, c1: usize| {
                out[count] = (self.cell_start[base + c0], self.cell_start[base + c1 + 1]);
                count += 1;
            };
            if self.periodic[0].is_some() && nx >= 3 {
                // Wrap: up to two ranges, visited in increasing cell order.
                if cx == 0 {
                    visit(0, 1);
                    visit(nx - 1, nx - 1);
                } else if cx == nx - 1 {
                    visit(0, 0);
                    visit(nx - 2, nx - 1);
                } else {
                    visit(cx - 1, cx + 1);
                }
            } else {
                let lo = cx.saturating_sub(1);
                let hi = (cx + 1).min(nx - 1);
                visit(lo, hi);
            }
        }
        count
    }

    /// Calls `f(b, r_ab, r²)` for every particle `b` with `|r_ab| < radius`, where
    /// `r_ab = x − x_b` and `x` lies in cell `cell` (`radius ≤ reach`). Neighbours come in a
    /// fixed order (by cell, then by index), so sums over them are deterministic.
    #[inline(always)]
    pub fn for_each_neighbour<F: FnMut(usize, [f64; D], f64)>(
        &self,
        pos: &[Vec<f64>; D],
        x: [f64; D],
        cell: usize,
        radius2: f64,
        mut f: F,
    ) {
        let any_periodic = self.periodic.iter().any(Option::is_some);
        let mut ranges = [(0u32, 0u32); MAX_RANGES];
        let count = self.ranges(cell, &mut ranges);
        for &(s, e) in &ranges[..count] {
            let (s, e) = (s as usize, e as usize);
            if !any_periodic {
                // Fast path: contiguous slices, no minimum image, no bounds checks.
                let cols: [&[f64]; D] = std::array::from_fn(|d| &pos[d][s..e]);
                for j in 0..e - s {
                    let mut r = [0.0; D];
                    let mut r2 = 0.0;
                    for d in 0..D {
                        let v = x[d] - cols[d][j];
                        r[d] = v;
                        r2 += v * v;
                    }
                    if r2 < radius2 {
                        f(s + j, r, r2);
                    }
                }
                continue;
            }
            for b in s..e {
                let r = self.relative(x, std::array::from_fn(|d| pos[d][b]));
                let mut r2 = 0.0;
                for d in 0..D {
                    r2 += r[d] * r[d];
                }
                if r2 < radius2 {
                    f(b, r, r2);
                }
            }
        }
    }

    /// Fills `list` with the neighbours `b ≠ skip` of a point `x` in cell `cell` with
    /// `|r_ab| < radius`, in the order of [`CellGrid::for_each_neighbour`], with `r_ab` and
    /// `r²`.
    ///
    /// This is the first half of a pair pass split in two: the candidates of each contiguous
    /// cell row are all tested (one subtraction and square per dimension, no branch) and the
    /// ones inside the support are appended by advancing the list's length by the test's
    /// outcome (a branch-free compaction: about a quarter of the candidates are inside, so a
    /// branch on the test would be mispredicted often). The pair arithmetic then runs over
    /// the list alone.
    #[inline(always)]
    pub fn gather_neighbours(
        &self,
        pos: &[Vec<f64>; D],
        x: [f64; D],
        cell: usize,
        radius2: f64,
        skip: usize,
        list: &mut NeighbourList<D>,
    ) {
        self.gather_neighbours_with(pos, x, cell, radius2, skip, list, simd_rows());
    }

    /// [`CellGrid::gather_neighbours`], with the AVX2 row kernel when `simd` (and the grid
    /// is 2D and not periodic), the portable loops otherwise. Both give the same list.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn gather_neighbours_with(
        &self,
        pos: &[Vec<f64>; D],
        x: [f64; D],
        cell: usize,
        radius2: f64,
        skip: usize,
        list: &mut NeighbourList<D>,
        simd: bool,
    ) {
        let count = self.ranges(cell, &mut list.ranges);
        self.compact_ranges(pos, x, count, radius2, skip, list, simd);
    }

    /// The forward half of [`CellGrid::gather_neighbours`] for the pair-once sums (2D, no
    /// periodic dimension): the particles `b > skip` within the support, with `skip` the
    /// particle at `x` in cell `cell`. Those are the rest of its own row of cells from
    /// `skip + 1` to the end of the next cell, and the row above (the row below and the cell
    /// before come first in the sorted order). Every pair of the full search is found by
    /// exactly one of its two particles. Same order and arithmetic as the full search.
    pub fn gather_forward(
        &self,
        pos: &[Vec<f64>; D],
        x: [f64; D],
        cell: usize,
        radius2: f64,
        skip: usize,
        list: &mut NeighbourList<D>,
    ) {
        assert!(
            D == 2 && self.periodic.iter().all(Option::is_none),
            "gather_forward: 2D without periodicity"
        );
        let (nx, nz) = (self.dims[0], self.dims[1]);
        let (cx, cz) = (cell % nx, cell / nx);
        let hi = (cx + 1).min(nx - 1);
        let mut count = 0;
        list.ranges[count] = ((skip + 1) as u32, self.cell_start[cz * nx + hi + 1]);
        count += 1;
        if cz + 1 < nz {
            let base = (cz + 1) * nx;
            list.ranges[count] = (
                self.cell_start[base + cx.saturating_sub(1)],
                self.cell_start[base + hi + 1],
            );
            count += 1;
        }
        self.compact_ranges(pos, x, count, radius2, skip, list, simd_rows());
    }

    /// The compaction of [`CellGrid::gather_neighbours`] over the first `count` ranges of
    /// `list.ranges`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn compact_ranges(
        &self,
        pos: &[Vec<f64>; D],
        x: [f64; D],
        count: usize,
        radius2: f64,
        skip: usize,
        list: &mut NeighbourList<D>,
        simd: bool,
    ) {
        let total: usize = list.ranges[..count].iter().map(|&(s, e)| (e - s) as usize).sum();
        list.len = 0;
        list.reserve(total);
        let any_periodic = self.periodic.iter().any(Option::is_some);
        let NeighbourList {
            idx, scratch, ranges, ..
        } = &mut *list;
        // Room for `total` entries: every slot written below is < `total`.
        let idx = &mut idx[..total];
        let mut len = 0usize;
        #[cfg(target_arch = "x86_64")]
        if simd && D == 2 && !any_periodic {
            for &(s, e) in &ranges[..count] {
                let (s, e) = (s as usize, e as usize);
                // SAFETY: the CPU has AVX2 (`simd_rows`); `len + (e − s) ≤ total`, the room
                // in `idx`.
                len += unsafe {
                    compact_row_avx2(
                        &pos[0][s..e],
                        &pos[1][s..e],
                        [x[0], x[1]],
                        s,
                        radius2,
                        skip,
                        idx[len..].as_mut_ptr(),
                    )
                };
            }
            list.len = len;
            return;
        }
        let _ = simd;
        for &(s, e) in &ranges[..count] {
            let (s, e) = (s as usize, e as usize);
            let m = e - s;
            // 1. r² of every candidate of the row (no branch: vectorised).
            let row = &mut scratch[..m];
            if any_periodic {
                for (j, out) in row.iter_mut().enumerate() {
                    *out = self.separation(pos, x, s + j, true).1;
                }
            } else {
                // `separation`'s arithmetic on contiguous slices.
                let cols: [&[f64]; D] = std::array::from_fn(|d| &pos[d][s..e]);
                for (j, out) in row.iter_mut().enumerate() {
                    let mut r2 = 0.0;
                    for d in 0..D {
                        let v = x[d] - cols[d][j];
                        r2 += v * v;
                    }
                    *out = r2;
                }
            }
            // 2. Compaction: every candidate's index is written, and kept by advancing
            // `len` (`len ≤` the candidates seen so far `< total`).
            for (j, &r2) in row.iter().enumerate() {
                let b = s + j;
                idx[len] = b as u32;
                len += usize::from((r2 < radius2) & (b != skip));
            }
        }
        list.len = len;
    }

    /// `(r_ab, r²)` of a point `x` and particle `b`: `r_ab = x − x_b` (the minimum image when
    /// `any_periodic`), `r² = Σ_d r_d²` summed from 0 in dimension order. The pair loops
    /// recompute it from the list of [`CellGrid::gather_neighbours`] with this same
    /// arithmetic, so their r² is the one the list was selected with, bit for bit.
    #[inline(always)]
    pub fn separation(&self, pos: &[Vec<f64>; D], x: [f64; D], b: usize, any_periodic: bool) -> ([f64; D], f64) {
        let r = if any_periodic {
            self.relative(x, std::array::from_fn(|d| pos[d][b]))
        } else {
            std::array::from_fn(|d| x[d] - pos[d][b])
        };
        let mut r2 = 0.0;
        for d in 0..D {
            r2 += r[d] * r[d];
        }
        (r, r2)
    }
}

/// Whether this CPU runs the AVX2 row kernel of [`CellGrid::gather_neighbours`] (detected
/// at run time: the build targets plain x86-64).
#[inline(always)]
fn simd_rows() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Lane positions kept for each 4-bit mask of [`compact_row_avx2`], packed to the front.
#[cfg(target_arch = "x86_64")]
const COMPACT_LUT: [[i32; 4]; 16] = {
    let mut t = [[0i32; 4]; 16];
    let mut m = 0;
    while m < 16 {
        let (mut k, mut lane) = (0, 0);
        while lane < 4 {
            if m & (1 << lane) != 0 {
                t[m][k] = lane as i32;
                k += 1;
            }
            lane += 1;
        }
        m += 1;
    }
    t
};

/// One contiguous row of candidates `s..s + px.len()` in 2D, four at a time: `r²` with the
/// same IEEE operations as [`CellGrid::separation`] (`(x − x_b)² + (z − z_b)²`; the scalar
/// `0 + r_x²` is `r_x²` exactly, a square is never −0), the lanes with `r² < radius2` and
/// `b ≠ skip` kept, their indices packed by a 16-entry table and stored at `out`. Returns
/// how many were kept. The rest of the row (under four) takes the scalar path.
///
/// # Safety
/// The CPU has AVX2; `out` has room for `px.len()` values; `pz.len() == px.len()`;
/// `s + px.len() < 2³¹`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn compact_row_avx2(
    px: &[f64],
    pz: &[f64],
    x: [f64; 2],
    s: usize,
    radius2: f64,
    skip: usize,
    out: *mut u32,
) -> usize {
    use std::arch::x86_64::*;
    let m = px.len();
    debug_assert_eq!(pz.len(), m);
    let (xa, za, r2max) = (_mm256_set1_pd(x[0]), _mm256_set1_pd(x[1]), _mm256_set1_pd(radius2));
    let mut kept = 0usize;
    let mut j = 0usize;
    while j + 4 <= m {
        let vx = _mm256_sub_pd(xa, _mm256_loadu_pd(px.as_ptr().add(j)));
        let vz = _mm256_sub_pd(za, _mm256_loadu_pd(pz.as_ptr().add(j)));
        let r2 = _mm256_add_pd(_mm256_mul_pd(vx, vx), _mm256_mul_pd(vz, vz));
        let mut mask = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, r2max)) as usize;
        let off = skip.wrapping_sub(s + j);
        if off < 4 {
            mask &= !(1 << off);
        }
        let lanes = _mm_loadu_si128(COMPACT_LUT[mask].as_ptr() as *const __m128i);
        let b = _mm_add_epi32(_mm_set1_epi32((s + j) as i32), lanes);
        // Four slots written, `kept ≤ j` of them before: within the room of `m`.
        _mm_storeu_si128(out.add(kept) as *mut __m128i, b);
        kept += mask.count_ones() as usize;
        j += 4;
    }
    while j < m {
        let (vx, vz) = (x[0] - px[j], x[1] - pz[j]);
        let mut r2 = 0.0;
        r2 += vx * vx;
        r2 += vz * vz;
        *out.add(kept) = (s + j) as u32;
        kept += usize::from((r2 < radius2) & (s + j != skip));
        j += 1;
    }
    kept
}

/// Most contiguous ranges a neighbour search visits: two per row of cells (a periodic wrap),
/// `3^(D−1)` rows for `D ≤ 3`.
const MAX_RANGES: usize = 18;

/// The neighbours of one particle (see [`CellGrid::gather_neighbours`]): their indices
/// (`r_ab` and `r²` are recomputed by the pair loop with [`CellGrid::separation`], the same
/// arithmetic). The first `len` entries are the list; the arrays are only
/// grown, never shrunk, so a list reused from particle to particle allocates once.
#[derive(Clone, Debug)]
pub struct NeighbourList<const D: usize> {
    /// Number of neighbours.
    pub len: usize,
    /// Neighbour indices.
    pub idx: Vec<u32>,
    /// r² of the candidates of one cell row.
    scratch: Vec<f64>,
    /// The cell ranges of the last search.
    ranges: [(u32, u32); MAX_RANGES],
    _d: std::marker::PhantomData<[(); D]>,
}

impl<const D: usize> Default for NeighbourList<D> {
    fn default() -> Self {
        NeighbourList {
            len: 0,
            idx: Vec::new(),
            scratch: Vec::new(),
            ranges: [(0, 0); MAX_RANGES],
            _d: std::marker::PhantomData,
        }
    }
}

impl<const D: usize> NeighbourList<D> {
    /// Empties the list.
    #[inline(always)]
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Makes room for `extra` more entries after the first `len`.
    #[inline(always)]
    fn reserve(&mut self, extra: usize) {
        let need = self.len + extra;
        if self.idx.len() < need {
            let grow = need.max(64).next_power_of_two();
            self.idx.resize(grow, 0);
            self.scratch.resize(grow, 0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::Kind;
    use proptest::prelude::*;

    fn brute(pos: &[Vec<f64>; 2], i: usize, r: f64, per: Option<f64>) -> Vec<u32> {
        let mut v = Vec::new();
        for j in 0..pos[0].len() {
            let mut dx = pos[0][i] - pos[0][j];
            if let Some(l) = per {
                dx -= l * (dx / l).round();
            }
            let dz = pos[1][i] - pos[1][j];
            if dx * dx + dz * dz < r * r {
                v.push(j as u32);
            }
        }
        v
    }

    proptest! {
        #[test]
        fn matches_brute_force(pts in proptest::collection::vec((0.0f64..1.0, 0.0f64..0.7), 1..300),
                               r in 0.02f64..0.2, periodic in any::<bool>()) {
            let mut p = Particles::<2>::new();
            for (i, (x, z)) in pts.iter().enumerate() {
                p.push([*x, *z], [0.0; 2], 1000.0, 1.0, Kind::Fluid, i as u32);
            }
            let per = if periodic { Some((0.0, 1.0)) } else { None };
            let mut g = CellGrid::<2>::new(r, [per, None]);
            g.rebuild(&mut p);
            // ids of neighbours, compared as sets of ids
            for i in 0..p.len() {
                let mut found = Vec::new();
                g.for_each_neighbour(&p.pos, p.position(i), p.cell[i] as usize, r * r, |b, _, _| found.push(p.id[b]));
                let mut expect: Vec<u32> = brute(&p.pos, i, r, per.map(|x| x.1)).into_iter().map(|j| p.id[j as usize]).collect();
                found.sort();
                expect.sort();
                prop_assert_eq!(found, expect);
            }
        }
    }

    proptest! {
        /// `gather_neighbours` lists the neighbours of `for_each_neighbour` but `skip`, in its
        /// order, with the same r².
        #[test]
        fn gather_matches_for_each(pts in proptest::collection::vec((0.0f64..1.0, 0.0f64..0.7), 1..200),
                                   r in 0.02f64..0.2, periodic in any::<bool>()) {
            let mut p = Particles::<2>::new();
            for (i, (x, z)) in pts.iter().enumerate() {
                p.push([*x, *z], [0.0; 2], 1000.0, 1.0, Kind::Fluid, i as u32);
            }
            let per = if periodic { Some((0.0, 1.0)) } else { None };
            let mut g = CellGrid::<2>::new(r, [per, None]);
            g.rebuild(&mut p);
            let mut list = NeighbourList::<2>::default();
            for i in 0..p.len() {
                let mut expect = Vec::new();
                g.for_each_neighbour(&p.pos, p.position(i), p.cell[i] as usize, r * r, |b, _, r2| {
                    if b != i {
                        expect.push((b as u32, r2.to_bits()));
                    }
                });
                for simd in [false, true] {
                    g.gather_neighbours_with(&p.pos, p.position(i), p.cell[i] as usize, r * r, i, &mut list, simd && simd_rows());
                    let any = per.is_some();
                    let found: Vec<(u32, u64)> = (0..list.len)
                        .map(|k| (list.idx[k], g.separation(&p.pos, p.position(i), list.idx[k] as usize, any).1.to_bits()))
                        .collect();
                    prop_assert_eq!(&found, &expect);
                }
            }
        }
    }

    #[test]
    fn sorted_by_cell_and_stable() {
        let mut p = Particles::<2>::new();
        for i in 0..100u32 {
            let x = ((i * 37) % 100) as f64 * 0.01;
            p.push([x, 0.5], [0.0; 2], 1000.0, 1.0, Kind::Fluid, i);
        }
        let mut g = CellGrid::<2>::new(0.05, [None, None]);
        g.rebuild(&mut p);
        for i in 1..p.len() {
            assert!(p.cell[i] >= p.cell[i - 1]);
            assert!(p.pos[0][i] >= p.pos[0][i - 1] - 0.05);
        }
    }

    #[test]
    fn wrap_and_minimum_image() {
        let g = CellGrid::<2>::new(0.1, [Some((0.0, 1.0)), None]);
        assert!((g.wrap(0, 1.25) - 0.25).abs() < 1e-15);
        assert!((g.wrap(0, -0.25) - 0.75).abs() < 1e-15);
        let r = g.relative([0.95, 0.0], [0.05, 0.0]);
        assert!((r[0] + 0.1).abs() < 1e-12);
    }
}
