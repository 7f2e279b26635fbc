//! Contact between the nodes of two sheets stepped together (two sheets
//! of one `SheetSet`): a speculative, momentum-conserving impulse between
//! each pair of nodes that the next substep could bring within
//! `ρ = r_A + r_B` of each other, before either sheet steps.
//!
//! A pair `a ∈ A`, `b ∈ B` at distance `d`, gap `g = d − ρ`, along `n =
//! (x_b − x_a)/d`, closing at `u = (v_b − v_a)·n`, may close by at most
//! its gap in the substep `h`: where `u < −g/h` (or, inside already, `u <
//! −g/h > 0`, opening it in one substep) the pair takes the impulse `j =
//! (−g/h − u)/(w_a + w_b)` along `n`, `Δv_a = −w_a·j·n`, `Δv_b = w_b·j·n`
//! (`w` the inverse masses; a fixed or attached node does not move, and
//! what it takes goes to its support). Equal and opposite: the two
//! sheets' momentum is kept. The pairs are swept a few times (Gauss–
//! Seidel), as the sheet's own self contact is.
//!
//! The ledger: the kinetic energy the pairs change, `ΔK_A + ΔK_B = −D ≤ 0`
//! while pairs close, is booked in each sheet as contact work `ΔK + D/2`
//! from the other sheet and contact dissipation `D/2`: each sheet's ledger
//! closes, and the sheets exchange no work on the whole.
//!
//! The broad phase is a Verlet list per pair of sheets (`PairList`, skin
//! `ρ`), made over the two sheets' common box only: the other sheet's
//! nodes there sorted by a spatial hash of cells `2ρ` wide, each of the
//! first sheet's nodes there looking in its 27 cells. It is made again
//! when the nodes have drifted too far for it (a largest-drift pass over
//! both sheets each substep). Sheets whose boxes over the engine step do
//! not meet cost nothing; whose boxes in a substep do not, one box each. A sheet taking large steps, or without
//! a contact radius (self contact off), takes no part.
//!
//! **Thin rings.** A sheet whose links take part in its own self contact
//! (a radius below `L/√6`, `contact/link_contact.rs`) offers them to the
//! other sheet's nodes too: node `c` of one and the link `p–q` of the
//! other, closest point `x_q' = (1 − t)·x_p + t·x_q` inside it, take the
//! same speculative impulse for the separation `D = x_c − x_q'`, shared as
//! `g = (1, −(1 − t), −t)` with `W = w_c + (1 − t)²·w_p + t²·w_q`: the
//! impulses sum to zero. The list then holds node pairs out to half the
//! longest such link farther, and each (node, link) is met from the pair
//! of its nearer end. (A sheet's links take part when they do in its own
//! contact: a sheet of thinner rings against them, `r_A + r_B < 2r_B`,
//! finds them as that sheet's own nodes would.)

use crate::sheet::Sheet;
use glam::DVec3;

/// Sweeps over a substep's pairs.
const SWEEPS: usize = 4;

/// The sheets of a substep as the stage takes them (the substep loop's).
pub(crate) trait SubstepSheets {
    /// How many.
    fn count(&self) -> usize;
    /// Sheet `k`, if it takes part (stepped explicitly, not failed).
    fn taking_part(&self, k: usize) -> Option<&Sheet>;
    /// Sheets `a < b`, both mutable.
    fn two_mut(&mut self, a: usize, b: usize) -> (&mut Sheet, &mut Sheet);
}

/// A sheet as the stage sees it.
struct Side {
    radius: f64,
    /// Half the longest link its links' contact covers, m (zero: its
    /// links take no part).
    half_cover: f64,
    lo: DVec3,
    hi: DVec3,
    fastest: f64,
}

fn side(sheet: &Sheet) -> Option<Side> {
    let radius = sheet.contact_radius()?;
    let nodes = sheet.network().nodes();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let mut fastest = 0.0f64;
    for (i, p) in nodes.positions().iter().enumerate() {
        lo = lo.min(p);
        hi = hi.max(p);
        fastest = fastest.max(nodes.velocity(i).length_squared());
    }
    Some(Side {
        radius,
        half_cover: sheet.self_contact_links().map_or(0.0, |l| 0.5 * l.cover()),
        lo,
        hi,
        fastest: fastest.sqrt(),
    })
}

/// Scratch memory of the stage, and each pair of sheets' list.
#[derive(Clone, Debug, Default)]
pub(crate) struct SheetContactScratch {
    /// The other sheet's nodes in the common box, by cell key.
    keyed: Vec<(u64, u32)>,
    /// Each pair of sheets' Verlet list.
    lists: Vec<PairList>,
    /// The nodes a substep's impulses changed.
    marks: [Marks; 2],
    /// The listed pairs within `ρ + h·(|v|max_A + |v|max_B)` this substep.
    near: Vec<(u32, u32)>,
    /// The (node, link) pairs within it this substep: a node of the first
    /// sheet and a link of the second (`.0`), or the reverse (`.1`).
    near_links: [Vec<(u32, u32)>; 2],
}

