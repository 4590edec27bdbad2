//! A checking reader over a JSON value: every problem is recorded with its dotted path,
//! the offending value and the rule, and reading goes on so that all problems are
//! reported at once.

use serde_json::{Map, Value};
use std::fmt;

/// One problem found in a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Issue {
    /// Dotted path of the field, e.g. `muscle.serial.stiffness` (array items by index).
    pub path: String,
    /// The offending value as JSON text (`<missing>` for an absent field).
    pub value: String,
    /// The rule it breaks.
    pub rule: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.path, self.value, self.rule)
    }
}

/// Collected problems.
#[derive(Debug, Default)]
pub struct Issues(pub Vec<Issue>);

impl Issues {
    /// Records a problem.
    pub fn push(&mut self, path: &str, value: impl Shown, rule: impl Into<String>) {
        self.0.push(Issue { path: path.to_string(), value: value.shown(), rule: rule.into() });
    }
}

/// A value as a message shows it: numbers in their shortest round-trip form
/// ([`crate::num::Num`]: `1e308`, not 309 digits), text as it is.
pub trait Shown {
    /// The text.
    fn shown(self) -> String;
}

impl Shown for f64 {
    fn shown(self) -> String {
        crate::num::Num(self).to_string()
    }
}

impl Shown for &f64 {
    fn shown(self) -> String {
        crate::num::Num(*self).to_string()
    }
}

impl Shown for String {
    fn shown(self) -> String {
        self
    }
}

impl Shown for &String {
    fn shown(self) -> String {
        self.clone()
    }
}

impl Shown for &str {
    fn shown(self) -> String {
        self.to_string()
    }
}

/// Reads a scenario file's text: opened once (a FIFO works), at most
/// [`crate::limits::SCENARIO_BYTES`] long, UTF-8.
///
/// # Errors
/// The file cannot be read, is over the limit (the message names it and its variable), or
/// is not UTF-8 (the message names the byte).
pub fn read_file(path: &std::path::Path) -> std::io::Result<String> {
    let bytes = crate::limits::read_bounded(path, &crate::limits::SCENARIO_BYTES)?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not UTF-8 text (byte {} is not)", at + 1))
    })
}

/// Short JSON text of a value for messages (long values are cut).
pub fn show(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 60 {
        let cut: String = s.chars().take(57).collect();
        format!("{cut}...")
    } else {
        s
    }
}

/// Joins a path and a key.
pub fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// A numeric rule.
#[derive(Debug, Clone, Copy)]
pub enum Rule {
    /// Any finite number.
    Any,
    /// `> 0`.
    Positive,
    /// `>= 0`.
    NonNegative,
    /// `>= 0` and `< 1` (e.g. `kappa`).
    UnitHalfOpen,
    /// `> 0` and `< 1`.
    UnitOpen,
    /// `> 0` and `<= 1`.
    UnitLeftOpen,
    /// `>= 0` and `<= 1`.
    UnitClosed,
    /// `> 1`.
    GreaterThanOne,
}

impl Rule {
    fn check(self, x: f64) -> Option<&'static str> {
        let ok = match self {
            Rule::Any => true,
            Rule::Positive => x > 0.0,
            Rule::NonNegative => x >= 0.0,
            Rule::UnitHalfOpen => (0.0..1.0).contains(&x),
            Rule::UnitOpen => x > 0.0 && x < 1.0,
            Rule::UnitLeftOpen => x > 0.0 && x <= 1.0,
            Rule::UnitClosed => (0.0..=1.0).contains(&x),
            Rule::GreaterThanOne => x > 1.0,
        };
        if ok {
            return None;
        }
        Some(match self {
            Rule::Any => "must be a finite number",
            Rule::Positive => "must be > 0",
            Rule::NonNegative => "must be >= 0",
            Rule::UnitHalfOpen => "must be in [0, 1)",
            Rule::UnitOpen => "must be in (0, 1)",
            Rule::UnitLeftOpen => "must be in (0, 1]",
            Rule::UnitClosed => "must be in [0, 1]",
            Rule::GreaterThanOne => "must be > 1",
        })
    }
}

