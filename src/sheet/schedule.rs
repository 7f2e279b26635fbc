//! The link schedule: the links cut into *segments*, and how each step's
//! segments and nodes are shared among the threads.
//!
//! A segment is a stretch of at most [`SEGMENT`] consecutive links whose
//! ends are consecutive nodes too: link `l0 + k` joins `a0 + k` and
//! `b0 + k`. The square grid (links stored row by row: the row's links
//! along x, then those from the row to the next along y) is segments of
//! about a row each, in increasing node order; any other network is
//! segments too, shorter ones. The segments are the unit of the link pass,
//! and their order is the order in which every node receives its links'
//! forces and heat.
//!
//! **Sharing a step among `T` threads.** The nodes are cut into `T` strips
//! (at multiples of [`NODE_BLOCK`]); thread `t` owns strip `t` (it alone
//! writes those nodes' accumulators) and the segments from the first whose
//! `a0` lies in strip `t` (it alone evaluates and commits them). A segment
//! with an end in another strip is evaluated again, from a copy of its
//! state taken before the pass, by each other thread whose strip it
//! touches (a *ghost*), which adds its forces to its own nodes only. So
//! every node gets the same additions in the same order for any `T`, and
//! the result is the same bit for bit.

use super::link_pass::SEGMENT;
use super::node_pass::NODE_BLOCK;
use std::ops::Range;

/// Links `link .. link + len` join nodes `a + k` and `b + k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Segment {
    pub link: u32,
    pub a: u32,
    pub b: u32,
    pub len: u32,
}

impl Segment {
    /// Its links.
    pub fn links(&self) -> Range<usize> {
        self.link as usize..(self.link + self.len) as usize
    }

    /// Whether an end of one of its links lies in `nodes`.
    pub fn touches(&self, nodes: &Range<usize>) -> bool {
        let (a, b, len) = (self.a as usize, self.b as usize, self.len as usize);
        let hit = |s: usize| s < nodes.end && nodes.start < s + len;
        hit(a) || hit(b)
    }
}

/// The links of `ends`, in order, cut into segments.
pub(crate) fn segments(ends: &[[u32; 2]]) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for (l, &[a, b]) in ends.iter().enumerate() {
        if let Some(s) = out.last_mut()
            && (s.len as usize) < SEGMENT
            && s.link + s.len == l as u32
            && s.a + s.len == a
            && s.b + s.len == b
            // a run never holds a link's two ends twice
            && a.max(b) >= s.a.max(s.b) + s.len
        {
            s.len += 1;
            continue;
        }
        out.push(Segment {
            link: l as u32,
            a,
            b,
            len: 1,
        });
    }
    out
}

/// A segment's links' reference geometry when they all have the same:
/// one buffer each, read from L1 by every such segment instead of a
/// per-link array from memory.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Geometry {
    /// `1/L0²`, 1/m², [`SEGMENT`] times.
    pub inv_rest_length_sq: Box<[f64]>,
    /// `L0²`, m², [`SEGMENT`] times.
    pub rest_length_sq: Box<[f64]>,
}

/// The link pass's units: the segments, and what each added to the
/// totals at its last evaluation.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct LinkSchedule {
    /// In link order.
    pub segments: Vec<Segment>,
    /// Per segment: the shared geometry of its links, if they all have the
    /// same (an index into `geometries`).
    pub geometry: Vec<Option<u32>>,
    /// The shared geometries (a grid has one).
    pub geometries: Vec<Geometry>,
    /// One per segment. A segment the awake range leaves out keeps the
    /// sums of its last evaluation (its links have not moved since).
    pub sums: Vec<super::link_pass::SegmentSums>,
    /// The largest `|b − a|` of any link: how far a link reaches.
    pub span: usize,
}

