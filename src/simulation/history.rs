//! The history of a run: one row every record interval and on every rupture.

use crate::ledger::EnergyLedger;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// One row of the history.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HistoryRow {
    /// Simulated time, s.
    pub time: f64,
    /// Projectile centre of mass, m.
    pub projectile_position: DVec3,
    /// Projectile velocity, m/s.
    pub projectile_velocity: DVec3,
    /// Ruptured links so far.
    pub broken_links: usize,
    /// Highest node temperature, K.
    pub max_temperature: f64,
    /// Mean temperature of the whole sheet, K.
    pub mean_temperature: f64,
    /// Mean temperature of the contact region, K.
    pub mean_temperature_contact: f64,
    /// Every term of the energy ledger, J.
    pub ledger: EnergyLedger,
}

/// One of a scenario's `[[sheets]]` at a history row's time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SheetHistoryRow {
    /// Simulated time, s (a [`HistoryRow`]'s).
    pub time: f64,
    /// Which sheet, from 0 in the file's order.
    pub sheet: usize,
    /// Its ruptured links so far.
    pub broken_links: usize,
    /// Its highest node temperature, K.
    pub max_temperature: f64,
    /// Its mean node temperature, K.
    pub mean_temperature: f64,
}

/// The rows of a run, in time order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// The rows.
    pub rows: Vec<HistoryRow>,
    /// With `[[sheets]]`, each sheet's row at each row's time, the sheets
    /// in order (empty without them; `sheets.csv`).
    #[serde(default)]
    pub sheets: Vec<SheetHistoryRow>,
}

impl History {
    /// The CSV header, with units.
    pub const CSV_HEADER: &'static str = "time_s,projectile_x_m,projectile_y_m,projectile_z_m,\
projectile_vx_m_s,projectile_vy_m_s,projectile_vz_m_s,broken_links,max_temperature_k,\
mean_temperature_k,mean_temperature_contact_k,kinetic_nodes_j,kinetic_bodies_j,elastic_j,heat_j,\
released_at_rupture_j,contact_dissipation_j,damping_j,external_work_j,initial_energy_j,balance_error";

    /// Writes the history as CSV (header with units, one row per line).
    ///
    /// # Errors
    /// the writer's I/O error.
    pub fn write_csv(&self, mut out: impl std::io::Write) -> std::io::Result<()> {
        writeln!(out, "{}", Self::CSV_HEADER)?;
        for r in &self.rows {
            Self::write_row(&mut out, r)?;
        }
        Ok(())
    }

    /// The header of `sheets.csv`, with units.
    pub const SHEETS_CSV_HEADER: &'static str =
        "time_s,sheet,broken_links,max_temperature_k,mean_temperature_k";

    /// Writes the sheets' rows ([`Self::sheets`]) as CSV.
    ///
    /// # Errors
    /// the writer's I/O error.
    pub fn write_sheets_csv(&self, mut out: impl std::io::Write) -> std::io::Result<()> {
        writeln!(out, "{}", Self::SHEETS_CSV_HEADER)?;
        for r in &self.sheets {
            writeln!(
                out,
                "{:e},{},{},{:e},{:e}",
                r.time, r.sheet, r.broken_links, r.max_temperature, r.mean_temperature
            )?;
        }
        Ok(())
    }

    /// Writes one row of the CSV.
    ///
    /// # Errors
    /// the writer's I/O error.
    pub fn write_row(mut out: impl std::io::Write, r: &HistoryRow) -> std::io::Result<()> {
        let (p, v, l) = (r.projectile_position, r.projectile_velocity, &r.ledger);
        writeln!(
            out,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            r.time,
            p.x,
            p.y,
            p.z,
            v.x,
            v.y,
            v.z,
            r.broken_links,
            r.max_temperature,
            r.mean_temperature,
            r.mean_temperature_contact,
            l.kinetic_nodes,
            l.kinetic_bodies,
            l.elastic,
            l.heat,
            l.released_at_rupture,
            l.contact_dissipation,
            l.damping,
            l.external_work,
            l.initial,
            l.balance_error()
        )
    }
}
