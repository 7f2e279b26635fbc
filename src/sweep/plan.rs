//! A sweep plan: a base scenario and axes over its keys, expanded into
//! cases, each a resolved [`Scenario`] with a stable hash.
//!
//! ```toml
//! base = "../scenarios/edges-600.toml"   # or [scenario] inline
//! combine = "product"                   # or "zip"
//!
//! [[axes]]
//! key = "projectiles.0.speed"           # a key path as written in a scenario
//! from = 300.0
//! to = 900.0
//! step = 100.0                          # or count = 7
//!
//! [[axes]]
//! key = "supports.0.kind"
//! values = ["edges", "corners"]
//!
//! [[axes]]
//! key = "projectiles.0.direction.0"     # seeded samples
//! random = { distribution = "normal", mean = 0.0, sd = 0.05, samples = 8, seed = 1 }
//! ```

use crate::error::{MailleError, Result};
use crate::scenario::Scenario;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// How the axes' values are combined into cases.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Every combination (default).
    #[default]
    Product,
    /// The `k`-th value of every axis together (the axes of equal length).
    Zip,
}

/// A distribution of random axis samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform in `[low, high)`.
    Uniform,
    /// Normal with `mean` and standard deviation `sd`.
    Normal,
}

/// Seeded random samples of an axis.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomAxis {
    /// The distribution.
    pub distribution: Distribution,
    /// Uniform: lower bound.
    pub low: Option<f64>,
    /// Uniform: upper bound.
    pub high: Option<f64>,
    /// Normal: mean.
    pub mean: Option<f64>,
    /// Normal: standard deviation.
    pub sd: Option<f64>,
    /// Number of samples (≥ 1).
    pub samples: usize,
    /// Seed (default: `0`): the same seed gives the same samples anywhere.
    #[serde(default)]
    pub seed: u64,
}

/// One axis of a plan, as written.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// The scenario key path, as written in a scenario file with array
    /// entries by index: `projectiles.0.speed`, `material.rupture_strain`.
    pub key: String,
    /// A list of values.
    pub values: Option<Vec<toml::Value>>,
    /// A range's first value.
    pub from: Option<f64>,
    /// A range's last value (included when the steps reach it).
    pub to: Option<f64>,
    /// A range's step.
    pub step: Option<f64>,
    /// A range's number of values, `from` and `to` included.
    pub count: Option<usize>,
    /// Seeded random samples.
    pub random: Option<RandomAxis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanFile {
    base: Option<String>,
    scenario: Option<toml::Table>,
    #[serde(default)]
    combine: Combine,
    #[serde(default)]
    axes: Vec<AxisSpec>,
}

/// One case of a sweep.
#[derive(Clone, Debug)]
pub struct Case {
    /// Its position in the plan's order.
    pub index: usize,
    /// The value of each axis, as TOML.
    pub values: Vec<toml::Value>,
    /// The scenario, resolved and checked.
    pub scenario: Scenario,
    /// 16 hex digits of the FNV-1a hash of the resolved scenario's JSON:
    /// the same on any machine and for any key order in the files.
    pub hash: String,
}

/// A sweep: its axes and its cases, every one checked before any runs.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The axes' key paths.
    pub keys: Vec<String>,
    /// The cases, in the plan's order (the last axis fastest).
    pub cases: Vec<Case>,
}

/// The most cases a plan may give (and the most values one axis may): a
/// plan is resolved and checked whole before any case runs, about 30 µs
/// and 1 kB a case (each case's scenario made from its table, not
/// printed and read back), so this is a few seconds of set-up at most.
pub const MAX_CASES: usize = 100_000;

fn bad(name: String, value: String, allowed: &'static str) -> MailleError {
    MailleError::InvalidParameter {
        name,
        value,
        allowed,
    }
}

