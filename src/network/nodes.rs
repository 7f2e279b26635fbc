//! Node arrays (struct of arrays).

use super::Vec3s;
use glam::DVec3;

/// The lumped masses at the pin-joints, one entry per node in each array.
///
/// A fixed node has an inverse mass of zero: forces do not move it, and its
/// velocity (zero unless prescribed) is kept as it is. Its mass still counts
/// for its heat capacity and kinetic energy.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Nodes {
    pub(crate) position: Vec3s,
    pub(crate) reference_position: Vec<DVec3>,
    pub(crate) velocity: Vec3s,
    pub(crate) mass: Vec<f64>,
    pub(crate) inv_mass: Vec<f64>,
    pub(crate) temperature: Vec<f64>,
    pub(crate) fixed: Vec<bool>,
}

impl Nodes {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there is no node.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a node at rest at `position` (m) with `mass` (kg) and
    /// `temperature` (K); returns its index. Validation happens in
    /// [`crate::network::Network::new`].
    pub fn push(&mut self, position: DVec3, mass: f64, temperature: f64) -> usize {
        self.position.push(position);
        self.reference_position.push(position);
        self.velocity.push(DVec3::ZERO);
        self.mass.push(mass);
        self.inv_mass.push(1.0 / mass);
        self.temperature.push(temperature);
        self.fixed.push(false);
        self.position.len() - 1
    }

    /// Current positions, m.
    pub fn positions(&self) -> &Vec3s {
        &self.position
    }

    /// Current position of node `i`, m.
    #[inline]
    pub fn position(&self, i: usize) -> DVec3 {
        self.position.get(i)
    }

    /// Mutable current positions, m: set an initial deformation here before
    /// building a [`crate::sheet::Sheet`] (the reference positions, and so
    /// the links' reference lengths, stay as built).
    pub fn positions_mut(&mut self) -> &mut Vec3s {
        &mut self.position
    }

    /// Reference (initial) positions, m.
    pub fn reference_positions(&self) -> &[DVec3] {
        &self.reference_position
    }

    /// Current velocities, m/s.
    pub fn velocities(&self) -> &Vec3s {
        &self.velocity
    }

    /// Current velocity of node `i`, m/s.
    #[inline]
    pub fn velocity(&self, i: usize) -> DVec3 {
        self.velocity.get(i)
    }

    /// Mutable velocities, m/s: set initial or prescribed velocities here.
    /// A fixed node keeps the velocity it is given (prescribed motion).
    pub fn velocities_mut(&mut self) -> &mut Vec3s {
        &mut self.velocity
    }

    /// Lumped masses, kg.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// Inverse masses, 1/kg (zero for fixed nodes).
    pub fn inv_masses(&self) -> &[f64] {
        &self.inv_mass
    }

    /// Temperatures, K.
    pub fn temperatures(&self) -> &[f64] {
        &self.temperature
    }

    /// Mutable temperatures, K.
    pub fn temperatures_mut(&mut self) -> &mut [f64] {
        &mut self.temperature
    }

    /// Fixed flags.
    pub fn fixed(&self) -> &[bool] {
        &self.fixed
    }

    /// Fixes node `i` in place (inverse mass zero, velocity zero).
    pub fn fix(&mut self, i: usize) {
        self.fixed[i] = true;
        self.inv_mass[i] = 0.0;
        self.velocity.set(i, DVec3::ZERO);
    }

    /// Holds node `i` at the prescribed constant `velocity` (m/s): it moves
    /// with it whatever the links do, and the ledger books the work the
    /// prescription does.
    pub fn prescribe_velocity(&mut self, i: usize, velocity: DVec3) {
        self.fixed[i] = true;
        self.inv_mass[i] = 0.0;
        self.velocity.set(i, velocity);
    }
}
