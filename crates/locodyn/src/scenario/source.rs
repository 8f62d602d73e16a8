//! Scenario text, command-line overrides (`--set path=value`) and the mapping of error spans
//! back to the file, line and column (or the command-line argument) a value came from.
//!
//! Overrides are applied to the TOML document before it is deserialised, so a scenario is parsed
//! once, from the resolved text. An error found in the resolved text is located by its key path:
//! a path that an override set points at that `--set` argument, any other path at the place the
//! same key has in the original file.

use std::fmt;
use std::ops::Range;

use toml_edit::{Document, DocumentMut, Item, Table, Value};

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PathSeg {
    Key(String),
    Index(usize),
}

/// Writes a path as `a.b[2].c`.
pub fn format_path(path: &[PathSeg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            PathSeg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            PathSeg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// A `--set path.to.key=value` override.
///
/// Path syntax: keys separated by dots, array elements by a zero-based index in brackets,
/// e.g. `track.gradients[1].value=6permille` or `vehicles.wagon.mass=80t`. The value is taken as
/// TOML when it parses as a TOML value (number, boolean, quoted string, array, inline table) and
/// as a string otherwise, so `5 MN*m/rad` and `5 MN m/rad` need no quotes.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    pub path: Vec<PathSeg>,
    pub value: String,
    /// The argument as the user typed it, for messages.
    pub arg: String,
}

impl Override {
    /// Parses `path=value`.
    pub fn parse(arg: &str) -> Result<Override, String> {
        let (path_text, value) = arg
            .split_once('=')
            .ok_or_else(|| format!("`{arg}`: expected path.to.key=value"))?;
        let path = parse_path(path_text.trim()).map_err(|e| format!("`{arg}`: {e}"))?;
        Ok(Override {
            path,
            value: value.trim().to_string(),
            arg: arg.to_string(),
        })
    }
}

fn parse_path(text: &str) -> Result<Vec<PathSeg>, String> {
    if text.is_empty() {
        return Err("empty key path".into());
    }
    let mut out = Vec::new();
    for part in text.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() && (out.is_empty() || rest.is_empty()) {
            return Err(format!("empty key in path `{text}`"));
        }
        if !key.is_empty() {
            if !key
                .chars()
                .all(|c| c.is_alphanumeric() || c == '_' || c == '-')
            {
                return Err(format!("`{key}` is not a valid key"));
            }
            out.push(PathSeg::Key(key.to_string()));
        }
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .ok_or_else(|| format!("missing `]` in `{part}`"))?;
            let idx: usize = rest[1..close]
                .trim()
                .parse()
                .map_err(|_| format!("`{}` is not an array index", &rest[1..close]))?;
            out.push(PathSeg::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("unexpected `{rest}` after an index"));
            }
        }
    }
    Ok(out)
}

/// Where a value came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// A place in the scenario file; line and column count from 1 (column in characters).
    File {
        name: String,
        line: usize,
        column: usize,
        span: Range<usize>,
    },
    /// A `--set` argument.
    CommandLine { arg: String },
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::File {
                name, line, column, ..
            } => write!(f, "{name}:{line}:{column}"),
            Origin::CommandLine { arg } => write!(f, "command line `--set {arg}`"),
        }
    }
}

/// A scenario's text after overrides, with what is needed to locate errors.
#[derive(Clone, Debug)]
pub struct ScenarioSource {
    /// The name shown in messages (the file path, or `<default>`).
    pub name: String,
    /// The text as written in the file.
    pub original: String,
    /// The text after all overrides: what is parsed, and what is written next to results.
    pub resolved: String,
    pub overrides: Vec<Override>,
}

/// Errors before deserialisation: TOML syntax or an override that cannot be applied.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceError {
    pub origin: Origin,
    pub message: String,
}

impl ScenarioSource {
    /// Applies the overrides in order to the scenario text.
    pub fn new(
        name: impl Into<String>,
        original: impl Into<String>,
        overrides: Vec<Override>,
    ) -> Result<Self, SourceError> {
        let name = name.into();
        let original = original.into();
        let doc = Document::parse(original.clone()).map_err(|e| SourceError {
            origin: locate_in(&name, &original, e.span().unwrap_or(0..0)),
            message: format!("TOML syntax error: {}", e.message()),
        })?;
        if overrides.is_empty() {
            return Ok(ScenarioSource {
                name,
                resolved: original.clone(),
                original,
                overrides,
            });
        }
        let mut doc = doc.into_mut();
        for o in &overrides {
            apply_override(&mut doc, o).map_err(|message| SourceError {
                origin: Origin::CommandLine { arg: o.arg.clone() },
                message,
            })?;
        }
        Ok(ScenarioSource {
            name,
            original,
            resolved: doc.to_string(),
            overrides,
        })
    }

