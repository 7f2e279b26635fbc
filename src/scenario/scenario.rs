//! The scenario type.

use crate::contact::ContactParameters;
use crate::error::{
    MailleError, Result, non_negative, positive, positive_at_most, shown_number, shown_vector,
};
use crate::integrators::{IntegratorSettings, TimeStep};
use crate::material::{Material, ModelSwitches};
use crate::network::SquareGrid;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A set of nodes of the sheet held fixed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Supports {
    /// The nodes lying exactly on the four edges of the sheet's bounding
    /// rectangle. (An empty struct, so that a key beside its `kind` is
    /// refused rather than ignored.)
    Edges {},
    /// The nodes within `radius` (m) of a corner (paper: 2.7 mm).
    Corners {
        /// Selection radius, m.
        radius: f64,
    },
    /// A named list of node indices.
    Nodes {
        /// A name for messages and summaries.
        name: String,
        /// The node indices.
        indices: Vec<u32>,
    },
}

impl Supports {
    /// The short label used in file names and summaries: `edges`,
    /// `corners`, or the list's name.
    pub fn label(&self) -> &str {
        match self {
            Supports::Edges {} => "edges",
            Supports::Corners { .. } => "corners",
            Supports::Nodes { name, .. } => name,
        }
    }
}

/// The shape of a projectile, in its own frame (a cylinder, capsule or cone
/// along its local z, which is turned onto the direction of flight).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ProjectileShape {
    /// A sphere (the paper's).
    Ball {
        /// Radius, m.
        radius: f64,
    },
    /// A box.
    Cuboid {
        /// Half the side along each local axis, m.
        #[serde(with = "vector3")]
        half_extents: DVec3,
    },
    /// A cylinder along local z: a flat-nosed fragment-simulating
    /// projectile.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half its length, m.
        half_length: f64,
    },
    /// A capsule along local z.
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Half the length of its cylindrical part, m.
        half_length: f64,
    },
    /// A cone along local z, tip forward.
    Cone {
        /// Radius of the base, m.
        radius: f64,
        /// Half its height, m.
        half_height: f64,
    },
}

impl ProjectileShape {
    /// Checks every length is above 0 and at most 1 km; `key` names the
    /// shape in messages (`projectiles[0].shape`).
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming the length out of range.
    pub fn validate(&self, key: &str) -> Result<()> {
        match self {
            ProjectileShape::Ball { radius } => {
                length(format!("{key}.radius"), *radius)?;
            }
            ProjectileShape::Cuboid { half_extents } => {
                for c in half_extents.to_array() {
                    length(format!("{key}.half_extents"), c)?;
                }
            }
            ProjectileShape::Cylinder {
                radius,
                half_length,
            }
            | ProjectileShape::Capsule {
                radius,
                half_length,
            } => {
                length(format!("{key}.radius"), *radius)?;
                length(format!("{key}.half_length"), *half_length)?;
            }
            ProjectileShape::Cone {
                radius,
                half_height,
            } => {
                length(format!("{key}.radius"), *radius)?;
                length(format!("{key}.half_height"), *half_height)?;
            }
        }
        Ok(())
    }

    /// The radius of the projectile across its direction of flight, m: the
    /// contact region of the summaries is the nodes within it of the axis.
    pub fn radius(&self) -> f64 {
        match self {
            ProjectileShape::Ball { radius }
            | ProjectileShape::Cylinder { radius, .. }
            | ProjectileShape::Capsule { radius, .. }
            | ProjectileShape::Cone { radius, .. } => *radius,
            ProjectileShape::Cuboid { half_extents } => half_extents.x.max(half_extents.y),
        }
    }
}

/// How a scene body moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyKind {
    /// Never moves (a backing plate, a frame, the ground).
    Fixed,
    /// Moves at its given velocity whatever touches it.
    Kinematic,
    /// Moves under the sheet's impulses, with its mass.
    Dynamic,
}

