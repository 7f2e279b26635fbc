//! Threads for one sheet: a rayon pool, and the fixed cuts of the node and
//! link arrays that make every total independent of the thread count.
//!
//! Each pass is split so that no two threads write the same entry: the
//! link pass by segments of links (each writes only its own links), the
//! gather and the node passes by ranges of nodes (each thread adds, in the
//! same order as one thread would, the contributions to its own nodes).
//! Sums are taken per fixed block — per segment, per [`NODE_BLOCK`] nodes —
//! and the blocks added in order, so one thread and many give the same
//! answer bit for bit.

use std::ops::Range;
use std::sync::Arc;

/// Nodes per block of the node totals.
pub(crate) const NODE_BLOCK: usize = 4096;

/// The fewest nodes or links a pass shares among threads.
pub(crate) const MIN_PARALLEL: usize = 50_000;

/// How many threads a sheet steps on, and their pool.
#[derive(Clone, Default)]
pub(crate) struct Parallel {
    pool: Option<Arc<rayon::ThreadPool>>,
}

impl std::fmt::Debug for Parallel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Parallel({} threads)", self.threads())
    }
}

impl Parallel {
    /// `threads` threads (1: no pool, everything on the caller's thread).
    pub fn new(threads: usize) -> crate::error::Result<Self> {
        if threads <= 1 {
            return Ok(Self { pool: None });
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|k| format!("maille-sheet-{k}"))
            .build()
            .map_err(|e| crate::error::MailleError::InvalidParameter {
                name: "threads".into(),
                value: format!("{threads} ({e})"),
                allowed: "a thread count the system can start",
            })?;
        Ok(Self {
            pool: Some(Arc::new(pool)),
        })
    }

    /// Threads in use.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// The pool, when there is more than one thread and a pass over `items`
    /// nodes or links is worth sharing (at least [`MIN_PARALLEL`]): below
    /// that, handing the work out costs more than it saves. Either way the
    /// bits are the same.
    pub fn pool_for(&self, items: usize) -> Option<&rayon::ThreadPool> {
        self.pool.as_deref().filter(|_| items >= MIN_PARALLEL)
    }

    /// The pool itself, if any.
    pub fn shared_pool(&self) -> Option<Arc<rayon::ThreadPool>> {
        self.pool.clone()
    }
}

/// `0..n` nodes cut into ranges for `threads` threads.
pub(crate) fn node_ranges(n: usize, threads: usize) -> Vec<Range<usize>> {
    ranges(n, threads, 256)
}

/// `0..n` cut into `parts` ranges of nearly equal length, each (but the
/// last) a multiple of `align`.
pub(crate) fn ranges(n: usize, parts: usize, align: usize) -> Vec<Range<usize>> {
    let parts = parts.max(1);
    let step = n.div_ceil(parts).div_ceil(align) * align;
    (0..parts)
        .map(|k| (k * step).min(n)..((k + 1) * step).min(n))
        .filter(|r| !r.is_empty())
        .collect()
}

/// `s` cut at `ranges` (consecutive, covering a prefix of `s`).
pub(crate) fn split_mut<'a, T>(mut s: &'a mut [T], ranges: &[Range<usize>]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(ranges.len());
    let mut at = 0;
    for r in ranges {
        let (head, tail) = std::mem::take(&mut s).split_at_mut(r.end - at);
        out.push(&mut head[r.start - at..]);
        s = tail;
        at = r.end;
    }
    out
}