/// The nodes of one sheet whose velocity the stage changed in a substep,
/// and their kinetic energy before (no allocation once warm).
#[derive(Clone, Debug, Default)]
struct Marks {
    seen: Vec<bool>,
    nodes: Vec<u32>,
    before: f64,
}

impl Marks {
    /// Notes node `i` of `s` before its velocity changes.
    fn note(&mut self, s: &Sheet, i: usize) {
        if self.seen.len() < s.network().nodes().len() {
            self.seen.resize(s.network().nodes().len(), false);
        }
        if !self.seen[i] {
            self.seen[i] = true;
            self.nodes.push(i as u32);
            self.before += kinetic(s, i);
        }
    }

    /// The kinetic energy change of the noted nodes, J; forgets them.
    fn change(&mut self, s: &Sheet) -> f64 {
        let after: f64 = self.nodes.iter().map(|&i| kinetic(s, i as usize)).sum();
        for &i in &self.nodes {
            self.seen[i as usize] = false;
        }
        self.nodes.clear();
        after - std::mem::take(&mut self.before)
    }
}

/// Node `i`'s kinetic energy, J (zero for a fixed node). (Between steps
/// the velocities are central differences' full-step ones, whose kinetic
/// energy the ledger measures less a term in the acceleration that the
/// impulses leave alone.)
fn kinetic(s: &Sheet, i: usize) -> f64 {
    let n = s.network().nodes();
    let w = n.inv_masses()[i];
    if w > 0.0 {
        0.5 * n.velocity(i).length_squared() / w
    } else {
        0.0
    }
}

/// The node pairs of two sheets within `ρ + s` when listed (a Verlet list
/// with skin `s = max(ρ, 2h·(|v|max_A + |v|max_B))`), kept while `2·max|x − x_listed| + h·(|v|max_A +
/// |v|max_B) ≤ s`: a pair not listed was `ρ + s` apart, so it is still
/// farther than `ρ + h·|v_rel|`, beyond what a substep can close.
#[derive(Clone, Debug)]
struct PairList {
    sheets: [usize; 2],
    skin: f64,
    at_a: Vec<DVec3>,
    at_b: Vec<DVec3>,
    pairs: Vec<(u32, u32)>,
}

/// The stage over the pairs `pairs` of `sheets` (positions, lower first)
/// that may touch (module docs), for a substep of `h` (s).
pub(crate) fn between_sheets(
    sheets: &mut (impl SubstepSheets + ?Sized),
    pairs: &[[usize; 2]],
    h: f64,
    scratch: &mut SheetContactScratch,
) {
    if h <= 0.0 {
        return;
    }
    for &[a, b] in pairs {
        if a >= b || b >= sheets.count() {
            continue;
        }
        let (Some(sa), Some(sb)) = (
            sheets.taking_part(a).and_then(side),
            sheets.taking_part(b).and_then(side),
        ) else {
            continue;
        };
        let reach = sa.radius + sb.radius;
        let extra = sa.half_cover.max(sb.half_cover);
        let closing = h * (sa.fastest + sb.fastest);
        // (a skin of ρ, or more for sheets so fast that a list made now
        // holds for this substep only)
        let skin = reach.max(2.0 * closing);
        let (lo, hi) = (
            sa.lo.max(sb.lo) - (reach + skin),
            sa.hi.min(sb.hi) + (reach + skin),
        );
        let (lo, hi) = (lo - extra, hi + extra);
        if !lo.cmple(hi).all() {
            continue;
        }
        let (sheet_a, sheet_b) = sheets.two_mut(a, b);
        let at = scratch.lists.iter().position(|l| l.sheets == [a, b]);
        let k = match at {
            Some(k) if scratch.lists[k].holds(sheet_a, sheet_b, closing) => k,
            _ => {
                let list = PairList {
                    sheets: [a, b],
                    skin,
                    at_a: sheet_a.network().nodes().positions().iter().collect(),
                    at_b: sheet_b.network().nodes().positions().iter().collect(),
                    pairs: find_pairs(sheet_a, sheet_b, (lo, hi), reach + extra + skin, scratch),
                };
                match at {
                    Some(k) => {
                        scratch.lists[k] = list;
                        k
                    }
                    None => {
                        scratch.lists.push(list);
                        scratch.lists.len() - 1
                    }
                }
            }
        };
        // (the pairs a substep can close at all, by a squared distance)
        let (pa, pb) = (
            sheet_a.network().nodes().positions(),
            sheet_b.network().nodes().positions(),
        );
        let near2 = (reach + closing).powi(2);
        scratch.near.clear();
        scratch.near.extend(
            scratch.lists[k].pairs.iter().filter(|&&(i, j)| {
                (pb.get(j as usize) - pa.get(i as usize)).length_squared() < near2
            }),
        );
        if extra > 0.0 {
            let far2 = (reach + closing + extra).powi(2);
            let listed = &scratch.lists[k].pairs;
            near_links(
                sheet_a,
                sheet_b,
                listed,
                far2,
                reach + closing,
                &mut scratch.near_links,
            );
        }
        let links = &scratch.near_links;
        if !scratch.near.is_empty() || links.iter().any(|l| !l.is_empty()) {
            push_pairs(
                sheet_a,
                sheet_b,
                reach,
                h,
                &scratch.near,
                links,
                &mut scratch.marks,
            );
        }
    }
}