/// A rigid body of the scene besides the projectiles: an obstacle the sheet
/// can touch (a backing plate behind it, a block it is pushed onto). Rapier
/// steps it; the sheet meets it through the same projection as the
/// projectiles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneBody {
    /// How it moves (default: `fixed`).
    pub kind: BodyKind,
    /// Its shape (default: a 5 mm ball).
    pub shape: ProjectileShape,
    /// Position of its centre, m (default: the origin).
    #[serde(with = "vector3")]
    pub position: DVec3,
    /// Orientation as a rotation vector, rad (default: none).
    #[serde(with = "vector3")]
    pub orientation: DVec3,
    /// Linear velocity, m/s (default: at rest; `kinematic` and `dynamic`).
    #[serde(with = "vector3")]
    pub velocity: DVec3,
    /// Angular velocity, rad/s (default: none).
    #[serde(with = "vector3")]
    pub angular_velocity: DVec3,
    /// Mass, kg (default: `1`; `dynamic` only).
    pub mass: f64,
}

impl Default for SceneBody {
    fn default() -> Self {
        Self {
            kind: BodyKind::Fixed,
            shape: ProjectileShape::Ball { radius: 5e-3 },
            position: DVec3::ZERO,
            orientation: DVec3::ZERO,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            mass: 1.0,
        }
    }
}

/// Nodes of the sheet attached to a scene body: they follow the body
/// rigidly (their places in its frame fixed as they are at the start) and
/// pull on it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttachmentSpec {
    /// The body, by its index in `bodies` (default: `0`).
    pub body: usize,
    /// The nodes, selected as a support set is (default: the edges).
    pub nodes: Supports,
}

impl Default for AttachmentSpec {
    fn default() -> Self {
        Self {
            body: 0,
            nodes: Supports::Edges {},
        }
    }
}

/// A rigid projectile. By default it starts touching the sheet's plane
/// `z = 0` at `aim`, coming from the side its direction points away from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Projectile {
    /// The shape (default: the paper's sphere, radius `3.35e-3` m).
    pub shape: ProjectileShape,
    /// Mass, kg (default: `4.4e-3`).
    pub mass: f64,
    /// Impact speed, m/s (default: `600`).
    pub speed: f64,
    /// Direction of flight, normalised on use (default: `+z`, normal to the
    /// sheet).
    #[serde(with = "vector3")]
    pub direction: DVec3,
    /// Point of the sheet's plane the projectile's axis goes through, m
    /// (default: the centre, the origin).
    #[serde(with = "vector3")]
    pub aim: DVec3,
    /// Starting position of the centre of mass, m, instead of touching the
    /// sheet at `aim` (default: none).
    #[serde(with = "vector3::option", default)]
    pub position: Option<DVec3>,
    /// Extra rotation of the shape about its centre, as a rotation vector
    /// (axis × angle), rad, applied after its axis is turned onto the
    /// direction of flight (default: none).
    #[serde(with = "vector3")]
    pub orientation: DVec3,
    /// Angular velocity, rad/s (default: none).
    #[serde(with = "vector3")]
    pub angular_velocity: DVec3,
}

impl Default for Projectile {
    fn default() -> Self {
        Self {
            shape: ProjectileShape::Ball { radius: 3.35e-3 },
            mass: 4.4e-3,
            speed: 600.0,
            direction: DVec3::Z,
            aim: DVec3::ZERO,
            position: None,
            orientation: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        }
    }
}

impl Projectile {
    /// Unit direction of flight.
    pub fn unit_direction(&self) -> DVec3 {
        self.direction.normalize()
    }

    /// Initial velocity, m/s.
    pub fn initial_velocity(&self) -> DVec3 {
        self.speed * self.unit_direction()
    }

    /// Initial rotation: the local z axis onto the direction of flight,
    /// then `orientation`.
    pub fn initial_rotation(&self) -> glam::DQuat {
        glam::DQuat::from_scaled_axis(self.orientation)
            * glam::DQuat::from_rotation_arc(DVec3::Z, self.unit_direction())
    }
}

