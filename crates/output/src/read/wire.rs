//! The protobuf wire format, read: a message is a sequence of (field number, value)
//! pairs, each value a varint, 8 or 4 little-endian bytes, or a length-prefixed run of
//! bytes.

/// One field's value on the wire.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum WireValue<'a> {
    /// Wire type 0.
    Varint(u64),
    /// Wire type 1 (a `double`, `fixed64`).
    Fixed64([u8; 8]),
    /// Wire type 2 (a string, bytes, an embedded message, a packed list).
    Bytes(&'a [u8]),
    /// Wire type 5 (a `float`, `fixed32`).
    Fixed32([u8; 4]),
}

/// Reads a varint at the front of `buf`, advancing it.
pub(crate) fn varint(buf: &mut &[u8]) -> Result<u64, String> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let (&b, rest) = buf.split_first().ok_or("a varint runs past the end of the message")?;
        *buf = rest;
        v |= u64::from(b & 0x7f) << shift;
        if b & 0x80 == 0 {
            return Ok(v);
        }
    }
    Err("a varint is longer than 10 bytes".into())
}

/// Bytes as UTF-8 text (names in descriptors).
pub(crate) fn text(b: &[u8]) -> Result<String, String> {
    String::from_utf8(b.to_vec()).map_err(|_| "a name in the descriptor is not UTF-8".to_string())
}

/// The text of the first length-delimited field `number` among `parts`, if any.
pub(crate) fn text_field(parts: &[(u64, WireValue<'_>)], number: u64) -> Result<Option<String>, String> {
    parts
        .iter()
        .find_map(|(n, v)| match (n, v) {
            (n, WireValue::Bytes(s)) if *n == number => Some(text(s)),
            _ => None,
        })
        .transpose()
}

/// Appends `v` as a varint (for building descriptors in tests).
#[cfg(test)]
pub(crate) fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn take<'a>(buf: &mut &'a [u8], n: usize) -> Result<&'a [u8], String> {
    if buf.len() < n {
        return Err(format!("a field needs {n} bytes but the message has {} left", buf.len()));
    }
    let (head, rest) = buf.split_at(n);
    *buf = rest;
    Ok(head)
}

/// Splits a message into its fields, in wire order.
pub(crate) fn fields(mut buf: &[u8]) -> Result<Vec<(u64, WireValue<'_>)>, String> {
    let mut out = Vec::new();
    while !buf.is_empty() {
        let key = varint(&mut buf)?;
        let value = match key & 7 {
            0 => WireValue::Varint(varint(&mut buf)?),
            1 => WireValue::Fixed64(take(&mut buf, 8)?.try_into().map_err(|_| "short fixed64")?),
            2 => {
                let n = varint(&mut buf)?;
                let n = usize::try_from(n).map_err(|_| format!("a length of {n} bytes"))?;
                WireValue::Bytes(take(&mut buf, n)?)
            }
            5 => WireValue::Fixed32(take(&mut buf, 4)?.try_into().map_err(|_| "short fixed32")?),
            w => return Err(format!("wire type {w} of field {} is not supported", key >> 3)),
        };
        out.push((key >> 3, value));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_each_wire_type() {
        // field 1 varint 300, field 2 double 1.5, field 3 bytes "ab", field 4 fixed32 7
        let mut m = vec![0x08, 0xac, 0x02, 0x11];
        m.extend_from_slice(&1.5f64.to_le_bytes());
        m.extend_from_slice(&[0x1a, 2, b'a', b'b', 0x25, 7, 0, 0, 0]);
        let f = fields(&m).unwrap();
        assert_eq!(f[0], (1, WireValue::Varint(300)));
        assert_eq!(f[1], (2, WireValue::Fixed64(1.5f64.to_le_bytes())));
        assert_eq!(f[2], (3, WireValue::Bytes(b"ab")));
        assert_eq!(f[3], (4, WireValue::Fixed32([7, 0, 0, 0])));
    }

    #[test]
    fn truncated_messages_are_errors() {
        assert!(fields(&[0x08]).is_err());
        assert!(fields(&[0x11, 1, 2]).unwrap_err().contains("needs 8 bytes"));
        assert!(fields(&[0x1a, 5, b'a']).is_err());
        assert!(fields(&[0x0b]).unwrap_err().contains("wire type 3"));
    }
}