/// Checks a number against a rule; records and returns `None` on failure.
pub fn number(v: &Value, path: &str, rule: Rule, issues: &mut Issues) -> Option<f64> {
    let Some(x) = v.as_f64() else {
        let why = match v {
            // "1e-3", "NaN", "inf": a number (or a non-finite one) written as a string.
            Value::String(t) if t.trim().parse::<f64>().is_ok() => {
                "must be a number, not a string (write it without quotes; NaN and infinities are not allowed)"
            }
            Value::Null => "must be a number (null is not a value: leave the field out to get its default)",
            _ => "must be a number",
        };
        issues.push(path, show(v), why);
        return None;
    };
    if !x.is_finite() {
        issues.push(path, show(v), "must be a finite number");
        return None;
    }
    if let Some(msg) = rule.check(x) {
        issues.push(path, show(v), msg);
        return None;
    }
    Some(x)
}

/// Reads the fields of one JSON object, then reports any it did not read.
pub struct Obj<'a> {
    map: &'a Map<String, Value>,
    path: String,
    seen: Vec<&'static str>,
    all_seen: bool,
}

impl<'a> Obj<'a> {
    /// Starts reading `v` at `path`; records a problem and returns `None` unless it is an
    /// object.
    pub fn new(v: &'a Value, path: &str, issues: &mut Issues) -> Option<Self> {
        match v.as_object() {
            Some(map) => Some(Self { map, path: path.to_string(), seen: Vec::new(), all_seen: false }),
            None => {
                issues.push(path_or_root(path), show(v), "must be an object");
                None
            }
        }
    }

    /// Path of a field of this object.
    pub fn path_of(&self, key: &str) -> String {
        join(&self.path, key)
    }

    /// The raw value of an optional field. `null` is returned as a value (and then
    /// fails its type rule): leaving a field out is how a default is asked for, so a
    /// `null` is more likely a mistake than a request (`--set PATH=null` removes a field).
    pub fn get(&mut self, key: &'static str) -> Option<&'a Value> {
        self.seen.push(key);
        self.map.get(key)
    }

    /// A required field's raw value.
    pub fn require(&mut self, key: &'static str, issues: &mut Issues) -> Option<&'a Value> {
        let v = self.get(key);
        if v.is_none() {
            issues.push(&self.path_of(key), "<missing>", "is required");
        }
        v
    }

    /// A required number.
    pub fn num(&mut self, key: &'static str, rule: Rule, issues: &mut Issues) -> Option<f64> {
        let v = self.require(key, issues)?;
        number(v, &self.path_of(key), rule, issues)
    }

    /// An optional number (absent gives `Ok(None)`, bad gives `Err(())`).
    // The problem itself is already recorded in `issues`; `Err` only says "no value".
    #[allow(clippy::result_unit_err)]
    pub fn opt_num(&mut self, key: &'static str, rule: Rule, issues: &mut Issues) -> Result<Option<f64>, ()> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => number(v, &self.path_of(key), rule, issues).map(Some).ok_or(()),
        }
    }

    /// A required string.
    pub fn string(&mut self, key: &'static str, issues: &mut Issues) -> Option<&'a str> {
        let v = self.require(key, issues)?;
        match v.as_str() {
            Some(s) => Some(s),
            None => {
                issues.push(&self.path_of(key), show(v), "must be a string");
                None
            }
        }
    }

    /// The `tag` field that selects a variant, checked against the allowed names.
    pub fn tag(&mut self, key: &'static str, allowed: &[&'static str], issues: &mut Issues) -> Option<&'static str> {
        let s = self.string(key, issues)?;
        match allowed.iter().find(|a| **a == s) {
            Some(a) => Some(a),
            None => {
                let hint = closest(s, allowed).map(|c| format!(" (did you mean {c:?}?)")).unwrap_or_default();
                issues.push(
                    &self.path_of(key),
                    format!("{s:?}"),
                    format!("must be one of {}{hint}", allowed.join(", ")),
                );
                // Which other fields belong here depends on the variant: do not also
                // report each of them as unknown.
                self.seen_all();
                None
            }
        }
    }

