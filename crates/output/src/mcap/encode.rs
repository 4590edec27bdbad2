//! The hot path of a run's output: one channel's message as compact JSON, from the
//! channel's field table (see [`super::channels`]).
//!
//! Two things make it cheaper than a general JSON writer, without changing a byte of the
//! output (a test compares it with [`super::json::Obj`] field by field):
//!
//! * each key is stored once as the bytes `,"name":`, copied in one go;
//! * each numeric field remembers its last value and that value's text: a number equal
//!   to the previous one (bit for bit) is copied instead of formatted again. Many sample
//!   fields stay constant for long stretches (activation, `F_AE` on the plateau, zero
//!   serial damping, the energy of events), and the time `t` is the same in the four
//!   messages of one sample, so these share one slot.

use super::channels::{self, Field, Get};
use super::json;
use super::options::Encoding;
use super::proto_encode::ProtoEncoders;
use super::run_info::INFO;
use super::scene::{self, Frame};
use super::scene_json;
use sedof_core::integrate::StepRecord;
use sedof_core::problem::quantity::Channel;
use sedof_core::problem::{Event, RunHeader, Sample};
use std::io::Write as _;

/// The eight channels' encoders and their number slots (one set per thread that builds
/// chunks; the slots only save work, they never change the output).
pub(crate) struct Encoders {
    pub numbers: Numbers,
    pub state: Encoder<Sample>,
    pub forces: Encoder<Sample>,
    pub energy: Encoder<Sample>,
    pub protocol: Encoder<Sample>,
    pub step: Encoder<StepRecord>,
    pub event: Encoder<Event>,
    pub info: Encoder<RunHeader>,
    /// The protobuf encoders, in a protobuf file (the JSON ones are then unused).
    proto: Option<ProtoEncoders>,
}

impl Encoders {
    pub fn new(encoding: Encoding) -> Self {
        let mut n = Numbers::new();
        Encoders {
            proto: (encoding == Encoding::Protobuf).then(ProtoEncoders::new),
            state: Encoder::new(channels::sampled_fields(Channel::State), &mut n),
            forces: Encoder::new(channels::sampled_fields(Channel::Forces), &mut n),
            energy: Encoder::new(channels::sampled_fields(Channel::Energy), &mut n),
            protocol: Encoder::new(channels::sampled_fields(Channel::Protocol), &mut n),
            step: Encoder::new(channels::STEP.to_vec(), &mut n),
            event: Encoder::new(channels::EVENT.to_vec(), &mut n),
            info: Encoder::new(INFO.to_vec(), &mut n),
            numbers: n,
        }
    }

    /// Appends the message of sampled channel `slot` (in [`Channel::ALL`] order) for `s`.
    #[inline]
    pub fn sample(&mut self, slot: usize, out: &mut Vec<u8>, s: &Sample) {
        if let Some(p) = &self.proto {
            p.sampled[slot].encode(out, s);
            return;
        }
        let e = match slot {
            0 => &self.state,
            1 => &self.forces,
            2 => &self.energy,
            _ => &self.protocol,
        };
        e.encode(&mut self.numbers, out, s);
    }

    /// Appends the message of a step record.
    pub fn step(&mut self, out: &mut Vec<u8>, st: &StepRecord) {
        match &self.proto {
            Some(p) => p.step.encode(out, st),
            None => self.step.encode(&mut self.numbers, out, st),
        }
    }

    /// Appends the message of an event.
    pub fn event(&mut self, out: &mut Vec<u8>, e: &Event) {
        match &self.proto {
            Some(p) => p.event.encode(out, e),
            None => self.event.encode(&mut self.numbers, out, e),
        }
    }

    /// Appends the `/run/info` message.
    pub fn info(&mut self, out: &mut Vec<u8>, i: &RunHeader) {
        match &self.proto {
            Some(p) => p.info.encode(out, i),
            None => self.info.encode(&mut self.numbers, out, i),
        }
    }

    /// Appends a `/muscle/scene` message (Foxglove's `SceneUpdate`).
    pub fn scene(&mut self, out: &mut Vec<u8>, f: &Frame) {
        match &self.proto {
            Some(_) => scene::encode_protobuf(out, f),
            None => scene_json::encode(out, &scene::update(f)),
        }
    }
}

/// The last value of a numeric field and its text.
#[derive(Debug, Clone, Copy)]
struct Cached {
    bits: u64,
    len: u8,
    text: [u8; 32],
}

/// Number slots shared by the encoders of one file (slot 0 is the time `t`).
#[derive(Debug, Clone)]
pub(crate) struct Numbers(Vec<Cached>);

impl Numbers {
    pub fn new() -> Self {
        Numbers(vec![Self::EMPTY])
    }

    /// A slot that never matches (a NaN pattern; non-finite values bypass the slots).
    const EMPTY: Cached = Cached { bits: f64::NAN.to_bits(), len: 0, text: [0; 32] };

    fn add(&mut self) -> usize {
        self.0.push(Self::EMPTY);
        self.0.len() - 1
    }

    #[inline]
    fn write(&mut self, slot: usize, out: &mut Vec<u8>, x: f64) {
        if !x.is_finite() {
            out.extend_from_slice(b"null");
            return;
        }
        let c = &mut self.0[slot];
        if c.bits != x.to_bits() {
            let mut b = zmij::Buffer::new();
            let s = b.format_finite(x).as_bytes();
            c.text[..s.len()].copy_from_slice(s);
            c.len = s.len() as u8;
            c.bits = x.to_bits();
        }
        out.extend_from_slice(&c.text[..c.len as usize]);
    }
}

