//! The general network type.

use super::{Links, Nodes};
use crate::error::{MailleError, Result};
use glam::DVec3;

/// A sheet's topology and state: [`Nodes`] and the [`Links`] between them.
///
/// Build one from any node and link lists with [`Network::new`], or the
/// paper's square sheet with [`crate::network::SquareGrid`]. The network is
/// stress-free in the configuration it is built in: each link's reference
/// length `L0` is the distance between its nodes' reference positions.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Network {
    pub(crate) nodes: Nodes,
    pub(crate) links: Links,
    /// Each node's contact radius for the sheet's self contact, m (none:
    /// the sheet's default, half the shortest link).
    #[serde(default)]
    pub(crate) contact_radius: Option<f64>,
}

impl Network {
    /// Validates `nodes` and `links` and sets every link's reference length.
    ///
    /// Errors: an empty node list, a non-finite position, a mass, area or
    /// temperature that is not finite and positive, a link to a node that
    /// does not exist, a link of zero length.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter) (or a network error) for fewer than two nodes or one link, a link to a missing node, a self-link, a duplicate link, or a value out of bounds.
    pub fn new(nodes: Nodes, mut links: Links) -> Result<Self> {
        if nodes.is_empty() {
            return Err(MailleError::EmptyNetwork);
        }
        if nodes.len() < 2 || links.is_empty() {
            return Err(MailleError::InvalidParameter {
                name: "network".into(),
                value: format!("{} nodes, {} links", nodes.len(), links.len()),
                allowed: "at least two nodes and one link",
            });
        }
        for i in 0..nodes.len() {
            let p = nodes.reference_position[i];
            if !(p.is_finite() && p.abs().max_element() <= 1e3) {
                return Err(MailleError::InvalidParameter {
                    name: format!("nodes[{i}].position"),
                    value: crate::error::shown_vector(p),
                    allowed: "finite coordinates, each at most 1e3 m",
                });
            }
            crate::error::positive_at_most(
                format!("nodes[{i}].mass"),
                nodes.mass[i],
                1e9,
                "a mass above 0 and at most 1e9 kg",
            )?;
            crate::error::positive_at_most(
                format!("nodes[{i}].temperature"),
                nodes.temperature[i],
                1e5,
                "a temperature above 0 and at most 1e5 K",
            )?;
        }
        let mut seen: std::collections::HashMap<(usize, usize), usize> =
            std::collections::HashMap::with_capacity(links.len());
        let n = nodes.len();
        for l in 0..links.len() {
            let [a, b] = links.ends[l].map(|i| i as usize);
            for node in [a, b] {
                if node >= n {
                    return Err(MailleError::LinkNodeOutOfRange {
                        link: l,
                        node,
                        nodes: n,
                    });
                }
            }
            let length = nodes.reference_position[a].distance(nodes.reference_position[b]);
            if a == b || length <= 0.0 {
                return Err(MailleError::DegenerateLink {
                    link: l,
                    a,
                    b,
                    length,
                });
            }
            crate::error::positive_at_most(
                format!("links[{l}].area"),
                links.area[l],
                1.0,
                "an area above 0 and at most 1 m²",
            )?;
            if let Some(first) = seen.insert((a.min(b), a.max(b)), l) {
                return Err(MailleError::InvalidParameter {
                    name: format!("links[{l}]"),
                    value: format!("nodes {a} and {b}, as links[{first}]"),
                    allowed: "each pair of nodes joined by one link at most",
                });
            }
            links.rest_length[l] = length;
        }
        Ok(Self {
            nodes,
            links,
            contact_radius: None,
        })
    }

    /// The networks `parts` side by side as one (their nodes, then their
    /// links, in order: part `k`'s node `i` becomes node `i + Σ_{j<k} n_j`),
    /// each part stress-free where its nodes are now (its current
    /// positions become the reference), with its masses, temperatures and
    /// fixed nodes. One sheet of several parts keeps them apart by its
    /// self contact ([`crate::sheet::Sheet::with_contact_radius`]): two
    /// sheets that touch, a ply over another.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming `sheets` for no part, and
    /// `sheets[k].contact_radius` for a part whose contact radius is not
    /// the first part's; else as [`Self::new`].
    pub fn join(parts: &[Network]) -> Result<Self> {
        let Some(first) = parts.first() else {
            return Err(MailleError::InvalidParameter {
                name: "sheets".into(),
                value: "none".into(),
                allowed: "at least one sheet",
            });
        };
        let radius = first.contact_radius;
        let mut nodes = Nodes::default();
        let mut links = Links::default();
        let mut fixed = Vec::new();
        for (k, part) in parts.iter().enumerate() {
            if part.contact_radius != radius {
                return Err(MailleError::InvalidParameter {
                    name: format!("sheets[{k}].contact_radius"),
                    value: format!(
                        "{:?} m, the first sheet's {radius:?} m",
                        part.contact_radius
                    ),
                    allowed: "the same contact radius for every sheet (one sheet of several parts keeps one radius)",
                });
            }
            let offset = nodes.len() as u32;
            let n = &part.nodes;
            for i in 0..n.len() {
                let j = nodes.push(n.position.get(i), n.mass[i], n.temperature[i]);
                if n.fixed[i] {
                    fixed.push((j, n.velocity.get(i)));
                }
            }
            for (l, &[a, b]) in part.links.ends.iter().enumerate() {
                links.push(a + offset, b + offset, part.links.area[l]);
            }
        }
        for (i, velocity) in fixed {
            nodes.prescribe_velocity(i, velocity);
        }
        let mut joined = Self::new(nodes, links)?;
        joined.contact_radius = radius;
        Ok(joined)
    }

    /// Gives every node the contact radius `radius` (m) the sheet's self
    /// contact keeps them `2·radius` apart by (default: none, half the
    /// shortest link; checked by [`crate::sheet::Sheet::new`]).
    #[must_use]
    pub fn with_contact_radius(mut self, radius: f64) -> Self {
        self.contact_radius = Some(radius);
        self
    }

    /// The contact radius set with [`Self::with_contact_radius`], m.
    pub fn contact_radius(&self) -> Option<f64> {
        self.contact_radius
    }

    /// Each node's piece: the connected components of the nodes over the
    /// intact links, each named by its smallest node (union by the smaller
    /// root, paths halved).
    pub(crate) fn pieces(&self) -> Vec<u32> {
        let n = self.nodes.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn root(parent: &mut [u32], mut k: u32) -> u32 {
            while parent[k as usize] != k {
                let up = parent[parent[k as usize] as usize];
                parent[k as usize] = up;
                k = up;
            }
            k
        }
        let links = &self.links;
        for (&[a, b], _) in links.ends.iter().zip(&links.intact).filter(|(_, ok)| **ok) {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
        (0..n as u32).map(|k| root(&mut parent, k)).collect()
    }

    /// The nodes.
    pub fn nodes(&self) -> &Nodes {
        &self.nodes
    }

    /// The nodes, mutable (velocities, temperatures, supports).
    pub fn nodes_mut(&mut self) -> &mut Nodes {
        &mut self.nodes
    }

    /// The links.
    pub fn links(&self) -> &Links {
        &self.links
    }

    /// Reference midpoint of link `l`, m.
    pub fn link_reference_midpoint(&self, l: usize) -> DVec3 {
        let p = &self.nodes.reference_position;
        let [a, b] = self.links.ends[l];
        0.5 * (p[a as usize] + p[b as usize])
    }

    /// Total mass of the nodes, kg.
    pub fn total_mass(&self) -> f64 {
        self.nodes.mass.iter().sum()
    }
}
