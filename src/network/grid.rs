//! The paper's plain square sheet.

use super::{Links, Network, NodeSelection, Nodes};
use crate::error::{MailleError, Result, positive, positive_at_most};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// How the reference cross-section `A0` of each link is chosen (the paper
/// does not give it; MODEL.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkArea {
    /// `A0 = t·h`: the sheet's cross-section per grid line, thickness times
    /// node spacing (3.654 × 10⁻⁷ m² for the paper's sheet). The default.
    SheetSection,
    /// `A0 = m/(2ρh)`: the links' own material makes up the lumped node mass
    /// (each node carries half of each of its four links), ρ in kg/m³.
    FromNodeMass {
        /// Material density ρ, kg/m³.
        density: f64,
    },
    /// A given area, m².
    Explicit(f64),
}

/// Builder of an `n × n` square grid of nodes in the x–y plane, centred on
/// the origin, each node joined to its four neighbours along the grid lines:
/// `n²` nodes and `2·n·(n−1)` links.
///
/// Defaults are the paper's sheet (MODEL.md §6). Node `(i, j)` (`i` along x,
/// `j` along y) has index `i + n·j`; its coordinates are `(i − (n−1)/2)·h`
/// and `(j − (n−1)/2)·h`, so the sheet is mirror-symmetric bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[must_use]
pub struct SquareGrid {
    /// Nodes along each side, `n ≥ 2` (default: `105`).
    pub nodes_per_side: usize,
    /// Side length of the square, m (default: `0.076`).
    pub side: f64,
    /// Sheet thickness `t`, m (default: `0.5e-3`).
    pub thickness: f64,
    /// Lumped mass of every node, kg (default: `7.0748e-7`, the paper's);
    /// not used when `density` is set.
    pub node_mass: f64,
    /// Density of the sheet's material, kg/m³ (default: none). When set,
    /// each node carries `ρ·t·(side/n)²` — the sheet's areal mass `ρ·t`
    /// shared by its `n²` nodes — instead of `node_mass`, so a sheet of
    /// any resolution has the same mass (and, with the default `t·h`
    /// links, the same membrane stiffness `𝔼·t`): the paper's aluminium,
    /// 2700, gives its 105² sheet 7.0727e-7 kg a node (the paper's
    /// 7.0748e-7 to 0.03 %) and a 41² sheet 4.64e-6 kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// Link cross-section rule (default: [`LinkArea::SheetSection`], `t·h`).
    pub link_area: LinkArea,
    /// Initial temperature of every node, K (default: `300`).
    pub temperature: f64,
    /// Layers of the sheet (default: `1`), from 1 to 16: layered armour,
    /// the same grid repeated `layer_spacing` behind the first along the
    /// sheet's normal (`+z` in the grid's frame, the way the paper's
    /// projectile flies), unlinked to each other.
    /// Layer `k`'s node `(i, j)` has index `k·n² + i + n·j`, its links
    /// follow layer `k − 1`'s. The layers touch through the sheet's self
    /// contact ([`crate::material::ModelSwitches::self_contact`]).
    #[serde(skip_serializing_if = "is_one")]
    pub layers: usize,
    /// Distance between neighbouring layers, m (default: `1e-3`); at
    /// least twice the contact radius, so the layers do not start
    /// overlapping.
    #[serde(skip_serializing_if = "is_default_spacing")]
    pub layer_spacing: f64,
    /// Each node's contact radius `r` for the sheet's self contact, m
    /// (default: none, half the link spacing `h/2`, so nodes are kept a
    /// link apart: see [`crate::sheet::Sheet::with_contact_radius`]); above
    /// zero and at most `h`. Below `h/√6 ≈ 0.408·h` the links take part
    /// in contact too (the rings alone leave gaps a ring could pass, or
    /// nearly).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_radius: Option<f64>,
}

/// The default layer spacing, m.
const LAYER_SPACING: f64 = 1e-3;

fn is_one(n: &usize) -> bool {
    *n == 1
}

fn is_default_spacing(s: &f64) -> bool {
    *s == LAYER_SPACING
}

impl Default for SquareGrid {
    fn default() -> Self {
        Self {
            nodes_per_side: 105,
            side: 0.076,
            thickness: 0.5e-3,
            node_mass: 7.0748e-7,
            density: None,
            link_area: LinkArea::SheetSection,
            temperature: 300.0,
            layers: 1,
            layer_spacing: LAYER_SPACING,
            contact_radius: None,
        }
    }
}

impl SquareGrid {
    /// The paper's sheet: 105 × 105 nodes over 76 mm.
    pub fn paper() -> Self {
        Self::default()
    }

    /// Sets the number of nodes per side.
    pub fn nodes_per_side(mut self, n: usize) -> Self {
        self.nodes_per_side = n;
        self
    }

    /// Node spacing `h = side/(n − 1)`, m.
    pub fn spacing(&self) -> f64 {
        self.side / (self.nodes_per_side as f64 - 1.0)
    }