    /// Reports a tag that `tag` let through but the caller has no arm for (a tag added to
    /// the allowed list without its parser): the same issue as for a misspelt tag, never a
    /// silent parse as some other variant.
    pub fn unknown_tag<T>(
        &mut self,
        key: &'static str,
        value: &str,
        allowed: &[&'static str],
        issues: &mut Issues,
    ) -> Option<T> {
        issues.push(&self.path_of(key), format!("{value:?}"), format!("must be one of {}", allowed.join(", ")));
        self.seen_all();
        None
    }

    /// Marks every field as read (when the object's variant is unknown, its other fields
    /// cannot be judged).
    fn seen_all(&mut self) {
        self.all_seen = true;
    }

    /// Reports fields that were never asked for (misspelt or unknown), with the closest
    /// known name when one is near.
    pub fn finish(self, issues: &mut Issues) {
        if self.all_seen {
            return;
        }
        let mut known: Vec<&str> = self.seen.clone();
        known.sort_unstable();
        known.dedup();
        for key in self.map.keys() {
            if !self.seen.iter().any(|s| s == key) {
                let hint = closest(key, &known).map(|c| format!("did you mean {c:?}? ")).unwrap_or_default();
                // An empty key is shown as `""` so the issue still names a field.
                let shown = if key.is_empty() { "\"\"" } else { key.as_str() };
                issues.push(
                    &join(&self.path, shown),
                    show(&self.map[key]),
                    format!("unknown field ({hint}known here: {})", known.join(", ")),
                );
            }
        }
    }
}

/// The name in `known` nearest to `word` by edit distance, if it is a plausible typo
/// (at most 2 edits, and fewer than half the word).
pub fn closest<'k>(word: &str, known: &[&'k str]) -> Option<&'k str> {
    let limit = 2.min(word.chars().count().saturating_sub(1) / 2).max(1);
    known
        .iter()
        .map(|k| (edit_distance(word, k), *k))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
}

/// Levenshtein distance with adjacent transpositions counted as one edit
/// (`stifness`, `stiffnes`, `stiffenss` are all one edit from `stiffness`).
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        for j in 0..=b.len() {
            d[i * w + j] = if i == 0 {
                j
            } else if j == 0 {
                i
            } else {
                let cost = usize::from(a[i - 1] != b[j - 1]);
                let mut v = (d[(i - 1) * w + j] + 1).min(d[i * w + j - 1] + 1).min(d[(i - 1) * w + j - 1] + cost);
                if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                    v = v.min(d[(i - 2) * w + j - 2] + 1);
                }
                v
            };
        }
    }
    d[a.len() * w + b.len()]
}

fn path_or_root(path: &str) -> &str {
    if path.is_empty() {
        "<scenario>"
    } else {
        path
    }
}

/// Reads a list of `[a, b]` pairs of numbers.
pub fn pairs(v: &Value, path: &str, issues: &mut Issues) -> Option<Vec<(f64, f64)>> {
    let Some(items) = v.as_array() else {
        issues.push(path, show(v), "must be an array of [x, y] pairs");
        return None;
    };
    if items.is_empty() {
        issues.push(path, "[]", "must not be empty");
        return None;
    }
    let mut out = Vec::with_capacity(items.len());
    let mut ok = true;
    for (i, item) in items.iter().enumerate() {
        let p = format!("{path}.{i}");
        match item.as_array().map(|a| a.as_slice()) {
            Some([a, b]) => {
                let a = number(a, &format!("{p}.0"), Rule::Any, issues);
                let b = number(b, &format!("{p}.1"), Rule::Any, issues);
                match (a, b) {
                    (Some(a), Some(b)) => out.push((a, b)),
                    _ => ok = false,
                }
            }
            _ => {
                issues.push(&p, show(item), "must be a pair [x, y] of numbers");
                ok = false;
            }
        }
    }
    ok.then_some(out)
}

