//! What Newton needs of the links: each link's energy, force and
//! stiffness at some positions (tension-only, at the step's start plastic
//! strain), and their sums with the contact barrier's.

use super::contact::Barrier;
use super::pairs::PairBarrier;
use crate::material::LinkLawKind;
use crate::sheet::Sheet;
use glam::DVec3;

/// One link's state at some positions: its energy, the force on `a`
/// (towards `b` when taut), and its stiffness block.
struct LinkState {
    energy: f64,
    force_on_a: DVec3,
    stiffness: [[f64; 3]; 3],
}

/// The link `l` between positions `xa`, `xb`: energy, force, stiffness.
#[inline]
fn link_state(
    law: LinkLawKind,
    youngs: f64,
    rest_length: f64,
    area: f64,
    plastic_strain: f64,
    xa: DVec3,
    xb: DVec3,
) -> LinkState {
    let d = xb - xa;
    let l2 = d.length_squared();
    let l0 = rest_length;
    let stretch_sq = l2 / (l0 * l0);
    let volume = area * l0;
    let (strain, stretch) = match law {
        LinkLawKind::GreenLagrange => (0.5 * (stretch_sq - 1.0), stretch_sq.sqrt()),
        LinkLawKind::Hookean => {
            let s = stretch_sq.sqrt();
            (s - 1.0, s)
        }
    };
    let elastic = strain - plastic_strain;
    if elastic <= 0.0 || l2 == 0.0 {
        return LinkState {
            energy: 0.0,
            force_on_a: DVec3::ZERO,
            stiffness: [[0.0; 3]; 3],
        };
    }
    let s = youngs * elastic;
    let l = l2.sqrt();
    let n = d / l;
    // T: axial force; k: dT/dℓ.
    let (tension, k) = match law {
        LinkLawKind::GreenLagrange => (area * stretch * s, area / l0 * (youngs * stretch_sq + s)),
        LinkLawKind::Hookean => (area * s, area * youngs / l0),
    };
    let across = tension / l;
    let mut stiffness = [[0.0; 3]; 3];
    let nn = [n.x, n.y, n.z];
    for (r, row) in stiffness.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let delta = if r == c { 1.0 } else { 0.0 };
            *v = k * nn[r] * nn[c] + across * (delta - nn[r] * nn[c]);
        }
    }
    LinkState {
        energy: volume * 0.5 * youngs * elastic * elastic,
        force_on_a: tension * n,
        stiffness,
    }
}

/// Elastic strain below zero within which a slack link keeps its axial
/// stiffness in Newton's matrix ([`LinkData::newton_stiffness`]): about a
/// sheet's strain when it sags under its own weight (a 76 mm aluminium
/// sheet sags 70 µm: strains near 1e-6). Measured on
/// `examples/drop_then_strike.rs` (0.3 s of settling) with the band read
/// from a switch since removed (commit 7339dc2 had it on from the first
/// iteration): 752 Newton iterations with none, 648 with 1e-6, 657 with
/// 1e-5, 3350 with 1e-4 (a band that wide holds links that stay slack at
/// the solution, and Newton with their stiffness converges only
/// linearly).
const NEAR_SLACK: f64 = 1e-6;

/// What Newton needs of the links, gathered once a step.
pub(super) struct LinkData<'a> {
    pub(super) law: LinkLawKind,
    /// Young's modulus 𝔼, Pa.
    pub(super) youngs: f64,
    pub(super) ends: &'a [[u32; 2]],
    pub(super) rest: &'a [f64],
    pub(super) area: &'a [f64],
    pub(super) plastic: &'a [f64],
    pub(super) intact: &'a [bool],
    /// The shortest intact link's rest length, m (∞ without one).
    shortest: f64,
    /// The contact barrier of the attempt in hand, if a body is near.
    pub(super) barrier: Option<Barrier<'a>>,
    /// The barrier between the sheet's own nodes, if its self contact is on.
    pub(super) pairs: Option<PairBarrier<'a>>,
}

impl<'a> LinkData<'a> {
    /// The links of `sheet`, without contact.
    pub(super) fn of(sheet: &'a Sheet) -> Self {
        let material = sheet.material();
        let links = sheet.network().links();
        Self {
            law: material.law,
            youngs: material.youngs_modulus,
            ends: links.ends(),
            rest: links.rest_lengths(),
            area: links.areas(),
            plastic: links.plastic_strains(),
            intact: links.intact(),
            shortest: links.shortest_intact().unwrap_or(f64::INFINITY),
            barrier: None,
            pairs: None,
        }
    }

    /// The shortest intact link's rest length, m.
    pub(super) fn shortest(&self) -> f64 {
        self.shortest
    }

    fn state(&self, l: usize, x: &[DVec3]) -> LinkState {
        let [a, b] = self.ends[l];
        link_state(
            self.law,
            self.youngs,
            self.rest[l],
            self.area[l],
            self.plastic[l],
            x[a as usize],
            x[b as usize],
        )
    }

