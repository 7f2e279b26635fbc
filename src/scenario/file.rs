//! Scenario files: TOML in, TOML out, and errors that name the file, the
//! key, its line and what is allowed.

#[cfg(feature = "scenario-files")]
use super::Scenario;
#[cfg(feature = "scenario-files")]
use crate::error::shown;
use crate::error::{MailleError, Result};
use crate::network::{Links, Network, Nodes, SquareGrid};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The commented starting scenario `maille init` writes: the paper's
/// edge-supported case at 600 m/s, every key at its default.
pub const TEMPLATE: &str = include_str!("template.toml");

#[cfg(feature = "scenario-files")]
/// Reads and checks a scenario file. Errors name the file, and the key with
/// its line and column when the file has them.
///
/// # Errors
/// [`MailleError::Read`](crate::MailleError::Read) if the file cannot be read; then as [`parse`].
pub fn load(path: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(path).map_err(|source| MailleError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

#[cfg(feature = "scenario-files")]
/// Parses and checks the text of a scenario file named `file` (used in
/// messages, and to resolve a relative `network_file`).
///
/// # Errors
/// [`MailleError::Scenario`] naming the file, key, line and column of what is wrong (syntax, an unknown key, a value out of range).
pub fn parse(text: &str, file: &Path) -> Result<Scenario> {
    let mut scenario: Scenario = toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map_or((None, None), |s| {
            let (l, c) = line_column(text, s.start);
            (Some(l), Some(c))
        });
        let key = line
            .and_then(|l| key_on_line(text, l))
            .map(|k| shown(&k))
            .unwrap_or_default();
        MailleError::Scenario {
            file: file.to_path_buf(),
            key,
            line,
            column,
            message: shown_message(e.message().trim()),
        }
    })?;
    if let Some(net) = &scenario.network_file
        && net.is_relative()
    {
        let base = file.parent().unwrap_or(Path::new("."));
        scenario.network_file = Some(base.join(net));
    }
    scenario.validate().map_err(|e| in_file(e, text, file))?;
    Ok(scenario)
}

#[cfg(feature = "scenario-files")]
/// Places an error about a scenario in its file: a parameter error gets the
/// key's line and column.
pub fn in_file(e: MailleError, text: &str, file: &Path) -> MailleError {
    match e {
        MailleError::InvalidParameter {
            name,
            value,
            allowed,
        } => {
            let at = locate(text, &name);
            MailleError::Scenario {
                file: file.to_path_buf(),
                key: name,
                line: at.map(|a| a.0),
                column: at.map(|a| a.1),
                message: format!("{} is not allowed: {allowed}", shown(&value)),
            }
        }
        MailleError::EmptySelection { name, hint } => {
            // `supports[1]`, `attachments[0].nodes`: the key the selection
            // came from, where it is one.
            let key = if name.starts_with("supports") || name.starts_with("attachments") {
                name.split(':').next().unwrap_or_default().to_string()
            } else {
                "supports".into()
            };
            let at = locate(text, &key);
            MailleError::Scenario {
                file: file.to_path_buf(),
                key,
                line: at.map(|a| a.0),
                column: at.map(|a| a.1),
                message: format!("the node selection `{name}` picks no node: {hint}"),
            }
        }
        MailleError::EmptyNetwork
        | MailleError::LinkNodeOutOfRange { .. }
        | MailleError::DegenerateLink { .. } => {
            let at = locate(text, "network_file");
            MailleError::Scenario {
                file: file.to_path_buf(),
                key: "network_file".into(),
                line: at.map(|a| a.0),
                column: at.map(|a| a.1),
                message: e.to_string(),
            }
        }
        other => other,
    }
}

/// A parser's message, each line's quoted inputs and the whole kept short:
/// control characters escaped, at most 200 characters.
fn shown_message(message: &str) -> String {
    let escaped: String = message
        .chars()
        .flat_map(|c| {
            if c.is_control() && c != '\n' {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect();
    if escaped.chars().count() > 200 {
        let cut: String = escaped.chars().take(199).collect();
        format!("{cut}…")
    } else {
        escaped
    }
}

/// A parser's message about a file that may not be a network file at all
/// (a system file named by mistake): what it quotes of the file's text is
/// left out, the rest kept short (see [`shown_message`]).
fn without_contents(message: &str) -> String {
    let mut out = String::new();
    let mut quoted = false;
    for c in message.chars() {
        if c == '"' {
            if !quoted {
                out.push_str("\"…\"");
            }
            quoted = !quoted;
        } else if !quoted {
            out.push(c);
        }
    }
    shown_message(&out)
}

#[cfg(feature = "scenario-files")]
/// The scenario as TOML, every value written out: reads back to the same
/// scenario.
pub fn to_toml(scenario: &Scenario) -> String {
    toml::to_string_pretty(scenario).expect("a scenario always serialises to TOML")
}

/// 1-based line and column of byte `offset`.
#[cfg(feature = "scenario-files")]
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, column)
}

#[cfg(feature = "scenario-files")]
/// The key assigned or the table opened on 1-based `line`.
fn key_on_line(text: &str, line: usize) -> Option<String> {
    let l = text.lines().nth(line - 1)?.trim();
    if l.starts_with('[') {
        return Some(l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    }
    let key = l.split('=').next()?.trim();
    // Only what reads as a key: a line of some other file (`base =
    // "/etc/passwd"`) is not echoed.
    let key_like = key.len() <= 64
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '"' | ' ' | '\''));
    (!key.is_empty() && key_like).then(|| key.to_string())
}

