//! JSON pieces for messages: string literals, the key rule, and [`Obj`], a plain object
//! writer (keys and enum strings known at compile time, numbers by [`write_f64`]:
//! shortest round-trip text, `null` for anything non-finite, so a message never carries
//! `NaN`, which JSON cannot express). `Obj` is the reference the output's faster encoder
//! (`super::encode`) is tested against.

#[cfg(test)]
use crate::number::write_f64;
use std::io::Write as _;

/// Writes one flat JSON object into a caller's buffer, field by field.
#[cfg(test)]
pub(crate) struct Obj<'a> {
    out: &'a mut Vec<u8>,
    first: bool,
}

#[cfg(test)]
impl<'a> Obj<'a> {
    /// Opens an object at the end of `out` (messages are appended to a batch buffer).
    pub(crate) fn begin(out: &'a mut Vec<u8>) -> Self {
        out.push(b'{');
        Obj { out, first: true }
    }

    /// Keys are the channels' field names, plain ASCII identifiers (a test in
    /// `channels.rs` checks every one), so they are copied without escaping.
    fn key(&mut self, k: &str) {
        debug_assert!(plain_key(k), "field name {k:?} would need escaping");
        if !self.first {
            self.out.push(b',');
        }
        self.first = false;
        self.out.push(b'"');
        self.out.extend_from_slice(k.as_bytes());
        self.out.extend_from_slice(b"\":");
    }

    /// A number (`null` if not finite).
    pub(crate) fn num(&mut self, k: &str, x: f64) {
        self.key(k);
        write_f64(self.out, x);
    }

    /// An optional number: the key is left out when absent.
    pub(crate) fn opt(&mut self, k: &str, x: Option<f64>) {
        if let Some(v) = x {
            self.num(k, v);
        }
    }

    /// An unsigned integer.
    pub(crate) fn int(&mut self, k: &str, n: u64) {
        self.key(k);
        // Writing into a Vec cannot fail.
        let _ = write!(self.out, "{n}");
    }

    /// A boolean.
    pub(crate) fn bool(&mut self, k: &str, b: bool) {
        self.key(k);
        self.out.extend_from_slice(if b { b"true" } else { b"false" });
    }

    /// A list of numbers.
    pub(crate) fn nums(&mut self, k: &str, xs: &[f64]) {
        self.key(k);
        nums(self.out, xs);
    }

    /// A string.
    pub(crate) fn str(&mut self, k: &str, s: &str) {
        self.key(k);
        string(self.out, s);
    }

    /// Closes the object.
    pub(crate) fn end(self) {
        self.out.push(b'}');
    }
}

/// True for names made only of ASCII letters, digits and `_` (no JSON escaping needed).
pub(crate) fn plain_key(k: &str) -> bool {
    !k.is_empty() && k.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
}

/// Appends `xs` as a JSON array of shortest round-trip numbers (`null` for a non-finite
/// one, which the field lists never hand over).
pub(crate) fn nums(out: &mut Vec<u8>, xs: &[f64]) {
    out.push(b'[');
    for (i, &x) in xs.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        crate::number::write_f64(out, x);
    }
    out.push(b']');
}

/// Appends `s` as a JSON string literal (RFC 8259 escapes).
pub(crate) fn string(out: &mut Vec<u8>, s: &str) {
    out.push(b'"');
    for &b in s.as_bytes() {
        match b {
            b'"' => out.extend_from_slice(b"\\\""),
            b'\\' => out.extend_from_slice(b"\\\\"),
            b'\n' => out.extend_from_slice(b"\\n"),
            b'\r' => out.extend_from_slice(b"\\r"),
            b'\t' => out.extend_from_slice(b"\\t"),
            0..=0x1f => {
                let _ = write!(out, "\\u{b:04x}");
            }
            _ => out.push(b),
        }
    }
    out.push(b'"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_valid_json_that_parses_back_exactly() {
        let mut buf = Vec::new();
        let mut o = Obj::begin(&mut buf);
        o.num("x", 0.1 + 0.2);
        o.num("nan", f64::NAN);
        o.opt("none", None);
        o.opt("some", Some(-1e-300));
        o.int("n", u64::MAX);
        o.bool("b", true);
        o.str("s", "a\"b\\c\n\u{1}é");
        o.end();
        let v: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(v["x"].as_f64().unwrap(), 0.1 + 0.2);
        assert!(v["nan"].is_null());
        assert!(v.get("none").is_none(), "absent optional numbers are left out");
        assert_eq!(v["some"].as_f64().unwrap(), -1e-300);
        assert_eq!(v["n"].as_u64().unwrap(), u64::MAX);
        assert_eq!(v["b"], serde_json::Value::Bool(true));
        assert_eq!(v["s"].as_str().unwrap(), "a\"b\\c\n\u{1}é");
        // Objects are appended: a cleared buffer holds only the next one.
        buf.clear();
        let mut o = Obj::begin(&mut buf);
        o.int("k", 7);
        o.end();
        assert_eq!(buf, br#"{"k":7}"#);
    }
}
