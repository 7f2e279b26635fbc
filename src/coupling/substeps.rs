//! The substep loop every coupling runs: within one step of the rigid-body
//! engine, `n` sheet substeps of `h`, with the bodies near the sheets as
//! [`Track`]s. Rapier-free: the rapier pipeline gathers the tracks from its
//! world and hands their results back, and a [`Simulation`]'s shared
//! clock is the same loop with one substep and frozen poses.
//!
//! One substep:
//!
//! ```text
//! dynamic bodies:  V += h·g
//! attached nodes:  v = (aim − x)/h          aim: the body point at the substep's end
//!                  the body takes −m·Δv at the node
//! each sheet:      integrator step of h against the bodies near it
//!                  (contact impulses to the bodies; an adaptive
//!                  integrator that cuts its step steps again to h)
//!                  the attached nodes' links pull on their bodies (the
//!                  work a dynamic holder does through them is internal:
//!                  it leaves the sheet's external work)
//! advanced poses:  each body moved over h (holders to where their nodes were aimed)
//! ```
//!
//! [`Simulation`]: crate::simulation::Simulation

use crate::contact::ContactBody;
use crate::error::{MailleError, Result};
use crate::integrators::{Integrator, StepReport};
use crate::sheet::Sheet;
use glam::{DQuat, DVec3};

/// A body the sheets may touch or hold during one engine step, as the
/// substeps see it. `H` is the engine's handle of the body.
#[derive(Clone, Debug)]
pub(crate) struct Track<H> {
    /// The engine's body (`None`: a collider without a body, immovable).
    pub handle: Option<H>,
    /// Whether it moves under impulses.
    pub dynamic: bool,
    /// Holds attached nodes.
    pub holds: bool,
    /// A holder in contact with other bodies of the engine: its velocity
    /// stays the engine's through the substeps (the impulses the sheets
    /// give it are only summed, for the engine to apply with its contacts).
    pub supported: bool,
    /// The snapshot the substeps move.
    pub body: ContactBody,
    /// Its gravity, m/s² (zero unless dynamic).
    pub gravity: DVec3,
    /// Centre of mass at the engine step's start, m.
    pub start_com: DVec3,
    /// Rotation at the engine step's start.
    pub start_rotation: DQuat,
    /// Impulse the sheets gave it over the engine step, N·s.
    pub impulse: DVec3,
    /// Angular impulse about its centre of mass, N·m·s.
    pub angular_impulse: DVec3,
    /// Which sheets (by position) it may touch.
    pub sheets: Vec<usize>,
}

impl<H> Track<H> {
    /// The track of `body` (the engine's `handle`, `None` for a collider
    /// without one), as an engine step starts: no impulse yet, not holding
    /// nor supported, the sheets it may touch still to be listed.
    pub fn new(handle: Option<H>, dynamic: bool, body: ContactBody, gravity: DVec3) -> Self {
        Self {
            handle,
            dynamic,
            holds: false,
            supported: false,
            start_com: body.center_of_mass,
            start_rotation: body.rotation,
            body,
            gravity,
            impulse: DVec3::ZERO,
            angular_impulse: DVec3::ZERO,
            sheets: Vec::new(),
        }
    }

    /// Gives the body `impulse` (N·s) at the point `at` (m): its impulse
    /// and angular impulse grow, and a dynamic body's velocities change.
    fn take(&mut self, impulse: DVec3, at: DVec3) {
        let torque = (at - self.body.center_of_mass).cross(impulse);
        self.impulse += impulse;
        self.angular_impulse += torque;
        if self.dynamic && !self.supported {
            self.body.linvel += self.body.inv_mass * impulse;
            self.body.angvel += self.body.inv_inertia * torque;
        }
    }
}

/// Nodes attached to a tracked body.
#[derive(Clone, Debug)]
pub(crate) struct TrackAttachment {
    /// The holding body's position in the tracks.
    pub track: usize,
    /// The attached nodes.
    pub nodes: Vec<u32>,
    /// Each node's position in the body's frame, m.
    pub local: Vec<DVec3>,
}

