//! The library's one error type.
//!
//! Every fallible call of `maille` returns [`MailleError`]. Each variant
//! names what is wrong and, where it is a bad input, what is allowed, so the
//! binary can print it as it stands.

use std::path::PathBuf;

/// Everything that can go wrong in `maille`.
#[derive(Debug, thiserror::Error)]
pub enum MailleError {
    /// A parameter is outside the range the model accepts.
    #[error("invalid `{}` = {}: {allowed}", shown(name), shown(value))]
    InvalidParameter {
        /// The parameter's name: its key in a scenario file (`projectiles[0].mass`).
        name: String,
        /// The value that was given, formatted.
        value: String,
        /// What values are allowed.
        allowed: &'static str,
    },

    /// A network with no node in it.
    #[error("the network has no nodes: a sheet needs at least two nodes and one link")]
    EmptyNetwork,

    /// A link refers to a node index that does not exist.
    #[error(
        "link {link} refers to node {node}, but the network has only {nodes} nodes (indices 0..{nodes})"
    )]
    LinkNodeOutOfRange {
        /// Index of the offending link.
        link: usize,
        /// The node index it refers to.
        node: usize,
        /// Number of nodes in the network.
        nodes: usize,
    },

    /// A link joins a node to itself, or two nodes at the same place.
    #[error(
        "link {link} between nodes {a} and {b} has reference length {length} m: links must join two distinct nodes at a positive distance"
    )]
    DegenerateLink {
        /// Index of the offending link.
        link: usize,
        /// First node.
        a: usize,
        /// Second node.
        b: usize,
        /// Its reference length, m.
        length: f64,
    },

    /// A named selection of nodes picks no node, so it would silently do nothing.
    #[error("the node selection `{name}` picks no node: {hint}")]
    EmptySelection {
        /// Name of the selection.
        name: String,
        /// What to change so that it selects something.
        hint: String,
    },

    /// A rigid body cannot be used as it is set up.
    #[error("rigid body: {0}")]
    Body(String),

    /// The solution stopped being physical: a non-finite value, or an energy
    /// balance error past the limit the run was given.
    #[error("unstable at t = {time:.6e} s (step {step}, dt = {dt:.3e} s): {quantity}")]
    Unstable {
        /// Simulated time when the instability was detected, s.
        time: f64,
        /// Index of the step.
        step: u64,
        /// The step size in use, s.
        dt: f64,
        /// The offending quantity and its value.
        quantity: String,
    },

    /// The contact projection of a step did not converge: its result would
    /// leave nodes inside a body or let the body through.
    #[error(
        "contact did not converge at t = {time:.6e} s (step {step}, dt = {dt:.3e} s): the projection out of a body reached its cap of {iterations} iterations; raise `contact.max_iterations` or lower the step (`dt_safety`)"
    )]
    ContactNotConverged {
        /// Simulated time at the start of the step, s.
        time: f64,
        /// Index of the step.
        step: u64,
        /// The step size, s.
        dt: f64,
        /// The iteration cap that was reached.
        iterations: u32,
    },

    /// The projection out of a body created kinetic energy instead of
    /// dissipating it: its iteration settled on a spurious root.
    #[error(
        "contact with {body} created {energy:.3e} J at t = {time:.6e} s (step {step}, dt = {dt:.3e} s): the projection out of a body settled on a twist that gains energy, which a capture cannot; a body that started overlapping the sheet does this (start it clear of every node), else lower the step (`dt_safety`)"
    )]
    ContactGainedEnergy {
        /// Simulated time at the start of the step, s.
        time: f64,
        /// Index of the step.
        step: u64,
        /// The step size, s.
        dt: f64,
        /// The energy created, J.
        energy: f64,
        /// The body, as its scene names it (`projectiles[0]`, `bodies[1]`;
        /// "a body at (x, y, z)" where the caller has no names).
        body: String,
        /// Where that body's centre of mass was at the start of the step, m.
        body_at: glam::DVec3,
    },

    /// A large implicit step's contact created energy: the sheet's contact
    /// column went below zero. The large step moves a dynamic body only
    /// after the sheet's step (its velocity lags its impulse by the step),
    /// so a body pressed into the sheet over a long step is thrown.
    #[error(
        "a large step's contact created {energy:.3e} J at t = {time:.6e} s (step {step}, dt = {dt:.3e} s), changing the velocity of {body} by {speed:.3} m/s: a large step moves a dynamic body only after the sheet's step, so a body pressed into the sheet over {dt:.3e} s is thrown (its velocity lags its impulse by the step); step the sheet explicitly while a dynamic body touches it (StepMode::Explicit, or StepMode::Auto), or shorten the rapier step"
    )]
    LargeStepThrewBody {
        /// Simulated time at the start of the step, s.
        time: f64,
        /// Index of the step.
        step: u64,
        /// The step size, s.
        dt: f64,
        /// The energy created, J.
        energy: f64,
        /// The body that gained the most, as its scene names it ("a body
        /// at (x, y, z)" where the caller has no names).
        body: String,
        /// Where that body's centre of mass was at the start of the step, m.
        body_at: glam::DVec3,
        /// That body's velocity change in the step, m/s.
        speed: f64,
    },

    /// The contact column of the ledger went the wrong way: the bodies
    /// gained energy in rapier's contacts between them, or the sheet's
    /// contact column went below zero over the run.
    #[error(
        "energy created by {by}: {energy:.3e} J at t = {time:.6e} s (step {step}, dt = {dt:.3e} s): contact dissipates energy and cannot create it (a kinematic body driving a dynamic one in rapier does work the ledger cannot book: keep them apart)"
    )]
    EnergyCreated {
        /// Simulated time at the start of the step, s.
        time: f64,
        /// Index of the step.
        step: u64,
        /// The step size, s.
        dt: f64,
        /// The energy created, J.
        energy: f64,
        /// What created it, naming the body (`projectiles[0] in rapier's
        /// contacts between the bodies`).
        by: String,
    },

    /// A body's surface swept past a node within one step, unseen at both
    /// ends of the step: the step is too long for the body's speed.
    #[error(
        "a body passed through node {node} within one step at t = {time:.6e} s (step {step}, dt = {dt:.3e} s): the step is too long for the body's speed; lower the step (`dt_safety`, `time_step`)"
    )]
    Tunnelled {
        /// Simulated time at the start of the step, s.
        time: f64,
        /// Index of the step.
        step: u64,
        /// The step size, s.
        dt: f64,
        /// The node passed through.
        node: u32,
    },

    /// A sheet too large for the memory the machine has available.
    #[error(
        "{what} needs about {} ({} B per node, {} B per link), but {} are available: use a smaller sheet",
        crate::machine::human_bytes(*needed),
        crate::machine::BYTES_PER_NODE,
        crate::machine::BYTES_PER_LINK,
        crate::machine::human_bytes(*available)
    )]
    TooLarge {
        /// The sheet (`a 46000 × 46000 sheet`).
        what: String,
        /// Bytes it would need.
        needed: u64,
        /// Bytes available now.
        available: u64,
    },

    /// A scenario file (or a file it names) is not a valid scenario.
    #[error("{}: {}{}", file.display(), at(key, *line, *column), message)]
    Scenario {
        /// The file.
        file: PathBuf,
        /// The key concerned, as written in the file (`projectiles[0].mass`);
        /// empty when the file cannot be parsed as TOML at all.
        key: String,
        /// 1-based line, where known.
        line: Option<usize>,
        /// 1-based column, where known.
        column: Option<usize>,
        /// What is wrong and what is allowed.
        message: String,
    },

    /// Reading a file failed.
    #[error("cannot read `{path}`")]
    Read {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// The run was stopped before its end (Ctrl-C, or a step limit).
    #[error("interrupted at t = {time:.6e} s (step {step}): {reason}")]
    Interrupted {
        /// Simulated time, s.
        time: f64,
        /// Steps taken.
        step: u64,
        /// Why.
        reason: String,
    },

    /// A checkpoint file cannot be written or used.
    #[error("checkpoint `{path}` cannot be used: {reason}")]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },

    /// Reading or writing a file failed.
    #[error("cannot write `{path}`")]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// Serialising a result failed.
    #[error("cannot serialise `{path}`")]
    Json {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
}

fn at(key: &str, line: Option<usize>, column: Option<usize>) -> String {
    let place = match (line, column) {
        (Some(l), Some(c)) => format!("line {l}, column {c}: "),
        (Some(l), None) => format!("line {l}: "),
        _ => String::new(),
    };
    if key.is_empty() {
        place
    } else {
        format!("{place}`{key}`: ")
    }
}

impl MailleError {
    /// The error a step's contact report stands for, if any: a projection
    /// that hit its cap, or a node a body passed through.
    pub(crate) fn from_contact(
        report: &crate::contact::ContactReport,
        time: f64,
        step: u64,
        dt: f64,
        iterations: u32,
    ) -> Option<Self> {
        if report.cap_hits > 0 {
            return Some(MailleError::ContactNotConverged {
                time,
                step,
                dt,
                iterations,
            });
        }
        if report.energy_gained > 0.0 {
            return Some(MailleError::ContactGainedEnergy {
                time,
                step,
                dt,
                energy: report.energy_gained,
                body: format!("a body at {}", shown_vector(report.energy_gained_at)),
                body_at: report.energy_gained_at,
            });
        }
        report.tunnelled.map(|node| MailleError::Tunnelled {
            time,
            step,
            dt,
            node,
        })
    }
}

/// A value as a message shows it: non-printing characters escaped, and cut
/// to [`SHOWN_CHARS`] characters (`…` marking the cut), so that no input —
/// a 10 kB key, a NUL byte, a file's contents — is echoed as it stands.
pub fn shown(value: &str) -> String {
    let mut out = String::new();
    let mut chars = 0;
    for c in value.chars() {
        let piece: String = if c.is_control() || c == '\u{feff}' {
            c.escape_default().collect()
        } else {
            c.to_string()
        };
        chars += piece.chars().count();
        if chars > SHOWN_CHARS - 1 {
            out.push('…');
            return out;
        }
        out.push_str(&piece);
    }
    out
}

/// The most characters of an input a message shows (see [`shown`]).
pub const SHOWN_CHARS: usize = 40;

/// A number as a message shows it: as written when short, else in
/// scientific notation (`1e308`, not 309 digits).
pub fn shown_number(value: f64) -> String {
    let plain = format!("{value}");
    if plain.len() <= 12 {
        plain
    } else {
        format!("{value:e}")
    }
}

/// A vector as a message shows it: `[x, y, z]`, each as [`shown_number`].
pub fn shown_vector(v: glam::DVec3) -> String {
    format!(
        "[{}, {}, {}]",
        shown_number(v.x),
        shown_number(v.y),
        shown_number(v.z)
    )
}

/// Shorthand for `Result<T, MailleError>`.
pub type Result<T> = std::result::Result<T, MailleError>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: impl Into<String>, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(MailleError::InvalidParameter {
            name: name.into(),
            value: shown_number(value),
            allowed: "a finite number greater than zero",
        })
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(name: impl Into<String>, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(MailleError::InvalidParameter {
            name: name.into(),
            value: shown_number(value),
            allowed: "a finite number, zero or greater",
        })
    }
}

/// Checks that `value` is finite and in `(0, max]`; `allowed` says so in
/// words, with the unit.
pub(crate) fn positive_at_most(
    name: impl Into<String>,
    value: f64,
    max: f64,
    allowed: &'static str,
) -> Result<f64> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(value)
    } else {
        Err(MailleError::InvalidParameter {
            name: name.into(),
            value: shown_number(value),
            allowed,
        })
    }
}