/// When a run stops (whichever comes first).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EndConditions {
    /// Time limit, s (default: `150e-6`).
    pub t_end: f64,
    /// Stop once the projectile has gone through and cleared the sheet
    /// (default: `true`).
    pub stop_on_perforation: bool,
    /// Stop once the projectile has been stopped and turned back
    /// (default: `true`).
    pub stop_on_rebound: bool,
    /// Fail the run when the energy balance error exceeds this fraction of
    /// the initial energy (default: `0.02`; the paper's cases close their
    /// ledger to about 4e-4 and the longest soak to 6.7e-3, so 2 % is a
    /// solver that went wrong, not roundoff).
    pub max_balance_error: f64,
    /// Stop after this many steps, as if interrupted (default: none).
    pub max_steps: Option<u64>,
}

impl Default for EndConditions {
    fn default() -> Self {
        Self {
            t_end: 150e-6,
            stop_on_perforation: true,
            stop_on_rebound: true,
            max_balance_error: 0.02,
            max_steps: None,
        }
    }
}

/// What a run writes besides its history and summary.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSettings {
    /// Write the sheet and the projectiles as a ParaView series every this
    /// many steps (default: `0`, none).
    pub vtk_every: u64,
    /// Time of the temperature map, s (default: none, just before the first
    /// rupture).
    pub map_time: Option<f64>,
    /// Draw the PNG pictures (default: `false` for `run`; `paper` draws its
    /// own).
    pub pictures: bool,
}

/// One of several sheets of a scenario (`[[sheets]]`): a square grid put
/// where its pose says, with its own supports. The sheets are the parts of
/// one sheet, in order (part `k`'s nodes and links follow part `k − 1`'s),
/// sharing its material, switches, threads and contact radius.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SheetPart {
    /// The grid (default: the paper's 105 × 105), built in the x–y plane
    /// about the origin and then posed.
    pub grid: SquareGrid,
    /// Where the grid's centre goes, m (default: the origin).
    pub centre: DVec3,
    /// The grid's unit normal, its +z (default: `[0, 0, 1]`); the grid's x
    /// axis is the world's x projected into its plane (the world's y for a
    /// normal within 25° of x).
    pub normal: DVec3,
    /// The node sets held fixed, selected on the grid before it is posed
    /// (default: its edges; empty: a free sheet).
    pub supports: Vec<Supports>,
}

impl Default for SheetPart {
    fn default() -> Self {
        Self {
            grid: SquareGrid::paper(),
            centre: DVec3::ZERO,
            normal: DVec3::Z,
            supports: vec![Supports::Edges {}],
        }
    }
}

impl SheetPart {
    /// The pose of the grid (see [`SheetPart::normal`]).
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] for a zero normal.
    pub fn pose(&self) -> Result<crate::network::SheetPose> {
        let n = self.normal.normalize_or_zero();
        let x_axis = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        crate::network::SheetPose::in_plane(self.centre, self.normal, x_axis)
    }
}

