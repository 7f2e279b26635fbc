//! Link arrays (struct of arrays).

/// The chain rings between nodes: two node indices, the reference geometry
/// and the material state, one entry per link in each array.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Links {
    pub(crate) ends: Vec<[u32; 2]>,
    pub(crate) rest_length: Vec<f64>,
    pub(crate) area: Vec<f64>,
    pub(crate) plastic_strain: Vec<f64>,
    pub(crate) strain: Vec<f64>,
    pub(crate) intact: Vec<bool>,
}

impl Links {
    /// Number of links, intact or ruptured.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// True when there is no link.
    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// Adds an intact, stress-free link between nodes `a` and `b` with
    /// reference cross-section `area` (m²). Its reference length is set from
    /// the nodes' reference positions by [`crate::network::Network::new`].
    pub fn push(&mut self, a: u32, b: u32, area: f64) -> usize {
        self.ends.push([a, b]);
        self.rest_length.push(f64::NAN);
        self.area.push(area);
        self.plastic_strain.push(0.0);
        self.strain.push(0.0);
        self.intact.push(true);
        self.ends.len() - 1
    }

    /// The two end nodes `[a, b]` of each link.
    pub fn ends(&self) -> &[[u32; 2]] {
        &self.ends
    }

    /// Reference lengths `L0`, m.
    pub fn rest_lengths(&self) -> &[f64] {
        &self.rest_length
    }

    /// Reference cross-sections `A0`, m².
    pub fn areas(&self) -> &[f64] {
        &self.area
    }

    /// Plastic (Green–Lagrange) strains `Ep`, dimensionless.
    pub fn plastic_strains(&self) -> &[f64] {
        &self.plastic_strain
    }

    /// Green–Lagrange strains `E` at the last link update, dimensionless
    /// (the value at rupture for a ruptured link).
    pub fn strains(&self) -> &[f64] {
        &self.strain
    }

    /// Intact flags: `false` once a link has ruptured, for good.
    pub fn intact(&self) -> &[bool] {
        &self.intact
    }

    /// The shortest intact link's rest length, m; `None` once none is
    /// intact.
    pub fn shortest_intact(&self) -> Option<f64> {
        self.rest_length
            .iter()
            .zip(&self.intact)
            .filter(|(_, ok)| **ok)
            .map(|(l, _)| *l)
            .reduce(f64::min)
    }

    /// Ruptured links in each of `parts` equal runs of the links, in
    /// order: per layer for a layered grid (`SquareGrid::layers`, whose
    /// layers' links follow each other), `[broken_count]` for one.
    pub fn broken_counts(&self, parts: usize) -> Vec<usize> {
        let run = self.intact.len().div_ceil(parts.max(1)).max(1);
        (0..self.intact.len())
            .step_by(run)
            .map(|start| self.broken_in(start..(start + run).min(self.intact.len())))
            .collect()
    }

    /// Ruptured links among `links` (a range of link indices).
    pub fn broken_in(&self, links: std::ops::Range<usize>) -> usize {
        self.intact[links].iter().filter(|&&ok| !ok).count()
    }

    /// Number of ruptured links.
    pub fn broken_count(&self) -> usize {
        self.broken_in(0..self.intact.len())
    }
}