impl AxisSpec {
    /// The axis's values.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] for an empty axis, a range that
    /// gives no value, or more than one way of giving values.
    pub fn expand(&self, k: usize) -> Result<Vec<toml::Value>> {
        let name = format!("axes[{k}] (key `{}`)", self.key);
        let ways = [
            self.values.is_some(),
            self.from.is_some() || self.to.is_some(),
            self.random.is_some(),
        ];
        if ways.iter().filter(|w| **w).count() != 1 {
            return Err(bad(
                name,
                "its values".into(),
                "exactly one of `values = [...]`, `from`/`to` with `step` or `count`, or `random = {...}`",
            ));
        }
        if let Some(v) = &self.values {
            if v.is_empty() {
                return Err(bad(name, "values = []".into(), "at least one value"));
            }
            return Ok(v.clone());
        }
        if let Some(r) = &self.random {
            return random_values(r, &name);
        }
        let (Some(from), Some(to)) = (self.from, self.to) else {
            return Err(bad(name, "a range".into(), "both `from` and `to`"));
        };
        let finite = from.is_finite() && to.is_finite();
        match (self.step, self.count) {
            (Some(step), None) if finite && step.is_finite() && step > 0.0 && to >= from => {
                let n = ((to - from) / step + 1e-9).floor() + 1.0;
                if n.is_nan() || n > MAX_CASES as f64 {
                    return Err(bad(
                        name,
                        format!("{n:e} values (step = {step:e})"),
                        "at most 100 000 values on an axis",
                    ));
                }
                let n = n as usize;
                Ok((0..n)
                    .map(|i| toml::Value::Float(from + i as f64 * step))
                    .collect())
            }
            (None, Some(count)) if count > MAX_CASES => Err(bad(
                name,
                format!("count = {count}"),
                "at most 100 000 values on an axis",
            )),
            (None, Some(count)) if finite && count >= 1 && (count > 1 || from == to) => Ok((0
                ..count)
                .map(|i| {
                    let s = if count == 1 {
                        0.0
                    } else {
                        i as f64 / (count - 1) as f64
                    };
                    toml::Value::Float(from + s * (to - from))
                })
                .collect()),
            _ => Err(bad(
                name,
                format!(
                    "from = {from}, to = {to}, step = {:?}, count = {:?}",
                    self.step, self.count
                ),
                "finite `from` ≤ `to` with one of `step` > 0 or `count` ≥ 2 (1 when from = to)",
            )),
        }
    }
}

/// splitmix64: a small, fixed generator, so a seed means the same samples
/// on every machine and every version of maille.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn unit(state: &mut u64) -> f64 {
    (splitmix(state) >> 11) as f64 / (1u64 << 53) as f64
}

fn random_values(r: &RandomAxis, name: &str) -> Result<Vec<toml::Value>> {
    if r.samples == 0 || r.samples > MAX_CASES {
        return Err(bad(
            name.into(),
            format!("samples = {}", r.samples),
            "1 to 100 000 samples",
        ));
    }
    let mut state = r.seed;
    match r.distribution {
        Distribution::Uniform => {
            let (Some(low), Some(high)) = (r.low, r.high) else {
                return Err(bad(name.into(), "uniform".into(), "`low` and `high`"));
            };
            if !(low.is_finite() && high.is_finite() && low < high) {
                return Err(bad(
                    name.into(),
                    format!("low = {low}, high = {high}"),
                    "finite low < high",
                ));
            }
            Ok((0..r.samples)
                .map(|_| toml::Value::Float(low + unit(&mut state) * (high - low)))
                .collect())
        }
        Distribution::Normal => {
            let (Some(mean), Some(sd)) = (r.mean, r.sd) else {
                return Err(bad(name.into(), "normal".into(), "`mean` and `sd`"));
            };
            if !(mean.is_finite() && sd.is_finite() && sd >= 0.0) {
                return Err(bad(
                    name.into(),
                    format!("mean = {mean}, sd = {sd}"),
                    "finite mean and sd ≥ 0",
                ));
            }
            // Box–Muller.
            Ok((0..r.samples)
                .map(|_| {
                    let u1 = 1.0 - unit(&mut state);
                    let u2 = unit(&mut state);
                    let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                    toml::Value::Float(mean + sd * z)
                })
                .collect())
        }
    }
}

/// The case hash of a resolved scenario (see [`Case::hash`]): its
/// [`Scenario::fingerprint`] in 16
/// hex digits.
pub fn scenario_hash(scenario: &Scenario) -> String {
    format!("{:016x}", scenario.fingerprint())
}

/// Sets `path` (dot-separated, array entries by index) in `table` to
/// `value`. Every step but the last must exist; the last may be a key the
/// resolved scenario left out (an unset option), which the scenario's own
/// check then accepts or refuses by name.
fn set_path(
    table: &mut toml::Table,
    path: &str,
    value: toml::Value,
) -> std::result::Result<(), String> {
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err("an empty part".into());
    }
    let (last, init) = parts.split_last().expect("split gives at least one part");
    let Some((first, rest)) = init.split_first() else {
        table.insert((*last).to_string(), value);
        return Ok(());
    };
    let mut node = table
        .get_mut(*first)
        .ok_or_else(|| format!("no `{first}` in the scenario"))?;
    for (d, part) in rest.iter().enumerate() {
        node = entry(node, part, &parts[..=d].join("."))?;
    }
    match node {
        toml::Value::Table(t) => {
            t.insert((*last).to_string(), value);
        }
        other => *entry(other, last, &init.join("."))? = value,
    }
    Ok(())
}