/// Why a scenario text is not JSON, located by line, column and, as far as the text up
/// to the error allows, the dotted path of the field being read.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonError {
    /// Line (1-based).
    pub line: usize,
    /// Column (1-based).
    pub column: usize,
    /// Dotted path of the enclosing field (`<scenario>` at the top level).
    pub path: String,
    /// The offending token, where one can be cut out of the text.
    pub token: Option<String>,
    /// What is wrong.
    pub rule: String,
    /// The text is JSON, but an object repeats a key (at `line`, `column`; the rule says
    /// where the first one is).
    pub duplicate_key: bool,
}

impl fmt::Display for JsonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = if self.duplicate_key { "duplicate key" } else { "not valid JSON" };
        write!(f, "{what} at line {}, column {}: {}", self.line, self.column, self.path)?;
        if let Some(t) = &self.token {
            write!(f, " = {t}")?;
        }
        write!(f, ": {}", self.rule)
    }
}

/// Parses scenario text. Errors name the field they occur in, and the two mistakes JSON
/// itself cannot express get a rule of their own: numbers beyond the range of a double
/// (`1e999`) and the non-JSON words `NaN` / `Infinity`. A key that an object repeats is
/// refused too (JSON readers would keep one of the two values silently), naming the key's
/// path and both positions.
pub fn parse_json(text: &str) -> Result<Value, JsonError> {
    let value = parse_syntax(text)?;
    match super::duplicates::first_duplicate(text) {
        Some(d) => Err(JsonError {
            line: d.line,
            column: d.column,
            path: d.path,
            token: None,
            rule: format!(
                "is given twice, first at line {}, column {} (only one value per key is allowed: remove one)",
                d.first.0, d.first.1
            ),
            duplicate_key: true,
        }),
        None => Ok(value),
    }
}

fn parse_syntax(text: &str) -> Result<Value, JsonError> {
    serde_json::from_str(text).map_err(|e| {
        let offset = byte_offset(text, e.line(), e.column());
        let path = path_at(text, offset);
        let msg = e.to_string();
        let msg = msg.split(" at line ").next().unwrap_or(&msg).to_string();
        let (token, rule) = if msg.contains("number out of range") {
            let tok = number_token_before(text, offset);
            (tok, "must be a finite number (it overflows a double, whose largest value is about 1.8e308)".to_string())
        } else if let Some(word) = non_finite_word(text, offset) {
            (Some(word), "must be a finite number (NaN and infinities are not JSON and not allowed)".to_string())
        } else {
            (None, msg)
        };
        JsonError { line: e.line(), column: e.column(), path, token, rule, duplicate_key: false }
    })
}

/// Byte offset of a 1-based (line, column) from serde_json (column 0 means "before the
/// first character" on that line).
fn byte_offset(text: &str, line: usize, column: usize) -> usize {
    let mut start = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            let col = column.saturating_sub(1).min(l.len());
            let mut off = start + col;
            while off < text.len() && !text.is_char_boundary(off) {
                off += 1;
            }
            return off.min(text.len());
        }
        start += l.len();
    }
    text.len()
}

/// The dotted path of the value being read at `offset`, by scanning the containers
/// opened before it.
fn path_at(text: &str, offset: usize) -> String {
    enum Frame {
        Obj { key: Option<String>, after_colon: bool },
        Arr(usize),
    }
    let bytes = text.as_bytes();
    let end = offset.min(bytes.len());
    let mut stack: Vec<Frame> = Vec::new();
    let mut i = 0;
    while i < end {
        match bytes[i] {
            b'{' => stack.push(Frame::Obj { key: None, after_colon: false }),
            b'[' => stack.push(Frame::Arr(0)),
            b'}' | b']' => {
                stack.pop();
            }
            b':' => {
                if let Some(Frame::Obj { after_colon, .. }) = stack.last_mut() {
                    *after_colon = true;
                }
            }
            b',' => match stack.last_mut() {
                Some(Frame::Arr(n)) => *n += 1,
                Some(Frame::Obj { key, after_colon }) => {
                    *key = None;
                    *after_colon = false;
                }
                None => {}
            },
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                if let Some(Frame::Obj { key, after_colon: false }) = stack.last_mut() {
                    *key = Some(text.get(start..i.min(bytes.len())).unwrap_or("").to_string());
                }
            }
            _ => {}
        }
        i += 1;
    }
    let parts: Vec<String> = stack
        .iter()
        .filter_map(|f| match f {
            // An empty key (`{"": 1}`) still needs a visible path part.
            Frame::Obj { key, .. } => key.as_ref().map(|k| if k.is_empty() { "\"\"".to_string() } else { k.clone() }),
            Frame::Arr(n) => Some(n.to_string()),
        })
        .collect();
    if parts.is_empty() {
        "<scenario>".to_string()
    } else {
        parts.join(".")
    }
}