impl LinkSchedule {
    /// The schedule of the links `ends` of reference lengths `rest_length`
    /// (m).
    pub fn new(ends: &[[u32; 2]], rest_length: &[f64]) -> Self {
        let segments = segments(ends);
        let span = ends
            .iter()
            .map(|&[a, b]| a.abs_diff(b) as usize)
            .max()
            .unwrap_or(0);
        let mut geometries: Vec<Geometry> = Vec::new();
        let geometry = segments
            .iter()
            .map(|g| {
                let l0 = rest_length[g.link as usize];
                if rest_length[g.links()]
                    .iter()
                    .any(|l| l.to_bits() != l0.to_bits())
                {
                    return None;
                }
                let at = geometries
                    .iter()
                    .position(|c| c.rest_length_sq[0].to_bits() == (l0 * l0).to_bits())
                    .unwrap_or_else(|| {
                        geometries.push(Geometry {
                            inv_rest_length_sq: vec![1.0 / (l0 * l0); SEGMENT].into(),
                            rest_length_sq: vec![l0 * l0; SEGMENT].into(),
                        });
                        geometries.len() - 1
                    });
                Some(at as u32)
            })
            .collect();
        Self {
            sums: vec![Default::default(); segments.len()],
            segments,
            geometry,
            geometries,
            span,
        }
    }
}

/// What a thread does with one segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Task {
    /// Index of the segment.
    pub segment: u32,
    /// `None`: the thread owns it. `Some(at)`: a ghost, its state copied at
    /// `at` in the snapshot.
    pub ghost: Option<u32>,
}

/// How one step is shared: strips of nodes, owned ranges of links and
/// segments, and each thread's tasks.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Plan {
    /// Threads that have work (the rest of the team idles).
    pub members: usize,
    /// `members + 1` cuts of the node arrays.
    pub node_cuts: Vec<usize>,
    /// `members + 1` cuts of the node blocks.
    pub block_cuts: Vec<usize>,
    /// `members + 1` cuts of the segments (owned ranges).
    pub segment_cuts: Vec<usize>,
    /// `members + 1` cuts of the links (the owned segments' links).
    pub link_cuts: Vec<usize>,
    /// Each thread's segments, in segment order.
    pub tasks: Vec<Vec<Task>>,
    /// For each task, the node below which no later task of the thread
    /// touches the thread's strip: those nodes' sums are final.
    pub finals: Vec<Vec<u32>>,
    /// The segments that have ghosts, with where their copy starts.
    pub ghosted: Vec<(u32, u32)>,
    /// Links in the snapshot.
    pub snapshot_len: usize,
    /// The node range the plan was made for (the reach of the awake
    /// range) and the awake range: the plan is reused while they hold.
    pub made_for: (Range<usize>, Range<usize>, usize),
}

impl Plan {
    /// A plan for `threads` threads over `nodes` nodes, whose links are the
    /// `segments` (`links` of them), for the nodes `awake` and the nodes
    /// their links `reach`. Fewer threads take part when a strip would be
    /// smaller than `min_strip` nodes.
    #[allow(clippy::too_many_arguments)]
    pub fn make(
        &mut self,
        threads: usize,
        nodes: usize,
        links: usize,
        segments: &[Segment],
        awake: Range<usize>,
        reach: Range<usize>,
        min_strip: usize,
    ) {
        let key = (reach.clone(), awake.clone(), threads);
        if self.made_for == key && !self.node_cuts.is_empty() {
            return;
        }
        self.made_for = key;
        let blocks = nodes.div_ceil(NODE_BLOCK);
        // Strips over the reach, on block boundaries.
        let (b0, b1) = (reach.start / NODE_BLOCK, reach.end.div_ceil(NODE_BLOCK));
        let span = b1.saturating_sub(b0);
        let members = threads
            .min((reach.len() / min_strip.max(1)).max(1))
            .min(span.max(1));
        self.members = members;
        self.block_cuts.clear();
        self.block_cuts.push(0);
        for m in 1..members {
            self.block_cuts.push(b0 + span * m / members);
        }
        self.block_cuts.push(blocks);
        self.node_cuts.clear();
        self.node_cuts
            .extend(self.block_cuts.iter().map(|&b| (b * NODE_BLOCK).min(nodes)));
        // Owned segments: from the first whose `a` lies in the strip.
        self.segment_cuts.clear();
        self.segment_cuts.push(0);
        let mut s = 0;
        for m in 1..members {
            let cut = self.node_cuts[m];
            while s < segments.len() && (segments[s].a as usize) < cut {
                s += 1;
            }
            self.segment_cuts.push(s);
        }
        self.segment_cuts.push(segments.len());
        self.link_cuts.clear();
        self.link_cuts.extend(
            self.segment_cuts
                .iter()
                .map(|&s| segments.get(s).map_or(links, |g: &Segment| g.link as usize)),
        );
        // Tasks: the owned segments touching the awake nodes, and the
        // others' segments touching the strip.
        self.tasks.resize_with(members, Vec::new);
        for t in &mut self.tasks {
            t.clear();
        }
        self.finals.resize_with(members, Vec::new);
        self.ghosted.clear();
        self.snapshot_len = 0;
        let mut owner = 0;
        for (k, g) in segments.iter().enumerate() {
            if !g.touches(&awake) {
                continue;
            }
            while k >= self.segment_cuts[owner + 1] {
                owner += 1;
            }
            let mut ghost_at = None;
            for m in 0..members {
                let strip = self.node_cuts[m]..self.node_cuts[m + 1];
                if m == owner {
                    self.tasks[m].push(Task {
                        segment: k as u32,
                        ghost: None,
                    });
                } else if g.touches(&strip) {
                    let at = *ghost_at.get_or_insert_with(|| {
                        let at = self.snapshot_len as u32;
                        self.ghosted.push((k as u32, at));
                        self.snapshot_len += g.len as usize;
                        at
                    });
                    self.tasks[m].push(Task {
                        segment: k as u32,
                        ghost: Some(at),
                    });
                }
            }
        }
        self.find_finals(segments);
    }

