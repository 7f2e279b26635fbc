//! The sheets of a rapier scene, and their attachments to rigid bodies.

use super::convert::{quat_in, vec_in};
use super::perforation::StruckBodies;
use crate::coupling::step_mode::{StepKind, StepMode, SwitchState};
use crate::error::{MailleError, Result};
use crate::integrators::{BackwardEulerSettings, Integrator, IntegratorSettings, TimeStep};
use crate::network::NodeSelection;
use crate::rapier::prelude::{RigidBodyHandle, RigidBodySet};
use crate::sheet::{Sheet, SheetSurface};
use glam::DVec3;
use std::collections::HashMap;

/// A handle to a sheet of a [`SheetSet`]: copyable, and never valid again
/// once its sheet is removed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SheetHandle {
    index: u32,
    generation: u32,
}

/// A set of nodes held by a rigid body: they follow it exactly, and the body
/// feels the pull of their links.
#[derive(Clone, Debug, PartialEq)]
pub struct Attachment {
    /// The body.
    pub body: RigidBodyHandle,
    /// The attached nodes.
    pub nodes: Vec<u32>,
    /// Each node's position in the body's frame, m.
    pub(crate) local: Vec<DVec3>,
}

/// A sheet in a rapier scene: the [`Sheet`], the integrator that advances
/// it, how the pipeline steps it ([`StepMode`]), its attachments and its
/// friction with bodies.
pub struct ChainMailSheet {
    sheet: Sheet,
    integrator: Box<dyn Integrator + Send>,
    /// The large-step integrator, built when first used.
    large: Option<Box<dyn Integrator + Send>>,
    /// How the pipeline steps the sheet (default: [`StepMode::Explicit`]).
    pub mode: StepMode,
    pub(crate) switch: SwitchState,
    pub(crate) attachments: Vec<Attachment>,
    /// Coulomb friction coefficient between this sheet and every body,
    /// dimensionless (default: `0`, frictionless as in the paper).
    pub friction: f64,
    /// The sheet's own gravity, m/s² (default: `None`, the world's, taken
    /// every step); set, the pipeline leaves it as it is.
    pub gravity: Option<DVec3>,
    /// What a renderer draws of it, and what rays meet.
    surface: SheetSurface,
    /// The nodes of the pieces already cut off from every support and
    /// attachment (or free from the start), by node.
    detached: Vec<bool>,
    /// The bodies that struck it, for the perforation events.
    pub(crate) struck: StruckBodies,
    /// The sheet as the rapier step began, for a non-strict pipeline to
    /// put back a sheet whose step failed.
    backup: Option<Sheet>,
}

impl ChainMailSheet {
    /// `sheet`, advanced by central differences at `0.4 ×` its critical step.
    pub fn new(sheet: Sheet) -> Self {
        Self {
            surface: SheetSurface::new(&sheet),
            detached: Vec::new(),
            struck: StruckBodies::default(),
            backup: None,
            sheet,
            integrator: IntegratorSettings::CentralDifference {}.build(TimeStep::default()),
            large: None,
            mode: StepMode::Explicit,
            switch: SwitchState::default(),
            attachments: Vec::new(),
            friction: 0.0,
            gravity: None,
        }
    }

    /// Uses `settings` and `time_step` to advance the sheet.
    #[must_use]
    pub fn with_integrator(mut self, settings: &IntegratorSettings, time_step: TimeStep) -> Self {
        self.integrator = settings.build(time_step);
        self
    }

    /// Steps the sheet by `mode`: explicit substeps, large steps, or
    /// switched between them ([`StepMode::Auto`]).
    ///
    /// ```
    /// # use maille::coupling::rapier::ChainMailSheet;
    /// # use maille::coupling::{StepMode, SwitchRule};
    /// # fn f(sheet: maille::sheet::Sheet) -> ChainMailSheet {
    /// ChainMailSheet::new(sheet).with_mode(StepMode::Auto(SwitchRule::default()))
    /// # }
    /// ```
    #[must_use]
    pub fn with_mode(mut self, mode: StepMode) -> Self {
        self.mode = mode;
        self
    }

    /// Gives the sheet its own gravity `g` (m/s²) instead of the world's
    /// (e.g. zero for a sheet on a frame whose sag does not matter over an
    /// impact's microseconds).
    #[must_use]
    pub fn with_gravity(mut self, g: DVec3) -> Self {
        self.gravity = Some(g);
        self
    }

    /// Sets the friction coefficient with every body.
    #[must_use]
    pub fn with_friction(mut self, friction: f64) -> Self {
        self.friction = friction;
        self
    }

    /// Marks the pieces free before the pipeline's first step (a sheet
    /// with no support or attachment, a part of one), so that only pieces
    /// cut off later are given by [`Self::newly_detached`].
    pub(crate) fn prime_detached(&mut self) {
        if self.detached.len() != self.sheet.network().nodes().len() {
            self.detached.clear();
            self.newly_detached();
        }
    }