/// Everything a run needs. The defaults are the paper's edge-supported case
/// at 600 m/s; a scenario file (TOML) holds the same fields, any of them
/// left out taking its default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// A name, used for output folders (default: `edges-600`).
    pub name: String,
    /// The sheet, a square grid (default: the paper's 105 × 105).
    pub sheet: SquareGrid,
    /// A general network instead of the grid: a JSON or TOML file of nodes
    /// (`position`, `mass`) and links (`a`, `b`, `area`), relative to the
    /// scenario file (default: none).
    pub network_file: Option<PathBuf>,
    /// Several sheets instead of the one `sheet` (default: none), at most
    /// 16: each its own grid, pose and supports, all of the one
    /// `material`, stepped as the parts of one sheet so that its self
    /// contact keeps them apart (`[[sheets]]` in a file; see
    /// [`SheetPart`]). With them, `sheet`, `network_file` and the
    /// top-level `supports` are left out.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sheets: Vec<SheetPart>,
    /// The link material (default: the paper's aluminium).
    pub material: Material,
    /// Which parts of the model are computed (default: all).
    pub switches: ModelSwitches,
    /// The node sets held fixed (default: the edges; empty: a free sheet).
    pub supports: Vec<Supports>,
    /// The projectiles (default: the paper's sphere at 600 m/s). The first
    /// is *the* projectile of the history and summary.
    pub projectiles: Vec<Projectile>,
    /// Other rigid bodies the sheet can touch (default: none), at most 64.
    pub bodies: Vec<SceneBody>,
    /// Node sets attached to scene bodies (default: none), at most 1024.
    pub attachments: Vec<AttachmentSpec>,
    /// Gravity on the sheet's free nodes and on the dynamic bodies, m/s²
    /// (default: none, as in the paper: over an impact's microseconds it
    /// moves nothing). Each component at most 1e9 in size.
    #[serde(with = "vector3")]
    pub gravity: DVec3,
    /// The integrator (default: central differences).
    pub integrator: IntegratorSettings,
    /// The step rule (default: `0.4 ×` the critical step, every step); the
    /// initial step of an adaptive integrator.
    pub time_step: TimeStep,
    /// The contact iteration (default: tolerance `1e-12`, cap `50`).
    pub contact: ContactParameters,
    /// End conditions (default: 150 µs, stop on perforation or rebound).
    pub end: EndConditions,
    /// Interval between history rows, s (default: `0.5e-6`); a row is also
    /// written on every step with a rupture.
    pub record_interval: f64,
    /// Extra outputs (default: none).
    pub output: OutputSettings,
    /// Threads the sheet steps on (default: `1`); any count gives the same
    /// results bit for bit.
    pub threads: usize,
    /// Skip the nodes the disturbance has not reached yet (default:
    /// `true`); on or off give the same results bit for bit (see
    /// [`Sheet::awake_nodes`](crate::sheet::Sheet::awake_nodes)).
    pub rest_skipping: bool,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "edges-600".into(),
            sheet: SquareGrid::paper(),
            network_file: None,
            sheets: Vec::new(),
            material: Material::aluminium(),
            switches: ModelSwitches::default(),
            supports: vec![Supports::Edges {}],
            projectiles: vec![Projectile::default()],
            bodies: Vec::new(),
            attachments: Vec::new(),
            gravity: DVec3::ZERO,
            integrator: IntegratorSettings::default(),
            time_step: TimeStep::default(),
            contact: ContactParameters::default(),
            end: EndConditions::default(),
            record_interval: 0.5e-6,
            output: OutputSettings::default(),
            threads: 1,
            rest_skipping: true,
        }
    }
}

fn finite_vector(name: String, v: DVec3) -> Result<()> {
    bounded_vector(
        name,
        v,
        1e6,
        "three finite numbers, each at most 1e6 in size",
    )
}

/// Checks that every component of `v` is finite and at most `max` in size.
fn bounded_vector(name: String, v: DVec3, max: f64, allowed: &'static str) -> Result<()> {
    if v.is_finite() && v.abs().max_element() <= max {
        Ok(())
    } else {
        Err(MailleError::InvalidParameter {
            name,
            value: shown_vector(v),
            allowed,
        })
    }
}

impl Scenario {
    /// The scenario's fingerprint: FNV-1a ([`crate::fingerprint::Fnv1a`])
    /// of its JSON, the same on any machine and for any key order in the
    /// files it was read from (a sweep case's folder, a checkpoint's
    /// header).
    pub fn fingerprint(&self) -> u64 {
        let json = serde_json::to_string(self).expect("a scenario always serialises");
        crate::fingerprint::Fnv1a::of(json.as_bytes())
    }

    /// The first projectile: the one the history and summary follow.
    pub fn projectile(&self) -> &Projectile {
        &self.projectiles[0]
    }

    /// The first projectile, mutable.
    pub fn projectile_mut(&mut self) -> &mut Projectile {
        &mut self.projectiles[0]
    }

    /// The supports' label for summaries: the labels joined by `+`, `none`
    /// for a free sheet.
    pub fn supports_label(&self) -> String {
        if self.supports.is_empty() {
            "none".into()
        } else {
            self.supports
                .iter()
                .map(|s| s.label())
                .collect::<Vec<_>>()
                .join("+")
        }
    }

    /// Checks every parameter that the builders downstream do not check;
    /// errors name the parameter by its key in a scenario file.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter) naming the first key out of its range (and what is allowed).
    pub fn validate(&self) -> Result<()> {
        self.validate_parts()?;
        check_name(&self.name)?;
        bounded_vector(
            "gravity".into(),
            self.gravity,
            1e9,
            "three finite numbers, each at most 1e9 m/s² in size",
        )?;
        self.validate_projectiles()?;
        self.validate_bodies()?;
        self.validate_attachments()?;
        self.validate_run()
    }