    /// Fills `finals` from `tasks`.
    fn find_finals(&mut self, segments: &[Segment]) {
        for m in 0..self.members {
            let strip = self.node_cuts[m]..self.node_cuts[m + 1];
            let (tasks, finals) = (&self.tasks[m], &mut self.finals[m]);
            finals.clear();
            finals.resize(tasks.len(), 0);
            let mut lowest = strip.end;
            for (k, t) in tasks.iter().enumerate().rev() {
                finals[k] = lowest as u32;
                let g = &segments[t.segment as usize];
                for start in [g.a as usize, g.b as usize] {
                    let r = start.max(strip.start)..(start + g.len as usize).min(strip.end);
                    if !r.is_empty() {
                        lowest = lowest.min(r.start);
                    }
                }
            }
        }
    }

    /// Thread `m`'s strip of nodes.
    pub fn strip(&self, m: usize) -> Range<usize> {
        self.node_cuts[m]..self.node_cuts[m + 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_ends(n: u32) -> Vec<[u32; 2]> {
        let mut ends = Vec::new();
        for j in 0..n {
            for i in 0..n - 1 {
                ends.push([i + n * j, i + 1 + n * j]);
            }
            if j + 1 < n {
                for i in 0..n {
                    ends.push([i + n * j, i + n * (j + 1)]);
                }
            }
        }
        ends
    }

    #[test]
    fn a_grid_is_a_segment_a_row_and_direction() {
        let s = segments(&grid_ends(105));
        assert_eq!(s.len(), 105 + 104);
        assert_eq!(
            s[0],
            Segment {
                link: 0,
                a: 0,
                b: 1,
                len: 104
            }
        );
        assert_eq!(
            s[1],
            Segment {
                link: 104,
                a: 0,
                b: 105,
                len: 105
            }
        );
        assert!(s.windows(2).all(|w| w[0].a <= w[1].a));
    }

    #[test]
    fn every_segment_is_owned_once_and_ghosts_touch_their_strip() {
        let ends = grid_ends(61);
        let s = segments(&ends);
        let n = 61 * 61;
        let mut plan = Plan::default();
        plan.make(3, n, ends.len(), &s, 0..n, 0..n, 1);
        assert_eq!(plan.members, 3);
        let mut owned = vec![0; s.len()];
        for (m, tasks) in plan.tasks.iter().enumerate() {
            for t in tasks {
                match t.ghost {
                    None => owned[t.segment as usize] += 1,
                    Some(_) => assert!(s[t.segment as usize].touches(&plan.strip(m))),
                }
            }
            assert!(tasks.windows(2).all(|w| w[0].segment < w[1].segment));
        }
        assert!(owned.iter().all(|&o| o == 1));
        assert!(!plan.ghosted.is_empty());
    }
}
