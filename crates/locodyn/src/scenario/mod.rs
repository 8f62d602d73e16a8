//! Scenario files: TOML text -> overrides -> serde types with spans -> validated SI model.
//!
//! [`load`] does all of it and returns either the [`Scenario`] or every error found, each with
//! its [`Origin`] (file, line, column or the `--set` argument), what was expected with its unit,
//! and a suggestion where one helps (the nearest valid key for an unknown key).

mod lower;
pub mod model;
pub mod presets;
pub mod raw;
pub mod source;

use std::fmt;

pub use model::*;
pub use source::{Origin, Override, ScenarioSource, SourceError};

use crate::text::nearest;

/// One problem in a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    pub origin: Origin,
    pub message: String,
    pub help: Option<String>,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.origin, self.message)?;
        if let Some(h) = &self.help {
            write!(f, " (help: {h})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioError {}

/// Parses, overrides and validates a scenario.
pub fn load(
    name: &str,
    text: &str,
    overrides: Vec<Override>,
) -> Result<(Scenario, ScenarioSource), Vec<ScenarioError>> {
    if !overrides.is_empty() {
        let schema = json_schema();
        let errors: Vec<ScenarioError> = overrides
            .iter()
            .filter_map(|o| check_override_path(&schema, o).err())
            .collect();
        if !errors.is_empty() {
            return Err(errors);
        }
    }
    let source = ScenarioSource::new(name, text, overrides).map_err(|e| {
        vec![ScenarioError {
            origin: e.origin,
            message: e.message,
            help: None,
        }]
    })?;
    let raw: raw::RawScenario = match toml::from_str(&source.resolved) {
        Ok(r) => r,
        Err(e) => return Err(vec![serde_error(&source, &e)]),
    };
    let mut l = lower::Lower::new(&source, &raw.parameters);
    let scenario = lower::lower(&mut l, &raw);
    let errors = l.errors;
    match scenario {
        Some(s) if errors.is_empty() => Ok((s, source)),
        _ => Err(errors),
    }
}

/// Reads only the `[contact]` section of a TOML text (a snippet or a whole scenario).
pub fn load_contact(
    name: &str,
    text: &str,
) -> Result<crate::contact::ContactLaw, Vec<ScenarioError>> {
    #[derive(serde::Deserialize)]
    struct ContactOnly {
        contact: Option<raw::RawContact>,
        #[serde(default)]
        parameters: std::collections::BTreeMap<String, raw::Q>,
    }
    let source = ScenarioSource::new(name, text, Vec::new()).map_err(|e| {
        vec![ScenarioError {
            origin: e.origin,
            message: e.message,
            help: None,
        }]
    })?;
    let only: ContactOnly =
        toml::from_str(&source.resolved).map_err(|e| vec![serde_error(&source, &e)])?;
    let Some(contact) = only.contact else {
        return Err(vec![ScenarioError {
            origin: source.locate(0..0),
            message: "no [contact] section".into(),
            help: Some("write [contact] with model = \"polach\" or \"curve\"".into()),
        }]);
    };
    let mut l = lower::Lower::new(&source, &only.parameters);
    let law = lower::lower_contact(&mut l, &contact, "contact");
    match law {
        Some(law) if l.errors.is_empty() => Ok(law),
        _ => Err(l.errors),
    }
}

/// Checks that an override's key path exists in the format, suggesting the nearest key.
fn check_override_path(schema: &serde_json::Value, o: &Override) -> Result<(), ScenarioError> {
    use serde_json::Value;
    let resolve = |start: &Value| -> Vec<Value> {
        // Follow $ref and spread anyOf, so that Option<T> and references reduce to their types.
        let mut out = Vec::new();
        let mut stack = vec![start.clone()];
        while let Some(node) = stack.pop() {
            let v = &node;
            if let Some(r) = v.get("$ref").and_then(|r| r.as_str()) {
                let name = r.trim_start_matches("#/$defs/");
                if let Some(d) = schema["$defs"].get(name) {
                    stack.push(d.clone());
                }
            } else if let Some(list) = v.get("anyOf").and_then(|a| a.as_array()) {
                stack.extend(list.iter().cloned());
            } else {
                out.push(v.clone());
            }
        }
        out
    };
    let mut nodes = vec![schema.clone()];
    let mut walked = Vec::new();
    for seg in &o.path {
        let mut next = Vec::new();
        let mut keys: Vec<String> = Vec::new();
        for node in nodes.iter().flat_map(&resolve) {
            match seg {
                source::PathSeg::Key(k) => {
                    if let Some(p) = node.get("properties").and_then(|p| p.as_object()) {
                        keys.extend(p.keys().cloned());
                        if let Some(child) = p.get(k) {
                            next.push(child.clone());
                        }
                    }
                    if let Some(ap) = node.get("additionalProperties").filter(|a| a.is_object()) {
                        next.push(ap.clone());
                    }
                }
                source::PathSeg::Index(_) => {
                    if let Some(items) = node.get("items") {
                        next.push(items.clone());
                    }
                }
            }
        }
        if next.is_empty() {
            let at = source::format_path(&walked);
            let (message, help) = match seg {
                source::PathSeg::Key(k) => (
                    format!(
                        "unknown key `{k}`{}",
                        if at.is_empty() {
                            String::new()
                        } else {
                            format!(" in `{at}`")
                        }
                    ),
                    match nearest(k, keys.iter().map(|s| s.as_str()), 2) {
                        Some(n) => Some(format!(
                            "did you mean `{n}`? valid keys here: {}",
                            keys.join(", ")
                        )),
                        None if keys.is_empty() => Some(format!("`{at}` is a value, not a table")),
                        None => Some(format!("valid keys here: {}", keys.join(", "))),
                    },
                ),
                source::PathSeg::Index(i) => (
                    format!("`{at}` is not an array, so `[{i}]` cannot index it"),
                    None,
                ),
            };
            return Err(ScenarioError {
                origin: Origin::CommandLine { arg: o.arg.clone() },
                message,
                help,
            });
        }
        walked.push(seg.clone());
        nodes = next;
    }
    Ok(())
}

/// Turns a deserialisation error into a located message, suggesting the nearest key.
fn serde_error(source: &ScenarioSource, e: &toml::de::Error) -> ScenarioError {
    let origin = source.locate(e.span().unwrap_or(0..0));
    let msg = e.message().trim().to_string();
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        if let Some((field, tail)) = rest.split_once('`') {
            let valid: Vec<&str> = tail
                .split('`')
                .enumerate()
                .filter(|(i, _)| i % 2 == 1)
                .map(|(_, s)| s)
                .collect();
            let help = match nearest(field, valid.iter().copied(), 2) {
                Some(n) => format!("did you mean `{n}`? valid keys here: {}", valid.join(", ")),
                None if valid.is_empty() => "this table takes no keys".to_string(),
                None => format!("valid keys here: {}", valid.join(", ")),
            };
            return ScenarioError {
                origin,
                message: format!("unknown key `{field}`"),
                help: Some(help),
            };
        }
    }
    if msg.contains("untagged enum RawNumber") {
        return ScenarioError {
            origin,
            message: "expected a number or a string with units".into(),
            help: Some("write e.g. 300000, \"300 kN\" or \"$parameter\"".into()),
        };
    }
    ScenarioError {
        origin,
        message: msg,
        help: None,
    }
}

/// The JSON Schema of the scenario format, for editors.
pub fn json_schema() -> serde_json::Value {
    raw::json_schema()
}
