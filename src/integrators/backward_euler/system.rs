//! The linear system of one Newton iteration, `(M + Δt²K)·δ = −∇Φ`: its
//! pattern (lower triangle, by columns) and symbolic factorisation, built
//! once per sheet; its assembly and its sparse Cholesky solve, once per
//! iteration.

use super::links::LinkData;
use super::start::Start;
use crate::error::{MailleError, Result};
use crate::sheet::Sheet;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use glam::DVec3;
use std::collections::HashMap;

/// The most a self-contact pair's `Δt²·κ·b''` may add to the matrix, as
/// a multiple of its lighter free node's mass. The pair's block
/// `k·[[nnᵀ, −nnᵀ], [−nnᵀ, nnᵀ]]` is eliminated in floating point: the
/// second node's pivot `m + k − k²/(m + k)` loses `k·ε` to rounding, so a
/// barrier near its pole (`k/m` of 10¹⁸ in a 2 g banner at 1/240 s) left a
/// negative pivot. At 10⁸ the rounding is 10⁻⁸ of the mass, and the Newton
/// step's relative motion along `n` is still cut to 10⁻⁸ of the inertial
/// one: the line search, on the exact energy, does the rest.
const PAIR_STIFFNESS_CAP: f64 = 1e8;

/// The linear system's fixed part: which nodes are free, the pattern of
/// `M + Δt²K` (lower triangle, by columns) and its symbolic factorisation.
pub(super) struct System {
    /// The free nodes' index among the unknowns (`u32::MAX`: constrained).
    pub(super) dof: Vec<u32>,
    /// The sorted supports the system was built for.
    pub(super) supports: Vec<u32>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// Per free node, the slots of its diagonal block's lower part
    /// `(0,0) (1,0) (2,0) (1,1) (2,1) (2,2)`.
    diagonal: Vec<[usize; 6]>,
    /// Per link with both ends free, the slots of its off-diagonal block
    /// `[r][c]` (row in the later node, column in the earlier one).
    off: OffSlots,
    /// The pairs of nodes the pattern holds beyond the links (the large
    /// step's self contact, `pairs.rs`), `a < b`, and their blocks' slots.
    extra: HashMap<[u32; 2], Option<[[usize; 3]; 3]>>,
    /// The symbolic factorisation (supernodal, AMD ordering), once per sheet.
    symbolic: SymbolicCholesky<usize>,
    /// The factor's values and the factorisation's scratch, reused.
    factor: Vec<f64>,
    scratch: MemBuffer,
}

/// The unknowns' index of each free node (`u32::MAX`: constrained), and
/// how many are free.
fn free_unknowns(inv_masses: &[f64]) -> (Vec<u32>, u32) {
    let mut dof = vec![u32::MAX; inv_masses.len()];
    let mut k = 0u32;
    for (i, &w) in inv_masses.iter().enumerate() {
        if w > 0.0 {
            dof[i] = k;
            k += 1;
        }
    }
    (dof, k)
}

/// Per link with both ends free, the slots of its off-diagonal block.
type OffSlots = Vec<Option<[[usize; 3]; 3]>>;

/// The lower triangle's pattern by columns (`col_ptr`, `row_idx`): each
/// free node's own block, and for a link between free nodes `p < q` the
/// block at rows of `q`, columns of `p`.
fn pattern(dof: &[u32], ends: &[[u32; 2]], unknowns: usize) -> (Vec<usize>, Vec<usize>) {
    let mut rows: Vec<Vec<usize>> = vec![Vec::new(); unknowns];
    for &p in dof {
        if p == u32::MAX {
            continue;
        }
        let p = 3 * p as usize;
        for c in 0..3 {
            for r in c..3 {
                rows[p + c].push(p + r);
            }
        }
    }
    for &[a, b] in ends {
        let (da, db) = (dof[a as usize], dof[b as usize]);
        if da == u32::MAX || db == u32::MAX || da == db {
            continue;
        }
        let (p, q) = (3 * da.min(db) as usize, 3 * da.max(db) as usize);
        for c in 0..3 {
            for r in 0..3 {
                rows[p + c].push(q + r);
            }
        }
    }
    let mut col_ptr = Vec::with_capacity(unknowns + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    for r in &mut rows {
        r.sort_unstable();
        r.dedup();
        row_idx.extend_from_slice(r);
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}

/// Where each node's diagonal block and each link's off-diagonal block
/// sit among the pattern's values.
fn block_slots(
    dof: &[u32],
    ends: &[[u32; 2]],
    col_ptr: &[usize],
    row_idx: &[usize],
) -> (Vec<[usize; 6]>, OffSlots) {
    let slot = |row: usize, col: usize| -> usize {
        let range = col_ptr[col]..col_ptr[col + 1];
        col_ptr[col]
            + row_idx[range]
                .binary_search(&row)
                .expect("the pattern holds every block")
    };
    let mut diagonal = Vec::new();
    for &p in dof.iter().filter(|&&p| p != u32::MAX) {
        let p = 3 * p as usize;
        diagonal.push([
            slot(p, p),
            slot(p + 1, p),
            slot(p + 2, p),
            slot(p + 1, p + 1),
            slot(p + 2, p + 1),
            slot(p + 2, p + 2),
        ]);
    }
    let off = ends
        .iter()
        .map(|&[a, b]| {
            let (da, db) = (dof[a as usize], dof[b as usize]);
            if da == u32::MAX || db == u32::MAX || da == db {
                return None;
            }
            let (p, q) = (3 * da.min(db) as usize, 3 * da.max(db) as usize);
            let mut s = [[0; 3]; 3];
            for (r, row) in s.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = slot(q + r, p + c);
                }
            }
            Some(s)
        })
        .collect();
    (diagonal, off)
}

