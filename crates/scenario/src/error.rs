//! Scenario errors: each names the dotted key, the offending value and what is allowed, on
//! one line.

use thiserror::Error;

/// Everything that can be wrong with a scenario. `Display` is one line, fit for a terminal.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// The TOML text does not parse.
    #[error("{origin}: line {line}, column {column}: invalid TOML: {message}")]
    Syntax {
        /// Where the text came from (a file path).
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser expected.
        message: String,
    },
    /// A `--set` argument that is not `KEY=VALUE`.
    #[error("--set `{text}`: expected KEY=VALUE with a dotted key, e.g. particle.radius=484e-9")]
    BadAssignment {
        /// The argument as given.
        text: String,
    },
    /// A key is not part of the scenario schema.
    #[error("scenario key `{key}`: unknown key; allowed here: {allowed}")]
    UnknownKey {
        /// Dotted key.
        key: String,
        /// The keys allowed at that level.
        allowed: String,
    },
    /// A choice that is not one of the allowed names.
    #[error("scenario key `{key}` = {value}: unknown choice; allowed: {allowed}")]
    UnknownChoice {
        /// Dotted key.
        key: String,
        /// The value given.
        value: String,
        /// The allowed names.
        allowed: String,
    },
    /// A value of the wrong type.
    #[error("scenario key `{key}` = {value}: wrong type ({found}); expected {expected}")]
    WrongType {
        /// Dotted key.
        key: String,
        /// The value given.
        value: String,
        /// What was found.
        found: String,
        /// What is allowed.
        expected: String,
    },
    /// A value outside its physical range.
    #[error("scenario key `{key}` = {value}: out of range; allowed: {allowed}")]
    OutOfRange {
        /// Dotted key.
        key: String,
        /// The value given.
        value: String,
        /// The allowed range, with units.
        allowed: String,
    },
    /// A NaN or infinite number.
    #[error("scenario key `{key}` = {value}: not a finite number; allowed: finite values")]
    NotFinite {
        /// Dotted key.
        key: String,
        /// The value given.
        value: String,
    },
    /// A dotted key walks through a value that is not a table.
    #[error("scenario key `{key}` = {value} is a value, not a section; it has no sub-keys")]
    NotATable {
        /// Dotted key of the value.
        key: String,
        /// Its value.
        value: String,
    },
    /// A section given a plain value by `--set`.
    #[error("scenario key `{key}` is a section; set one of its keys, e.g. `{key}.<key>=VALUE`")]
    IsATable {
        /// Dotted key of the section.
        key: String,
    },
    /// A section given a plain value in a file.
    #[error("scenario key `{key}` = {value}: this is a section and needs a table of keys")]
    IsATableValue {
        /// Dotted key of the section.
        key: String,
        /// The value given.
        value: String,
    },
    /// A derived quantity of in-range inputs that is not finite.
    #[error(
        "scenario: {quantity} = {value} is not finite; it is computed from {inputs} \
         (change one of them)"
    )]
    NotFiniteDerived {
        /// The quantity, with its unit.
        quantity: String,
        /// Its value (NaN or ±inf).
        value: String,
        /// The keys it is computed from, with their values.
        inputs: String,
    },
    /// A scenario text longer than [`crate::MAX_SCENARIO_BYTES`].
    #[error("{origin}: {bytes} bytes; allowed: at most {limit} bytes (1 MiB) per scenario file")]
    TooLarge {
        /// Where the text came from (a file path).
        origin: String,
        /// Its length, bytes.
        bytes: usize,
        /// The limit, bytes.
        limit: usize,
    },
    /// Any other deserialization failure.
    #[error("scenario key `{key}`: {message}")]
    Other {
        /// Dotted key.
        key: String,
        /// The deserializer's message.
        message: String,
    },
}

/// Longest quoted text (value, key or message) in an error, characters; longer ones are
/// cut and end in "…".
pub const MAX_QUOTED_CHARS: usize = 80;

/// `text` cut to [`MAX_QUOTED_CHARS`] characters plus "…" when longer.
pub(crate) fn clip(text: &str) -> String {
    match text.char_indices().nth(MAX_QUOTED_CHARS) {
        Some((end, _)) => format!("{}…", &text[..end]),
        None => text.to_string(),
    }
}

