//! What a renderer draws of a sheet: its nodes as a vertex buffer, a
//! surface of triangles over its intact links whose faces vanish as links
//! rupture, per-vertex normals, the intact links as debug lines, and a
//! per-node value to colour by.
//!
//! The surface's faces are the network's *cells*, its 4-cycles of links
//! (a square grid's `(n − 1)²` squares), found once from the topology and
//! wound consistently (each cell's neighbours across a shared link turn
//! the other way round it, so the normals of a grid all point along its
//! normal, +z unposed). A cell is drawn, as two triangles, while its four
//! links are intact.

use super::Sheet;
use glam::DVec3;
use std::collections::{HashMap, VecDeque};

/// A sheet's cells, for drawing (module docs).
#[derive(Clone, Debug)]
pub struct SheetSurface {
    /// Each cell's nodes in winding order.
    cells: Vec<[u32; 4]>,
    /// Each cell's links: `(c0, c1)`, `(c1, c2)`, `(c2, c3)`, `(c3, c0)`.
    links: Vec<[u32; 4]>,
}

impl SheetSurface {
    /// The cells of `sheet`'s network (its links at the start, broken
    /// ones included).
    pub fn new(sheet: &Sheet) -> Self {
        let network = sheet.network();
        let n = network.nodes().len();
        let ends = network.links().ends();
        let mut neighbours = vec![Vec::new(); n];
        let mut link_of = HashMap::with_capacity(ends.len());
        for (l, &[a, b]) in ends.iter().enumerate() {
            neighbours[a as usize].push(b);
            neighbours[b as usize].push(a);
            link_of.insert((a.min(b), a.max(b)), l as u32);
        }
        for row in &mut neighbours {
            row.sort_unstable();
            row.dedup();
        }
        let link = |a: u32, b: u32| link_of[&(a.min(b), a.max(b))];
        // each 4-cycle once: from its smallest node `a`, its neighbours
        // `b < d` there, and a common neighbour `c` of theirs above `a`
        let mut cells = Vec::new();
        for a in 0..n as u32 {
            let na = &neighbours[a as usize];
            for (k, &b) in na.iter().enumerate().filter(|(_, b)| **b > a) {
                for &d in na[k + 1..].iter().filter(|d| **d > a) {
                    for &c in &neighbours[b as usize] {
                        if c > a && c != d && neighbours[d as usize].binary_search(&c).is_ok() {
                            cells.push([a, b, c, d]);
                        }
                    }
                }
            }
        }
        wind_consistently(&mut cells);
        let links = cells
            .iter()
            .map(|&[a, b, c, d]| [link(a, b), link(b, c), link(c, d), link(d, a)])
            .collect();
        Self { cells, links }
    }

    /// The cells (each a 4-cycle of nodes, in winding order).
    pub fn cells(&self) -> &[[u32; 4]] {
        &self.cells
    }

    /// The cells whose four links are intact in `sheet`: each its index
    /// into [`Self::cells`] and its nodes in winding order.
    pub fn drawn_cells<'a>(
        &'a self,
        sheet: &'a Sheet,
    ) -> impl Iterator<Item = (u32, [u32; 4])> + 'a {
        let intact = sheet.network().links().intact();
        self.cells
            .iter()
            .zip(&self.links)
            .enumerate()
            .filter(move |(_, (_, links))| links.iter().all(|&l| intact[l as usize]))
            .map(|(k, (cell, _))| (k as u32, *cell))
    }

    /// Replaces `out` with the triangles of the cells whose four links are
    /// intact in `sheet` (two a cell, `[c0, c1, c2]` and `[c0, c2, c3]`),
    /// node indices into [`Sheet::positions_into`]'s vertices.
    pub fn triangles_into(&self, sheet: &Sheet, out: &mut Vec<[u32; 3]>) {
        out.clear();
        for (_, [a, b, c, d]) in self.drawn_cells(sheet) {
            out.push([a, b, c]);
            out.push([a, c, d]);
        }
    }

    /// Replaces `out` with each node's unit normal: the area-weighted mean
    /// of the normals of the drawn triangles round it (zero for a node on
    /// none).
    pub fn normals_into(&self, sheet: &Sheet, out: &mut Vec<[f32; 3]>) {
        let p = sheet.network().nodes().positions();
        let mut sum = vec![DVec3::ZERO; p.len()];
        for (_, cell) in self.drawn_cells(sheet) {
            let [a, b, c, d] = cell.map(|k| k as usize);
            for [i, j, k] in [[a, b, c], [a, c, d]] {
                // (twice the area along the normal)
                let w = (p.get(j) - p.get(i)).cross(p.get(k) - p.get(i));
                for v in [i, j, k] {
                    sum[v] += w;
                }
            }
        }
        out.clear();
        out.extend(
            sum.iter()
                .map(|s| s.normalize_or_zero().as_vec3().to_array()),
        );
    }
}

/// Where a ray meets a sheet's surface ([`SheetSurface::cast_ray`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// The ray's parameter at the hit: the point is `origin + toi·dir`
    /// (in units of `dir`'s length).
    pub toi: f64,
    /// The point hit, m.
    pub point: DVec3,
    /// The unit normal of the triangle hit, turned to face the ray.
    pub normal: DVec3,
    /// The node of that triangle nearest the point.
    pub node: u32,
    /// The cell hit (an index into [`SheetSurface::cells`]).
    pub cell: u32,
}

