//! The dynamic bodies inside the large step's solve: each body's end
//! centre of mass `c` and its rotation `θ` past the one its start spin
//! gives join the unknowns, with the inertia
//! `½·M·|c − ĉ|² + ½·θᵀ·I·θ` (`ĉ` where its start velocity takes it),
//! coupled to the nodes through the contact barrier, so the contact
//! impulse is implicit on both sides: a body pressed into the sheet is
//! held, not thrown.
//!
//! A node in contact at the surface point `s` moves with the body's
//! twist as `δs = δc + δθ × r` (`r = s − c`), so its barrier couples the
//! node to the body through `a = Gᵀn` (`G = [I, −[r]×]`). The Newton
//! system is the nodes' `K` (sparse, factorised once an iteration)
//! bordered by the bodies:
//!
//! ```text
//! [ K   C ] [δx]   [r_x]      C = −Δt²κb″·n·aᵀ at each node in contact with a body
//! [ Cᵀ  B ] [δq] = [r_q]      B = diag(M·I, I) + Σ Δt²κb″·a·aᵀ
//!
//! K·y = r_x,  K·Z = C,  (B − CᵀZ)·δq = r_q − Cᵀy,  δx = y − Z·δq      (a Schur complement)
//! ```

use super::contact::Mover;
use super::links::LinkData;
use super::system::System;
use crate::error::Result;
use crate::sheet::Sheet;
use glam::DVec3;

/// The implicit bodies of an attempt (the barrier's [`Mover`]s); body
/// `j`'s centre is the unknown `x[n + 2j]` and its rotation `x[n + 2j + 1]`.
pub(super) struct Bodies<'a> {
    movers: &'a [Mover],
    /// Where Newton starts each body: its centre of mass now, and the
    /// rotation back to where it is now (`−Δt·ω`).
    pub(super) starts: Vec<[DVec3; 2]>,
}

impl<'a> Bodies<'a> {
    /// The implicit bodies of `data`'s barrier (none without one), for a
    /// step of `dt` (s).
    pub(super) fn of(data: &'a LinkData, dt: f64) -> Self {
        let Some(p) = &data.barrier else {
            return Self {
                movers: &[],
                starts: Vec::new(),
            };
        };
        Self {
            movers: &p.movers,
            starts: p
                .movers
                .iter()
                .map(|m| {
                    let b = &p.bodies()[m.body];
                    [b.center_of_mass, -dt * b.angvel]
                })
                .collect(),
        }
    }

    /// Whether there are none.
    pub(super) fn is_empty(&self) -> bool {
        self.movers.is_empty()
    }

    /// The bodies' inertia terms with their unknowns after the `n` nodes
    /// of `x`, J·s².
    pub(super) fn inertia(&self, x: &[DVec3], n: usize) -> f64 {
        self.movers
            .iter()
            .enumerate()
            .map(|(j, m)| {
                let (c, theta) = (x[n + 2 * j], x[n + 2 * j + 1]);
                0.5 * m.mass * (c - m.target).length_squared() + 0.5 * theta.dot(m.inertia * theta)
            })
            .sum()
    }

    /// `∂Φ/∂c_j = M·(c − ĉ) − Δt²·F` and `∂Φ/∂θ_j = I·θ − Δt²·τ` (`F`, `τ`
    /// the barrier's force and torque on the body, in `f` after the nodes).
    pub(super) fn gradient(
        &self,
        j: usize,
        x: &[DVec3],
        f: &[DVec3],
        dt2: f64,
        n: usize,
    ) -> [DVec3; 2] {
        let m = &self.movers[j];
        [
            m.mass * (x[n + 2 * j] - m.target) - dt2 * f[n + 2 * j],
            m.inertia * x[n + 2 * j + 1] - dt2 * f[n + 2 * j + 1],
        ]
    }

