//! The particles cut into one contiguous range per worker thread, each range run first by
//! its own worker (`rayon::broadcast`, then the others take what it has not started), so
//! that a particle's data stays in one core's cache from one pass of the step to the next.
//!
//! Rayon's work-stealing hands a pass's pieces to whichever worker is free, so consecutive
//! passes over the same arrays touch a particle from different cores, and its cache lines
//! travel between them (docs/performance.md, "Each core keeps its own particles"). The ranges
//! follow the rows of cells (the last dimension's slabs of the grid), so the pair-once pass
//! can hand out rows, and they balance the particle count.
//!
//! Nothing physical depends on the ranges: every sum's order is fixed by the cells and the
//! blocks, never by which thread runs them.
use std::ops::Range;
use std::sync::atomic::AtomicU64;
use std::sync::atomic::Ordering::{AcqRel, Acquire, Relaxed};

/// Particles per chunk of the per-particle passes ([`RowPartition::for_each_chunk`]): the
/// unit a thread hands over to an idle one.
pub const CHUNK: usize = 1024;

/// One range of rows of cells, and the particles in them, per worker thread.
#[derive(Debug, Default)]
pub struct RowPartition {
    /// `rows[t]..rows[t+1]`: the rows of cells of thread `t`.
    rows: Vec<usize>,
    /// `first[t]..first[t+1]`: the particles (sorted by cell) of thread `t`.
    first: Vec<usize>,
    /// `chunks[t]..chunks[t+1]`: thread `t`'s chunks of particles; chunk `c` of thread `t`
    /// starts at particle `first[t] + (c − chunks[t]) CHUNK`.
    chunks: Vec<usize>,
    /// Per thread, the items it has not handed out yet: `front << 32 | back`.
    queues: Vec<AtomicU64>,
}

impl Clone for RowPartition {
    fn clone(&self) -> Self {
        RowPartition {
            rows: self.rows.clone(),
            first: self.first.clone(),
            chunks: self.chunks.clone(),
            queues: self.queues.iter().map(|q| AtomicU64::new(q.load(Relaxed))).collect(),
        }
    }
}

impl RowPartition {
    /// Cuts the rows of a grid with `cells_per_row` cells per row, `cell_start` its cell
    /// offsets (`cell_start[c]..cell_start[c+1]` the particles of cell `c`), into `threads`
    /// ranges with about equal particle counts. Allocates only when `threads` grows.
    pub fn update(&mut self, cell_start: &[u32], cells_per_row: usize, threads: usize) {
        let threads = threads.max(1);
        let n_rows = (cell_start.len() - 1) / cells_per_row.max(1);
        let n = *cell_start.last().unwrap_or(&0) as usize;
        let row_start = |r: usize| cell_start[r * cells_per_row] as usize;
        self.rows.clear();
        self.first.clear();
        self.rows.push(0);
        self.first.push(0);
        for t in 1..threads {
            let target = n * t / threads;
            // The first row starting at or after the target, not before the previous cut.
            let lo = *self.rows.last().unwrap();
            let (mut a, mut b) = (lo, n_rows);
            while a < b {
                let m = (a + b) / 2;
                if row_start(m) < target {
                    a = m + 1;
                } else {
                    b = m;
                }
            }
            self.rows.push(a);
            self.first.push(row_start(a));
        }
        self.rows.push(n_rows);
        self.first.push(n);
        self.chunks.clear();
        self.chunks.push(0);
        for t in 0..threads {
            let len = self.first[t + 1] - self.first[t];
            self.chunks.push(self.chunks[t] + len.div_ceil(CHUNK));
        }
        self.queues.resize_with(threads, || AtomicU64::new(0));
    }

    /// One range of all `n` particles (no rows): for particles without a current cell list.
    pub fn whole(&mut self, n: usize) {
        self.rows.clear();
        self.rows.extend([0, 0]);
        self.first.clear();
        self.first.extend([0, n]);
        self.chunks.clear();
        self.chunks.extend([0, n.div_ceil(CHUNK)]);
        self.queues.resize_with(1, || AtomicU64::new(0));
    }

