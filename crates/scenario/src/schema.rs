//! Walks the generated JSON Schema: the numeric keys of a scenario, and the allowed ranges of
//! [`crate::RANGES`] written into their descriptions.

use crate::{NumericKey, Shape, range_of};
use serde_json::{Map, Value};

/// The `$defs` name a `{"$ref": "#/$defs/Name"}` schema points to.
fn ref_name(schema: &Value) -> Option<String> {
    schema
        .get("$ref")?
        .as_str()?
        .strip_prefix("#/$defs/")
        .map(str::to_string)
}

/// Whether a leaf schema is a number or an integer (also when it may be null), and which.
fn numeric(schema: &Value) -> Option<bool> {
    let is = |t: &str| match t {
        "number" => Some(false),
        "integer" => Some(true),
        _ => None,
    };
    match schema.get("type")? {
        Value::String(t) => is(t),
        Value::Array(ts) => ts.iter().filter_map(Value::as_str).find_map(is),
        _ => None,
    }
}

/// Every (dotted key, shape, integer, `$defs` name, field name) of the schema's numeric leaves.
fn leaves(schema: &Value) -> Vec<(NumericKey, String, String)> {
    let mut out = Vec::new();
    let (Some(root), Some(defs)) = (
        schema.get("properties").and_then(Value::as_object),
        schema.get("$defs").and_then(Value::as_object),
    ) else {
        return out;
    };
    for (section, sec_schema) in root {
        let Some(def) = ref_name(sec_schema) else {
            continue;
        };
        let Some(fields) = defs
            .get(&def)
            .and_then(|d| d.get("properties"))
            .and_then(Value::as_object)
        else {
            continue;
        };
        for (name, field) in fields {
            let key = format!("{section}.{name}");
            if let Some(integer) = numeric(field).filter(|_| field.get("items").is_none()) {
                let k = NumericKey {
                    key,
                    shape: Shape::Scalar,
                    integer,
                };
                out.push((k, def.clone(), name.clone()));
                continue;
            }
            let Some(items) = field.get("items") else {
                continue;
            };
            if let Some(integer) = numeric(items) {
                let k = NumericKey {
                    key,
                    shape: Shape::Pair,
                    integer,
                };
                out.push((k, def.clone(), name.clone()));
            } else if let Some(item_def) = ref_name(items)
                && let Some(item_fields) = defs
                    .get(&item_def)
                    .and_then(|d| d.get("properties"))
                    .and_then(Value::as_object)
            {
                for (sub, sub_schema) in item_fields {
                    if let Some(integer) = numeric(sub_schema) {
                        let k = NumericKey {
                            key: format!("{key}.{sub}"),
                            shape: Shape::ListItem,
                            integer,
                        };
                        out.push((k, item_def.clone(), sub.clone()));
                    }
                }
            }
        }
    }
    out
}

/// The numeric keys of a scenario schema, in schema order.
pub(crate) fn numeric_keys(schema: &Value) -> Vec<NumericKey> {
    leaves(schema).into_iter().map(|(k, _, _)| k).collect()
}

/// Appends "Allowed: <range>." to the description of every numeric key with a range and sets
/// its JSON Schema bounds (on the items of a pair).
pub(crate) fn annotate_ranges(schema: &mut Value) {
    for (key, def, field) in leaves(schema) {
        let Some(range) = range_of(&key.key) else {
            continue;
        };
        let Some(leaf) = schema
            .get_mut("$defs")
            .and_then(|d| d.get_mut(&def))
            .and_then(|d| d.get_mut("properties"))
            .and_then(|p| p.get_mut(&field))
            .and_then(Value::as_object_mut)
        else {
            continue;
        };
        let text = format!("Allowed: {}.", range.text());
        let description = match leaf.get("description").and_then(Value::as_str) {
            Some(d) => format!("{d} {text}"),
            None => text,
        };
        leaf.insert("description".into(), Value::String(description));
        let bounds: &mut Map<String, Value> = match key.shape {
            Shape::Pair => match leaf.get_mut("items").and_then(Value::as_object_mut) {
                Some(items) => items,
                None => continue,
            },
            _ => leaf,
        };
        let (lo, hi) = (
            if range.lo_open {
                "exclusiveMinimum"
            } else {
                "minimum"
            },
            if range.hi_open {
                "exclusiveMaximum"
            } else {
                "maximum"
            },
        );
        bounds.remove("minimum");
        bounds.remove("maximum");
        bounds.insert(lo.into(), serde_json::json!(range.lo));
        bounds.insert(hi.into(), serde_json::json!(range.hi));
    }
}