    /// The Newton step of nodes and bodies by the Schur complement of the
    /// bodies' block (module docs), `system` assembled at `x` with the
    /// right-hand side `rhs` and the forces `force`. Returns the nodes'
    /// step, the bodies' (centre, rotation; two slots a body) and their
    /// right-hand side `−∂Φ/∂q`, in the same slots (`sheet` and `dt`, s,
    /// name the step in an error).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn schur_solve(
        &self,
        data: &LinkData,
        sheet: &Sheet,
        dt: f64,
        system: &mut System,
        x: &[DVec3],
        force: &[DVec3],
        rhs: &[f64],
    ) -> Result<(Vec<f64>, Vec<DVec3>, Vec<DVec3>)> {
        let p = data.barrier.as_ref().expect("bodies come with a barrier");
        let dt2 = dt * dt;
        let n = p.n;
        let nb = self.movers.len();
        let m = 6 * nb;
        let unknowns = system.unknowns();
        // The couplings: (node's first unknown, body, n, a = Gᵀn, Δt²κb″).
        let mut couplings = Vec::new();
        let placed = p.placed(x);
        for &i in &p.nodes {
            let i = i as usize;
            let dof = system.dof[i];
            if dof == u32::MAX {
                continue;
            }
            p.touches(x[i], &placed, |t| {
                let Some(j) = p.implicit[t.body] else {
                    return;
                };
                let nn = t.normal;
                let r = t.surface - p.centre(j, x);
                // a = Gᵀn: n for the centre, r × n for the rotation
                let rn = r.cross(nn);
                let a = [nn.x, nn.y, nn.z, rn.x, rn.y, rn.z];
                couplings.push((3 * dof as usize, j, nn, a, dt2 * p.of(&t)[2]));
            });
        }
        // friction with an implicit body: its two tangent directions
        for c in &p.slips {
            let dof = system.dof[c.node as usize];
            let Some(j) = p.implicit[c.body] else {
                continue;
            };
            if dof == u32::MAX {
                continue;
            }
            let st = p.slip_state(c, x, &placed);
            let r = st.point - p.centre(j, x);
            let (t1, t2) = c.normal.any_orthonormal_pair();
            for t in [t1, t2] {
                let rt = r.cross(t);
                let a = [t.x, t.y, t.z, rt.x, rt.y, rt.z];
                couplings.push((3 * dof as usize, j, t, a, dt2 * st.stiffness));
            }
        }
        // [r_x, C's 6·nb columns], solved with one factorisation.
        let mut columns = vec![0.0; unknowns * (1 + m)];
        columns[..unknowns].copy_from_slice(rhs);
        for &(row, j, nn, a, kk) in &couplings {
            for (c, ac) in a.iter().enumerate() {
                let col = &mut columns[unknowns * (1 + 6 * j + c)..];
                for r in 0..3 {
                    col[row + r] -= kk * nn[r] * ac;
                }
            }
        }
        system.solve(sheet, dt, &mut columns)?;
        let (y, z) = columns.split_at(unknowns);
        // S = B − CᵀZ and its right-hand side r_q − Cᵀy.
        let mut s = vec![vec![0.0; m]; m];
        let mut b = vec![0.0; m];
        let mut body_rhs = Vec::with_capacity(2 * nb);
        for j in 0..nb {
            let g = self.gradient(j, x, force, dt2, n);
            body_rhs.push(-g[0]);
            body_rhs.push(-g[1]);
            for r in 0..3 {
                s[6 * j + r][6 * j + r] += self.movers[j].mass;
                for c in 0..3 {
                    s[6 * j + 3 + r][6 * j + 3 + c] += self.movers[j].inertia.col(c)[r];
                }
                b[6 * j + r] = -g[0][r];
                b[6 * j + 3 + r] = -g[1][r];
            }
        }
        let mut nz = vec![0.0; m];
        for &(row, j, nn, a, kk) in &couplings {
            let nv = |v: &[f64]| nn.x * v[row] + nn.y * v[row + 1] + nn.z * v[row + 2];
            let ny = nv(y);
            for (col, v) in nz.iter_mut().enumerate() {
                *v = nv(&z[unknowns * col..unknowns * (col + 1)]);
            }
            for (r, ar) in a.iter().enumerate() {
                for (c, ac) in a.iter().enumerate() {
                    s[6 * j + r][6 * j + c] += kk * ar * ac;
                }
                // (Cᵀv)_(j,r) = −kk·a_r·(n·v_p)
                b[6 * j + r] += kk * ar * ny;
                for (col, nzc) in nz.iter().enumerate() {
                    s[6 * j + r][col] += kk * ar * nzc;
                }
            }
        }
        let dq = dense_solve(s, b).unwrap_or_else(|| vec![0.0; m]);
        let mut delta = y.to_vec();
        for (col, &v) in dq.iter().enumerate() {
            if v != 0.0 {
                let zc = &z[unknowns * col..unknowns * (col + 1)];
                for (d, zv) in delta.iter_mut().zip(zc) {
                    *d -= zv * v;
                }
            }
        }
        let body_delta = (0..2 * nb)
            .map(|k| DVec3::new(dq[3 * k], dq[3 * k + 1], dq[3 * k + 2]))
            .collect();
        Ok((delta, body_delta, body_rhs))
    }
}

/// `x` with `a·x = b` by Gaussian elimination with partial pivoting;
/// `None` if `a` is singular.
fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let m = b.len();
    for c in 0..m {
        let p = (c..m).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c] == 0.0 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..m {
            let f = a[r][c] / a[c][c];
            if f != 0.0 {
                for k in c..m {
                    a[r][k] -= f * a[c][k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    let mut x = vec![0.0; m];
    for r in (0..m).rev() {
        let s: f64 = (r + 1..m).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}
