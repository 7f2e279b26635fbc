//! The paper's impact without rapier: a square sheet at the paper's
//! spacing, edges fixed, struck at its centre by the paper's sphere, stepped
//! by central differences against a [`ContactBody`] — the setup of the
//! speed benchmarks and of the tests that compare two ways of running one
//! sheet.

use glam::{DMat3, DVec3};
use maille::contact::{Ball, ContactBody};
use maille::error::Result;
use maille::integrators::{CentralDifference, Integrator};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::sheet::Sheet;
use std::sync::Arc;

/// What the impact is made of.
#[derive(Clone, Debug, PartialEq)]
pub struct GridImpact {
    /// Nodes per side (default: 105), at the paper's spacing
    /// (`0.076/104` m), so the sheet is `(n − 1)` spacings wide.
    pub nodes_per_side: usize,
    /// The links' material (default: [`Material::aluminium`]).
    pub material: Material,
    /// The parts of the model computed (default: all).
    pub switches: ModelSwitches,
    /// Threads the sheet steps on (default: 1).
    pub threads: usize,
    /// Skip the nodes at rest (default: `true`; see
    /// [`Sheet::with_rest_skipping`]).
    pub rest_skipping: bool,
    /// The sphere's speed, m/s, into the sheet (default: 600).
    pub speed: f64,
}

impl Default for GridImpact {
    fn default() -> Self {
        Self::new(105)
    }
}

impl GridImpact {
    /// The paper's impact at 600 m/s on an `n × n` sheet.
    pub fn new(nodes_per_side: usize) -> Self {
        Self {
            nodes_per_side,
            material: Material::aluminium(),
            switches: ModelSwitches::default(),
            threads: 1,
            rest_skipping: true,
            speed: 600.0,
        }
    }

    /// The sheet's grid: the paper's, `nodes_per_side` at its spacing.
    pub fn grid(&self) -> SquareGrid {
        let n = self.nodes_per_side;
        SquareGrid {
            nodes_per_side: n,
            side: SquareGrid::paper().spacing() * (n as f64 - 1.0),
            ..SquareGrid::paper()
        }
    }

    /// [`Self::new`] with a tenth of the paper's rupture strain: a sheet
    /// that tears widely (a 41² sheet loses 1004 of its 3280 links in the
    /// first 400 steps).
    pub fn torn(nodes_per_side: usize) -> Self {
        let paper = Material::aluminium();
        Self {
            material: Material {
                rupture_plastic_strain: 0.1 * paper.rupture_plastic_strain,
                ..paper
            },
            ..Self::new(nodes_per_side)
        }
    }

    /// The sheet and the sphere at first touch (the sphere, radius
    /// 3.35 mm and mass 4.4 g, touching the sheet's centre from below), with
    /// the step `0.4 ×` the sheet's critical step. Errors if the sheet
    /// cannot be built.
    ///
    /// # Errors
    /// what building the sheet refuses.
    pub fn start(&self) -> Result<ImpactState> {
        let mut network = self.grid().build()?;
        let edges = NodeSelection::edges(&network)?;
        network.fix(&edges);
        let sheet = Sheet::new(network, self.material.clone(), self.switches)?
            .with_threads(self.threads)?
            .with_rest_skipping(self.rest_skipping);
        let (r, mass) = (3.35e-3, 4.4e-3);
        let ball = ContactBody::new(
            Arc::new(Ball { radius: r }),
            DVec3::new(0.0, 0.0, -r),
            mass,
            DMat3::from_diagonal(DVec3::splat(1.0 / (0.4 * mass * r * r))),
        )
        .with_linvel(DVec3::new(0.0, 0.0, self.speed));
        let dt = 0.4 * sheet.critical_time_step();
        Ok(ImpactState {
            sheet,
            ball,
            dt,
            integrator: CentralDifference::default(),
        })
    }
}

/// A running [`GridImpact`].
#[derive(Clone)]
pub struct ImpactState {
    /// The sheet.
    pub sheet: Sheet,
    /// The sphere.
    pub ball: ContactBody,
    /// The step, s (fixed for the run).
    pub dt: f64,
    integrator: CentralDifference,
}

impl ImpactState {
    /// One step of the sheet and the sphere. Errors if the sheet goes
    /// unstable.
    ///
    /// # Errors
    /// [`MailleError::Unstable`](crate::MailleError::Unstable) or a contact error from the step.
    pub fn step(&mut self) -> Result<()> {
        self.integrator.step(
            &mut self.sheet,
            std::slice::from_mut(&mut self.ball),
            self.dt,
        )?;
        self.ball.integrate(self.dt);
        Ok(())
    }

    /// `steps` steps.
    ///
    /// # Errors
    /// [`MailleError::Unstable`](crate::MailleError::Unstable) (or a contact error) from a step.
    pub fn steps(&mut self, steps: usize) -> Result<()> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }

    /// Steps until the sheet's clock reaches `time` (s).
    ///
    /// # Errors
    /// [`MailleError::Unstable`](crate::MailleError::Unstable) (or a contact error) from a step.
    pub fn run_to(&mut self, time: f64) -> Result<()> {
        while self.sheet.time() < time {
            self.step()?;
        }
        Ok(())
    }
}