    /// The stiffness Newton's matrix gives link `l` at `x`: its own while
    /// taut; while slack by less than `NEAR_SLACK` of elastic strain, the
    /// axial stiffness it takes the moment it goes taut. (A slack link
    /// with none sends the Newton step far through its kink, the line
    /// search stops it there, still just slack, and the next iteration
    /// does the same: Newton crawls at steps of `1/(k+1)`. With the
    /// stiffness it reaches the kink's far side at once; the matrix stays
    /// positive definite and the direction a descent one.)
    ///
    /// Returns the stiffness and whether it is the near-slack one; `near`
    /// off gives the exact matrix.
    pub(super) fn newton_stiffness(
        &self,
        l: usize,
        x: &[DVec3],
        near: bool,
    ) -> Option<([[f64; 3]; 3], bool)> {
        let s = self.state(l, x);
        if s.energy != 0.0 {
            return Some((s.stiffness, false));
        }
        if !near {
            return None;
        }
        let [a, b] = self.ends[l];
        let d = x[b as usize] - x[a as usize];
        let l2 = d.length_squared();
        let l0 = self.rest[l];
        if l2 == 0.0 {
            return None;
        }
        let stretch_sq = l2 / (l0 * l0);
        let (strain, k) = match self.law {
            LinkLawKind::GreenLagrange => (
                0.5 * (stretch_sq - 1.0),
                self.area[l] / l0 * self.youngs * stretch_sq,
            ),
            LinkLawKind::Hookean => (stretch_sq.sqrt() - 1.0, self.area[l] * self.youngs / l0),
        };
        if strain - self.plastic[l] < -NEAR_SLACK {
            return None;
        }
        let n = d / l2.sqrt();
        let nn = [n.x, n.y, n.z];
        let mut stiffness = [[0.0; 3]; 3];
        for (r, row) in stiffness.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = k * nn[r] * nn[c];
            }
        }
        Some((stiffness, true))
    }

    /// `Σ ψ` and the link forces on every node at `x` (with the contact
    /// barrier's, when `contact`: on the nodes, and its reaction on the
    /// implicit bodies, `force[n + j]`).
    pub(super) fn energy_and_forces(&self, x: &[DVec3], force: &mut [DVec3], contact: bool) -> f64 {
        force.fill(DVec3::ZERO);
        let mut energy = 0.0;
        for l in 0..self.ends.len() {
            if !self.intact[l] {
                continue;
            }
            let s = self.state(l, x);
            let [a, b] = self.ends[l];
            force[a as usize] += s.force_on_a;
            force[b as usize] -= s.force_on_a;
            energy += s.energy;
        }
        if contact && let Some(p) = &self.barrier {
            let placed = p.placed(x);
            for &i in &p.nodes {
                let i = i as usize;
                p.touches(x[i], &placed, |t| {
                    let [e, push, _] = p.of(&t);
                    force[i] += push * t.normal;
                    if let Some(j) = p.implicit[t.body] {
                        // the reaction on the body at the surface point:
                        // a force on its centre, a torque about it
                        let on_body = -push * t.normal;
                        force[p.n + 2 * j] += on_body;
                        force[p.n + 2 * j + 1] += (t.surface - p.centre(j, x)).cross(on_body);
                    }
                    energy += e;
                });
            }
            for c in &p.slips {
                let i = c.node as usize;
                let st = p.slip_state(c, x, &placed);
                let on_node = -st.stiffness * st.slip;
                force[i] += on_node;
                if let Some(j) = p.implicit[c.body] {
                    force[p.n + 2 * j] -= on_node;
                    force[p.n + 2 * j + 1] += (st.point - p.centre(j, x)).cross(-on_node);
                }
                energy += st.energy;
            }
        }
        if contact && let Some(p) = &self.pairs {
            p.touches(x, |t| {
                let push = t.terms[1] * t.normal;
                if t.len == 2 {
                    force[t.nodes[0]] += push;
                    force[t.nodes[1]] -= push;
                } else {
                    // (a node and a link: the push on the node, shared by
                    // the link's ends as `q` is, `g = (1, −(1 − t), −t)`)
                    for k in 0..3 {
                        force[t.nodes[k]] += t.coef[k] * push;
                    }
                }
                energy += t.terms[0];
            });
        }
        energy
    }

    /// `Σ ψ` at `x` (with the contact barrier's, when `contact`).
    pub(super) fn energy(&self, x: &[DVec3], contact: bool) -> f64 {
        let links: f64 = (0..self.ends.len())
            .filter(|&l| self.intact[l])
            .map(|l| self.state(l, x).energy)
            .sum();
        let barrier = match (&self.barrier, contact) {
            (Some(p), true) => p.energy(x) + p.friction_energy(x),
            _ => 0.0,
        };
        let pairs = match (&self.pairs, contact) {
            (Some(p), true) => p.energy(x),
            _ => 0.0,
        };
        links + barrier + pairs
    }
}