    /// `[[sheets]]`: at most 16, each grid and pose valid, and none of
    /// the one-sheet keys beside them.
    fn validate_sheets(&self) -> Result<()> {
        let refuse = |name: &str, value: String, allowed: &'static str| {
            Err(MailleError::InvalidParameter {
                name: name.into(),
                value,
                allowed,
            })
        };
        if self.network_file.is_some() {
            return refuse(
                "network_file",
                "given beside [[sheets]]".into(),
                "a network file or [[sheets]], not both",
            );
        }
        if self.sheet != SquareGrid::paper() {
            return refuse(
                "sheet",
                "given beside [[sheets]] (or set by --nodes)".into(),
                "no [sheet] table beside [[sheets]]: each sheet has its own grid (sheets[k].grid)",
            );
        }
        if self.supports != [Supports::Edges {}] {
            return refuse(
                "supports",
                "given beside [[sheets]]".into(),
                "no top-level supports beside [[sheets]]: each sheet has its own (sheets[k].supports)",
            );
        }
        if self.sheets.len() > 16 {
            return refuse(
                "sheets",
                format!("{} sheets", self.sheets.len()),
                "1 to 16 sheets",
            );
        }
        for (k, part) in self.sheets.iter().enumerate() {
            part.grid
                .validate()
                .map_err(|e| prefix(&format!("sheets[{k}].grid."), e))?;
            bounded_vector(
                format!("sheets[{k}].centre"),
                part.centre,
                1e3,
                "three finite numbers, each at most 1e3 m in size",
            )?;
            if !(part.normal.is_finite() && part.normal.length() > 1e-9) {
                return refuse(
                    &format!("sheets[{k}].normal"),
                    crate::error::shown_vector(part.normal),
                    "a finite, non-zero vector",
                );
            }
        }
        Ok(())
    }

    /// The sheet (unless a network file gives it), the material, the step
    /// rule, the integrator and the switches that depend on them.
    fn validate_parts(&self) -> Result<()> {
        if self.sheets.is_empty() {
            if self.network_file.is_none() {
                self.sheet.validate().map_err(|e| prefix("sheet.", e))?;
            }
        } else {
            self.validate_sheets()?;
        }
        self.material
            .validate()
            .map_err(|e| prefix("material.", e))?;
        self.time_step
            .validate()
            .map_err(|e| prefix("time_step.", e))?;
        self.integrator
            .validate()
            .map_err(|e| prefix("integrator.", e))?;
        if self.switches.contact_heat {
            let allowed = if !self.switches.thermal {
                Some("true only with switches.thermal = true (the heat needs a thermal field)")
            } else if !matches!(self.integrator, IntegratorSettings::CentralDifference {}) {
                Some(
                    "true only with the central-difference integrator (the iterating \
                     integrators book the contact's loss as lost)",
                )
            } else {
                None
            };
            if let Some(allowed) = allowed {
                return Err(MailleError::InvalidParameter {
                    name: "switches.contact_heat".into(),
                    value: "true".into(),
                    allowed,
                });
            }
        }
        Ok(())
    }

    /// Each projectile: its shape, mass, speed, direction and pose.
    fn validate_projectiles(&self) -> Result<()> {
        if self.projectiles.is_empty() {
            return Err(MailleError::InvalidParameter {
                name: "projectiles".into(),
                value: "[]".into(),
                allowed: "at least one projectile",
            });
        }
        for (k, p) in self.projectiles.iter().enumerate() {
            let key = |f: &str| format!("projectiles[{k}].{f}");
            p.shape.validate(&key("shape"))?;
            positive_at_most(
                key("mass"),
                p.mass,
                1e9,
                "a mass above 0 and at most 1e9 kg",
            )?;
            if !(p.speed.is_finite() && (0.0..=1e8).contains(&p.speed)) {
                return Err(MailleError::InvalidParameter {
                    name: key("speed"),
                    value: shown_number(p.speed),
                    allowed: "a speed from 0 to 1e8 m/s (a third of light's: past it Newton's mechanics does not hold)",
                });
            }
            finite_vector(key("direction"), p.direction)?;
            finite_vector(key("aim"), p.aim)?;
            bounded_vector(
                key("orientation"),
                p.orientation,
                1e3,
                "a rotation vector of finite components, each at most 1e3 rad",
            )?;
            bounded_vector(
                key("angular_velocity"),
                p.angular_velocity,
                1e9,
                "finite components, each at most 1e9 rad/s",
            )?;
            if let Some(x) = p.position {
                finite_vector(key("position"), x)?;
            }
            if p.direction.length() == 0.0 || (p.position.is_none() && p.direction.z == 0.0) {
                return Err(MailleError::InvalidParameter {
                    name: key("direction"),
                    value: shown_vector(p.direction),
                    allowed: "a non-zero vector, with a component normal to the sheet (z) unless `position` is given",
                });
            }
        }
        Ok(())
    }

    /// The scene's bodies: how many, and each one's shape, pose, motion and
    /// mass.
    fn validate_bodies(&self) -> Result<()> {
        if self.bodies.len() > 64 {
            return Err(MailleError::InvalidParameter {
                name: "bodies".into(),
                value: self.bodies.len().to_string(),
                allowed: "at most 64 scene bodies",
            });
        }
        for (k, b) in self.bodies.iter().enumerate() {
            let key = |f: &str| format!("bodies[{k}].{f}");
            b.shape.validate(&key("shape"))?;
            bounded_vector(
                key("position"),
                b.position,
                1e3,
                "a position within 1 km, m",
            )?;
            bounded_vector(
                key("orientation"),
                b.orientation,
                1e3,
                "a rotation vector of finite components, each at most 1e3 rad",
            )?;
            bounded_vector(
                key("velocity"),
                b.velocity,
                1e8,
                "finite components, each at most 1e8 m/s",
            )?;
            bounded_vector(
                key("angular_velocity"),
                b.angular_velocity,
                1e9,
                "finite components, each at most 1e9 rad/s",
            )?;
            positive_at_most(
                key("mass"),
                b.mass,
                1e9,
                "a mass above 0 and at most 1e9 kg",
            )?;
        }
        Ok(())
    }

    /// The attachments: how many, and each to one of the bodies.
    fn validate_attachments(&self) -> Result<()> {
        if self.attachments.len() > 1024 {
            return Err(MailleError::InvalidParameter {
                name: "attachments".into(),
                value: self.attachments.len().to_string(),
                allowed: "at most 1024 attachments",
            });
        }
        for (k, a) in self.attachments.iter().enumerate() {
            if a.body >= self.bodies.len() {
                return Err(MailleError::InvalidParameter {
                    name: format!("attachments[{k}].body"),
                    value: a.body.to_string(),
                    allowed: "the index of one of `bodies`",
                });
            }
        }
        Ok(())
    }

    /// What a run needs beyond the parts: a first projectile that moves,
    /// the supports' radii, the end conditions, the history's size, the
    /// contact settings, the threads and the counts of projectiles and
    /// support sets.
    fn validate_run(&self) -> Result<()> {
        if self.projectiles[0].speed == 0.0 {
            return Err(MailleError::InvalidParameter {
                name: "projectiles[0].speed".into(),
                value: "0".into(),
                allowed: "a finite number greater than zero (the first projectile is the impact)",
            });
        }
        for (k, s) in self.supports.iter().enumerate() {
            if let Supports::Corners { radius } = s {
                positive(format!("supports[{k}].radius"), *radius)?;
            }
        }
        positive("end.t_end", self.end.t_end)?;
        positive("end.max_balance_error", self.end.max_balance_error)?;
        positive("record_interval", self.record_interval)?;
        if self.end.t_end / self.record_interval > MAX_RECORDS {
            return Err(MailleError::InvalidParameter {
                name: "record_interval".into(),
                value: format!(
                    "{} s ({} rows to end.t_end)",
                    shown_number(self.record_interval),
                    shown_number((self.end.t_end / self.record_interval).ceil())
                ),
                allowed: "an interval that gives at most 1e7 history rows over end.t_end (each row is kept for the summary and pictures)",
            });
        }
        positive("contact.tolerance", self.contact.tolerance)?;
        if self.contact.max_iterations == 0 {
            return Err(MailleError::InvalidParameter {
                name: "contact.max_iterations".into(),
                value: "0".into(),
                allowed: "an integer of 1 or more",
            });
        }
        if !(1..=256).contains(&self.threads) {
            return Err(MailleError::InvalidParameter {
                name: "threads".into(),
                value: self.threads.to_string(),
                allowed: "from 1 to 256 threads for the sheet (more than the machine's cores run as many as it has)",
            });
        }
        if self.projectiles.len() > MAX_PROJECTILES {
            return Err(MailleError::InvalidParameter {
                name: "projectiles".into(),
                value: format!("{} projectiles", self.projectiles.len()),
                allowed: "at most 64 projectiles",
            });
        }
        if self.supports.len() > MAX_SUPPORT_SETS {
            return Err(MailleError::InvalidParameter {
                name: "supports".into(),
                value: format!("{} support sets", self.supports.len()),
                allowed: "at most 1024 support sets (one `nodes` set can list any number of nodes)",
            });
        }
        if let Some(t) = self.output.map_time {
            non_negative("output.map_time", t)?;
        }
        Ok(())
    }
}