    /// Locates a byte span of the resolved text.
    pub fn locate(&self, span: Range<usize>) -> Origin {
        if self.overrides.is_empty() {
            return locate_in(&self.name, &self.original, span);
        }
        let resolved = match Document::parse(self.resolved.as_str()) {
            Ok(d) => d,
            Err(_) => return locate_in(&self.name, &self.resolved, span),
        };
        let path = path_at(resolved.as_table(), &span);
        // The last override that set this path or one of its parents wins.
        if let Some(o) = self
            .overrides
            .iter()
            .rev()
            .find(|o| path.starts_with(&o.path))
        {
            return Origin::CommandLine { arg: o.arg.clone() };
        }
        let original = Document::parse(self.original.as_str()).ok();
        if let Some(orig_span) = original.and_then(|d| span_of_path(d.as_table(), &path)) {
            return locate_in(&self.name, &self.original, orig_span);
        }
        // Only reachable for keys an override created inside an inline value.
        locate_in(
            &format!("{} (after --set)", self.name),
            &self.resolved,
            span,
        )
    }
}

/// Line and column (1-based, in characters) of a byte offset.
pub fn locate_in(name: &str, text: &str, span: Range<usize>) -> Origin {
    let start = floor_char_boundary(text, span.start.min(text.len()));
    let before = &text[..start];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..start].chars().count() + 1;
    Origin::File {
        name: name.to_string(),
        line,
        column,
        span,
    }
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn contains(outer: &Option<Range<usize>>, inner: &Range<usize>) -> bool {
    match outer {
        Some(r) => r.start <= inner.start && inner.end <= r.end.max(r.start + 1),
        None => false,
    }
}

/// The deepest key path whose key or value span contains `span`.
fn path_at(table: &Table, span: &Range<usize>) -> Vec<PathSeg> {
    let mut path = Vec::new();
    descend_table(table, span, &mut path);
    path
}

fn descend_table(table: &Table, span: &Range<usize>, path: &mut Vec<PathSeg>) -> bool {
    for (key, item) in table.iter() {
        let key_span = table.key(key).and_then(|k| k.span());
        path.push(PathSeg::Key(key.to_string()));
        if descend_item(item, span, path) || contains(&key_span, span) {
            return true;
        }
        path.pop();
    }
    false
}

fn descend_item(item: &Item, span: &Range<usize>, path: &mut Vec<PathSeg>) -> bool {
    match item {
        Item::Table(t) => descend_table(t, span, path) || contains(&t.span(), span),
        Item::ArrayOfTables(a) => {
            for (i, t) in a.iter().enumerate() {
                path.push(PathSeg::Index(i));
                if descend_table(t, span, path) || contains(&t.span(), span) {
                    return true;
                }
                path.pop();
            }
            false
        }
        Item::Value(v) => descend_value(v, span, path),
        Item::None => false,
    }
}

fn descend_value(value: &Value, span: &Range<usize>, path: &mut Vec<PathSeg>) -> bool {
    match value {
        Value::InlineTable(t) => {
            for (key, v) in t.iter() {
                path.push(PathSeg::Key(key.to_string()));
                if descend_value(v, span, path) {
                    return true;
                }
                path.pop();
            }
            contains(&value.span(), span)
        }
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                path.push(PathSeg::Index(i));
                if descend_value(v, span, path) {
                    return true;
                }
                path.pop();
            }
            contains(&value.span(), span)
        }
        _ => contains(&value.span(), span),
    }
}