/// The entry `part` of the table or array `node` (at `at`).
fn entry<'a>(
    node: &'a mut toml::Value,
    part: &str,
    at: &str,
) -> std::result::Result<&'a mut toml::Value, String> {
    match node {
        toml::Value::Table(t) => t
            .get_mut(part)
            .ok_or_else(|| format!("no `{part}` under `{at}`")),
        toml::Value::Array(a) => {
            let len = a.len();
            let i: usize = part
                .parse()
                .map_err(|_| format!("`{part}` is not an index of the array `{at}`"))?;
            a.get_mut(i)
                .ok_or_else(|| format!("index {i} past the {len} entries of `{at}`"))
        }
        _ => Err(format!("`{at}` is a value, not a table or array")),
    }
}

impl Sweep {
    /// Reads the plan at `path` (its `base` relative to the plan's folder).
    ///
    /// # Errors
    /// [`MailleError::Read`] for an unreadable file; [`MailleError::Scenario`]
    /// for a plan that is not TOML or names an unknown key;
    /// [`MailleError::InvalidParameter`] for a bad axis or a case the
    /// scenario refuses, naming the axis and its key.
    pub fn load(path: &Path) -> Result<Sweep> {
        let text = std::fs::read_to_string(path).map_err(|source| MailleError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Reads a plan from `text` (`file` names it in errors and locates `base`).
    ///
    /// # Errors
    /// As [`Self::load`].
    pub fn parse(text: &str, file: &Path) -> Result<Sweep> {
        Self::parse_inner(text, file).map_err(|e| match e {
            MailleError::InvalidParameter {
                name,
                value,
                allowed,
            } => MailleError::Scenario {
                file: file.to_path_buf(),
                key: name,
                line: None,
                column: None,
                message: format!("{value}: {allowed}"),
            },
            e => e,
        })
    }

    fn parse_inner(text: &str, file: &Path) -> Result<Sweep> {
        let (plan, base) = read_plan(text, file)?;
        let values = axis_values(&plan)?;
        let combos = combinations(&plan, &values)?;
        let cases = resolve_cases(&plan, &values, &combos, &base, file)?;
        Ok(Sweep {
            keys: plan.axes.iter().map(|a| a.key.clone()).collect(),
            cases,
        })
    }

    /// The cases of shard `i` of `n` (`0 ≤ i < n`): every `n`-th case from
    /// the `i`-th, the same split on any machine.
    pub fn shard(&self, i: usize, n: usize) -> impl Iterator<Item = &Case> {
        self.cases.iter().filter(move |c| n > 0 && c.index % n == i)
    }
}

/// The plan's table and its base scenario (a file beside the plan, or
/// inline).
fn read_plan(text: &str, file: &Path) -> Result<(PlanFile, Scenario)> {
    let plan: PlanFile = toml::from_str(text).map_err(|e| MailleError::Scenario {
        file: file.to_path_buf(),
        key: String::new(),
        line: None,
        column: None,
        message: e.to_string(),
    })?;
    let base = match (&plan.base, &plan.scenario) {
        (Some(b), None) => {
            let dir = file.parent().unwrap_or(Path::new("."));
            let p: PathBuf = dir.join(b);
            crate::scenario::load(&p)?
        }
        (None, Some(t)) => {
            let text = toml::to_string(t).expect("a table serialises");
            crate::scenario::parse(&text, file)?
        }
        _ => {
            return Err(bad(
                "base".into(),
                "the plan's base scenario".into(),
                "exactly one of `base = \"file.toml\"` or an inline `[scenario]` table",
            ));
        }
    };
    Ok((plan, base))
}

/// Each axis's values, the plan's keys and values checked: at least one
/// axis, each key on one axis, no value twice on an axis of a product.
fn axis_values(plan: &PlanFile) -> Result<Vec<Vec<toml::Value>>> {
    if plan.axes.is_empty() {
        return Err(bad("axes".into(), "none".into(), "at least one `[[axes]]`"));
    }
    for (k, a) in plan.axes.iter().enumerate() {
        if let Some(j) = plan.axes[..k].iter().position(|b| b.key == a.key) {
            return Err(bad(
                format!("axes[{k}] (key `{}`)", a.key),
                format!("the key of axes[{j}] again"),
                "each key on one axis only (two axes on one key would label rows with values the case does not have)",
            ));
        }
    }
    let values: Vec<Vec<toml::Value>> = plan
        .axes
        .iter()
        .enumerate()
        .map(|(k, a)| a.expand(k))
        .collect::<Result<_>>()?;
    // (In a zip, an axis may repeat a value beside others that differ:
    // the cases' own check below catches a case made twice.)
    for (k, v) in values
        .iter()
        .enumerate()
        .filter(|_| plan.combine == Combine::Product)
    {
        let mut seen = std::collections::HashMap::with_capacity(v.len());
        for (i, x) in v.iter().enumerate() {
            if let Some(&j) = seen.get(&x.to_string()) {
                return Err(bad(
                    format!("axes[{k}] (key `{}`)", plan.axes[k].key),
                    format!("value {x} at {j} and at {i}"),
                    "each value once (the same case twice is the same run twice)",
                ));
            }
            seen.insert(x.to_string(), i);
        }
    }
    Ok(values)
}

/// The cases as indices into each axis's values: the k-th of each
/// (`zip`), or every combination, the last axis fastest (`product`, at
/// most [`MAX_CASES`], counted before any is made).
fn combinations(plan: &PlanFile, values: &[Vec<toml::Value>]) -> Result<Vec<Vec<usize>>> {
    let combos: Vec<Vec<usize>> = match plan.combine {
        Combine::Zip => {
            let n = values[0].len();
            if let Some((k, v)) = values.iter().enumerate().find(|(_, v)| v.len() != n) {
                return Err(bad(
                    format!("axes[{k}] (key `{}`)", plan.axes[k].key),
                    format!("{} values", v.len()),
                    "as many values as the first axis: `combine = \"zip\"` takes the k-th of each",
                ));
            }
            (0..n).map(|i| vec![i; values.len()]).collect()
        }
        Combine::Product => {
            let total = values.iter().map(|v| v.len() as f64).product::<f64>();
            if total > MAX_CASES as f64 {
                return Err(bad(
                    "axes".into(),
                    format!("{total:e} cases"),
                    "at most 100 000 cases",
                ));
            }
            let mut combos = vec![vec![]];
            for v in values {
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        (0..v.len()).map(move |i| {
                            let mut c = c.clone();
                            c.push(i);
                            c
                        })
                    })
                    .collect();
            }
            combos
        }
    };
    Ok(combos)
}