    /// The mass of every node, kg: `ρ·t·(side/n)²` when `density` is set,
    /// else `node_mass`.
    pub fn mass_per_node(&self) -> f64 {
        match self.density {
            Some(rho) => {
                let cell = self.side / self.nodes_per_side as f64;
                rho * self.thickness * cell * cell
            }
            None => self.node_mass,
        }
    }

    /// The paper's sheet material at another resolution: the same side,
    /// thickness and areal mass (aluminium's 2700 kg/m³) at `n` nodes a
    /// side.
    pub fn paper_at(n: usize) -> Self {
        Self {
            density: Some(2700.0),
            ..Self::paper().nodes_per_side(n)
        }
    }

    /// The link cross-section `A0` this builder gives, m².
    pub fn area(&self) -> f64 {
        let h = self.spacing();
        match self.link_area {
            LinkArea::SheetSection => self.thickness * h,
            LinkArea::FromNodeMass { density } => self.mass_per_node() / (2.0 * density * h),
            LinkArea::Explicit(a) => a,
        }
    }

    /// Checks the parameters: at least 2 nodes per side, and a positive
    /// finite length, thickness, mass, density, area and temperature. Errors
    /// name the field (`node_mass`).
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter) naming the first value out of its range.
    pub fn validate(&self) -> Result<()> {
        let n = self.nodes_per_side;
        if !(2..=46_000).contains(&n) {
            return Err(MailleError::InvalidParameter {
                name: "nodes_per_side".into(),
                value: n.to_string(),
                allowed: "an integer from 2 to 46000",
            });
        }
        for (name, length) in [("side", self.side), ("thickness", self.thickness)] {
            if !(length.is_finite() && (1e-9..=1e3).contains(&length)) {
                return Err(MailleError::InvalidParameter {
                    name: name.into(),
                    value: crate::error::shown_number(length),
                    allowed: "a length from 1e-9 to 1e3 m",
                });
            }
        }
        positive_at_most(
            "node_mass",
            self.node_mass,
            1e9,
            "a mass above 0 and at most 1e9 kg",
        )?;
        positive_at_most(
            "temperature",
            self.temperature,
            1e5,
            "a temperature above 0 and at most 1e5 K",
        )?;
        if let Some(rho) = self.density {
            positive_at_most(
                "density",
                rho,
                1e6,
                "a density above 0 and at most 1e6 kg/m³",
            )?;
            positive_at_most(
                "density",
                self.mass_per_node(),
                1e9,
                "a density giving each node a mass above 0 and at most 1e9 kg",
            )?;
        }
        if let LinkArea::FromNodeMass { density } = self.link_area {
            positive("link_area.from_node_mass.density", density)?;
        }
        positive("link_area", self.area())?;
        if !(1..=16).contains(&self.layers) {
            return Err(MailleError::InvalidParameter {
                name: "layers".into(),
                value: self.layers.to_string(),
                allowed: "an integer from 1 to 16",
            });
        }
        let h = self.spacing();
        if let Some(r) = self.contact_radius
            && !(r > 0.0 && r <= h)
        {
            return Err(MailleError::InvalidParameter {
                name: "contact_radius".into(),
                value: format!(
                    "{} (the link spacing h: {h} m)",
                    crate::error::shown_number(r)
                ),
                allowed: "a contact radius above zero and at most the link spacing h",
            });
        }
        let reach = 2.0 * self.contact_radius.unwrap_or(0.5 * h);
        if self.layers > 1 && !(self.layer_spacing >= reach && self.layer_spacing <= 1.0) {
            return Err(MailleError::InvalidParameter {
                name: "layer_spacing".into(),
                value: format!(
                    "{} (twice the contact radius: {reach} m)",
                    crate::error::shown_number(self.layer_spacing)
                ),
                allowed: "a spacing of at least twice the contact radius (the layers may not \
                          start overlapping) and at most 1 m",
            });
        }
        Ok(())
    }

    /// Builds the network in the grid's own frame: the x–y plane, normal
    /// +z, centred on the origin, node `i + n·j` at
    /// `((i − c)·h, (j − c)·h, 0)`, `c = (n − 1)/2`.
    ///
    /// # Errors
    /// As [`SquareGrid::validate`], or [`MailleError::TooLarge`] for a sheet
    /// the machine's available memory cannot hold (checked before anything
    /// is allocated).
    pub fn build(&self) -> Result<Network> {
        self.build_at(SheetPose::IDENTITY)
    }

    /// Builds the network carried by `pose`: every node at
    /// `pose.rotation · p + pose.centre`, `p` its place in the grid's own
    /// frame ([`Self::build`]).
    ///
    /// # Errors
    /// As [`Self::build`], or if the pose is not finite.
    pub fn build_at(&self, pose: SheetPose) -> Result<Network> {
        if !(pose.centre.is_finite() && pose.rotation.is_finite()) {
            return Err(MailleError::InvalidParameter {
                name: "sheet pose".into(),
                value: format!("{:?}", pose),
                allowed: "a finite centre and rotation",
            });
        }
        let rotation = pose.rotation.normalize();
        self.validate()?;
        let n = self.nodes_per_side;
        let layers = self.layers;
        if let Some((needed, available)) = crate::machine::sheet_memory_shortfall(
            (layers * n * n) as u64,
            (layers * 2 * n * (n - 1)) as u64,
        ) {
            return Err(MailleError::TooLarge {
                what: format!("a {n} × {n} sheet of {layers} layer(s)"),
                needed,
                available,
            });
        }
        let area = self.area();
        let mass = self.mass_per_node();
        let h = self.spacing();
        let c = (n as f64 - 1.0) / 2.0;
        let mut nodes = Nodes::default();
        for k in 0..layers {
            let z = k as f64 * self.layer_spacing;
            for j in 0..n {
                for i in 0..n {
                    let p = DVec3::new((i as f64 - c) * h, (j as f64 - c) * h, z);
                    nodes.push(rotation * p + pose.centre, mass, self.temperature);
                }
            }
        }
        let mut links = Links::default();
        for k in 0..layers {
            let id = |i: usize, j: usize| (k * n * n + i + n * j) as u32;
            // Row by row: the row's links along x, then those from it to
            // the next row along y — two runs of consecutive nodes per
            // row, in increasing node order, which the link pass streams
            // through.
            for j in 0..n {
                for i in 0..n - 1 {
                    links.push(id(i, j), id(i + 1, j), area);
                }
                if j + 1 < n {
                    for i in 0..n {
                        links.push(id(i, j), id(i, j + 1), area);
                    }
                }
            }
        }
        let network = Network::new(nodes, links)?;
        Ok(match self.contact_radius {
            Some(r) => network.with_contact_radius(r),
            None => network,
        })
    }

    /// The nodes on the grid's four edges, by their grid indices, in every
    /// layer: the same nodes at any pose (`NodeSelection::edges` looks at
    /// x–y positions).
    pub fn edges(&self) -> NodeSelection {
        let n = self.nodes_per_side;
        let idx = (0..(self.layers.max(1) * n * n) as u32)
            .filter(|&k| {
                let (i, j) = (k as usize % n, k as usize / n % n);
                i == 0 || j == 0 || i + 1 == n || j + 1 == n
            })
            .collect();
        NodeSelection::from_indices("edges", idx).expect("a grid has edge nodes")
    }

    /// The nodes within `radius` (m) of one of the grid's four corners, in
    /// the grid's own frame, in every layer: the same nodes at any pose.
    ///
    /// # Errors
    /// If no node lies that close, or `radius` is not positive.
    pub fn corners(&self, radius: f64) -> Result<NodeSelection> {
        positive("corner radius", radius)?;
        let n = self.nodes_per_side;
        let h = self.spacing();
        let last = (n - 1) as f64;
        let idx: Vec<u32> = (0..(self.layers.max(1) * n * n) as u32)
            .filter(|&k| {
                let (i, j) = ((k as usize % n) as f64, (k as usize / n % n) as f64);
                [(0.0, 0.0), (last, 0.0), (0.0, last), (last, last)]
                    .iter()
                    .any(|&(ci, cj)| {
                        h * h * ((i - ci).powi(2) + (j - cj).powi(2)) <= radius * radius
                    })
            })
            .collect();
        if idx.is_empty() {
            return Err(super::node_selection::no_corner_node(radius));
        }
        NodeSelection::from_indices("corners", idx)
    }
}