/// The span of the value at `path` (or of its key, for a table) in a parsed document.
fn span_of_path(root: &Table, path: &[PathSeg]) -> Option<Range<usize>> {
    enum Node<'a> {
        Table(&'a Table),
        Item(&'a Item),
        Value(&'a Value),
    }
    let mut node = Node::Table(root);
    let mut last_key_span = None;
    for seg in path {
        if let Node::Item(Item::Table(t)) = node {
            node = Node::Table(t);
        }
        if let Node::Item(Item::Value(v)) = node {
            node = Node::Value(v);
        }
        node = match (node, seg) {
            (Node::Table(t), PathSeg::Key(k)) => {
                last_key_span = t.key(k).and_then(|k| k.span());
                Node::Item(t.get(k)?)
            }
            (Node::Item(Item::ArrayOfTables(a)), PathSeg::Index(i)) => {
                let t = a.get(*i)?;
                last_key_span = t.span();
                Node::Table(t)
            }
            (Node::Value(Value::InlineTable(t)), PathSeg::Key(k)) => {
                last_key_span = t.key(k).and_then(|k| k.span());
                Node::Value(t.get(k)?)
            }
            (Node::Value(Value::Array(a)), PathSeg::Index(i)) => Node::Value(a.get(*i)?),
            _ => return None,
        };
    }
    match node {
        Node::Table(t) => t.span().or(last_key_span),
        Node::Item(i) => i.span().or(last_key_span),
        Node::Value(v) => v.span().or(last_key_span),
    }
}

fn toml_value_of(text: &str) -> Value {
    // A bare word or a quantity such as `5 MN m/rad` is not TOML: take it as a string.
    match text.parse::<Value>() {
        Ok(v) => v,
        Err(_) => Value::from(text),
    }
}

/// A place in a document being edited.
enum Cursor<'a> {
    Table(&'a mut Table),
    Item(&'a mut Item),
    Value(&'a mut Value),
}

fn apply_override(doc: &mut DocumentMut, o: &Override) -> Result<(), String> {
    let value = toml_value_of(&o.value);
    let (last, parents) = o
        .path
        .split_last()
        .ok_or_else(|| "empty key path".to_string())?;
    let mut cursor = Cursor::Table(doc.as_table_mut());
    let mut walked: Vec<PathSeg> = Vec::new();
    for seg in parents {
        cursor = step(cursor, seg, &walked)?;
        walked.push(seg.clone());
    }
    let here = format_path(&walked);
    cursor = normalise(cursor);
    match (cursor, last) {
        (Cursor::Table(t), PathSeg::Key(k)) => {
            t.insert(k, Item::Value(value));
        }
        (Cursor::Value(Value::InlineTable(t)), PathSeg::Key(k)) => {
            t.insert(k, value);
        }
        (Cursor::Value(Value::Array(a)), PathSeg::Index(i)) => {
            if *i >= a.len() {
                return Err(format!(
                    "`{here}` has {} elements; index {i} is out of range",
                    a.len()
                ));
            }
            a.replace(*i, value);
        }
        (Cursor::Item(Item::ArrayOfTables(_)), PathSeg::Index(i)) => {
            return Err(format!(
                "`{here}[{i}]` is a table; set one of its keys, e.g. `{here}[{i}].key=...`"
            ))
        }
        _ => {
            return Err(format!(
                "`{}` cannot be set: `{here}` is not a table or array",
                format_path(&o.path)
            ))
        }
    }
    Ok(())
}

/// Turns item cursors into the table or value they hold.
fn normalise(cursor: Cursor<'_>) -> Cursor<'_> {
    match cursor {
        Cursor::Item(item) => match item {
            Item::Table(t) => Cursor::Table(t),
            Item::Value(v) => Cursor::Value(v),
            other => Cursor::Item(other),
        },
        other => other,
    }
}

fn step<'a>(cursor: Cursor<'a>, seg: &PathSeg, walked: &[PathSeg]) -> Result<Cursor<'a>, String> {
    let here = format_path(walked);
    match (normalise(cursor), seg) {
        (Cursor::Table(t), PathSeg::Key(k)) => {
            let item = t.entry(k).or_insert(Item::Table(Table::new()));
            if item.is_none() {
                *item = Item::Table(Table::new());
            }
            Ok(Cursor::Item(item))
        }
        (Cursor::Value(Value::InlineTable(t)), PathSeg::Key(k)) => {
            let v = t
                .entry(k)
                .or_insert(Value::InlineTable(toml_edit::InlineTable::new()));
            Ok(Cursor::Value(v))
        }
        (Cursor::Item(Item::ArrayOfTables(a)), PathSeg::Index(i)) => {
            let n = a.len();
            a.get_mut(*i)
                .map(Cursor::Table)
                .ok_or_else(|| format!("`{here}` has {n} elements; index {i} is out of range"))
        }
        (Cursor::Value(Value::Array(a)), PathSeg::Index(i)) => {
            let n = a.len();
            a.get_mut(*i)
                .map(Cursor::Value)
                .ok_or_else(|| format!("`{here}` has {n} elements; index {i} is out of range"))
        }
        (_, PathSeg::Key(k)) => Err(format!("`{here}` is not a table, so it has no key `{k}`")),
        (_, PathSeg::Index(_)) => Err(format!("`{here}` is not an array")),
    }
}