    /// Number of ranges.
    pub fn len(&self) -> usize {
        self.rows.len().saturating_sub(1)
    }

    /// Whether there is no range (before the first [`RowPartition::update`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the ranges cover exactly `n` particles (they were cut for the current cells).
    pub fn covers(&self, n: usize) -> bool {
        self.first.last() == Some(&n)
    }

    /// Thread `t`'s rows of cells.
    pub fn rows(&self, t: usize) -> Range<usize> {
        self.rows[t]..self.rows[t + 1]
    }

    /// Thread `t`'s particles.
    pub fn particles(&self, t: usize) -> Range<usize> {
        self.first[t]..self.first[t + 1]
    }

    /// Whether the passes run on the pool's workers, one range each.
    fn parallel(&self) -> bool {
        self.len() > 1 && rayon::current_num_threads() == self.len()
    }

    /// Runs `f(item, w)` for every item of `0..bound(T)`, thread `t` owning the items
    /// `bound(t)..bound(t+1)`: each worker `w` takes its own items from the front, then
    /// takes the items other threads have not started, from the back of their queues. So a
    /// particle stays on its core unless that core falls behind. Each item runs exactly
    /// once; which worker runs it must not matter to `f`'s result.
    pub fn for_each_item<F: Fn(usize, usize) + Sync>(&self, bound: impl Fn(usize) -> usize, f: F) {
        let t_n = self.len();
        if !self.parallel() {
            for i in bound(0)..bound(t_n) {
                f(i, 0);
            }
            return;
        }
        for (t, q) in self.queues.iter().enumerate() {
            q.store(((bound(t) as u64) << 32) | bound(t + 1) as u64, Relaxed);
        }
        // Take one item from queue `q`: from the front (owner) or the back (another worker).
        let take = |q: &AtomicU64, front: bool| -> Option<usize> {
            let mut cur = q.load(Acquire);
            loop {
                let (a, b) = (cur >> 32, cur & 0xffff_ffff);
                if a >= b {
                    return None;
                }
                let (next, item) = if front {
                    ((a + 1) << 32 | b, a)
                } else {
                    (a << 32 | (b - 1), b - 1)
                };
                match q.compare_exchange_weak(cur, next, AcqRel, Acquire) {
                    Ok(_) => return Some(item as usize),
                    Err(c) => cur = c,
                }
            }
        };
        rayon::broadcast(|ctx| {
            let w = ctx.index();
            while let Some(i) = take(&self.queues[w], true) {
                f(i, w);
            }
            for k in 1..t_n {
                let q = &self.queues[(w + k) % t_n];
                while let Some(i) = take(q, false) {
                    f(i, w);
                }
            }
        });
    }

    /// Runs `f(range, w)` over chunks of at most [`CHUNK`] particles covering every particle
    /// once, each thread's own chunks first ([`RowPartition::for_each_item`]).
    pub fn for_each_chunk<F: Fn(Range<usize>, usize) + Sync>(&self, f: F) {
        self.for_each_item(
            |t| self.chunks[t],
            |c, w| {
                // the thread owning chunk `c`
                let t = self.chunks.partition_point(|&s| s <= c) - 1;
                let a = self.first[t] + (c - self.chunks[t]) * CHUNK;
                f(a..(a + CHUNK).min(self.first[t + 1]), w)
            },
        );
    }

    /// `merge` of `f(range, w)` (`w` the worker) over the chunks of
    /// [`RowPartition::for_each_chunk`], starting from `zero`. The chunks merge in whatever
    /// order they finish, so `merge` must not depend on the order (counts, maxima: not
    /// floating-point sums).
    pub fn fold_chunks<T: Send + Copy, F: Fn(Range<usize>, usize) -> T + Sync, M: Fn(T, T) -> T + Sync>(
        &self,
        zero: T,
        f: F,
        merge: M,
    ) -> T {
        let acc = std::sync::Mutex::new(zero);
        self.for_each_chunk(|r, w| {
            let v = f(r, w);
            let mut a = acc.lock().unwrap_or_else(|e| e.into_inner());
            *a = merge(*a, v);
        });
        acc.into_inner().unwrap_or_else(|e| e.into_inner())
    }