/// The (node, link) pairs of `a` and `b` within `near` (m) of a link's
/// inner points (module docs), from the `listed` node pairs within
/// `√far2` (m), each from its link's nearer end: `out[0]` a node of `a`
/// and a link of `b`, `out[1]` the reverse.
fn near_links(
    a: &Sheet,
    b: &Sheet,
    listed: &[(u32, u32)],
    far2: f64,
    near: f64,
    out: &mut [Vec<(u32, u32)>; 2],
) {
    for o in out.iter_mut() {
        o.clear();
    }
    let (pa, pb) = (
        a.network().nodes().positions(),
        b.network().nodes().positions(),
    );
    let (la, lb) = (a.self_contact_links(), b.self_contact_links());
    let (ia, ib) = (a.network().links().intact(), b.network().links().intact());
    for &(i, j) in listed {
        let (xi, xj) = (pa.get(i as usize), pb.get(j as usize));
        if (xj - xi).length_squared() >= far2 {
            continue;
        }
        // (a node of one, and the links of the other at its partner)
        let sides = [(xi, j, lb, ib, pb, 0), (xj, i, la, ia, pa, 1)];
        for (xc, end, links, intact, p, side) in sides {
            let (Some(links), c) = (links, if side == 0 { i } else { j }) else {
                continue;
            };
            let at = |k: usize| p.get(k);
            let broken = |l: usize, _: usize| !intact[l];
            links.each_link_from_nearer_end(xc, end as usize, at, broken, |l, d2| {
                if d2 < near * near {
                    out[side].push((c, l));
                }
            });
        }
    }
    for o in out.iter_mut() {
        o.sort_unstable();
    }
}

impl PairList {
    /// Whether the list still holds every pair a substep closing by at most
    /// `closing` (m) can bring within `ρ` (the type's docs).
    fn holds(&self, a: &Sheet, b: &Sheet, closing: f64) -> bool {
        let drift = |s: &Sheet, at: &[DVec3]| -> Option<f64> {
            let p = s.network().nodes().positions();
            (p.len() == at.len()).then(|| {
                at.iter()
                    .enumerate()
                    .map(|(i, q)| (p.get(i) - *q).length_squared())
                    .fold(0.0, f64::max)
                    .sqrt()
            })
        };
        match (drift(a, &self.at_a), drift(b, &self.at_b)) {
            (Some(da), Some(db)) => 2.0 * da.max(db) + closing <= self.skin,
            _ => false,
        }
    }
}

/// The cell of `p` in a grid of cells `w` wide, as a hash key.
fn key(p: DVec3, w: f64, offset: [i64; 3]) -> u64 {
    let c = (p / w).floor();
    let (x, y, z) = (
        c.x as i64 + offset[0],
        c.y as i64 + offset[1],
        c.z as i64 + offset[2],
    );
    (x.wrapping_mul(92_837_111) ^ y.wrapping_mul(689_287_499) ^ z.wrapping_mul(283_923_481)) as u64
}