    /// The pieces of the sheet with no support (fixed node) and no
    /// attached node that were not such pieces when last asked (each its
    /// nodes in order). The first call marks the pieces free from the
    /// start without giving them.
    pub(crate) fn newly_detached(&mut self) -> Vec<Vec<u32>> {
        let network = self.sheet.network();
        let n = network.nodes().len();
        let piece = network.pieces();
        let mut anchored = vec![false; n];
        for (k, &fixed) in network.nodes().fixed().iter().enumerate() {
            anchored[piece[k] as usize] |= fixed;
        }
        for a in &self.attachments {
            for &k in &a.nodes {
                anchored[piece[k as usize] as usize] = true;
            }
        }
        let first = self.detached.is_empty();
        if first {
            self.detached = vec![false; n];
        }
        let mut found: Vec<Vec<u32>> = Vec::new();
        let mut slot = HashMap::new();
        for (k, &root) in piece.iter().enumerate() {
            let root = root as usize;
            if anchored[root] || self.detached[k] {
                continue;
            }
            self.detached[k] = true;
            if !first {
                let at = *slot.entry(root).or_insert_with(|| {
                    found.push(Vec::new());
                    found.len() - 1
                });
                found[at].push(k as u32);
            }
        }
        found
    }

    /// Keeps a copy of the sheet as it is (reusing the last copy's memory).
    pub(crate) fn back_up(&mut self) {
        match &mut self.backup {
            Some(b) => b.clone_from(&self.sheet),
            None => self.backup = Some(self.sheet.clone()),
        }
    }

    /// Puts the sheet back as [`Self::back_up`] kept it (the surface's
    /// cells follow its links).
    pub(crate) fn restore_backup(&mut self) {
        if let Some(b) = &self.backup {
            self.sheet.clone_from(b);
        }
    }

    /// The nodes still joined to a support or attachment (as last found by
    /// [`Self::newly_detached`]); a sheet with neither, its biggest piece.
    pub(crate) fn standing_nodes(&self) -> Vec<bool> {
        if self.detached.iter().any(|&d| !d) {
            return self.detached.iter().map(|&d| !d).collect();
        }
        let piece = self.sheet.network().pieces();
        let mut size = vec![0u32; piece.len()];
        for &r in &piece {
            size[r as usize] += 1;
        }
        let biggest = (0..size.len()).max_by_key(|&r| size[r]).unwrap_or(0) as u32;
        piece.iter().map(|&r| r == biggest).collect()
    }

    /// The sheet's surface: its cells, the triangles of the intact ones
    /// and their normals, for drawing ([`SheetSurface`]).
    pub fn surface(&self) -> &SheetSurface {
        &self.surface
    }

    /// The sheet.
    pub fn sheet(&self) -> &Sheet {
        &self.sheet
    }

    /// The sheet, mutable (between steps).
    pub fn sheet_mut(&mut self) -> &mut Sheet {
        &mut self.sheet
    }

    /// The integrator.
    pub fn integrator_mut(&mut self) -> &mut (dyn Integrator + Send) {
        self.integrator.as_mut()
    }

    pub(crate) fn parts(&mut self) -> (&mut Sheet, &mut (dyn Integrator + Send)) {
        (&mut self.sheet, self.integrator.as_mut())
    }

    /// The switching rule's choice for the next rapier step of `dt` (s),
    /// with `fastest` the fastest body near the sheet (m/s).
    pub(crate) fn choose_step(
        &mut self,
        fastest: f64,
        dt: f64,
    ) -> (StepKind, crate::coupling::StepReason) {
        let StepMode::Auto(rule) = &self.mode else {
            return (StepKind::Explicit, crate::coupling::StepReason::Forced);
        };
        let plastic = self.sheet.network().links().plastic_strains();
        self.switch.choose(rule, fastest, plastic, dt)
    }

    /// The sheet and the integrator of `kind` (the large one built on
    /// first use, with the mode's settings).
    pub(crate) fn parts_for(
        &mut self,
        kind: StepKind,
    ) -> (&mut Sheet, &mut (dyn Integrator + Send)) {
        match kind {
            StepKind::Explicit => (&mut self.sheet, self.integrator.as_mut()),
            StepKind::LargeStep => {
                let settings = match &self.mode {
                    StepMode::LargeStep(s) => s.clone(),
                    StepMode::Auto(rule) => rule.large_step.clone(),
                    StepMode::Explicit => BackwardEulerSettings::default(),
                };
                let large = self.large.get_or_insert_with(|| {
                    IntegratorSettings::BackwardEuler(settings).build(TimeStep::default())
                });
                (&mut self.sheet, large.as_mut())
            }
        }
    }

    /// The attachments.
    pub fn attachments(&self) -> &[Attachment] {
        &self.attachments
    }