/// Each case's scenario: the resolved base with the case's values set,
/// made from its table and checked; no two cases of one scenario.
fn resolve_cases(
    plan: &PlanFile,
    values: &[Vec<toml::Value>],
    combos: &[Vec<usize>],
    base: &Scenario,
    file: &Path,
) -> Result<Vec<Case>> {
    let resolved: toml::Table =
        toml::from_str(&crate::scenario::to_toml(base)).expect("a resolved scenario reads back");
    let mut cases = Vec::with_capacity(combos.len());
    let mut hashes = std::collections::HashMap::with_capacity(combos.len());
    for (index, combo) in combos.iter().enumerate() {
        let mut table = resolved.clone();
        let mut vals = Vec::with_capacity(combo.len());
        for (k, &i) in combo.iter().enumerate() {
            let v = values[k][i].clone();
            set_path(&mut table, &plan.axes[k].key, v.clone()).map_err(|why| {
                MailleError::Scenario {
                    file: file.to_path_buf(),
                    key: format!("axes[{k}].key"),
                    line: None,
                    column: None,
                    message: format!(
                        "`{}` is not a key of the scenario: {why} (a key path as written in a \
                         scenario file, array entries by index: `projectiles.0.speed`)",
                        plan.axes[k].key
                    ),
                }
            })?;
            vals.push(v);
        }
        // The case straight from its table (no text to print and read
        // again: a tenth of the time a case), then checked; its
        // network file is the base's, already resolved.
        let scenario = toml::Value::Table(table)
            .try_into::<Scenario>()
            .map_err(|e| MailleError::Scenario {
                file: file.to_path_buf(),
                key: String::new(),
                line: None,
                column: None,
                message: e.message().trim().to_string(),
            })
            .and_then(|s| s.validate().map(|()| s))
            .map_err(|e| {
                let what: Vec<String> = plan
                    .axes
                    .iter()
                    .zip(&vals)
                    .map(|(a, v)| format!("{} = {v}", a.key))
                    .collect();
                // The case's text is made here, not the plan's: its lines
                // would point nowhere in the plan.
                let why = match e {
                    MailleError::Scenario { key, message, .. } if !key.is_empty() => {
                        format!("`{key}`: {message}")
                    }
                    MailleError::Scenario { message, .. } => message,
                    e => e.to_string(),
                };
                MailleError::Scenario {
                    file: file.to_path_buf(),
                    key: format!("case {index} ({})", what.join(", ")),
                    line: None,
                    column: None,
                    message: format!("the scenario refuses it: {why}"),
                }
            })?;
        let hash = scenario_hash(&scenario);
        if let Some(other) = hashes.insert(hash.clone(), index) {
            return Err(bad(
                format!("case {index}"),
                format!("the same scenario as case {other}"),
                "cases that differ (the values of an axis that changes nothing, or the same values reached twice, run one scenario twice)",
            ));
        }
        cases.push(Case {
            index,
            values: vals,
            scenario,
            hash,
        });
    }
    Ok(cases)
}
