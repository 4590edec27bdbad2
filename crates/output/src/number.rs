//! Fast, deterministic number text: the shortest representation that parses back to the
//! same `f64` (the Żmij algorithm, as serde_json uses), never `NaN` or `inf` in the output.

/// Appends `x` to `out` as its shortest round-trip decimal; non-finite values as `null`.
#[inline]
pub fn write_f64(out: &mut Vec<u8>, x: f64) {
    if x.is_finite() {
        let mut buf = zmij::Buffer::new();
        out.extend_from_slice(buf.format_finite(x).as_bytes());
    } else {
        out.extend_from_slice(b"null");
    }
}

/// Appends `x` as the shortest text that parses back to the same `f64`, for tables:
/// `1` not `1.0`, `-0` not `-0.0`, `1e21` not `1e+21`, never rounded; non-finite values
/// as nothing (an empty CSV cell). JSON keeps [`write_f64`], whose `1.0` stays a float.
#[inline]
pub fn write_shortest(out: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        return;
    }
    let mut buf = zmij::Buffer::new();
    let text = buf.format_finite(x).as_bytes();
    match text.iter().position(|&b| b == b'e') {
        Some(e) => {
            let (mantissa, exp) = text.split_at(e);
            out.extend_from_slice(mantissa.strip_suffix(b".0").unwrap_or(mantissa));
            out.push(b'e');
            let exp = &exp[1..];
            out.extend_from_slice(exp.strip_prefix(b"+").unwrap_or(exp));
        }
        None => out.extend_from_slice(text.strip_suffix(b".0").unwrap_or(text)),
    }
}

/// [`write_shortest`] as a `String`.
pub fn shortest(x: f64) -> String {
    let mut out = Vec::with_capacity(24);
    write_shortest(&mut out, x);
    String::from_utf8(out).expect("ASCII")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_numbers_are_the_shortest_round_trip_text() {
        for (x, text) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (1.0, "1"),
            (1.25, "1.25"),
            (-3500.0, "-3500"),
            (0.1 + 0.2, "0.30000000000000004"),
            (1e21, "1e21"),
            (1.5e-7, "1.5e-7"),
            (5e-324, "5e-324"),
            (f64::MAX, "1.7976931348623157e308"),
        ] {
            let s = shortest(x);
            assert_eq!(s, text, "{x:e}");
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{s} parses back to {x:e}");
            // Nothing shorter parses back: one digit fewer in the mantissa is another number.
            assert!(!s.contains("e0") && !s.ends_with(".0") && !s.contains('+'), "{s}");
        }
        assert_eq!(shortest(f64::NAN), "");
        assert_eq!(shortest(f64::INFINITY), "");
    }

    #[test]
    fn round_trips_and_never_writes_nan() {
        for x in [0.0, -1.5, 1e-300, 0.1 + 0.2, 6.02214076e23] {
            let mut out = Vec::new();
            write_f64(&mut out, x);
            let back: f64 = std::str::from_utf8(&out).unwrap().parse().unwrap();
            assert_eq!(back, x);
        }
        let mut out = Vec::new();
        write_f64(&mut out, f64::NAN);
        assert_eq!(out, b"null");
    }
}
