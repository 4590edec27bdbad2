//! What a chunk is made from: the samples, steps and events of one stretch of the run,
//! copied as they come, with the sequence number each channel has reached.
//!
//! A batch holds everything needed to encode its chunk, so any thread can turn it into
//! the chunk's bytes ([`Batch::build`]). Where a batch ends is decided from the items
//! alone (an estimate of their encoded size reaching the chunk size), never from timing,
//! so the chunks and the file are the same whichever thread built which chunk.

use super::chunk::{ChunkBuf, SLOTS};
use super::encode::Encoders;
use super::options::Encoding;
use super::record::MESSAGE_HEAD;
use super::scene::Frame;
use sedof_core::integrate::StepRecord;
use sedof_core::problem::{Event, RunHeader, Sample};

/// Estimated encoded bytes of one output sample (four messages), of a step, of an
/// event and of a scene message (`/run/info` is one message and not counted). JSON: a
/// sample measured about 1.0-1.1 KiB on the shipped scenarios, a scene 2.3 KiB.
/// Protobuf: 9 or 10 bytes per number (key and 8 bytes), about 430 bytes a sample; a
/// scene about 900 bytes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sizes {
    sample: usize,
    step: usize,
    event: usize,
    scene: usize,
}

impl Sizes {
    pub fn of(encoding: Encoding) -> Self {
        match encoding {
            Encoding::Json => Sizes { sample: 1024, step: 128, event: 192, scene: 2304 },
            Encoding::Protobuf => Sizes { sample: 432, step: 40, event: 80, scene: 896 },
        }
    }
}

/// One thing to log, in the order the run produced it.
// Nearly every item is a sample; boxing them to shrink the rare steps and events would
// allocate once per sample.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub(crate) enum Item {
    Sample(Sample),
    Step(StepRecord),
    Event(Event),
    /// The `/run/info` message (once, first).
    Info(Box<RunHeader>),
    /// A `/muscle/scene` message.
    Scene(Frame),
}

/// The items of one chunk.
#[derive(Debug, Default)]
pub(crate) struct Batch {
    pub items: Vec<Item>,
    /// Sequence number of the first message of each channel slot in this batch.
    pub seq0: [u32; SLOTS],
    /// Messages so far, per channel slot.
    counts: [u32; SLOTS],
}

impl Batch {
    /// Adds an item; returns whether the batch has reached `chunk_size` (estimated with
    /// `sizes`).
    pub fn push(&mut self, item: Item, chunk_size: usize, sizes: Sizes) -> bool {
        match item {
            Item::Sample(_) => self.counts[..4].iter_mut().for_each(|c| *c += 1),
            Item::Step(_) => self.counts[4] += 1,
            Item::Event(_) => self.counts[5] += 1,
            Item::Info(_) => self.counts[6] += 1,
            Item::Scene(_) => self.counts[7] += 1,
        }
        self.items.push(item);
        let [samples, .., steps, events, _, scenes] = self.counts.map(|n| n as usize);
        samples * sizes.sample + steps * sizes.step + events * sizes.event + scenes * sizes.scene >= chunk_size
    }

    /// Sequence numbers of the batch after this one.
    pub fn next_seq0(&self) -> [u32; SLOTS] {
        let mut s = self.seq0;
        for (s, n) in s.iter_mut().zip(self.counts) {
            *s = s.wrapping_add(n);
        }
        s
    }

    /// Empties the batch for reuse; the next one starts at sequence numbers `seq0`.
    pub fn reset(&mut self, seq0: [u32; SLOTS]) {
        self.items.clear();
        self.seq0 = seq0;
        self.counts = [0; SLOTS];
    }

    /// Encodes every item into `chunk` (cleared first), channel ids from `ids`. Returns
    /// the payload bytes written.
    pub fn build(&self, ids: &[u16; SLOTS], enc: &mut Encoders, chunk: &mut ChunkBuf) -> u64 {
        chunk.clear();
        let mut seq = self.seq0;
        let mut put = |chunk: &mut ChunkBuf, slot: usize, t: f64, write: &mut dyn FnMut(&mut Vec<u8>)| {
            chunk.message(slot, ids[slot], seq[slot], ns(t), |out| write(out));
            seq[slot] = seq[slot].wrapping_add(1);
        };
        for it in &self.items {
            match it {
                Item::Sample(s) => {
                    let t = s.state.t;
                    for k in 0..4 {
                        put(chunk, k, t, &mut |out| enc.sample(k, out, s));
                    }
                }
                Item::Step(st) => put(chunk, 4, st.t, &mut |out| enc.step(out, st)),
                Item::Event(e) => put(chunk, 5, e.t, &mut |out| enc.event(out, e)),
                Item::Info(i) => put(chunk, 6, 0.0, &mut |out| enc.info(out, i)),
                Item::Scene(f) => put(chunk, 7, f.t, &mut |out| enc.scene(out, f)),
            }
        }
        (chunk.records.len() - MESSAGE_HEAD * chunk.messages as usize) as u64
    }
}

/// Simulation time in s to MCAP time in ns (rounded; never negative).
pub(crate) fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}