/// The pattern's symbolic Cholesky factorisation. Supernodal: a grid's
/// fill is dense enough for its blocked kernels to beat the simplicial
/// one (faer's automatic choice took the simplicial for a 41² sheet, at
/// 4 ms a factorisation).
fn analyse(
    sheet: &Sheet,
    unknowns: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> Result<SymbolicCholesky<usize>> {
    let pattern = SymbolicSparseColMatRef::new_checked(unknowns, unknowns, col_ptr, None, row_idx);
    factorize_symbolic_cholesky(
        pattern,
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        },
    )
    .map_err(|e| MailleError::Unstable {
        time: sheet.time(),
        step: sheet.totals().steps,
        dt: 0.0,
        quantity: format!("the large step's symbolic factorisation failed: {e:?}"),
    })
}

impl System {
    /// The system of `sheet`'s free nodes and intact or broken links.
    pub(super) fn new(sheet: &Sheet) -> Result<Self> {
        Self::with_pairs(sheet, Vec::new())
    }

    /// The system of `sheet`'s free nodes, its links and the pairs of
    /// nodes `extra` (`a < b`, none linked).
    fn with_pairs(sheet: &Sheet, extra: Vec<[u32; 2]>) -> Result<Self> {
        let nodes = sheet.network().nodes();
        let links = sheet.network().links().ends();
        let mut ends = links.to_vec();
        ends.extend_from_slice(&extra);
        let supports = sheet.supports().into_owned();
        let (dof, free) = free_unknowns(nodes.inv_masses());
        let unknowns = 3 * free as usize;
        let (col_ptr, row_idx) = pattern(&dof, &ends, unknowns);
        let (diagonal, mut off) = block_slots(&dof, &ends, &col_ptr, &row_idx);
        let extra = extra.into_iter().zip(off.drain(links.len()..)).collect();
        let values = vec![0.0; row_idx.len()];
        let symbolic = analyse(sheet, unknowns, &col_ptr, &row_idx)?;
        let factor = vec![0.0; symbolic.len_val()];
        let scratch = MemBuffer::new(
            symbolic
                .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
                .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq)),
        );
        Ok(Self {
            dof,
            supports,
            col_ptr,
            row_idx,
            values,
            diagonal,
            off,
            extra,
            symbolic,
            factor,
            scratch,
        })
    }

    /// Makes the pattern hold the blocks of the pairs of nodes `pairs`
    /// (`a < b`, none linked): if one is missing, the pattern and its
    /// symbolic factorisation are built again with them, the pairs held
    /// before and `likely()` (pairs about to need it, asked only then), or without the ones
    /// held before when they have grown past four times those needed.
    pub(super) fn hold_pairs(
        &mut self,
        sheet: &Sheet,
        pairs: &[[u32; 2]],
        likely: impl FnOnce() -> Vec<[u32; 2]>,
    ) -> Result<()> {
        if pairs.iter().all(|p| self.extra.contains_key(p)) {
            return Ok(());
        }
        let mut all: Vec<[u32; 2]> = pairs.iter().copied().chain(likely()).collect();
        if self.extra.len() <= 4 * all.len() + 256 {
            all.extend(self.extra.keys().copied());
        }
        all.sort_unstable();
        all.dedup();
        *self = Self::with_pairs(sheet, all)?;
        Ok(())
    }

    /// Whether this system still fits `sheet` (its nodes and supports).
    pub(super) fn fits(&self, sheet: &Sheet) -> bool {
        self.dof.len() == sheet.network().nodes().len() && *self.supports == *sheet.supports()
    }

    /// How many unknowns: three per free node.
    pub(super) fn unknowns(&self) -> usize {
        self.col_ptr.len() - 1
    }

    /// The step `δ` of the free node `i` among the unknowns' `delta`, or
    /// `None` for a constrained node.
    #[inline]
    pub(super) fn node_step(&self, i: usize, delta: &[f64]) -> Option<DVec3> {
        if i >= self.dof.len() {
            return None;
        }
        let p = self.dof[i];
        if p == u32::MAX {
            return None;
        }
        let p = 3 * p as usize;
        Some(DVec3::new(delta[p], delta[p + 1], delta[p + 2]))
    }

    /// Assembles `rhs = −∇Φ` and `M + Δt²K` at `x` from the forces `force`
    /// there: the nodes' masses, the links' (near-slack, when `near_slack`)
    /// stiffnesses and the contact barrier's `κ·b''·n⊗n`. Returns whether a
    /// near-slack stiffness entered the matrix.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn assemble(
        &mut self,
        data: &LinkData,
        start: &Start,
        target: &[DVec3],
        x: &[DVec3],
        force: &[DVec3],
        dt2: f64,
        near_slack: bool,
        rhs: &mut [f64],
    ) -> bool {
        self.values.fill(0.0);
        self.add_inertia(start, target, x, force, dt2, rhs);
        let modified = self.add_links(data, x, dt2, near_slack);
        self.add_barrier(data, x, dt2);
        self.add_pairs(data, start, x, dt2);
        modified
    }

    /// Adds `scale·block` (symmetric) to free node `node`'s diagonal block
    /// (nothing for a constrained node).
    fn add_diagonal(&mut self, node: usize, scale: f64, block: &[[f64; 3]; 3]) {
        let dof = self.dof[node];
        if dof == u32::MAX {
            return;
        }
        let d = &self.diagonal[dof as usize];
        self.values[d[0]] += scale * block[0][0];
        self.values[d[1]] += scale * block[1][0];
        self.values[d[2]] += scale * block[2][0];
        self.values[d[3]] += scale * block[1][1];
        self.values[d[4]] += scale * block[2][1];
        self.values[d[5]] += scale * block[2][2];
    }

    /// The self-contact barrier's `Δt²κ·b''·n⊗n` on each touching pair's
    /// diagonal blocks and, with the opposite sign, its off-diagonal one
    /// (held by [`Self::hold_pairs`]).
    fn add_pairs(&mut self, data: &LinkData, start: &Start, x: &[DVec3], dt2: f64) {
        let Some(p) = &data.pairs else {
            return;
        };
        p.touches(x, |t| {
            let nodes = &t.nodes[..t.len];
            // the lighter free node's mass: the cap on the pair's stiffness
            let mass = nodes
                .iter()
                .filter(|&&i| start.free[i])
                .map(|&i| start.mass[i])
                .fold(f64::INFINITY, f64::min);
            let k = (dt2 * t.terms[2]).min(PAIR_STIFFNESS_CAP * mass);
            let nn = t.normal;
            let block = [
                [nn.x * nn.x, nn.x * nn.y, nn.x * nn.z],
                [nn.y * nn.x, nn.y * nn.y, nn.y * nn.z],
                [nn.z * nn.x, nn.z * nn.y, nn.z * nn.z],
            ];
            if t.len == 2 {
                let (a, b) = (t.nodes[0], t.nodes[1]);
                for node in [a, b] {
                    self.add_diagonal(node, k, &block);
                }
                if let Some(Some(o)) = self.extra.get(&[a as u32, b as u32]) {
                    for r in 0..3 {
                        for c in 0..3 {
                            self.values[o[r][c]] -= k * block[r][c];
                        }
                    }
                }
                return;
            }
            // a node and a link: `κ·b''·g gᵀ ⊗ n⊗n`, `g = (1, −(1 − t), −t)`
            let g = t.coef;
            for (&node, gk) in nodes.iter().zip(g) {
                self.add_diagonal(node, k * gk * gk, &block);
            }
            let (c, ends) = (nodes[0] as u32, [nodes[1] as u32, nodes[2] as u32]);
            let mut add = |o: &[[usize; 3]; 3], scale: f64| {
                for r in 0..3 {
                    for col in 0..3 {
                        self.values[o[r][col]] += scale * block[r][col];
                    }
                }
            };
            for (e, ge) in ends.into_iter().zip([g[1], g[2]]) {
                if let Some(Some(o)) = self.extra.get(&[c.min(e), c.max(e)]) {
                    add(o, k * ge);
                }
            }
            if let Some(o) = t.link.and_then(|l| self.off[l].as_ref()) {
                add(o, k * g[1] * g[2]);
            }
        });
    }

    /// The gradient's rows and the mass on the diagonal.
    fn add_inertia(
        &mut self,
        start: &Start,
        target: &[DVec3],
        x: &[DVec3],
        force: &[DVec3],
        dt2: f64,
        rhs: &mut [f64],
    ) {
        let mass = &start.mass;
        for i in 0..self.dof.len() {
            let p = self.dof[i];
            if p == u32::MAX {
                continue;
            }
            let p = p as usize;
            let grad = mass[i] * (x[i] - target[i]) - dt2 * force[i];
            rhs[3 * p] = -grad.x;
            rhs[3 * p + 1] = -grad.y;
            rhs[3 * p + 2] = -grad.z;
            let d = &self.diagonal[p];
            self.values[d[0]] += mass[i];
            self.values[d[3]] += mass[i];
            self.values[d[5]] += mass[i];
        }
    }

    /// Each intact link's `Δt²K` on its ends' diagonal blocks and, with
    /// the opposite sign, its off-diagonal block.
    fn add_links(&mut self, data: &LinkData, x: &[DVec3], dt2: f64, near_slack: bool) -> bool {
        let mut modified = false;
        for l in 0..data.ends.len() {
            if !data.intact[l] {
                continue;
            }
            let Some((k, near)) = data.newton_stiffness(l, x, near_slack) else {
                continue;
            };
            modified |= near;
            let [a, b] = data.ends[l];
            for node in [a, b] {
                self.add_diagonal(node as usize, dt2, &k);
            }
            if let Some(o) = &self.off[l] {
                for r in 0..3 {
                    for c in 0..3 {
                        self.values[o[r][c]] -= dt2 * k[r][c];
                    }
                }
            }
        }
        modified
    }

    /// The contact barrier's stiffness `Δt²κ·b''(d)·n⊗n` on the nodes
    /// within its gap of a body, and friction's `Δt²μλ·f₁/|u|·(I − n⊗n)`.
    fn add_barrier(&mut self, data: &LinkData, x: &[DVec3], dt2: f64) {
        let Some(p) = &data.barrier else {
            return;
        };
        let placed = p.placed(x);
        for &i in &p.nodes {
            let i = i as usize;
            let dof = self.dof[i];
            if dof == u32::MAX {
                continue;
            }
            let slot = &self.diagonal[dof as usize];
            let values = &mut self.values;
            p.touches(x[i], &placed, |t| {
                let k = dt2 * p.of(&t)[2];
                let nn = t.normal;
                values[slot[0]] += k * nn.x * nn.x;
                values[slot[1]] += k * nn.y * nn.x;
                values[slot[2]] += k * nn.z * nn.x;
                values[slot[3]] += k * nn.y * nn.y;
                values[slot[4]] += k * nn.z * nn.y;
                values[slot[5]] += k * nn.z * nn.z;
            });
        }
        // friction: Δt²·μλ·f₁/|u|·(I − n⊗n)
        for c in &p.slips {
            let dof = self.dof[c.node as usize];
            if dof == u32::MAX {
                continue;
            }
            let k = dt2 * p.slip_state(c, x, &placed).stiffness;
            let nn = c.normal;
            let slot = &self.diagonal[dof as usize];
            self.values[slot[0]] += k * (1.0 - nn.x * nn.x);
            self.values[slot[1]] -= k * nn.y * nn.x;
            self.values[slot[2]] -= k * nn.z * nn.x;
            self.values[slot[3]] += k * (1.0 - nn.y * nn.y);
            self.values[slot[4]] -= k * nn.z * nn.y;
            self.values[slot[5]] += k * (1.0 - nn.z * nn.z);
        }
    }

    /// Factorises the assembled matrix and solves it in place for each
    /// column of `delta` (`unknowns` long each, one after the other; the
    /// right-hand sides on entry).
    pub(super) fn solve(&mut self, sheet: &Sheet, dt: f64, delta: &mut [f64]) -> Result<()> {
        let unknowns = self.unknowns();
        let Self {
            symbolic,
            factor,
            scratch,
            col_ptr,
            row_idx,
            values,
            ..
        } = self;
        let matrix = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(unknowns, unknowns, &*col_ptr, None, &*row_idx),
            &*values,
        );
        let llt = symbolic
            .factorize_numeric_llt::<f64>(
                factor,
                matrix,
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(scratch),
                Default::default(),
            )
            .map_err(|e| MailleError::Unstable {
                time: sheet.time(),
                step: sheet.totals().steps,
                dt,
                quantity: format!(
                    "the large step's matrix M + Δt²K is not positive definite: {e:?}"
                ),
            })?;
        if unknowns == 0 {
            return Ok(());
        }
        for column in delta.chunks_mut(unknowns) {
            llt.solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(column, unknowns, 1),
                Par::Seq,
                MemStack::new(scratch),
            );
        }
        Ok(())
    }
}