/// Writes the messages of one channel.
pub(crate) struct Encoder<T: 'static> {
    fields: Vec<Field<T>>,
    /// `,"name":` per field.
    keys: Vec<Box<[u8]>>,
    /// Number slot per field (unused for non-numeric fields).
    slots: Vec<usize>,
}

impl<T: 'static> Encoder<T> {
    /// Precomputes the keys and takes number slots from `numbers`.
    pub fn new(fields: Vec<Field<T>>, numbers: &mut Numbers) -> Self {
        debug_assert!(fields.iter().all(|f| json::plain_key(f.name)));
        let keys = fields.iter().map(|f| format!(",\"{}\":", f.name).into_bytes().into_boxed_slice()).collect();
        let slots = fields.iter().map(|f| if f.name == "t" { 0 } else { numbers.add() }).collect();
        Encoder { fields, keys, slots }
    }

    /// Appends the message for `v` to `out`.
    pub fn encode(&self, numbers: &mut Numbers, out: &mut Vec<u8>, v: &T) {
        out.push(b'{');
        let mut first = true;
        for (i, fd) in self.fields.iter().enumerate() {
            let key = |out: &mut Vec<u8>, first: &mut bool| {
                let k = &self.keys[i];
                out.extend_from_slice(if *first { &k[1..] } else { k });
                *first = false;
            };
            match &fd.get {
                Get::Num(g) => {
                    key(out, &mut first);
                    numbers.write(self.slots[i], out, g(v));
                }
                Get::Opt(g) => {
                    if let Some(x) = g(v) {
                        key(out, &mut first);
                        numbers.write(self.slots[i], out, x);
                    }
                }
                Get::Int(g) => {
                    key(out, &mut first);
                    // Writing into a Vec cannot fail.
                    let _ = write!(out, "{}", g(v));
                }
                Get::Bool(g) => {
                    key(out, &mut first);
                    out.extend_from_slice(if g(v) { b"true" } else { b"false" });
                }
                Get::Str(g, _) => {
                    key(out, &mut first);
                    json::string(out, g(v));
                }
                Get::Nums(g) => {
                    key(out, &mut first);
                    json::nums(out, g(v));
                }
            }
        }
        out.push(b'}');
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcap::channels::{sampled_fields, EVENT, STEP};

    fn samples() -> Vec<Sample> {
        let text = include_str!("../../../../bench/scenarios/quick-release-1s.json");
        let sc = sedof_core::scenario::Scenario::from_json(text).unwrap();
        let sc = sc.with_sets(&["duration=0.3", "output.rate=2000.0"]).unwrap();
        let p = sedof_core::problem::Problem::new(&sc).unwrap();
        struct Keep(Vec<Sample>);
        impl sedof_core::integrate::Sink for Keep {
            fn sample(&mut self, s: &Sample) -> std::io::Result<sedof_core::integrate::Flow> {
                self.0.push(*s);
                Ok(sedof_core::integrate::Flow::Continue)
            }
        }
        let mut k = Keep(Vec::new());
        let r = sedof_core::integrate::run(&p, &mut k, &Default::default());
        r.outcome.unwrap();
        k.0
    }

    #[test]
    fn cached_numbers_give_the_same_bytes_as_the_plain_writer() {
        let mut numbers = Numbers::new();
        let tables = Channel::ALL.map(sampled_fields);
        let encoders: Vec<_> = tables.iter().map(|t| Encoder::new(t.clone(), &mut numbers)).collect();
        let mut odd = samples();
        // Values that repeat, turn non-finite and vanish (an optional field), in turn.
        odd[3].state.f_ae = f64::NAN;
        odd[4].kappa_eff = None;
        odd[5].state.q = odd[4].state.q;
        let mut repeats = 0;
        for (k, s) in odd.iter().enumerate() {
            for (e, fields) in encoders.iter().zip(&tables) {
                let mut fast = Vec::new();
                e.encode(&mut numbers, &mut fast, s);
                let mut plain = Vec::new();
                channels::encode(&mut plain, fields, s);
                assert_eq!(String::from_utf8(fast).unwrap(), String::from_utf8(plain).unwrap(), "sample {k}");
            }
            repeats += usize::from(k > 0 && odd[k - 1].state.f_ae == s.state.f_ae);
        }
        assert!(repeats > 100, "the cache was exercised ({repeats} repeats)");
        let step = StepRecord {
            t: 0.1,
            h: 1e-4,
            method: sedof_core::scenario::Method::Bdf,
            rhs_evals: 12,
            rejected: 1,
            switched: true,
        };
        let ev = Event { t: 0.2, kind: sedof_core::problem::EventKind::Release, jump: -3.0, work: 0.0, loss: 1e-3 };
        let (es, ee) = (Encoder::new(STEP.to_vec(), &mut numbers), Encoder::new(EVENT.to_vec(), &mut numbers));
        let (mut a, mut b) = (Vec::new(), Vec::new());
        es.encode(&mut numbers, &mut a, &step);
        channels::encode(&mut b, STEP, &step);
        ee.encode(&mut numbers, &mut a, &ev);
        channels::encode(&mut b, EVENT, &ev);
        assert_eq!(a, b);
    }
}
