//! Error locations in a study file: a map from dotted key paths to lines,
//! and the mapping of serde's errors to messages that name key and line.

use super::error::StudyError;
use crate::design::PARAMETERS;
use std::collections::HashMap;

/// Source text of a study with a map from dotted key paths to lines, for
/// error messages that name the key and its line.
#[derive(Debug, Clone)]
pub struct Locator {
    file: String,
    text: String,
    lines: HashMap<String, usize>,
    text_len: usize,
    line_starts: Vec<usize>,
}

impl Locator {
    /// Indexes `text` (the study file's contents); `file` names it in errors.
    pub fn new(text: &str, file: &str) -> Result<Locator, StudyError> {
        let line_starts: Vec<usize> = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        let mut cx = Locator {
            file: file.to_string(),
            text: text.to_string(),
            lines: HashMap::new(),
            text_len: text.len(),
            line_starts,
        };
        let table = toml::de::DeTable::parse(text).map_err(|e| cx.toml_error(&e, None))?;
        cx.index_table(table.get_ref(), "");
        Ok(cx)
    }

    fn index_table(&mut self, table: &toml::de::DeTable<'_>, prefix: &str) {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.get_ref().to_string()
            } else {
                format!("{prefix}.{}", key.get_ref())
            };
            let line = self.line_of(key.span().start);
            self.lines.entry(path.clone()).or_insert(line);
            if let Some(inner) = value.get_ref().as_table() {
                self.index_table(inner, &path);
            }
        }
    }

    fn line_of(&self, offset: usize) -> usize {
        let offset = offset.min(self.text_len);
        self.line_starts.partition_point(|&s| s <= offset)
    }

    /// Line of `path`, or of its nearest enclosing table.
    pub fn line(&self, path: &str) -> Option<usize> {
        let mut p = path;
        loop {
            if let Some(&l) = self.lines.get(p) {
                return Some(l);
            }
            p = &p[..p.rfind('.')?];
        }
    }

    /// An error about `key` (a dotted path), at its line (or its table's).
    pub fn error(&self, key: &str, message: impl Into<String>) -> StudyError {
        StudyError {
            file: self.file.clone(),
            line: self.line(key),
            key: Some(key.to_string()),
            message: message.into(),
        }
    }

    pub(crate) fn toml_error(&self, e: &toml::de::Error, path: Option<String>) -> StudyError {
        let message = plain_words(e.message().trim());
        let path = path.filter(|p| !p.is_empty() && p != ".");
        let mut line = e.span().map(|s| self.line_of(s.start));
        let (key, message) = match (&path, missing_field(&message)) {
            // toml reports a missing field at the document start: point at
            // the section it is missing from instead.
            (Some(p), Some(field)) => {
                line = self.line(p).or(line);
                let key = format!("{p}.{field}");
                let message = format!(
                    "missing required key `{field}`: expected {}",
                    expected_value(&key)
                );
                (Some(key), message)
            }
            (None, Some(field)) => {
                line = None;
                let message = format!(
                    "missing required {} `{field}`",
                    if field == "name" { "key" } else { "section" }
                );
                (Some(field.to_string()), message)
            }
            _ if message.starts_with("duplicate key") => {
                (e.span().map(|s| self.key_path_at(s.start, s.end)), message)
            }
            _ => (path, message),
        };
        StudyError {
            file: self.file.clone(),
            line,
            key,
            message,
        }
    }

    /// Dotted path of the key written at `start..end`: its table header
    /// (the nearest `[...]` line above) and the key text.
    fn key_path_at(&self, start: usize, end: usize) -> String {
        let key = self.text[start..end.min(self.text.len())]
            .trim()
            .trim_matches('"')
            .to_string();
        let header = self.text[..start]
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
        match header {
            Some(h) if !h.is_empty() => format!("{h}.{key}"),
            _ => key,
        }
    }
}

/// serde's type names in words an engineer reads.
pub(crate) fn plain_words(message: &str) -> String {
    message
        .replace("expected f64", "expected a number")
        .replace("expected usize", "expected an integer")
        .replace("expected a sequence", "expected a list")
        .replace("expected a borrowed string", "expected a string")
}

/// What a key expects, for messages about missing keys.
pub(crate) fn expected_value(key: &str) -> String {
    match PARAMETERS.iter().find(|(p, _)| *p == key) {
        Some((_, unit)) => format!("a number ({unit})"),
        None => "a value (see the README's study-file reference)".into(),
    }
}

pub(crate) fn missing_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("missing field `")?;
    Some(&rest[..rest.find('`')?])
}

pub(crate) fn require(
    cx: &Locator,
    key: &str,
    v: f64,
    positive: bool,
    unit: &str,
) -> Result<f64, StudyError> {
    let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
    if ok {
        Ok(v)
    } else {
        let what = if positive { "> 0" } else { ">= 0" };
        Err(cx.error(key, format!("expected a number {what} ({unit}), got {v}")))
    }
}