/// Checks a scenario's name: a plain folder name, since runs write into
/// `results/<name>`: not empty, no path separator, not `.` or `..`, no
/// control character, at most 100 characters.
fn check_name(name: &str) -> Result<()> {
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && name.chars().count() <= 100
        && !name
            .chars()
            .any(|c| c == '/' || c == '\\' || c.is_control());
    if plain {
        Ok(())
    } else {
        Err(MailleError::InvalidParameter {
            name: "name".into(),
            value: format!("{name:?}"),
            allowed: "a plain folder name: not empty, no `/` or `\\`, not `.` or `..`, at most 100 characters",
        })
    }
}

/// The most projectiles a scenario may have (each is a rapier body tested
/// against every node near it, every step).
pub const MAX_PROJECTILES: usize = 64;

/// The most history rows a run may record (`end.t_end / record_interval`).
pub const MAX_RECORDS: f64 = 1e7;

/// The most support sets a scenario may have.
pub const MAX_SUPPORT_SETS: usize = 1024;

/// Checks a length of a projectile's shape: finite, above 0, at most 1 km.
fn length(name: String, value: f64) -> Result<f64> {
    positive_at_most(name, value, 1e3, "a length above 0 and at most 1e3 m")
}

/// Puts `table` in front of the parameter's name of an error.
fn prefix(table: &str, e: MailleError) -> MailleError {
    match e {
        MailleError::InvalidParameter {
            name,
            value,
            allowed,
        } => MailleError::InvalidParameter {
            name: format!("{table}{name}"),
            value,
            allowed,
        },
        other => other,
    }
}

