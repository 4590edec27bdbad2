//! Repeated keys in a scenario's JSON objects. JSON parsers (serde_json among them) keep
//! the last of two values for one key without a word, so `"duration": 0.35, ...,
//! "duration": 0.2` would run 0.2 s; the loader refuses such a file instead, naming the
//! key's path and where both stand.

use std::collections::HashMap;

/// A key given twice: where the second one stands (1-based line and column), its dotted
/// path, and where the first one stands.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Duplicate {
    pub line: usize,
    pub column: usize,
    pub path: String,
    pub first: (usize, usize),
}

/// A container being scanned: an object with the keys seen so far (and where), or an
/// array with the index of its current item.
enum Frame {
    Obj { keys: HashMap<String, (usize, usize)>, key: Option<String>, expect_key: bool },
    Arr(usize),
}

/// 1-based line and column (in characters) of a byte offset.
fn position(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// The dotted path of `key` inside the containers of `stack`.
fn path_of(stack: &[Frame], key: &str) -> String {
    let mut parts: Vec<String> = stack
        .iter()
        .filter_map(|f| match f {
            Frame::Obj { key, .. } => key.clone(),
            Frame::Arr(n) => Some(n.to_string()),
        })
        .collect();
    parts.push(if key.is_empty() { "\"\"".to_string() } else { key.to_string() });
    parts.join(".")
}

/// The first key that an object of `text` (valid JSON) repeats; `None` when every
/// object's keys are distinct.
pub(super) fn first_duplicate(text: &str) -> Option<Duplicate> {
    let bytes = text.as_bytes();
    let mut stack: Vec<Frame> = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'{' => stack.push(Frame::Obj { keys: HashMap::new(), key: None, expect_key: true }),
            b'[' => stack.push(Frame::Arr(0)),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Frame::Arr(n)) => *n += 1,
                Some(Frame::Obj { expect_key, .. }) => *expect_key = true,
                None => {}
            },
            b'"' => {
                let start = i;
                i += 1;
                let mut escaped = false;
                while i < bytes.len() && bytes[i] != b'"' {
                    if bytes[i] == b'\\' {
                        escaped = true;
                        i += 1;
                    }
                    i += 1;
                }
                let raw = &text[start..=i.min(bytes.len() - 1)];
                if let Some(Frame::Obj { keys, key, expect_key }) = stack.last_mut() {
                    if *expect_key {
                        *expect_key = false;
                        // Escapes (`"dura\u0074ion"`) name the same key as their plain text.
                        let name = if escaped {
                            serde_json::from_str::<String>(raw).unwrap_or_else(|_| raw.to_string())
                        } else {
                            raw[1..raw.len() - 1].to_string()
                        };
                        let here = position(text, start);
                        if let Some(&(l0, c0)) = keys.get(&name) {
                            let path = path_of(&stack[..stack.len() - 1], &name);
                            return Some(Duplicate { line: here.0, column: here.1, path, first: (l0, c0) });
                        }
                        keys.insert(name.clone(), here);
                        *key = Some(name);
                    }
                }
            }
            _ => {}
        }
        i += 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::super::read::parse_json;

    #[test]
    fn a_repeated_key_is_refused_with_its_path_and_both_positions() {
        let text = "{\n  \"duration\": 0.35,\n  \"muscle\": {\"f_ae_max\": 30},\n  \"duration\": 0.2\n}";
        let e = parse_json(text).unwrap_err();
        assert!(e.duplicate_key);
        assert_eq!((e.line, e.column, e.path.as_str()), (4, 3, "duration"));
        assert_eq!(
            e.to_string(),
            "duplicate key at line 4, column 3: duration: is given twice, first at line 2, column 3 \
             (only one value per key is allowed: remove one)"
        );
    }

    #[test]
    fn nested_and_escaped_repeats_are_found_and_the_same_key_in_two_objects_is_not_one() {
        let e = parse_json(r#"{"a": [{"x": 1}, {"x": 2, "y": {"k": 1, "k\u0000": 2, "\u006b": 3}}]}"#).unwrap_err();
        assert_eq!(e.path, "a.1.y.k");
        assert!(e.rule.contains("first at line 1, column 33"), "{}", e.rule);
        assert!(parse_json(r#"{"a": {"x": 1}, "b": {"x": 1}, "s": "{\"x\": 1, \"x\": 2}"}"#).is_ok());
        // A key whose text holds braces and quotes does not confuse the scan.
        assert!(parse_json(r#"{"{\"": 1, "}": 2, "[": [1, {"]": 3}]}"#).is_ok());
    }
}