/// One sheet as the substeps advance it.
pub(crate) struct SubstepSheet<'a> {
    /// The sheet.
    pub sheet: &'a mut Sheet,
    /// Its integrator.
    pub integrator: &'a mut (dyn Integrator + Send),
    /// Coulomb friction with every body.
    pub friction: f64,
    /// Its attached nodes, by track.
    pub attachments: &'a [TrackAttachment],
    /// Steps once, in the first substep, over all `n` of them (a large
    /// implicit step), instead of once per substep.
    pub once: bool,
    /// Integrator steps taken (counted by the loop).
    pub steps: u32,
    /// The integrator's iterations summed over its steps (counted by the loop).
    pub iterations: u32,
    /// Links that ruptured (counted by the loop).
    pub ruptures: u32,
    /// Whether the loop records [`Self::touches`] (the plugin's events;
    /// a `Simulation` needs none).
    pub record_touches: bool,
    /// The bodies it pushed, by track, and how hard (filled by the loop).
    pub touches: Vec<BodyTouch>,
    /// Its step's error, when the loop is not strict: it took no part in
    /// the substeps after it.
    pub failed: Option<MailleError>,
}

/// What a sheet's contact gave one body over the substeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BodyTouch {
    /// The body's track.
    pub track: usize,
    /// The contact impulse on the body, summed, N·s.
    pub impulse: DVec3,
    /// The largest contact force of one sheet step (its impulse over the
    /// step), N.
    pub max_force: DVec3,
}

impl super::sheet_contact::SubstepSheets for [SubstepSheet<'_>] {
    fn count(&self) -> usize {
        self.len()
    }

    fn taking_part(&self, k: usize) -> Option<&Sheet> {
        let s = &self[k];
        (!s.once && s.failed.is_none()).then_some(&*s.sheet)
    }

    fn two_mut(&mut self, a: usize, b: usize) -> (&mut Sheet, &mut Sheet) {
        let (left, right) = self.split_at_mut(b);
        (&mut *left[a].sheet, &mut *right[0].sheet)
    }
}

/// Scratch memory of the loop (no allocation per substep once warm).
#[derive(Clone, Debug, Default)]
pub(crate) struct SubstepScratch {
    /// The pose each track's attached nodes are aimed at, this substep.
    aims: Vec<(DQuat, DVec3)>,
    bodies: Vec<ContactBody>,
    track: Vec<usize>,
    attached_start: Vec<DVec3>,
    /// Each attached node's distance from its body point at the engine
    /// step's start, m (all sheets' attachments in order).
    lags: Vec<DVec3>,
    /// The pairs of sheets (by position, lower first) that may touch in
    /// this engine step: contact between them (`sheet_contact.rs`) in
    /// each substep.
    pub sheet_pairs: Vec<[usize; 2]>,
    sheet_contact: super::sheet_contact::SheetContactScratch,
}

/// What the substeps did.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SubstepOutcome {
    /// Links that ruptured.
    pub ruptures: u32,
    /// Largest number of nodes in contact in one substep.
    pub nodes_in_contact: u32,
    /// The last sheet step's report (a shared clock's only one).
    pub last: Option<StepReport>,
    /// Time the sheets advanced in the last substep, s: the substep, or
    /// less when an adaptive integrator cut its step and `fill` was off.
    pub taken: f64,
}

impl SubstepOutcome {
    fn add(&mut self, step: &StepReport) {
        self.ruptures += step.ruptures;
        self.nodes_in_contact = self.nodes_in_contact.max(step.contact.nodes_in_contact);
        self.last = Some(*step);
    }
}