/// A vector in a scenario file: exactly three numbers (`[x, y, z]`); a
/// list of two or four is refused by key and line rather than cut or
/// padded. Written as glam writes a `DVec3`.
pub(crate) mod vector3 {
    use glam::DVec3;
    use serde::{Deserialize, Deserializer, Serialize, Serializer, de::Error};

    pub fn serialize<S: Serializer>(v: &DVec3, out: S) -> Result<S::Ok, S::Error> {
        v.serialize(out)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(input: D) -> Result<DVec3, D::Error> {
        let v = Vec::<f64>::deserialize(input)?;
        match v[..] {
            [x, y, z] => Ok(DVec3::new(x, y, z)),
            _ => Err(D::Error::custom(format!(
                "a vector of {} components: exactly three numbers, [x, y, z]",
                v.len()
            ))),
        }
    }

    /// The same for an optional vector.
    pub mod option {
        use glam::DVec3;
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        pub fn serialize<S: Serializer>(v: &Option<DVec3>, out: S) -> Result<S::Ok, S::Error> {
            v.serialize(out)
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(input: D) -> Result<Option<DVec3>, D::Error> {
            #[derive(Deserialize)]
            struct Exact(#[serde(with = "super")] DVec3);
            Ok(Option::<Exact>::deserialize(input)?.map(|e| e.0))
        }
    }
}
