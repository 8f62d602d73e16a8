//! What several test files share: the shipped scenarios and the check of an error's place.

// Each test file that includes this module uses some of it.
#![allow(dead_code)]

use locodyn::scenario::{Origin, ScenarioError};

/// The shipped scenarios and benchmarks (`scenarios/*.toml`, `benchmarks/*.toml`) as
/// (path, text), sorted by path.
pub fn shipped_scenarios() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for dir in ["scenarios", "benchmarks"] {
        let dir = format!("{}/../../{dir}", env!("CARGO_MANIFEST_DIR"));
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let text = std::fs::read_to_string(&path).unwrap();
                out.push((path.display().to_string(), text));
            }
        }
    }
    out.sort();
    out
}

/// The text of a shipped file, by its path from the repository's root
/// (`benchmarks/sd1.toml`).
pub fn shipped(path: &str) -> String {
    let full = format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{full}: {e}"))
}

/// An error has a message and, in a file, a line, column and span within `text`.
pub fn assert_located(e: &ScenarioError, text: &str) {
    match &e.origin {
        Origin::File {
            line, column, span, ..
        } => {
            assert!(*line >= 1 && *column >= 1);
            assert!(*line <= text.lines().count().max(1) + 1, "{e:?}");
            assert!(span.start <= text.len(), "{e:?}");
        }
        Origin::CommandLine { .. } => {}
    }
    assert!(!e.message.is_empty());
}
