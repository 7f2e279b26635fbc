//! A chain-mail sheet for a game in one expression:
//! `ChainMailSheet::builder().size(0.5).rings(60.0).pin_edges().build(world.gravity)`.
//!
//! The sheet is square, `size` on a side with `rings` nodes a metre, of
//! the material's rings `thickness` thick: each node carries its share of
//! the sheet's areal mass `ρ·t` and each link the cross-section `t·h`
//! (`SquareGrid`'s `density` and `LinkArea::SheetSection`), so the sheet
//! weighs and stretches the same at any resolution. Unless posed, it lies
//! horizontal for the world's gravity, its normal up (`−g/|g|`; the x–y
//! plane without gravity), centred on the origin. Pins and attachments
//! select nodes by grid index, so they are the same nodes whatever the
//! pose. Named materials: [`Material::aluminium`] (the paper's),
//! [`Material::stainless_steel_304`] and [`Material::titanium_6al_4v`]
//! (sourced in their docs), or [`Material::named`].

use super::convert::vec_in;
use super::sheet_set::ChainMailSheet;
use crate::coupling::step_mode::StepMode;
use crate::error::{MailleError, Result};
use crate::material::{Material, ModelSwitches};
use crate::network::{NodeSelection, SheetPose, SquareGrid};
use crate::rapier::math::Vector;
use crate::rapier::prelude::{PhysicsWorld, RigidBodyHandle};
use crate::sheet::Sheet;
use glam::{DQuat, DVec3};

/// Which nodes a built sheet holds fixed, or attaches to a body.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pins {
    None,
    Edges,
    /// Within this distance of a corner, m.
    Corners(f64),
}

/// The nodes of `pins` (by grid index), if any.
fn pinned(grid: &SquareGrid, pins: Pins) -> Result<Option<NodeSelection>> {
    Ok(match pins {
        Pins::None => None,
        Pins::Edges => Some(grid.edges()),
        Pins::Corners(r) => Some(grid.corners(r)?),
    })
}

/// Builds a [`ChainMailSheet`] (module docs); from
/// [`ChainMailSheet::builder`].
#[derive(Clone, Debug)]
pub struct SheetBuilder {
    size: f64,
    rings: f64,
    thickness: f64,
    material: Material,
    switches: ModelSwitches,
    pose: Option<SheetPose>,
    centre: DVec3,
    pins: Pins,
    /// The nodes attached to a body, and the body.
    attached: Option<(Pins, RigidBodyHandle)>,
    mode: StepMode,
    friction: f64,
}

impl ChainMailSheet {
    /// A builder: a 0.3 m sheet of 50 rings a metre, aluminium rings 1 mm
    /// thick ([`Material::aluminium`], the paper's), horizontal, nothing
    /// pinned, [`StepMode::Auto`] with its default rule, frictionless.
    ///
    /// ```
    /// # use maille::coupling::rapier::ChainMailSheet;
    /// # use maille::rapier::prelude::*;
    /// # let world = PhysicsWorld::new();
    /// let sheet = ChainMailSheet::builder()
    ///     .size(0.5) // m, square
    ///     .rings(60.0) // rings (nodes) a metre: 31 a side
    ///     .thickness(1e-3) // m: 2.7 kg/m² of the paper's aluminium, links t·h
    ///     .pin_edges() // by grid index, whatever the pose
    ///     .build(world.gravity)?; // horizontal for the world's gravity
    /// # assert_eq!(sheet.sheet().network().nodes().len(), 31 * 31);
    /// # Ok::<(), maille::MailleError>(())
    /// ```
    pub fn builder() -> SheetBuilder {
        SheetBuilder {
            size: 0.3,
            rings: 50.0,
            thickness: 1e-3,
            material: Material::aluminium(),
            switches: ModelSwitches::default(),
            pose: None,
            centre: DVec3::ZERO,
            pins: Pins::None,
            attached: None,
            mode: StepMode::Auto(Default::default()),
            friction: 0.0,
        }
    }
}

impl SheetBuilder {
    /// The side of the square sheet, m (default: `0.3`).
    #[must_use]
    pub fn size(mut self, side: f64) -> Self {
        self.size = side;
        self
    }

    /// Rings (nodes) a metre along each side (default: `50`); the sheet has
    /// `round(size·rings) + 1` nodes a side.
    #[must_use]
    pub fn rings(mut self, per_metre: f64) -> Self {
        self.rings = per_metre;
        self
    }

    /// The rings' thickness `t`, m (default: `1e-3`): the areal mass is
    /// `ρ·t`, the links' cross-section `t·h`.
    #[must_use]
    pub fn thickness(mut self, t: f64) -> Self {
        self.thickness = t;
        self
    }

    /// The rings' material (default: [`Material::aluminium`]); its density
    /// sets the mass.
    #[must_use]
    pub fn material(mut self, material: Material) -> Self {
        self.material = material;
        self
    }

    /// The model's switches (default: [`ModelSwitches::default`], with
    /// self contact).
    #[must_use]
    pub fn switches(mut self, switches: ModelSwitches) -> Self {
        self.switches = switches;
        self
    }

    /// Places the sheet at `pose` instead of horizontal for the world's
    /// gravity (the grid's x–y plane carried by its rotation to its centre).
    #[must_use]
    pub fn posed(mut self, pose: SheetPose) -> Self {
        self.pose = Some(pose);
        self
    }

