//! The scenario type.

use crate::contact::ContactParameters;
use crate::error::{MailleError, Result, finite, positive};
use crate::integrators::{IntegratorSettings, TimeStep};
use crate::material::{Material, ModelSwitches};
use crate::network::SquareGrid;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Which nodes of the sheet are held fixed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Supports {
    /// Nothing is fixed: a free sheet.
    None,
    /// The nodes lying exactly on the four edges.
    Edges,
    /// The nodes within `radius` (m) of a corner (paper: 2.7 mm).
    Corners {
        /// Selection radius, m.
        radius: f64,
    },
}

impl Supports {
    /// The short label used in file names and summaries: `none`, `edges`,
    /// `corners`.
    pub fn label(&self) -> &'static str {
        match self {
            Supports::None => "none",
            Supports::Edges => "edges",
            Supports::Corners { .. } => "corners",
        }
    }
}

/// The rigid spherical projectile of the paper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Projectile {
    /// Sphere radius, m (default: `3.35e-3`).
    pub radius: f64,
    /// Mass, kg (default: `4.4e-3`).
    pub mass: f64,
    /// Impact speed, m/s (default: `600`).
    pub speed: f64,
    /// Direction of flight, normalised on use (default: `+z`, normal to the
    /// sheet).
    pub direction: DVec3,
    /// Point of the sheet's plane the projectile's axis goes through, m
    /// (default: the centre, the origin). The sphere starts touching the
    /// plane `z = 0` at this point, coming from the side its direction
    /// points away from.
    pub aim: DVec3,
}

impl Default for Projectile {
    fn default() -> Self {
        Self {
            radius: 3.35e-3,
            mass: 4.4e-3,
            speed: 600.0,
            direction: DVec3::Z,
            aim: DVec3::ZERO,
        }
    }
}

impl Projectile {
    /// Unit direction of flight.
    pub fn unit_direction(&self) -> DVec3 {
        self.direction.normalize()
    }

    /// Initial centre: touching the sheet's plane at `aim`, m.
    pub fn initial_center(&self) -> DVec3 {
        self.aim - self.radius * DVec3::new(0.0, 0.0, self.unit_direction().z.signum())
    }

    /// Initial velocity, m/s.
    pub fn initial_velocity(&self) -> DVec3 {
        self.speed * self.unit_direction()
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
    /// Abort when the energy balance error exceeds this fraction of the
    /// initial energy: the run has gone unstable (default: `0.1`).
    pub max_balance_error: f64,
}

impl Default for EndConditions {
    fn default() -> Self {
        Self {
            t_end: 150e-6,
            stop_on_perforation: true,
            stop_on_rebound: true,
            max_balance_error: 0.1,
        }
    }
}

/// Everything a run needs. The defaults are the paper's edge-supported case
/// at 600 m/s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// A name, used for output folders (default: `edges-600`).
    pub name: String,
    /// The sheet (default: the paper's 105 × 105 grid).
    pub sheet: SquareGrid,
    /// The link material (default: the paper's aluminium).
    pub material: Material,
    /// Which parts of the model are computed (default: all).
    pub switches: ModelSwitches,
    /// The supports (default: fixed edges).
    pub supports: Supports,
    /// The projectile (default: the paper's sphere at 600 m/s).
    pub projectile: Projectile,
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
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "edges-600".into(),
            sheet: SquareGrid::paper(),
            material: Material::aluminium(),
            switches: ModelSwitches::default(),
            supports: Supports::Edges,
            projectile: Projectile::default(),
            integrator: IntegratorSettings::default(),
            time_step: TimeStep::default(),
            contact: ContactParameters::default(),
            end: EndConditions::default(),
            record_interval: 0.5e-6,
        }
    }
}

impl Scenario {
    /// Checks every parameter that the builders downstream do not check.
    pub fn validate(&self) -> Result<()> {
        self.material.validate()?;
        self.time_step.validate()?;
        self.integrator.validate()?;
        let p = &self.projectile;
        positive("projectile radius", p.radius)?;
        positive("projectile mass", p.mass)?;
        positive("impact speed", p.speed)?;
        for (name, v) in [
            ("projectile direction", p.direction),
            ("projectile aim", p.aim),
        ] {
            if !v.is_finite() {
                return Err(MailleError::InvalidParameter {
                    name,
                    value: format!("{v}"),
                    allowed: "finite coordinates",
                });
            }
        }
        if p.direction.length() == 0.0 || p.direction.z == 0.0 {
            return Err(MailleError::InvalidParameter {
                name: "projectile direction",
                value: format!("{}", p.direction),
                allowed: "a vector with a non-zero component normal to the sheet (z)",
            });
        }
        if let Supports::Corners { radius } = self.supports {
            positive("corner radius", radius)?;
        }
        positive("t_end", self.end.t_end)?;
        positive("max_balance_error", self.end.max_balance_error)?;
        positive("record_interval", self.record_interval)?;
        positive("contact tolerance", self.contact.tolerance)?;
        if self.contact.max_iterations == 0 {
            return Err(MailleError::InvalidParameter {
                name: "contact max_iterations",
                value: "0".into(),
                allowed: "an integer of 1 or more",
            });
        }
        finite("t_end", self.end.t_end)?;
        Ok(())
    }
}
