//! Nodes at rest: the part of the sheet a disturbance has not reached yet.
//!
//! An explicit step moves information one link at a time, so after an
//! impact most of a large sheet is still exactly as it started for many
//! steps. A node is *at rest* when
//!
//! ```text
//! v_i = 0,  f_i = 0,  Q_i = 0,  θ_i = θ0,  and every link at i carries no force and no heat
//! ```
//!
//! A step changes nothing at such a node, or in a link between two of them
//! (same positions, same strain, stress zero, no flow, no conduction), and
//! adds exact zeros to every total — so those nodes and links can be left
//! out of the step without changing a single bit of the result.
//!
//! The nodes that are not at rest are kept as one range of node indices,
//! `awake`, with both ends multiples of [`ALIGN`] (so the node sums'
//! lanes see every node in the same lane as a full pass would). The range
//! only grows: a node wakes when contact moves it, or when a link from an
//! awake node gives it a force or heat (such a node lies within `span`
//! indices of the range, `span` the largest `|b − a|` of any link). Every
//! link with an end in the range is evaluated; a link with no end in it
//! joins two resting nodes and is skipped. On the square grid the range is
//! a band of rows that widens by about a row a step on each side of the
//! impact.

use std::ops::Range;

/// Alignment of the awake range: the lanes of the node totals.
pub(crate) const ALIGN: usize = super::link_pass::LANES;

/// Which nodes a step updates.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Rest {
    /// Skip the resting nodes (default: on). Off: every node, every step.
    pub enabled: bool,
    /// Nodes not (known to be) at rest.
    awake: Range<usize>,
    /// Nodes in the sheet.
    nodes: usize,
    /// Largest `|b − a|` over the links.
    span: usize,
}

impl Rest {
    /// Every one of `nodes` nodes awake, for links reaching `span` indices.
    pub fn all_awake(nodes: usize, span: usize) -> Self {
        Self {
            enabled: true,
            awake: 0..nodes,
            nodes,
            span,
        }
    }

    /// Whether this range was made for a sheet of `nodes` nodes whose
    /// links reach `span` indices, and lies within it (a checkpoint's check).
    #[cfg_attr(
        not(any(feature = "rapier-f64", feature = "rapier-f32")),
        allow(dead_code)
    )]
    pub fn fits(&self, nodes: usize, span: usize) -> bool {
        self.nodes == nodes
            && self.span == span
            && self.awake.start <= self.awake.end
            && self.awake.end <= nodes
    }

    /// The awake nodes.
    #[inline(always)]
    pub fn awake(&self) -> Range<usize> {
        self.awake.clone()
    }

    /// The nodes a link with an awake end can reach: the awake range
    /// widened by `span` on each side (and out to multiples of [`ALIGN`]).
    #[inline(always)]
    pub fn reach(&self) -> Range<usize> {
        if self.awake.is_empty() {
            return 0..0;
        }
        let start = self.awake.start.saturating_sub(self.span) / ALIGN * ALIGN;
        let end = ((self.awake.end + self.span).div_ceil(ALIGN) * ALIGN).min(self.nodes);
        start..end
    }

    /// Wakes every node.
    pub fn wake_all(&mut self) {
        self.awake = 0..self.nodes;
    }

    /// Wakes the nodes `lo..=hi` (and the range between them and the awake
    /// range).
    pub fn wake(&mut self, lo: usize, hi: usize) {
        let lo = lo / ALIGN * ALIGN;
        let hi = ((hi + 1).div_ceil(ALIGN) * ALIGN).min(self.nodes);
        self.awake = if self.awake.is_empty() {
            lo..hi
        } else {
            self.awake.start.min(lo)..self.awake.end.max(hi)
        };
    }

    /// Sets the awake range to the nodes `disturbed` says are not at rest
    /// (nothing, if none is); with skipping off, to every node.
    pub fn classify(&mut self, disturbed: impl Fn(usize) -> bool) {
        if !self.enabled {
            self.wake_all();
            return;
        }
        let first = (0..self.nodes).find(|&i| disturbed(i));
        self.awake = 0..0;
        if let Some(lo) = first {
            let hi = (lo..self.nodes).rev().find(|&i| disturbed(i)).unwrap_or(lo);
            self.wake(lo, hi);
        }
    }
}

/// `a ∩ b`.
pub(super) fn intersect(a: &Range<usize>, b: &Range<usize>) -> Range<usize> {
    let start = a.start.max(b.start);
    start..a.end.min(b.end).max(start)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_awake_range_is_aligned_grows_and_reaches_one_span() {
        let mut r = Rest::all_awake(103, 10);
        assert_eq!(ALIGN, 8);
        r.classify(|i| i == 41 || i == 50);
        assert_eq!(r.awake(), 40..56);
        assert_eq!(r.reach(), 24..72);
        r.wake(101, 101);
        assert_eq!(r.awake(), 40..103);
        r.classify(|_| false);
        assert_eq!(r.awake(), 0..0);
        assert_eq!(r.reach(), 0..0);
        r.enabled = false;
        r.classify(|_| false);
        assert_eq!(r.awake(), 0..103);
    }
}
