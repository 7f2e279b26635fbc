//! Material parameters and physics switches.

use super::LinkLawKind;
use crate::error::{MailleError, Result, non_negative, positive, positive_at_most};
use serde::{Deserialize, Serialize};

/// The link material (MODEL.md §6: aluminium). SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    /// The link law (default: the paper's Green–Lagrange link).
    pub law: LinkLawKind,
    /// Mass density ρ, kg/m³ (default: `2700`). Enters only the optional
    /// link-area rule `A0 = m/(2ρh)`; the lumped node mass sets the inertia.
    pub density: f64,
    /// Young's modulus 𝔼, Pa (default: `70e9`).
    pub youngs_modulus: f64,
    /// Initial yield stress σy0 at the initial temperature θ0, Pa
    /// (default: `400e6`).
    pub yield_stress: f64,
    /// Flow-rule modulus `a` of `dEp/dt = a·(σ/σy − 1)`, 1/s (default: `100`).
    pub flow_rate: f64,
    /// Thermal-softening modulus `d` of `σy = σy0 + d·(1 − θ/θ0)`, Pa
    /// (default: `1e6`).
    pub thermal_softening: f64,
    /// Specific heat `c`, J/(kg·K) (default: `900`).
    pub specific_heat: f64,
    /// Thermal conductivity `k`, W/(m·K) (default: `250`).
    pub conductivity: f64,
    /// Plastic strain at rupture `Ep*`, dimensionless (default: `0.03`).
    pub rupture_plastic_strain: f64,
    /// Engineering strain `λ − 1` at rupture, dimensionless (default: none,
    /// and links rupture on `Ep > Ep*` as MODEL.md). Set, a flowing link
    /// ruptures when its stretch passes `1 + rupture_stretch` instead, and
    /// `rupture_plastic_strain` is not used: the reading of the paper's
    /// rupture strain as an engineering (total) strain (README, "maille and
    /// the paper"). Positive.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rupture_stretch: Option<f64>,
    /// Initial (reference) temperature θ0 of the sheet, K (default: `300`;
    /// not given by the paper).
    pub initial_temperature: f64,
    /// Link damping η, Pa·s: a Kelvin–Voigt viscous stress `η·dE/dt` on
    /// taut links, the dissipated energy booked in the ledger (default: `0`:
    /// the paper's model has none). A link of damping ratio ζ has
    /// `η = 2ζ·√(𝔼·m·L0/A0)`.
    pub link_damping: f64,
    /// Melting point, K (default: `933`, aluminium's 933.5 K): a node
    /// hotter than this is past what the model describes (the flow rule has
    /// no melting), and the run says so in its warnings; the physics is
    /// unchanged.
    pub melting_point: f64,
    /// The share of a link's plastic heat each of its two end nodes gets,
    /// dimensionless (default: `0.5`, MODEL.md's and the paper's "half to
    /// each end"). `1.0` is the reading that gives the whole of it to each
    /// end (README, "maille and the paper"): it creates heat, `(2s − 1)`
    /// of the plastic work, which the ledger books as external work so it
    /// still closes. In (0, 1].
    pub plastic_heat_share: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self::aluminium()
    }
}

impl Material {
    /// The paper's aluminium (MODEL.md §6).
    pub fn aluminium() -> Self {
        Self {
            law: LinkLawKind::GreenLagrange,
            density: 2700.0,
            youngs_modulus: 70e9,
            yield_stress: 400e6,
            flow_rate: 100.0,
            thermal_softening: 1e6,
            specific_heat: 900.0,
            conductivity: 250.0,
            rupture_plastic_strain: 0.03,
            rupture_stretch: None,
            initial_temperature: 300.0,
            link_damping: 0.0,
            melting_point: 933.0,
            plastic_heat_share: 0.5,
        }
    }

    /// Stainless steel AISI 304, annealed: modern mail (butchers' gloves,
    /// divers' shark suits). Sourced: density 8000 kg/m³, Young's modulus
    /// 193 GPa, 0.2 % yield stress 215 MPa, specific heat 500 J/(kg·K),
    /// conductivity 16.2 W/(m·K), melting (solidus) 1673 K — ASM
    /// Aerospace Specification Metals / MatWeb, "AISI Type 304 Stainless
    /// Steel", and ASM Handbook vol. 1 (1990). Not sourced: the flow
    /// rule's rate `a`, the softening `d` and the rupture strain `Ep*` of
    /// this model have no published values for any metal but the paper's
    /// aluminium, whose values they keep (MODEL.md §6).
    pub fn stainless_steel_304() -> Self {
        Self {
            density: 8000.0,
            youngs_modulus: 193e9,
            yield_stress: 215e6,
            specific_heat: 500.0,
            conductivity: 16.2,
            melting_point: 1673.0,
            ..Self::aluminium()
        }
    }

    /// Titanium Ti-6Al-4V (grade 5), annealed: light armour rings.
    /// Sourced: density 4430 kg/m³, Young's modulus 113.8 GPa, yield
    /// stress 880 MPa, specific heat 526.3 J/(kg·K), conductivity 6.7
    /// W/(m·K), melting (solidus) 1877 K — ASM Aerospace Specification
    /// Metals / MatWeb, "Titanium Ti-6Al-4V (Grade 5), Annealed", and ASM
    /// Materials Properties Handbook: Titanium Alloys (1994). Not sourced:
    /// `a`, `d` and `Ep*`, the paper's aluminium's, as for
    /// [`Self::stainless_steel_304`].
    pub fn titanium_6al_4v() -> Self {
        Self {
            density: 4430.0,
            youngs_modulus: 113.8e9,
            yield_stress: 880e6,
            specific_heat: 526.3,
            conductivity: 6.7,
            melting_point: 1877.0,
            ..Self::aluminium()
        }
    }