impl SheetSurface {
    /// The first point where the ray `origin + t·dir`, `0 ≤ t ≤ max_toi`,
    /// meets a drawn triangle of `sheet` (the cells whose links are intact:
    /// a ray passes through a torn hole), by Möller–Trumbore on each.
    pub fn cast_ray(
        &self,
        sheet: &Sheet,
        origin: DVec3,
        dir: DVec3,
        max_toi: f64,
    ) -> Option<SurfaceHit> {
        let p = sheet.network().nodes().positions();
        let mut best: Option<SurfaceHit> = None;
        for (k, cell) in self.drawn_cells(sheet) {
            let [a, b, c, d] = cell.map(|i| i as usize);
            for [i, j, m] in [[a, b, c], [a, c, d]] {
                let (v0, v1, v2) = (p.get(i), p.get(j), p.get(m));
                let Some(t) = ray_triangle(origin, dir, v0, v1, v2) else {
                    continue;
                };
                let limit = best.map_or(max_toi, |h| h.toi);
                if !(t >= 0.0 && t <= limit) {
                    continue;
                }
                let point = origin + t * dir;
                let mut normal = (v1 - v0).cross(v2 - v0).normalize_or_zero();
                if normal.dot(dir) > 0.0 {
                    normal = -normal;
                }
                let node = [i, j, m]
                    .into_iter()
                    .min_by(|&x, &y| {
                        p.get(x)
                            .distance_squared(point)
                            .total_cmp(&p.get(y).distance_squared(point))
                    })
                    .expect("three vertices") as u32;
                best = Some(SurfaceHit {
                    toi: t,
                    point,
                    normal,
                    node,
                    cell: k,
                });
            }
        }
        best
    }
}

/// Möller–Trumbore: the `t` where `origin + t·dir` crosses the triangle
/// `(v0, v1, v2)`, edges and corners included; `None` if it misses or runs
/// parallel to it.
fn ray_triangle(origin: DVec3, dir: DVec3, v0: DVec3, v1: DVec3, v2: DVec3) -> Option<f64> {
    let (e1, e2) = (v1 - v0, v2 - v0);
    let h = dir.cross(e2);
    let det = e1.dot(h);
    if det.abs() <= f64::EPSILON * e1.length() * e2.length() * dir.length() {
        return None;
    }
    let s = origin - v0;
    let u = s.dot(h) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) / det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(q) / det)
}

/// Turns cells round so that two cells sharing a link traverse it in
/// opposite directions (breadth first from each cell not yet reached,
/// which keeps its own winding).
fn wind_consistently(cells: &mut [[u32; 4]]) {
    let edges = |c: &[u32; 4]| [[c[0], c[1]], [c[1], c[2]], [c[2], c[3]], [c[3], c[0]]];
    let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (k, c) in cells.iter().enumerate() {
        for [a, b] in edges(c) {
            by_edge.entry((a.min(b), a.max(b))).or_default().push(k);
        }
    }
    let mut done = vec![false; cells.len()];
    for first in 0..cells.len() {
        if done[first] {
            continue;
        }
        done[first] = true;
        let mut queue = VecDeque::from([first]);
        while let Some(k) = queue.pop_front() {
            for [a, b] in edges(&cells[k]) {
                for &m in &by_edge[&(a.min(b), a.max(b))] {
                    if done[m] {
                        continue;
                    }
                    // the same direction round the shared link: turn it round
                    if edges(&cells[m]).contains(&[a, b]) {
                        let [c0, c1, c2, c3] = cells[m];
                        cells[m] = [c0, c3, c2, c1];
                    }
                    done[m] = true;
                    queue.push_back(m);
                }
            }
        }
    }
}

impl Sheet {
    /// Replaces `out` with the nodes' positions as `f32` (a vertex buffer;
    /// m, node `i` at `out[i]`).
    pub fn positions_into(&self, out: &mut Vec<[f32; 3]>) {
        out.clear();
        out.extend(
            self.network()
                .nodes()
                .positions()
                .iter()
                .map(|p| p.as_vec3().to_array()),
        );
    }

    /// Replaces `out` with the nodes' positions, m.
    pub fn positions_f64_into(&self, out: &mut Vec<[f64; 3]>) {
        out.clear();
        out.extend(
            self.network()
                .nodes()
                .positions()
                .iter()
                .map(|p| p.to_array()),
        );
    }

    /// The intact links as line segments (end positions, m), for debug
    /// drawing.
    pub fn intact_lines(&self) -> impl Iterator<Item = [DVec3; 2]> + '_ {
        let links = self.network().links();
        let p = self.network().nodes().positions();
        links
            .ends()
            .iter()
            .zip(links.intact())
            .filter(|(_, ok)| **ok)
            .map(move |(&[a, b], _)| [p.get(a as usize), p.get(b as usize)])
    }

    /// Replaces `out` with each node's largest plastic strain over its
    /// links (broken ones included), for colouring.
    pub fn node_plastic_strains_into(&self, out: &mut Vec<f64>) {
        let links = self.network().links();
        out.clear();
        out.resize(self.network().nodes().len(), 0.0);
        for (&[a, b], &ep) in links.ends().iter().zip(links.plastic_strains()) {
            for k in [a as usize, b as usize] {
                out[k] = out[k].max(ep);
            }
        }
    }
}
