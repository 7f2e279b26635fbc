//! Named selections of nodes: supports, contact regions, attachments.

use super::Network;
use crate::error::{MailleError, Result};
use glam::DVec3;

/// A named, sorted set of node indices.
///
/// Supports are selections applied with [`Network::fix`]; the contact region
/// of the paper's figures is a selection too. Builders refuse to return an
/// empty selection, since a support that fixes nothing is always a mistake.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodeSelection {
    name: String,
    indices: Vec<u32>,
}

impl NodeSelection {
    /// A selection of the given node indices (sorted and de-duplicated).
    /// Errors if `indices` is empty.
    ///
    /// # Errors
    /// [`MailleError::EmptySelection`](crate::MailleError::EmptySelection) for no index.
    pub fn from_indices(name: impl Into<String>, mut indices: Vec<u32>) -> Result<Self> {
        let name = name.into();
        indices.sort_unstable();
        indices.dedup();
        if indices.is_empty() {
            return Err(MailleError::EmptySelection {
                name,
                hint: "give at least one node index".into(),
            });
        }
        Ok(Self { name, indices })
    }

    /// The selection's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The selected node indices, sorted.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Number of selected nodes.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// True when the selection is empty (never, for a built selection).
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// Whether node `i` is selected.
    pub fn contains(&self, i: u32) -> bool {
        self.indices.binary_search(&i).is_ok()
    }

    /// The nodes lying exactly on the four edges of the bounding rectangle of
    /// the reference positions in the x–y plane ("fixed edges" of the paper).
    /// For a sheet posed out of that plane, select by grid index
    /// ([`SquareGrid::edges`](crate::network::SquareGrid::edges)).
    ///
    /// # Errors
    /// [`MailleError::EmptySelection`] if the network has no node (an empty selection);
    /// [`MailleError::InvalidParameter`] naming `edges` for a sheet that
    /// stands up out of the x–y plane (a y-up game's banner, an x–z floor):
    /// its x–y box is thinner than its height.
    pub fn edges(network: &Network) -> Result<Self> {
        let p = &network.nodes.reference_position;
        let (lo, hi) = lying_in_x_y(p, "edges")?;
        let idx = (0..p.len() as u32)
            .filter(|&i| {
                let q = p[i as usize];
                q.x == lo.x || q.x == hi.x || q.y == lo.y || q.y == hi.y
            })
            .collect();
        Self::from_indices("edges", idx)
    }

    /// The nodes whose reference position lies within `radius` (m, inclusive)
    /// of a corner of the x–y bounding rectangle ("fixed corners" of the
    /// paper, radius 2.7 mm). Errors if no node is that close. For a sheet
    /// posed out of that plane, select by grid index
    /// ([`SquareGrid::corners`](crate::network::SquareGrid::corners)).
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter) for a radius not above zero, or naming `corners` for a sheet standing up out of the x–y plane (as [`Self::edges`]); [`MailleError::EmptySelection`](crate::MailleError::EmptySelection) if no node lies that close to a corner.
    pub fn corners(network: &Network, radius: f64) -> Result<Self> {
        crate::error::positive("corner radius", radius)?;
        let p = &network.nodes.reference_position;
        let (lo, hi) = lying_in_x_y(p, "corners")?;
        let corners = [(lo.x, lo.y), (hi.x, lo.y), (lo.x, hi.y), (hi.x, hi.y)];
        let r2 = radius * radius;
        let idx: Vec<u32> = (0..p.len() as u32)
            .filter(|&i| {
                let q = p[i as usize];
                corners.iter().any(|&(cx, cy)| {
                    let (dx, dy) = (q.x - cx, q.y - cy);
                    dx * dx + dy * dy <= r2
                })
            })
            .collect();
        if idx.is_empty() {
            return Err(no_corner_node(radius));
        }
        Self::from_indices("corners", idx)
    }

    /// The nodes whose reference position lies within `radius` (m, inclusive)
    /// of the line through `point` along `direction`: the paper's contact
    /// region is this selection about the impact axis with the projectile's
    /// radius.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] for a radius not above zero or a zero direction; [`MailleError::EmptySelection`] if no node lies that close to the axis.
    pub fn within_axis(
        name: impl Into<String>,
        network: &Network,
        point: DVec3,
        direction: DVec3,
        radius: f64,
    ) -> Result<Self> {
        let name = name.into();
        crate::error::positive("selection radius", radius)?;
        let d = direction.normalize_or_zero();
        if d == DVec3::ZERO {
            return Err(MailleError::InvalidParameter {
                name: "axis direction".into(),
                value: format!("{direction}"),
                allowed: "a non-zero vector",
            });
        }
        let p = &network.nodes.reference_position;
        let idx: Vec<u32> = (0..p.len() as u32)
            .filter(|&i| {
                let r = p[i as usize] - point;
                (r - r.dot(d) * d).length_squared() <= radius * radius
            })
            .collect();
        if idx.is_empty() {
            return Err(MailleError::EmptySelection {
                name,
                hint: format!("no node lies within {radius} m of the axis through {point}"),
            });
        }
        Self::from_indices(name, idx)
    }
}

/// The error of a corner selection that finds no node within `radius` (m).
pub(crate) fn no_corner_node(radius: f64) -> MailleError {
    MailleError::EmptySelection {
        name: "corners".into(),
        hint: format!(
            "no node lies within {radius} m of a corner; use a radius of at least the node spacing"
        ),
    }
}

impl Network {
    /// Fixes every node of `selection` in place. (Here, with the
    /// selections, so that the network does not import what selects from
    /// it.)
    pub fn fix(&mut self, selection: &NodeSelection) {
        for &i in selection.indices() {
            self.nodes.fix(i as usize);
        }
    }
}

/// The x–y bounding box of `p`, refused (naming `what`) when the sheet
/// stands up out of the x–y plane: its box thinner in x or y than in z,
/// where a selection by x–y position would take the wrong nodes (all of
/// them, for an x–z sheet).
fn lying_in_x_y(p: &[DVec3], what: &str) -> Result<(DVec3, DVec3)> {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for q in p {
        lo = lo.min(*q);
        hi = hi.max(*q);
    }
    let size = hi - lo;
    if !p.is_empty() && size.x.min(size.y) <= size.z {
        return Err(MailleError::InvalidParameter {
            name: what.into(),
            value: format!(
                "a sheet {:.3e} × {:.3e} m in x–y and {:.3e} m high in z",
                size.x, size.y, size.z
            ),
            allowed: "a sheet lying in the x–y plane; for a posed sheet select by grid index \
                      (SquareGrid::edges, SquareGrid::corners)",
        });
    }
    Ok((lo, hi))
}
