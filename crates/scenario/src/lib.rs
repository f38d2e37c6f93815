//! # nanopush-scenario
//!
//! The scenario file: what a user writes to describe a pushing set-up, and how it becomes
//! validated physics parameters.
//!
//! - One embedded default ([`DEFAULT_TOML`], the file `scenarios/default.toml`, equal to
//!   MODEL.md §12) is the only place default values live.
//! - A user file is merged over it key by key, then `--set KEY=VALUE` overrides are applied
//!   ([`ScenarioBuilder`]).
//! - The merged table is deserialized with the key path tracked, and then checked for physical
//!   ranges ([`validate`]). Every failure is one [`ScenarioError`] whose message names the
//!   dotted key, the offending value and what is allowed.
//! - [`schema`] is the JSON Schema of the file, generated from the same types, with the units
//!   in each key's description.
//!
//! Parsing and validation are pure (strings in, values out): reading files is the caller's job.

mod error;
mod schema;
mod validate;

pub use nanopush_physics::params::Setup;

pub use error::{MAX_QUOTED_CHARS, ScenarioError};
pub use validate::{RANGES, Range, range_of, validate};

/// Largest scenario text [`ScenarioBuilder::merge_toml`] accepts, bytes (1 MiB; the default
/// scenario is ~10 kB, and a TOML table costs ~30× its text in memory).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// The embedded default scenario (`scenarios/default.toml`): the seed's set-up as fixed by
/// MODEL.md §12.
pub const DEFAULT_TOML: &str = include_str!("../../../scenarios/default.toml");

/// A complete, validated pushing scenario: the physics crate's [`Setup`], read from TOML.
pub type Scenario = Setup;

/// The embedded default scenario.
///
/// # Panics
/// Never in a released build: a test checks that [`DEFAULT_TOML`] parses and validates.
pub fn defaults() -> Scenario {
    match ScenarioBuilder::new().build() {
        Ok(s) => s,
        Err(e) => panic!("embedded default scenario is invalid: {e}"),
    }
}

/// The scenario as a TOML document (what `nanopush scenario show` prints).
pub fn to_toml(scenario: &Scenario) -> String {
    // Plain structs of numbers, strings and tables always serialize.
    toml::to_string(scenario).unwrap_or_else(|e| format!("# cannot serialize scenario: {e}\n"))
}

/// Builds a [`Scenario`]: defaults, then files, then `--set` overrides, in call order.
#[derive(Debug, Clone)]
pub struct ScenarioBuilder {
    table: toml::Table,
}

impl Default for ScenarioBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl ScenarioBuilder {
    /// Starts from the embedded defaults.
    pub fn new() -> Self {
        let table = DEFAULT_TOML.parse::<toml::Table>().unwrap_or_default();
        ScenarioBuilder { table }
    }

    /// Merges a TOML document over the current values, key by key. `origin` names the source
    /// (a file path) in error messages.
    pub fn merge_toml(self, text: &str, origin: &str) -> Result<Self, ScenarioError> {
        self.merge_toml_inner(text, origin)
            .map_err(ScenarioError::clipped)
    }

