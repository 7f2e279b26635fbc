//! The part of a sheet that changes as it steps, to write and read back
//! (a run's checkpoint): the state, the link schedule's sums and the awake
//! range. What the sheet derives from them (the threads' plan, the
//! scratch) is rebuilt, so a restored sheet steps on bit for bit.

use super::node_pass::{KickSums, MeasureSums};
use super::rest::Rest;
use super::schedule::LinkSchedule;
use super::sheet::Sheet;
use super::state::SheetState;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A sheet's changing state, serializable.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct SheetCheckpoint {
    state: SheetState,
    schedule: LinkSchedule,
    rest: Rest,
    kick_sums: Vec<KickSums>,
    measure_sums: Vec<MeasureSums>,
    block_boxes: Vec<(DVec3, DVec3)>,
    step_dt: f64,
    links_stale: bool,
}

impl Sheet {
    /// The sheet's changing state.
    pub(crate) fn checkpoint(&self) -> SheetCheckpoint {
        let e = &self.execution;
        SheetCheckpoint {
            state: self.state.clone(),
            schedule: self.schedule.clone(),
            rest: e.rest.clone(),
            kick_sums: e.kick_sums.clone(),
            measure_sums: e.measure_sums.clone(),
            block_boxes: e.block_boxes.clone(),
            step_dt: self.step_dt,
            links_stale: self.links_stale,
        }
    }

    /// Puts back a state taken by [`Self::checkpoint`] from a sheet built
    /// the same way (same network, material and settings). Everything a
    /// step indexes by is checked against this sheet first, and nothing is
    /// changed unless all of it holds: the network's topology, reference
    /// geometry, masses and supports, the link schedule's segments, the
    /// length of every per-node and per-link array, every node and link
    /// index the state holds, and the awake range.
    ///
    /// # Errors
    /// What does not match, in words.
    pub(crate) fn restore(&mut self, c: SheetCheckpoint) -> Result<(), String> {
        self.check_restore(&c)?;
        self.state = c.state;
        self.schedule = c.schedule;
        let e = &mut self.execution;
        e.rest = c.rest;
        e.kick_sums = c.kick_sums;
        e.measure_sums = c.measure_sums;
        e.block_boxes = c.block_boxes;
        e.plan = Default::default();
        self.step_dt = c.step_dt;
        self.links_stale = c.links_stale;
        self.rehash_self_contact();
        Ok(())
    }

    fn check_restore(&self, c: &SheetCheckpoint) -> Result<(), String> {
        fn same<T: serde::Serialize>(what: &str, a: &T, b: &T) -> Result<(), String> {
            let bytes = |x: &T| bincode::serialize(x).map_err(|e| e.to_string());
            if bytes(a)? == bytes(b)? {
                Ok(())
            } else {
                Err(format!(
                    "its {what} differ from the sheet its scenario builds"
                ))
            }
        }
        fn len(what: &str, got: usize, allowed: &[usize]) -> Result<(), String> {
            if allowed.contains(&got) {
                Ok(())
            } else {
                Err(format!("its {what} has {got} entries, not {allowed:?}"))
            }
        }
        let (fresh, got) = (&self.state, &c.state);
        let (n, m) = (fresh.network.nodes.len(), fresh.network.links.len());
        let (fn_, gn) = (&fresh.network.nodes, &got.network.nodes);
        len("node positions", gn.position.len(), &[n])?;
        len("node velocities", gn.velocity.len(), &[n])?;
        len("node temperatures", gn.temperature.len(), &[n])?;
        len("node inverse masses", gn.inv_mass.len(), &[n])?;
        same(
            "node reference positions",
            &fn_.reference_position,
            &gn.reference_position,
        )?;
        same("node masses", &fn_.mass, &gn.mass)?;
        same("fixed nodes", &fn_.fixed, &gn.fixed)?;
        let (fl, gl) = (&fresh.network.links, &got.network.links);
        same("link ends", &fl.ends, &gl.ends)?;
        same("link rest lengths", &fl.rest_length, &gl.rest_length)?;
        same("link areas", &fl.area, &gl.area)?;
        len("link plastic strains", gl.plastic_strain.len(), &[m])?;
        len("link strains", gl.strain.len(), &[m])?;
        len("link intact flags", gl.intact.len(), &[m])?;
        if got.totals.broken_links != gl.broken_count() {
            return Err(format!(
                "it counts {} broken links but {} are marked broken",
                got.totals.broken_links,
                gl.broken_count()
            ));
        }
        // (The links' derived constants change as links break: their
        // lengths are checked, not their values.)
        let k = &got.constants;
        for k in [
            &k.inv_rest_length_sq,
            &k.rest_length_sq,
            &k.area_over_length,
        ] {
            len("link constants", k.len(), &[m])?;
        }
        same("mass classes", &fresh.mass_classes, &got.mass_classes)?;
        len("node forces", got.force.len(), &[n])?;
        len("node heat", got.heat.len(), &[n])?;
        len("next temperatures", got.temperature_next.len(), &[n])?;
        len("damping forces", got.damping_force.len(), &[0, n])?;
        len(
            "trial plastic strains",
            got.trial_plastic_strain.len(),
            &[0, m],
        )?;
        len("trial ruptures", got.trial_ruptured.len(), &[0, m])?;
        len(
            "contact heat balances",
            got.contact_heat_owed.len(),
            &[0, n],
        )?;
        if let Some(&i) = got.supports.nodes.iter().find(|&&i| i as usize >= n) {
            return Err(format!("it supports node {i} of a sheet of {n} nodes"));
        }
        if got.supports.track_impulses {
            len(
                "support impulses",
                got.supports.step_impulse.len(),
                &[got.supports.nodes.len()],
            )?;
        }
        if let Some(r) = got.ruptures.iter().find(|r| r.link as usize >= m) {
            return Err(format!("it ruptured link {} of {m} links", r.link));
        }
        let (fs, gs) = (&self.schedule, &c.schedule);
        same("link segments", &fs.segments, &gs.segments)?;
        same("segment geometries", &fs.geometry, &gs.geometry)?;
        same("shared geometries", &fs.geometries, &gs.geometries)?;
        len("segment sums", gs.sums.len(), &[fs.segments.len()])?;
        if gs.span != fs.span {
            return Err(format!("its link span {} is not {}", gs.span, fs.span));
        }
        let e = &self.execution;
        if !c.rest.fits(n, fs.span) {
            return Err(format!("its awake range does not fit {n} nodes"));
        }
        len("kick sums", c.kick_sums.len(), &[e.kick_sums.len()])?;
        len(
            "measure sums",
            c.measure_sums.len(),
            &[e.measure_sums.len()],
        )?;
        len(
            "block boxes",
            c.block_boxes.len(),
            &[0, n.div_ceil(super::node_pass::NODE_BLOCK)],
        )?;
        Ok(())
    }
}