    /// The material of `name`: `"aluminium"` (the paper's),
    /// `"stainless-steel-304"` or `"titanium-6al-4v"`.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming `material` and the names
    /// allowed, for any other.
    pub fn named(name: &str) -> Result<Self> {
        match name {
            "aluminium" => Ok(Self::aluminium()),
            "stainless-steel-304" => Ok(Self::stainless_steel_304()),
            "titanium-6al-4v" => Ok(Self::titanium_6al_4v()),
            _ => Err(MailleError::InvalidParameter {
                name: "material".into(),
                value: name.into(),
                allowed: "aluminium, stainless-steel-304 or titanium-6al-4v",
            }),
        }
    }

    /// Checks every parameter: moduli, yield stress, flow rate, specific
    /// heat, rupture strain, density and temperature strictly positive and
    /// finite; softening modulus and conductivity finite and not negative.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming the first parameter out of its range.
    pub fn validate(&self) -> Result<()> {
        positive("density", self.density)?;
        positive("youngs_modulus", self.youngs_modulus)?;
        positive("yield_stress", self.yield_stress)?;
        positive("flow_rate", self.flow_rate)?;
        non_negative("thermal_softening", self.thermal_softening)?;
        positive("specific_heat", self.specific_heat)?;
        non_negative("conductivity", self.conductivity)?;
        positive("rupture_plastic_strain", self.rupture_plastic_strain)?;
        if let Some(e) = self.rupture_stretch {
            positive("rupture_stretch", e)?;
        }
        positive_at_most(
            "initial_temperature",
            self.initial_temperature,
            1e5,
            "a temperature above 0 and at most 1e5 K",
        )?;
        non_negative("link_damping", self.link_damping)?;
        positive_at_most(
            "melting_point",
            self.melting_point,
            1e5,
            "a temperature above 0 and at most 1e5 K",
        )?;
        if !(self.plastic_heat_share > 0.0 && self.plastic_heat_share <= 1.0) {
            return Err(MailleError::InvalidParameter {
                name: "plastic_heat_share".into(),
                value: self.plastic_heat_share.to_string(),
                allowed: "a share in (0, 1]: 0.5 gives half to each end, 1 the whole to each",
            });
        }
        if self.thermal_softening > 0.0 && !(self.yield_stress / self.thermal_softening).is_finite()
        {
            return Err(MailleError::InvalidParameter {
                name: "thermal_softening".into(),
                value: self.thermal_softening.to_string(),
                allowed: "a value small enough that σy0/d is finite",
            });
        }
        Ok(())
    }

    /// On the stretch reading ([`Self::rupture_stretch`] set), the strain
    /// of the link law at which a link ruptures, `strain((1 + e)²)`.
    pub fn rupture_strain_on_stretch(&self) -> Option<f64> {
        self.rupture_stretch
            .map(|e| self.law.strain((1.0 + e) * (1.0 + e)))
    }
}

/// Which parts of the model a run computes. Everything is on by default: the
/// paper's model, and contact between the sheet's own nodes, which the
/// paper leaves out (its six cases switch it off: [`Self::paper`]); a
/// switched-off part is not computed at all.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSwitches {
    /// Viscoplastic flow (default: `true`). Off: the links stay elastic.
    pub plasticity: bool,
    /// Thermal field: plastic heating and conduction (default: `true`).
    /// Off: isothermal at θ0; plastic work is still booked in the ledger,
    /// as heat given to a bath.
    pub thermal: bool,
    /// Fourier conduction along the links (default: `true`); needs
    /// `thermal`. Off: adiabatic, only the plastic term heats.
    pub conduction: bool,
    /// Rupture at `Ep > Ep*` (default: `true`).
    pub rupture: bool,
    /// The energy the contact projection dissipates (its perfectly
    /// inelastic captures) returned as heat to the nodes it projected,
    /// each node its own share (the body's work on it less its kinetic
    /// energy's change, summed over the run so that a node riding on a
    /// body gets no heat it did not take), instead of lost (default:
    /// `false`, MODEL.md: "dissipated by contact"). A reading
    /// (README, "maille and the paper"). Needs `thermal`; the explicit step
    /// only (an iterating integrator's contact, and a large implicit
    /// step's contact hold, stay booked as contact dissipation; a scenario
    /// refuses the reading with them).
    pub contact_heat: bool,
    /// Contact between the sheet's own nodes (default: `true`): the
    /// layers of a layered sheet, and the parts of one that fold onto each
    /// other, kept twice the contact radius apart
    /// ([`crate::sheet::Sheet::with_contact_radius`]). The explicit step
    /// only. Off: nodes pass through each other, as before it existed.
    #[serde(skip_serializing_if = "is_true")]
    pub self_contact: bool,
}

/// `*b` (serde's test for leaving a default `true` out of a file).
fn is_true(b: &bool) -> bool {
    *b
}

impl Default for ModelSwitches {
    fn default() -> Self {
        Self {
            plasticity: true,
            thermal: true,
            conduction: true,
            rupture: true,
            contact_heat: false,
            self_contact: true,
        }
    }
}

impl ModelSwitches {
    /// The paper's model: everything on but [`Self::self_contact`].
    pub fn paper() -> Self {
        Self {
            self_contact: false,
            ..Self::default()
        }
    }

    /// Elastic links only: no plasticity, heat or rupture.
    pub fn elastic() -> Self {
        Self {
            plasticity: false,
            thermal: false,
            conduction: false,
            rupture: false,
            contact_heat: false,
            self_contact: true,
        }
    }
}