    fn merge_toml_inner(mut self, text: &str, origin: &str) -> Result<Self, ScenarioError> {
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(ScenarioError::TooLarge {
                origin: origin.to_string(),
                bytes: text.len(),
                limit: MAX_SCENARIO_BYTES,
            });
        }
        let overlay = text
            .parse::<toml::Table>()
            .map_err(|e| ScenarioError::syntax(origin, text, &e))?;
        merge_table(&mut self.table, overlay, "")?;
        Ok(self)
    }

    /// Applies one `KEY=VALUE` override, e.g. `particle.radius=484e-9` or `model.contact=dmt`.
    /// The value is read as a TOML value; if that fails it is taken as a string.
    pub fn set(self, assignment: &str) -> Result<Self, ScenarioError> {
        self.set_inner(assignment).map_err(ScenarioError::clipped)
    }

    fn set_inner(mut self, assignment: &str) -> Result<Self, ScenarioError> {
        let Some((key, value)) = assignment.split_once('=') else {
            return Err(ScenarioError::BadAssignment {
                text: assignment.to_string(),
            });
        };
        let key = key.trim();
        let value_text = value.trim();
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            return Err(ScenarioError::BadAssignment {
                text: assignment.to_string(),
            });
        }
        let value = parse_value(key, value_text)?;
        let parts: Vec<&str> = key.split('.').map(str::trim).collect();
        let (last, sections) = parts
            .split_last()
            .ok_or_else(|| ScenarioError::BadAssignment {
                text: assignment.to_string(),
            })?;
        let mut table = &mut self.table;
        let mut walked = String::new();
        for part in sections {
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(part);
            let entry = table
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = match entry {
                toml::Value::Table(t) => t,
                other => {
                    return Err(ScenarioError::NotATable {
                        key: walked,
                        value: other.to_string(),
                    });
                }
            };
        }
        if let Some(toml::Value::Table(_)) = table.get(*last) {
            return Err(ScenarioError::IsATable {
                key: key.to_string(),
            });
        }
        table.insert(last.to_string(), value);
        Ok(self)
    }

    /// Deserializes and validates the merged scenario.
    pub fn build(self) -> Result<Scenario, ScenarioError> {
        self.build_inner().map_err(ScenarioError::clipped)
    }

    fn build_inner(self) -> Result<Scenario, ScenarioError> {
        error::check_finite(&self.table, "")?;
        let value = toml::Value::Table(self.table.clone());
        let scenario: Scenario = serde_path_to_error::deserialize(value)
            .map_err(|e| ScenarioError::from_path_error(&self.table, e))?;
        validate(&scenario)?;
        Ok(scenario)
    }
}

/// The JSON Schema (draft 2020-12) of a scenario file, with units in every description and
/// the allowed range of every numeric key ([`RANGES`]) appended to its description as
/// "Allowed: ..." and given as `minimum`/`maximum` (or their exclusive forms).
pub fn schema() -> serde_json::Value {
    let schema = schemars::schema_for!(Scenario);
    let mut value = serde_json::to_value(&schema).unwrap_or(serde_json::Value::Null);
    schema::annotate_ranges(&mut value);
    value
}

/// Every numeric key of the scenario, found by walking [`schema`] (not a hand list).
pub fn numeric_keys() -> Vec<NumericKey> {
    schema::numeric_keys(&schema())
}

/// A numeric key of the scenario schema.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NumericKey {
    /// Dotted key as in [`RANGES`]: `sample.field_size` for a pair, `sample.particles.x` for
    /// a field of every list item.
    pub key: String,
    /// Where the value sits.
    pub shape: Shape,
    /// Whether the value is an integer (else any number).
    pub integer: bool,
}

/// Where a numeric key's value sits in the scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// One value: `section.key = v`.
    Scalar,
    /// A pair: `section.key = [x, y]`; errors name `section.key.x` or `.y`.
    Pair,
    /// A field of each table of an array of tables (`[[sample.particles]]`); errors name
    /// `sample.particles[i].field`.
    ListItem,
}

/// A `--set` value as TOML, or as a string when it is not TOML. An integer literal outside
/// TOML's 64-bit signed range is an error that says so (the parser would take it for a
/// string).
fn parse_value(key: &str, text: &str) -> Result<toml::Value, ScenarioError> {
    let doc = format!("v = {text}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => Ok(t
            .remove("v")
            .unwrap_or(toml::Value::String(text.to_string()))),
        Err(_) => {
            let digits = text
                .strip_prefix(['+', '-'])
                .unwrap_or(text)
                .replace('_', "");
            if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
                let beyond_u64 = !text.starts_with('-') && digits.parse::<u64>().is_err();
                let why = if beyond_u64 {
                    "it exceeds u64 (at most 18446744073709551615); TOML integers are 64-bit \
                     signed, at most 9223372036854775807"
                } else {
                    "TOML integers are 64-bit signed: [-9223372036854775808, 9223372036854775807]"
                };
                return Err(ScenarioError::OutOfRange {
                    key: key.to_string(),
                    value: text.to_string(),
                    allowed: format!("an integer literal TOML can hold; {why}"),
                });
            }
            Ok(toml::Value::String(text.to_string()))
        }
    }
}

fn merge_table(
    base: &mut toml::Table,
    overlay: toml::Table,
    prefix: &str,
) -> Result<(), ScenarioError> {
    for (k, v) in overlay {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_table(b, o, &path)?,
            (Some(toml::Value::Table(_)), other) => {
                return Err(ScenarioError::IsATableValue {
                    key: path,
                    value: other.to_string(),
                });
            }
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