    /// Where the sheet's centre is, m, when it is not [`Self::posed`]
    /// (default: the origin).
    #[must_use]
    pub fn centre(mut self, centre: DVec3) -> Self {
        self.centre = centre;
        self
    }

    /// Fixes the nodes on the sheet's four edges.
    #[must_use]
    pub fn pin_edges(mut self) -> Self {
        self.pins = Pins::Edges;
        self
    }

    /// Fixes the nodes within `radius` (m) of its four corners.
    #[must_use]
    pub fn pin_corners(mut self, radius: f64) -> Self {
        self.pins = Pins::Corners(radius);
        self
    }

    /// Attaches the nodes on the sheet's four edges to `body` (a frame, a
    /// door, a character): they follow it and pull on it. Needs the
    /// bodies: build with [`Self::build_in`].
    #[must_use]
    pub fn attach_edges(mut self, body: RigidBodyHandle) -> Self {
        self.attached = Some((Pins::Edges, body));
        self
    }

    /// Attaches the nodes within `radius` (m) of its four corners to
    /// `body`; build with [`Self::build_in`].
    #[must_use]
    pub fn attach_corners(mut self, radius: f64, body: RigidBodyHandle) -> Self {
        self.attached = Some((Pins::Corners(radius), body));
        self
    }

    /// How the pipeline steps it (default: [`StepMode::Auto`]).
    #[must_use]
    pub fn mode(mut self, mode: StepMode) -> Self {
        self.mode = mode;
        self
    }

    /// Coulomb friction with every body (default: `0`).
    #[must_use]
    pub fn friction(mut self, friction: f64) -> Self {
        self.friction = friction;
        self
    }

    /// The pose the sheet takes in a world of gravity `gravity` (m/s²):
    /// the one given, else horizontal with its normal up.
    pub fn pose_for(&self, gravity: DVec3) -> SheetPose {
        self.pose.unwrap_or_else(|| SheetPose {
            centre: self.centre,
            rotation: match (-gravity).try_normalize() {
                Some(up) => DQuat::from_rotation_arc(DVec3::Z, up),
                None => DQuat::IDENTITY,
            },
        })
    }

    /// The sheet's grid: `round(size·rings) + 1` nodes a side, each
    /// carrying `ρ·t·h²`.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming `size`, `rings` or
    /// `thickness` for a value that is not a positive number, or a sheet
    /// of fewer than 2 or more than 2001 nodes a side.
    pub fn grid(&self) -> Result<SquareGrid> {
        for (name, v) in [
            ("size", self.size),
            ("rings", self.rings),
            ("thickness", self.thickness),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(MailleError::InvalidParameter {
                    name: name.into(),
                    value: format!("{v}"),
                    allowed: "a positive number (size and thickness in m, rings a metre)",
                });
            }
        }
        let n = (self.size * self.rings).round() + 1.0;
        if !(2.0..=2001.0).contains(&n) {
            return Err(MailleError::InvalidParameter {
                name: "rings".into(),
                value: format!(
                    "{} a metre over {} m: {n} nodes a side",
                    self.rings, self.size
                ),
                allowed: "from 2 to 2001 nodes a side",
            });
        }
        Ok(SquareGrid {
            side: self.size,
            thickness: self.thickness,
            density: Some(self.material.density),
            ..SquareGrid::paper().nodes_per_side(n as usize)
        })
    }

    /// The sheet in a world of gravity `gravity` (rapier's vector, m/s²):
    /// posed ([`Self::pose_for`]), pinned, with its mode and friction.
    ///
    /// # Errors
    /// As [`StepMode::validate`] (large steps need the `large-step`
    /// feature), [`Self::grid`], [`crate::network::NodeSelection`]'s
    /// corner radius and [`Sheet::new`]; [`MailleError::InvalidParameter`]
    /// naming `attach` for a sheet attached to a body (that needs the
    /// bodies: [`Self::build_in`]).
    pub fn build(&self, gravity: Vector) -> Result<ChainMailSheet> {
        if self.attached.is_some() {
            return Err(MailleError::InvalidParameter {
                name: "attach".into(),
                value: "attach_edges or attach_corners".into(),
                allowed: "build_in(&world), which finds the body: build(gravity) has no bodies",
            });
        }
        self.build_sheet(gravity)
    }

    /// [`Self::build`] in `world`: its gravity, and the body of
    /// [`Self::attach_edges`] or [`Self::attach_corners`] from its bodies.
    ///
    /// # Errors
    /// As [`Self::build`], and [`ChainMailSheet::attach`]'s for a body not
    /// in the world.
    pub fn build_in(&self, world: &PhysicsWorld) -> Result<ChainMailSheet> {
        let mut sheet = self.build_sheet(world.gravity)?;
        if let Some((pins, body)) = self.attached {
            let grid = self.grid()?;
            if let Some(nodes) = pinned(&grid, pins)? {
                sheet.attach(&nodes, body, &world.bodies)?;
            }
        }
        Ok(sheet)
    }

    fn build_sheet(&self, gravity: Vector) -> Result<ChainMailSheet> {
        self.mode.validate()?;
        let grid = self.grid()?;
        let mut network = grid.build_at(self.pose_for(vec_in(gravity)))?;
        if let Some(pinned) = pinned(&grid, self.pins)? {
            network.fix(&pinned);
        }
        let sheet = Sheet::new(network, self.material.clone(), self.switches)?;
        Ok(ChainMailSheet::new(sheet)
            .with_mode(self.mode.clone())
            .with_friction(self.friction))
    }
}