/// The pairs of `a`'s and `b`'s nodes inside the box `(lo, hi)` within a
/// cell `w` (m) of each other, in order.
fn find_pairs(
    a: &Sheet,
    b: &Sheet,
    (lo, hi): (DVec3, DVec3),
    w: f64,
    scratch: &mut SheetContactScratch,
) -> Vec<(u32, u32)> {
    let inside = |p: DVec3| p.cmpge(lo).all() && p.cmple(hi).all();
    scratch.keyed.clear();
    for (j, p) in b.network().nodes().positions().iter().enumerate() {
        if inside(p) {
            scratch.keyed.push((key(p, w, [0; 3]), j as u32));
        }
    }
    scratch.keyed.sort_unstable();
    let mut pairs = Vec::new();
    if scratch.keyed.is_empty() {
        return pairs;
    }
    let pb = b.network().nodes().positions();
    for (i, p) in a.network().nodes().positions().iter().enumerate() {
        if !inside(p) {
            continue;
        }
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let k = key(p, w, [dx, dy, dz]);
                    let from = scratch.keyed.partition_point(|e| e.0 < k);
                    for &(kk, j) in &scratch.keyed[from..] {
                        if kk != k {
                            break;
                        }
                        if (pb.get(j as usize) - p).length_squared() < w * w {
                            pairs.push((i as u32, j));
                        }
                    }
                }
            }
        }
    }
    // (cells that share a key list a pair twice)
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// The impulses of the module docs on `pairs` of `a`'s and `b`'s nodes
/// with contact distance `reach` (m) over the substep `h` (s), booked in
/// both ledgers.
fn push_pairs(
    a: &mut Sheet,
    b: &mut Sheet,
    reach: f64,
    h: f64,
    pairs: &[(u32, u32)],
    links: &[Vec<(u32, u32)>; 2],
    marks: &mut [Marks; 2],
) {
    let mut pushed = false;
    for _ in 0..SWEEPS {
        let mut moved = false;
        for &(i, j) in pairs {
            let (i, j) = (i as usize, j as usize);
            let (na, nb) = (a.network().nodes(), b.network().nodes());
            let (wa, wb) = (na.inv_masses()[i], nb.inv_masses()[j]);
            if wa + wb == 0.0 {
                continue;
            }
            let to = nb.position(j) - na.position(i);
            let d = to.length();
            let n = if d > 0.0 { to / d } else { DVec3::Z };
            let goal = -(d - reach) / h;
            let (va, vb) = (na.velocity(i), nb.velocity(j));
            let u = (vb - va).dot(n);
            // (a hair's rounding left alone, or every sweep pushes again)
            if u >= goal - 1e-9 * goal.abs() {
                continue;
            }
            marks[0].note(a, i);
            marks[1].note(b, j);
            let jn = (goal - u) / (wa + wb);
            a.set_node_velocity(i, va - wa * jn * n);
            b.set_node_velocity(j, vb + wb * jn * n);
            pushed = true;
            moved = true;
        }
        for &(c, l) in &links[0] {
            moved |= push_link(a, b, c as usize, l as usize, reach, h, marks, [0, 1]);
        }
        for &(c, l) in &links[1] {
            moved |= push_link(b, a, c as usize, l as usize, reach, h, marks, [1, 0]);
        }
        pushed |= moved;
        if !moved {
            break;
        }
    }
    if !pushed {
        return;
    }
    let (da, db) = (marks[0].change(a), marks[1].change(b));
    // Closing pairs lose D; opening an overlap may give energy, booked as
    // the other sheet's work and no dissipation.
    let loss = (-(da + db)).max(0.0);
    a.book_sheet_contact(da + 0.5 * loss, 0.5 * loss);
    b.book_sheet_contact(db + 0.5 * loss, 0.5 * loss);
}

/// The speculative impulse between node `c` of `x` and link `l` of `y`
/// (module docs, "Thin rings"), `marks[k[0]]` noting `x`'s nodes and
/// `marks[k[1]]` `y`'s; whether it pushed.
#[allow(clippy::too_many_arguments)]
fn push_link(
    x: &mut Sheet,
    y: &mut Sheet,
    c: usize,
    l: usize,
    reach: f64,
    h: f64,
    marks: &mut [Marks; 2],
    k: [usize; 2],
) -> bool {
    let Some(links) = y.self_contact_links() else {
        return false;
    };
    let [p, q] = links.ends(l).map(|i| i as usize);
    let (nx, ny) = (x.network().nodes(), y.network().nodes());
    let Some((t, to)) = crate::contact::inner_point(nx.position(c), ny.position(p), ny.position(q))
    else {
        return false;
    };
    let (wc, wp, wq) = (nx.inv_masses()[c], ny.inv_masses()[p], ny.inv_masses()[q]);
    let total = wc + (1.0 - t).powi(2) * wp + t * t * wq;
    if total == 0.0 {
        return false;
    }
    let d = to.length();
    let n = if d > 0.0 { to / d } else { DVec3::Z };
    let goal = -(d - reach) / h;
    let (vc, vp, vq) = (nx.velocity(c), ny.velocity(p), ny.velocity(q));
    let u = (vc - (1.0 - t) * vp - t * vq).dot(n);
    if u >= goal - 1e-9 * goal.abs() {
        return false;
    }
    marks[k[0]].note(x, c);
    marks[k[1]].note(y, p);
    marks[k[1]].note(y, q);
    let j = (goal - u) / total;
    x.set_node_velocity(c, vc + wc * j * n);
    y.set_node_velocity(p, vp - (1.0 - t) * wp * j * n);
    y.set_node_velocity(q, vq - t * wq * j * n);
    true
}