/// Runs `n` substeps of `h` (s) of `sheets` against `tracks`; with
/// `advanced`, the bodies are moved over each substep (else they stay where
/// the engine has them, only their velocities reacting). With `fill`, a
/// sheet whose adaptive integrator cuts its step takes more steps until it
/// reaches the substep's end (the engine's clock is fixed); without, it
/// stops short and [`SubstepOutcome::taken`] says where (a shared clock
/// that follows the sheet). Not `strict`, a sheet whose step fails keeps
/// its error in [`SubstepSheet::failed`] and sits out the rest; strict,
/// the error ends the loop.
///
/// ```text
/// attachment_lags → per substep: [kick_and_aim → between_sheets (the plugin's meeting sheets)
///   → per sheet: aim_attached_nodes → bodies_of_sheet
///   → fill_substep: (copy_bodies → integrator step → bodies take the impulses → pull_holders)] → move_bodies
/// ```
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_substeps<H>(
    tracks: &mut [Track<H>],
    sheets: &mut [SubstepSheet<'_>],
    n: u32,
    h: f64,
    advanced: bool,
    fill: bool,
    strict: bool,
    scratch: &mut SubstepScratch,
) -> Result<SubstepOutcome> {
    let mut outcome = SubstepOutcome::default();
    attachment_lags(tracks, sheets, scratch);
    for substep in 0..n {
        let at = Substep {
            index: substep,
            n,
            h,
            advanced,
            fill,
        };
        kick_and_aim(tracks, &at, scratch);
        if !scratch.sheet_pairs.is_empty() {
            super::sheet_contact::between_sheets(
                sheets,
                &scratch.sheet_pairs,
                h,
                &mut scratch.sheet_contact,
            );
        }
        let mut lag_at = 0;
        for (k, s) in sheets.iter_mut().enumerate() {
            let lag_at_sheet = lag_at;
            lag_at += s.attachments.iter().map(|a| a.nodes.len()).sum::<usize>();
            if (s.once && substep > 0) || s.failed.is_some() {
                continue;
            }
            aim_attached_nodes(tracks, s, &at, lag_at_sheet, scratch);
            bodies_of_sheet(tracks, k, scratch);
            if let Err(e) = fill_substep(tracks, s, &at, scratch, &mut outcome) {
                if strict {
                    return Err(e);
                }
                s.failed = Some(e);
            }
        }
        if advanced {
            move_bodies(tracks, h, scratch);
        }
    }
    Ok(outcome)
}

/// One substep of the loop.
struct Substep {
    /// Which substep, from 0.
    index: u32,
    /// How many in the engine step.
    n: u32,
    /// Its length, s.
    h: f64,
    /// Bodies moved over each substep.
    advanced: bool,
    /// An adaptive integrator's cut step filled to the substep's end.
    fill: bool,
}

impl Substep {
    /// The step of sheet `s`: the substep, or all of them (`once`), s.
    fn of(&self, s: &SubstepSheet<'_>) -> f64 {
        if s.once {
            self.n as f64 * self.h
        } else {
            self.h
        }
    }
}

/// Where the attached nodes are against their body points now: apart,
/// when the engine's contacts or joints moved a holder otherwise than the
/// last step's substeps predicted. The gap closes evenly over the engine
/// step (a change of velocity gap/Δt), not in the first substep (gap/h, a
/// shock of thousands of m/s for a frame landing on a box).
fn attachment_lags<H>(
    tracks: &[Track<H>],
    sheets: &[SubstepSheet<'_>],
    scratch: &mut SubstepScratch,
) {
    scratch.lags.clear();
    for s in sheets.iter() {
        for a in s.attachments {
            let b = &tracks[a.track].body;
            let nodes = s.sheet.network().nodes();
            for (&i, local) in a.nodes.iter().zip(&a.local) {
                scratch
                    .lags
                    .push(nodes.position(i as usize) - (b.rotation * *local + b.translation));
            }
        }
    }
}

/// Gravity's kick on the free dynamic bodies, and the pose each body
/// reaches at the substep's end at its current velocity: the attached
/// nodes are aimed there.
fn kick_and_aim<H>(tracks: &mut [Track<H>], at: &Substep, scratch: &mut SubstepScratch) {
    let h = at.h;
    for t in tracks.iter_mut() {
        if t.dynamic && !t.supported {
            t.body.linvel += h * t.gravity;
        }
    }
    scratch.aims.clear();
    scratch.aims.extend(tracks.iter().map(|t| {
        if at.advanced {
            let (r, x, _) = t.body.predicted_pose(t.body.linvel, t.body.angvel, h);
            (r, x)
        } else {
            (t.body.rotation, t.body.translation)
        }
    }));
}

/// Attached nodes: the velocity that lands them on their body point (less
/// the part of their lag still to close). The body gives them that change
/// of momentum, and feels its opposite. Only the attached nodes change:
/// the rest of the sheet keeps its resting nodes asleep.
fn aim_attached_nodes<H>(
    tracks: &mut [Track<H>],
    s: &mut SubstepSheet<'_>,
    at: &Substep,
    mut lag_at: usize,
    scratch: &mut SubstepScratch,
) {
    let hs = at.of(s);
    let (n, advanced) = (at.n, at.advanced);
    let left = if s.once {
        0.0
    } else {
        1.0 - (at.index + 1) as f64 / n as f64
    };
    scratch.attached_start.clear();
    let sheet = &mut *s.sheet;
    for a in s.attachments {
        let t = &mut tracks[a.track];
        let (r, x) = if s.once && advanced && n > 1 {
            let (r, x, _) = t.body.predicted_pose(t.body.linvel, t.body.angvel, hs);
            (r, x)
        } else {
            scratch.aims[a.track]
        };
        for (&i, local) in a.nodes.iter().zip(&a.local) {
            let i = i as usize;
            let nodes = sheet.network().nodes();
            let start = nodes.position(i);
            scratch.attached_start.push(start);
            let lag = scratch.lags[lag_at];
            lag_at += 1;
            let v = ((r * *local + x + left * lag) - start) / hs;
            t.take(-nodes.masses()[i] * (v - nodes.velocity(i)), start);
            sheet.set_node_velocity(i, v);
        }
    }
}

/// The tracks sheet `k` may touch.
fn bodies_of_sheet<H>(tracks: &[Track<H>], k: usize, scratch: &mut SubstepScratch) {
    scratch.track.clear();
    for (ti, t) in tracks.iter().enumerate() {
        if t.sheets.contains(&k) && !t.body.shapes.is_empty() {
            scratch.track.push(ti);
        }
    }
}

/// Each body as the sheet meets it, `done` (s) into the substep. (Each
/// copy reuses the scratch body's shape list: no allocation per substep
/// once warm.)
fn copy_bodies<H>(
    tracks: &[Track<H>],
    friction: f64,
    advanced: bool,
    done: f64,
    scratch: &mut SubstepScratch,
) {
    scratch.bodies.truncate(scratch.track.len());
    for (n, &ti) in scratch.track.iter().enumerate() {
        let t = &tracks[ti].body;
        if n == scratch.bodies.len() {
            scratch.bodies.push(t.clone());
        }
        let b = &mut scratch.bodies[n];
        let mut shapes = std::mem::take(&mut b.shapes);
        shapes.clone_from(&t.shapes);
        *b = ContactBody {
            shapes,
            friction,
            impulse: DVec3::ZERO,
            angular_impulse: DVec3::ZERO,
            ..*t
        };
        if advanced && done > 0.0 && tracks[ti].handle.is_some() {
            let (r, x, c) = b.predicted_pose(b.linvel, b.angvel, done);
            b.rotation = r;
            b.translation = x;
            b.center_of_mass = c;
        }
    }
}

/// The sheet's steps filling the substep: one, unless an adaptive
/// integrator cuts its step (then, with `fill`, more until the sheet
/// reaches the substep's end). The bodies take what each step gave them.
fn fill_substep<H>(
    tracks: &mut [Track<H>],
    s: &mut SubstepSheet<'_>,
    at: &Substep,
    scratch: &mut SubstepScratch,
    outcome: &mut SubstepOutcome,
) -> Result<()> {
    let hs = at.of(s);
    let mut done = 0.0;
    loop {
        copy_bodies(tracks, s.friction, at.advanced, done, scratch);
        let sheet = &mut *s.sheet;
        let contact_before = sheet.totals().contact_dissipation;
        let step = s.integrator.step(sheet, &mut scratch.bodies, hs - done)?;
        outcome.add(&step);
        s.steps += 1;
        s.iterations += step.iterations;
        s.ruptures += step.ruptures;
        for (b, &ti) in scratch.bodies.iter().zip(&scratch.track) {
            let t = &mut tracks[ti];
            t.body.linvel = b.linvel;
            t.body.angvel = b.angvel;
            t.impulse += b.impulse;
            t.angular_impulse += b.angular_impulse;
            if s.record_touches && b.impulse != DVec3::ZERO {
                let force = b.impulse / step.dt.max(f64::MIN_POSITIVE);
                match s.touches.iter_mut().find(|c| c.track == ti) {
                    Some(c) => {
                        c.impulse += b.impulse;
                        if force.length_squared() > c.max_force.length_squared() {
                            c.max_force = force;
                        }
                    }
                    None => s.touches.push(BodyTouch {
                        track: ti,
                        impulse: b.impulse,
                        max_force: force,
                    }),
                }
            }
        }
        if !s.attachments.is_empty() {
            pull_holders(
                sheet,
                tracks,
                s.attachments,
                &scratch.attached_start,
                contact_before,
                step.dt,
            )?;
        }
        done += step.dt;
        if !s.once {
            outcome.taken = outcome.taken.max(done);
        }
        if !at.fill || step.dt <= 0.0 || done >= hs * (1.0 - 1e-12) {
            return Ok(());
        }
    }
}

/// Moves the bodies over the substep `h` (s): a holder where its attached
/// nodes were aimed, any other body along its velocity.
fn move_bodies<H>(tracks: &mut [Track<H>], h: f64, scratch: &SubstepScratch) {
    for (t, &(r, x)) in tracks.iter_mut().zip(&scratch.aims) {
        if t.holds {
            let offset = t.body.rotation.inverse() * (t.body.center_of_mass - t.body.translation);
            t.body.rotation = r;
            t.body.translation = x;
            t.body.center_of_mass = x + r * offset;
        } else if t.handle.is_some() {
            let (r, x, c) = t.body.predicted_pose(t.body.linvel, t.body.angvel, h);
            t.body.rotation = r;
            t.body.translation = x;
            t.body.center_of_mass = c;
        }
    }
}

/// The attached nodes' links pull on their bodies, at the nodes. What a
/// dynamic holder did on its nodes is not external work: it is the body's
/// own kinetic energy, which the ledger counts. A holder its nodes held
/// against a body in contact recoils: what it gains past the work booked
/// at its nodes' velocities (`½·J·M⁻¹·J` and the spin's share) is energy
/// the contact did not dissipate, taken out of the contact column; more
/// than the strike lost (a holder lighter than what strikes its nodes) is
/// energy created, an error.
fn pull_holders<H>(
    sheet: &mut Sheet,
    tracks: &mut [Track<H>],
    attachments: &[TrackAttachment],
    attached_start: &[DVec3],
    contact_before: f64,
    dt: f64,
) -> Result<()> {
    let supports = sheet.supports();
    let reactions = sheet.support_step_impulses();
    let contact = sheet.support_contact_impulses();
    let velocities = sheet.network().nodes().velocities();
    let mut held_work = 0.0;
    let mut recoil = 0.0;
    let mut start = attached_start.iter();
    for a in attachments {
        let t = &mut tracks[a.track];
        let before = t.body.kinetic_energy();
        let (mut work, mut struck) = (0.0, false);
        for &i in &a.nodes {
            let x = *start.next().expect("one start per attached node");
            if let Ok(at) = supports.binary_search(&i) {
                t.take(-reactions[at], x);
                if t.dynamic {
                    let w = reactions[at].dot(velocities.get(i as usize));
                    held_work += w;
                    work += w;
                }
                struck |= contact.get(at).is_some_and(|j| *j != DVec3::ZERO);
            }
        }
        if struck && t.dynamic && !t.supported {
            recoil += t.body.kinetic_energy() - before + work;
        }
    }
    sheet.book_held_work(held_work);
    if recoil != 0.0 {
        // The recoil comes out of what the projection booked
        // as lost; a holder lighter than what struck it would
        // recoil with more (`J²/2M` past `½mv²`): created.
        let lost = sheet.totals().contact_dissipation - contact_before;
        if recoil > lost + 1e-9 * lost.abs().max(recoil) {
            return Err(crate::MailleError::EnergyCreated {
                time: sheet.time(),
                step: sheet.totals().steps,
                dt,
                energy: recoil - lost,
                by: "a body holding attached nodes, struck through them: it \
                     recoils with more than the strike lost (a holder lighter \
                     than what strikes its nodes)"
                    .into(),
            });
        }
        sheet.book_holder_recoil(recoil);
    }
    Ok(())
}