/// The number literal that ends at (or just before) `offset`.
fn number_token_before(text: &str, offset: usize) -> Option<String> {
    let bytes = text.as_bytes();
    let is_num = |b: u8| b.is_ascii_digit() || matches!(b, b'e' | b'E' | b'+' | b'-' | b'.');
    let mut end = offset.min(bytes.len());
    while end > 0 && !is_num(bytes[end - 1]) {
        end -= 1;
    }
    while end < bytes.len() && is_num(bytes[end]) {
        end += 1;
    }
    let mut start = end;
    while start > 0 && is_num(bytes[start - 1]) {
        start -= 1;
    }
    (start < end).then(|| text[start..end].to_string())
}

/// `NaN`, `Infinity`, `-Infinity`, `inf` written as bare words near `offset`.
fn non_finite_word(text: &str, offset: usize) -> Option<String> {
    let bytes = text.as_bytes();
    let mut start = offset.min(bytes.len());
    while start > 0 && (bytes[start - 1].is_ascii_alphabetic() || bytes[start - 1] == b'-') {
        start -= 1;
    }
    let mut end = start;
    while end < bytes.len() && (bytes[end].is_ascii_alphabetic() || bytes[end] == b'-') {
        end += 1;
    }
    let word = &text[start..end];
    let bare = word.trim_start_matches(['-', '+']).to_ascii_lowercase();
    matches!(bare.as_str(), "nan" | "infinity" | "inf").then(|| word.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_errors_name_the_field_and_the_rule() {
        let e = parse_json("{\"muscle\": {\"serial\": {\"stiffness\": 1e999}}}").unwrap_err();
        assert_eq!(e.path, "muscle.serial.stiffness");
        assert_eq!(e.token.as_deref(), Some("1e999"));
        assert!(e.rule.contains("finite"), "{e}");
        let e = parse_json("{\"a\": [1, 2, NaN]}").unwrap_err();
        assert_eq!((e.path.as_str(), e.token.as_deref()), ("a.2", Some("NaN")));
        let e = parse_json("{\"a\": {\"b\": -Infinity}}").unwrap_err();
        assert_eq!((e.path.as_str(), e.token.as_deref()), ("a.b", Some("-Infinity")));
        let e = parse_json("{\"a\": 1,, }").unwrap_err();
        assert_eq!(e.path, "<scenario>");
        assert!(e.token.is_none());
        assert!(parse_json("").unwrap_err().rule.contains("EOF"));
        // Found by tests/fuzz.rs: a corrupted text with an empty key gave an empty path.
        let e = parse_json("{\"\": {\"a\" 1}}").unwrap_err();
        assert_eq!(e.path, "\"\".a");
    }

    #[test]
    fn typos_get_the_nearest_known_name() {
        assert_eq!(closest("stifness", &["slack_length", "stiffness"]), Some("stiffness"));
        assert_eq!(closest("slack_lenght", &["slack_length", "stiffness"]), Some("slack_length"));
        assert_eq!(closest("kapa", &["kappa", "type"]), Some("kappa"));
        assert_eq!(closest("xyz", &["kappa", "type"]), None);
        assert_eq!(edit_distance("ab", "ba"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
    }
}