#[cfg(feature = "scenario-files")]
/// Where the key `path` (`projectiles[0].shape.radius`, `end.t_end`) is
/// written in `text`: its 1-based line, and the column of its value, from
/// toml's spanned parse of the text (dotted keys, quoted keys, inline and
/// multi-line tables alike); a key not written out gives the place of the
/// nearest enclosing key that is (`time_step = { fixed = 1e-5 }`).
pub fn locate(text: &str, path: &str) -> Option<(usize, usize)> {
    locate_exact(text, path).or_else(|| {
        let parent = &path[..path.rfind('.')?];
        locate(text, parent)
    })
}

#[cfg(feature = "scenario-files")]
fn locate_exact(text: &str, path: &str) -> Option<(usize, usize)> {
    use toml::de::{DeTable, DeValue};
    // toml's own parse of the document, every key and value with its span:
    // dotted and quoted keys, inline and multi-line tables all found.
    let doc = DeTable::parse(text).ok()?;
    let mut span = doc.span();
    let mut value: Option<&toml::Spanned<DeValue>> = None;
    for segment in path.split('.') {
        let (name, element) = match segment.find('[') {
            Some(i) => (
                &segment[..i],
                segment[i + 1..segment.len() - 1].parse::<usize>().ok(),
            ),
            None => (segment, None),
        };
        let table = match value {
            None => doc.get_ref(),
            Some(v) => match v.get_ref() {
                DeValue::Table(t) => t,
                _ => return None,
            },
        };
        let (_, found) = table.iter().find(|(k, _)| k.get_ref() == name)?;
        let found = match (element, found.get_ref()) {
            (Some(k), DeValue::Array(items)) => items.get(k)?,
            (Some(_), _) => return None,
            (None, _) => found,
        };
        span = found.span();
        value = Some(found);
    }
    let (line, column) = line_column(text, span.start);
    // A table opened by a header (`[time_step.stable]`): its header's line.
    let header = text[..span.start.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    if text[header..].trim_start().starts_with('[')
        && value.is_some_and(|v| matches!(v.get_ref(), DeValue::Table(_)))
    {
        return Some((line, 1));
    }
    Some((line, column))
}

/// A general network in a file: nodes and links.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkFile {
    /// The nodes.
    pub nodes: Vec<NodeEntry>,
    /// The links.
    pub links: Vec<LinkEntry>,
}

/// A node of a [`NetworkFile`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeEntry {
    /// Reference position, m.
    pub position: DVec3,
    /// Lumped mass, kg (default: the grid's node mass).
    #[serde(default)]
    pub mass: Option<f64>,
}

/// A link of a [`NetworkFile`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkEntry {
    /// First node.
    pub a: u32,
    /// Second node.
    pub b: u32,
    /// Reference cross-section, m² (default: the grid's link area).
    #[serde(default)]
    pub area: Option<f64>,
}

/// Reads a network file (`.json`, else TOML); masses and areas left out
/// take the grid's, temperatures `temperature` (K).
///
/// # Errors
/// [`MailleError::Read`] if the file cannot be read; [`MailleError::Scenario`] for a file that is not a network file or whose links are wrong (duplicates, self-links, missing nodes).
pub fn load_network(path: &Path, grid: &SquareGrid, temperature: f64) -> Result<Network> {
    let text = std::fs::read_to_string(path).map_err(|source| MailleError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let file: NetworkFile = if path.extension().is_some_and(|e| e == "json") {
        serde_json::from_str(&text).map_err(|e| MailleError::Scenario {
            file: path.to_path_buf(),
            key: String::new(),
            line: Some(e.line()),
            column: Some(e.column()),
            message: without_contents(&e.to_string()),
        })?
    } else {
        #[cfg(feature = "scenario-files")]
        {
            toml::from_str(&text).map_err(|e| {
                let (line, column) = e.span().map_or((None, None), |s| {
                    let (l, c) = line_column(&text, s.start);
                    (Some(l), Some(c))
                });
                // No key from the file's line: it may not be a network file.
                MailleError::Scenario {
                    file: path.to_path_buf(),
                    key: String::new(),
                    line,
                    column,
                    message: without_contents(e.message().trim()),
                }
            })?
        }
        #[cfg(not(feature = "scenario-files"))]
        {
            return Err(MailleError::Scenario {
                file: path.to_path_buf(),
                key: String::new(),
                line: None,
                column: None,
                message: "a TOML network file needs maille's `scenario-files` feature; give the network as .json".into(),
            });
        }
    };
    let mut nodes = Nodes::default();
    for n in &file.nodes {
        nodes.push(
            n.position,
            n.mass.unwrap_or(grid.mass_per_node()),
            temperature,
        );
    }
    let mut links = Links::default();
    for l in &file.links {
        links.push(l.a, l.b, l.area.unwrap_or_else(|| grid.area()));
    }
    Network::new(nodes, links).map_err(|e| MailleError::Scenario {
        file: path.to_path_buf(),
        key: "links".into(),
        line: None,
        column: None,
        message: e.to_string(),
    })
}
