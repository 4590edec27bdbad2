//! One channel's message on the protobuf wire, from the channel's field table (see
//! [`super::channels`] and the descriptor of [`super::proto_schema`]): field `k` (from 1)
//! is the `k`-th field. A number is its key and its 8 little-endian bytes (wire type
//! 1), so a value reads back bit for bit; an undefined optional number is left out; a
//! count or flag is a varint, a string its length and bytes. The keys are computed once;
//! encoding allocates nothing beyond the chunk's buffer.

use super::channels;
use super::field::{Field, Get};
use super::run_info::INFO;
use sedof_core::integrate::StepRecord;
use sedof_core::problem::quantity::Channel;
use sedof_core::problem::{Event, RunHeader, Sample};

/// Writes the protobuf messages of one channel.
pub(crate) struct ProtoEncoder<T: 'static> {
    fields: Vec<Field<T>>,
    /// The key (field number and wire type) of each field, as varint bytes.
    keys: Vec<([u8; 3], u8)>,
}

/// Appends `v` as a base-128 varint.
#[inline]
fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

impl<T: 'static> ProtoEncoder<T> {
    pub fn new(fields: Vec<Field<T>>) -> Self {
        let keys = fields
            .iter()
            .enumerate()
            .map(|(i, fd)| {
                let wire = match fd.get {
                    Get::Num(_) | Get::Opt(_) => 1,
                    Get::Int(_) | Get::Bool(_) => 0,
                    Get::Str(..) | Get::Nums(_) => 2,
                };
                let mut b = Vec::new();
                varint(&mut b, ((i as u64 + 1) << 3) | wire);
                let mut k = [0u8; 3];
                k[..b.len()].copy_from_slice(&b);
                (k, b.len() as u8)
            })
            .collect();
        ProtoEncoder { fields, keys }
    }

    /// Appends the message for `v` to `out`. Keys and numbers are written as fixed-size
    /// pieces (a key is one or two bytes for the field numbers used here), which the
    /// compiler turns into single stores instead of calls to `memcpy`.
    #[inline]
    pub fn encode(&self, out: &mut Vec<u8>, v: &T) {
        out.reserve(self.fields.len() * 11);
        for (fd, (k, n)) in self.fields.iter().zip(&self.keys) {
            let key = |out: &mut Vec<u8>| {
                out.push(k[0]);
                if *n > 1 {
                    out.extend_from_slice(&k[1..*n as usize]);
                }
            };
            match &fd.get {
                Get::Num(g) => {
                    key(out);
                    out.extend_from_slice(&g(v).to_le_bytes());
                }
                Get::Opt(g) => {
                    if let Some(x) = g(v) {
                        key(out);
                        out.extend_from_slice(&x.to_le_bytes());
                    }
                }
                Get::Int(g) => {
                    key(out);
                    varint(out, g(v));
                }
                Get::Bool(g) => {
                    key(out);
                    out.push(u8::from(g(v)));
                }
                Get::Str(g, _) => {
                    let s = g(v);
                    key(out);
                    varint(out, s.len() as u64);
                    out.extend_from_slice(s.as_bytes());
                }
                Get::Nums(g) => {
                    // Packed, as proto3 writes a repeated double: one length, then the values.
                    let xs = g(v);
                    key(out);
                    varint(out, 8 * xs.len() as u64);
                    for x in xs {
                        out.extend_from_slice(&x.to_le_bytes());
                    }
                }
            }
        }
    }
}

/// The protobuf encoders of the sedof channels (the scene has Foxglove's, [`super::scene`]) (one set per thread that builds chunks).
pub(crate) struct ProtoEncoders {
    /// The sampled channels, in [`Channel::ALL`] order.
    pub sampled: [ProtoEncoder<Sample>; 4],
    pub step: ProtoEncoder<StepRecord>,
    pub event: ProtoEncoder<Event>,
    pub info: ProtoEncoder<RunHeader>,
}

impl ProtoEncoders {
    pub fn new() -> Self {
        ProtoEncoders {
            sampled: Channel::ALL.map(|c| ProtoEncoder::new(channels::sampled_fields(c))),
            step: ProtoEncoder::new(channels::STEP.to_vec()),
            event: ProtoEncoder::new(channels::EVENT.to_vec()),
            info: ProtoEncoder::new(INFO.to_vec()),
        }
    }
}