    /// Runs `f(row, w)` for every row of cells `row ≡ parity (mod 2)`, each thread's own rows
    /// first ([`RowPartition::for_each_item`]).
    pub fn for_each_row_of_parity<F: Fn(usize, usize) + Sync>(&self, parity: usize, f: F) {
        // item i is row 2 i + parity; thread t owns the items of its rows
        let first_item = |t: usize| (self.rows[t] + 1 - parity) / 2;
        self.for_each_item(first_item, |i, w| f(2 * i + parity, w));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_cover_every_row_and_particle_once_in_order() {
        // 5 rows of 3 cells, 2 particles per cell but an empty row 2.
        let mut cs = vec![0u32];
        for r in 0..5 {
            for _ in 0..3 {
                let add = if r == 2 { 0 } else { 2 };
                cs.push(cs.last().unwrap() + add);
            }
        }
        let mut p = RowPartition::default();
        for threads in 1..=7 {
            p.update(&cs, 3, threads);
            assert_eq!(p.len(), threads);
            assert_eq!(p.rows(0).start, 0);
            assert_eq!(p.particles(0).start, 0);
            assert_eq!(p.rows(threads - 1).end, 5);
            assert_eq!(p.particles(threads - 1).end, 24);
            for t in 1..threads {
                assert_eq!(p.rows(t - 1).end, p.rows(t).start);
                assert_eq!(p.particles(t - 1).end, p.particles(t).start);
                assert_eq!(p.particles(t).start, cs[p.rows(t).start * 3] as usize);
            }
        }
        p.update(&cs, 3, 2);
        // 24 particles: the cut at 12 is the start of row 3 (rows 0, 1: 12 particles).
        assert_eq!((p.rows(0), p.particles(0)), (0..2, 0..12));
        assert_eq!((p.rows(1), p.particles(1)), (2..5, 12..24));
    }

    /// Every chunk and every row of a parity runs exactly once, on 1 to 4 workers, and the
    /// chunks cover the particles without a gap; with several workers each may take the
    /// others' items (a worker that sleeps through its queue leaves it to the others).
    #[test]
    fn every_item_runs_once_whatever_the_workers() {
        use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
        // 40 rows of 2 cells, 0 to 130 particles per cell
        let mut cs = vec![0u32];
        for c in 0..80u32 {
            cs.push(cs.last().unwrap() + (c * 37 % 131));
        }
        let n = *cs.last().unwrap() as usize;
        for threads in 1..=4 {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut p = RowPartition::default();
                p.update(&cs, 2, threads);
                assert!(p.covers(n));
                let hits: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
                p.for_each_chunk(|r, w| {
                    assert!(w < threads && r.len() <= CHUNK);
                    if w == 0 {
                        std::thread::sleep(std::time::Duration::from_micros(200));
                    }
                    for i in r {
                        hits[i].fetch_add(1, SeqCst);
                    }
                });
                assert!(
                    hits.iter().all(|h| h.load(SeqCst) == 1),
                    "{threads} workers: a particle missed or run twice"
                );
                for parity in 0..2 {
                    let rows: Vec<AtomicUsize> = (0..40).map(|_| AtomicUsize::new(0)).collect();
                    p.for_each_row_of_parity(parity, |r, _| {
                        rows[r].fetch_add(1, SeqCst);
                    });
                    for (r, h) in rows.iter().enumerate() {
                        assert_eq!(h.load(SeqCst), (r % 2 == parity) as usize, "row {r}, parity {parity}");
                    }
                }
                let most = p.fold_chunks(0usize, |r, _| r.end, usize::max);
                assert_eq!(most, n);
            });
        }
    }
}
