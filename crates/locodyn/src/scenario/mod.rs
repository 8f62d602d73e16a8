//! Scenario files: TOML text -> overrides -> serde types with spans -> validated SI model.
//!
//! [`load`] does all of it and returns either the [`Scenario`] or every error found, each with
//! its [`Origin`] (file, line, column or the `--set` argument), what was expected with its unit,
//! and a suggestion where one helps (the nearest valid key for an unknown key).

mod lower;
pub mod model;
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