impl ScenarioError {
    /// The error with every quoted value, key and message cut to [`MAX_QUOTED_CHARS`]
    /// characters (the allowed ranges are ours and stay whole).
    pub(crate) fn clipped(self) -> Self {
        use ScenarioError::*;
        let c = |s: String| clip(&s);
        match self {
            Syntax {
                origin,
                line,
                column,
                message,
            } => Syntax {
                origin: c(origin),
                line,
                column,
                message: c(message),
            },
            BadAssignment { text } => BadAssignment { text: c(text) },
            UnknownKey { key, allowed } => UnknownKey {
                key: c(key),
                allowed,
            },
            UnknownChoice {
                key,
                value,
                allowed,
            } => UnknownChoice {
                key: c(key),
                value: c(value),
                allowed,
            },
            WrongType {
                key,
                value,
                found,
                expected,
            } => WrongType {
                key: c(key),
                value: c(value),
                found: c(found),
                expected,
            },
            OutOfRange {
                key,
                value,
                allowed,
            } => OutOfRange {
                key: c(key),
                value: c(value),
                allowed,
            },
            NotFinite { key, value } => NotFinite {
                key: c(key),
                value: c(value),
            },
            NotATable { key, value } => NotATable {
                key: c(key),
                value: c(value),
            },
            IsATable { key } => IsATable { key: c(key) },
            IsATableValue { key, value } => IsATableValue {
                key: c(key),
                value: c(value),
            },
            NotFiniteDerived {
                quantity,
                value,
                inputs,
            } => NotFiniteDerived {
                quantity,
                value,
                inputs,
            },
            TooLarge {
                origin,
                bytes,
                limit,
            } => TooLarge {
                origin: c(origin),
                bytes,
                limit,
            },
            Other { key, message } => Other {
                key: c(key),
                message: c(message),
            },
        }
    }

    pub(crate) fn syntax(origin: &str, text: &str, err: &toml::de::Error) -> Self {
        let (line, column) = match err.span() {
            Some(span) => line_column(text, span.start),
            None => (1, 1),
        };
        ScenarioError::Syntax {
            origin: origin.to_string(),
            line,
            column,
            message: err.message().trim().replace('\n', " "),
        }
    }

    pub(crate) fn from_path_error(
        table: &toml::Table,
        err: serde_path_to_error::Error<toml::de::Error>,
    ) -> Self {
        let path = err.path().to_string();
        let path = if path == "." { String::new() } else { path };
        let message = err.inner().message().trim().replace('\n', " ");
        let join = |name: &str| {
            if path.rsplit('.').next() == Some(name) {
                path.clone()
            } else if path.is_empty() {
                name.to_string()
            } else {
                format!("{path}.{name}")
            }
        };
        if let Some(rest) = message.strip_prefix("unknown field `") {
            let (name, tail) = rest.split_once('`').unwrap_or((rest, ""));
            let allowed = tail
                .trim_start_matches(", expected one of ")
                .trim_start_matches(", expected ")
                .replace('`', "");
            return ScenarioError::UnknownKey {
                key: join(name),
                allowed,
            };
        }
        let value = lookup(table, &path).unwrap_or_else(|| "(missing)".to_string());
        if let Some(rest) = message.strip_prefix("unknown variant `") {
            let (_, tail) = rest.split_once('`').unwrap_or((rest, ""));
            let allowed = tail
                .trim_start_matches(", expected one of ")
                .trim_start_matches(", expected ")
                .replace('`', "\"");
            return ScenarioError::UnknownChoice {
                key: path,
                value,
                allowed,
            };
        }
        if let Some(rest) = message.strip_prefix("invalid type: ") {
            let (found, expected) = rest.split_once(", expected ").unwrap_or((rest, "?"));
            return ScenarioError::WrongType {
                key: path,
                value,
                found: found.to_string(),
                expected: describe_expected(expected),
            };
        }
        if let Some(rest) = message.strip_prefix("missing field `") {
            let name = rest.split('`').next().unwrap_or(rest);
            return ScenarioError::Other {
                key: join(name),
                message: "missing key (every key has a default; was a section replaced?)".into(),
            };
        }
        if message.starts_with("invalid value: ") {
            return ScenarioError::WrongType {
                key: path,
                value,
                found: message.trim_start_matches("invalid value: ").to_string(),
                expected: "a value of the documented type (see `nanopush scenario schema`)".into(),
            };
        }
        ScenarioError::Other { key: path, message }
    }
}

fn describe_expected(serde_expected: &str) -> String {
    match serde_expected {
        "f64" | "f32" => "a number (SI units)".to_string(),
        "i8" | "i16" | "i32" | "i64" | "u8" | "u32" | "u64" => "an integer".to_string(),
        other => other.to_string(),
    }
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// The TOML rendering of the value at a dotted path, if any.
pub(crate) fn lookup(table: &toml::Table, path: &str) -> Option<String> {
    let mut parts = path.split('.').filter(|p| !p.is_empty());
    let first = parts.next()?;
    let mut value = table.get(first)?;
    for part in parts {
        value = value.as_table()?.get(part)?;
    }
    Some(value.to_string())
}

/// Rejects NaN and infinite floats anywhere in the table, arrays included (TOML allows `nan`
/// and `inf`).
pub(crate) fn check_finite(table: &toml::Table, prefix: &str) -> Result<(), ScenarioError> {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Float(f) if !f.is_finite() => {
                return Err(ScenarioError::NotFinite {
                    key,
                    value: v.to_string(),
                });
            }
            toml::Value::Table(t) => check_finite(t, &key)?,
            toml::Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    let item_key = format!("{key}[{i}]");
                    match item {
                        toml::Value::Float(f) if !f.is_finite() => {
                            return Err(ScenarioError::NotFinite {
                                key: item_key,
                                value: item.to_string(),
                            });
                        }
                        toml::Value::Table(t) => check_finite(t, &item_key)?,
                        _ => {}
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}