    /// Attaches the nodes of `selection` to `body`: from now on they follow
    /// it (their positions in its frame are fixed as they are now) and pull
    /// on it. Errors if the body does not exist or a node is already held.
    ///
    /// # Errors
    /// [`MailleError::Body`](crate::MailleError::Body) if the body is not in the set; [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter) for a node index outside the sheet.
    pub fn attach(
        &mut self,
        selection: &NodeSelection,
        body: RigidBodyHandle,
        bodies: &RigidBodySet,
    ) -> Result<()> {
        let rb = bodies.get(body).ok_or_else(|| {
            MailleError::Body(format!("rigid body {body:?} is not in the body set"))
        })?;
        let pose = rb.position();
        let (rotation, translation) = (quat_in(pose.rotation), vec_in(pose.translation));
        let inverse = rotation.inverse();
        let nodes = self.sheet.network_mut().nodes_mut();
        let mut local = Vec::with_capacity(selection.len());
        for &i in selection.indices() {
            if nodes.fixed()[i as usize] {
                return Err(MailleError::InvalidParameter {
                    name: "attachment".into(),
                    value: format!("node {i} of selection `{}`", selection.name()),
                    allowed: "nodes that are not already fixed or attached",
                });
            }
            local.push(inverse * (nodes.position(i as usize) - translation));
            let v = nodes.velocity(i as usize);
            nodes.prescribe_velocity(i as usize, v);
        }
        self.attachments.push(Attachment {
            body,
            nodes: selection.indices().to_vec(),
            local,
        });
        // The body feels each attached node's pull.
        self.sheet.track_support_impulses(true);
        Ok(())
    }
}

struct Entry {
    generation: u32,
    sheet: Option<ChainMailSheet>,
}

/// The sheets of a scene. Handles are generational: removing a sheet
/// invalidates its handle for good.
#[derive(Default)]
pub struct SheetSet {
    entries: Vec<Entry>,
}

impl SheetSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a sheet after checking its mode ([`StepMode::validate`]: the
    /// settings, and large steps only in a build with the `large-step`
    /// feature); returns its handle. A mode set wrong later is refused at
    /// the next pipeline step.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming the mode or its setting.
    pub fn try_insert(&mut self, sheet: ChainMailSheet) -> Result<SheetHandle> {
        sheet.mode.validate()?;
        Ok(self.insert(sheet))
    }

    /// Adds a sheet; returns its handle. Its mode is checked at the
    /// pipeline's first step ([`Self::try_insert`] checks it here).
    pub fn insert(&mut self, sheet: ChainMailSheet) -> SheetHandle {
        if let Some(index) = self.entries.iter().position(|e| e.sheet.is_none()) {
            let e = &mut self.entries[index];
            e.generation += 1;
            e.sheet = Some(sheet);
            return SheetHandle {
                index: index as u32,
                generation: e.generation,
            };
        }
        self.entries.push(Entry {
            generation: 0,
            sheet: Some(sheet),
        });
        SheetHandle {
            index: self.entries.len() as u32 - 1,
            generation: 0,
        }
    }

    /// Removes a sheet and returns it.
    pub fn remove(&mut self, handle: SheetHandle) -> Option<ChainMailSheet> {
        let e = self.entries.get_mut(handle.index as usize)?;
        if e.generation != handle.generation {
            return None;
        }
        e.sheet.take()
    }

    /// The sheet of `handle`.
    pub fn get(&self, handle: SheetHandle) -> Option<&ChainMailSheet> {
        let e = self.entries.get(handle.index as usize)?;
        if e.generation == handle.generation {
            e.sheet.as_ref()
        } else {
            None
        }
    }

    /// The sheet of `handle`, mutable.
    pub fn get_mut(&mut self, handle: SheetHandle) -> Option<&mut ChainMailSheet> {
        let e = self.entries.get_mut(handle.index as usize)?;
        if e.generation == handle.generation {
            e.sheet.as_mut()
        } else {
            None
        }
    }

    /// Number of sheets.
    pub fn len(&self) -> usize {
        self.entries.iter().filter(|e| e.sheet.is_some()).count()
    }

    /// True when there is no sheet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every sheet with its handle.
    pub fn iter(&self) -> impl Iterator<Item = (SheetHandle, &ChainMailSheet)> {
        self.entries.iter().enumerate().filter_map(|(i, e)| {
            e.sheet.as_ref().map(|s| {
                (
                    SheetHandle {
                        index: i as u32,
                        generation: e.generation,
                    },
                    s,
                )
            })
        })
    }

    pub(crate) fn sheets_mut(&mut self) -> impl Iterator<Item = &mut ChainMailSheet> {
        self.entries.iter_mut().filter_map(|e| e.sheet.as_mut())
    }
}

impl std::ops::Index<SheetHandle> for SheetSet {
    type Output = ChainMailSheet;
    fn index(&self, handle: SheetHandle) -> &ChainMailSheet {
        self.get(handle).expect("a stale or foreign SheetHandle")
    }
}

impl std::ops::IndexMut<SheetHandle> for SheetSet {
    fn index_mut(&mut self, handle: SheetHandle) -> &mut ChainMailSheet {
        self.get_mut(handle)
            .expect("a stale or foreign SheetHandle")
    }
}
