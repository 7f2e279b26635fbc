//! The smooth problem of the work–precision study.

use glam::DVec3;
use maille::error::Result;
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::sheet::Sheet;
use serde::{Deserialize, Serialize};

/// A pre-tensioned elastic square sheet, edges fixed, struck at its centre
/// by an impulse: a Gaussian transverse velocity `v_z = V·exp(−r²/w²)` at
/// `t = 0`. Every link stays taut and nothing touches a body, so the
/// solution is smooth and both integrators should show their order, 2.
/// (An impact by the projectile is not smooth: each node it captures is a
/// velocity jump, and the observed order drops to 1.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SmoothImpulse {
    /// Nodes per side (default: `21`).
    pub nodes_per_side: usize,
    /// Green–Lagrange pre-strain of every link, dimensionless (default:
    /// `0.005`).
    pub pretension: f64,
    /// Peak transverse speed of the impulse, m/s (default: `20`).
    pub peak_speed: f64,
    /// Width `w` of the impulse, m (default: `3e-3`).
    pub width: f64,
    /// Duration, s (default: `20e-6`).
    pub t_end: f64,
    /// Interval between samples of the probe, s (default: `0.5e-6`).
    pub record_interval: f64,
}

impl Default for SmoothImpulse {
    fn default() -> Self {
        Self {
            nodes_per_side: 21,
            pretension: 0.005,
            peak_speed: 20.0,
            width: 3e-3,
            t_end: 20e-6,
            record_interval: 0.5e-6,
        }
    }
}

impl SmoothImpulse {
    /// The sheet at `t = 0`: the paper's grid at `nodes_per_side`, stretched
    /// uniformly to the pre-strain, edges fixed there, elastic links.
    ///
    /// # Errors
    /// what [`Sheet::new`](maille::sheet::Sheet::new) refuses.
    pub fn sheet(&self) -> Result<Sheet> {
        let mut network = SquareGrid::paper()
            .nodes_per_side(self.nodes_per_side)
            .build()?;
        let edges = NodeSelection::edges(&network)?;
        let stretch = (1.0 + 2.0 * self.pretension).sqrt();
        let nodes = network.nodes_mut();
        let [x, y, _] = nodes.positions_mut().components_mut();
        for (x, y) in x.iter_mut().zip(y.iter_mut()) {
            *x *= stretch;
            *y *= stretch;
        }
        let reference = nodes.reference_positions().to_vec();
        for (i, p) in reference.iter().enumerate() {
            let r2 = (p.x * p.x + p.y * p.y) * stretch * stretch;
            let v = DVec3::new(
                0.0,
                0.0,
                self.peak_speed * (-r2 / (self.width * self.width)).exp(),
            );
            nodes.velocities_mut().set(i, v);
        }
        network.fix(&edges);
        Sheet::new(network, Material::aluminium(), ModelSwitches::elastic())
    }

    /// The probe: the centre node, whose transverse velocity is compared.
    pub fn probe(&self) -> usize {
        let n = self.nodes_per_side;
        (n / 2) + n * (n / 2)
    }
}