/// Where a sheet is placed: the grid's own frame (x–y plane, normal +z,
/// centred on the origin) carried by the rotation `rotation` and then to
/// `centre`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetPose {
    /// Where the grid's centre goes, m (default: the origin).
    pub centre: DVec3,
    /// The grid's orientation (default: identity, the x–y plane).
    pub rotation: DQuat,
}

impl Default for SheetPose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl SheetPose {
    /// The grid where [`SquareGrid::build`] puts it.
    pub const IDENTITY: SheetPose = SheetPose {
        centre: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
    };

    /// The sheet centred at `centre` (m), in the plane of unit normal
    /// `normal`, its grid x axis along `x_axis` projected into the plane
    /// (e.g. a vertical sheet facing +x: normal `X`, x axis `Y`; a sheet
    /// lying flat in a y-up rapier world: normal `Y`, x axis `X`).
    ///
    /// # Errors
    /// If `normal` is zero or `x_axis` has no part in the plane.
    pub fn in_plane(centre: DVec3, normal: DVec3, x_axis: DVec3) -> Result<Self> {
        let z = normal.normalize_or_zero();
        let x = (x_axis - x_axis.dot(z) * z).normalize_or_zero();
        if z == DVec3::ZERO || x == DVec3::ZERO {
            return Err(MailleError::InvalidParameter {
                name: "sheet plane".into(),
                value: format!("normal {normal}, x axis {x_axis}"),
                allowed: "a non-zero normal and an x axis not along it",
            });
        }
        let y = z.cross(x);
        let rotation = DQuat::from_mat3(&glam::DMat3::from_cols(x, y, z));
        Ok(Self { centre, rotation })
    }
}
