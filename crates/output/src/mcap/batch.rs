//! What a chunk is made from: the samples, steps and events of one stretch of the run,
//! copied as they come, with the sequence number each channel has reached.
//!
//! A batch holds everything needed to encode its chunk, so any thread can turn it into
//! the chunk's bytes ([`Batch::build`]). Where a batch ends is decided from the items
//! alone (an estimate of their encoded size reaching the chunk size), never from timing,
//! so the chunks and the file are the same whichever thread built which chunk.

use super::chunk::{ChunkBuf, SLOTS};
use super::encode::Encoders;
use super::record::MESSAGE_HEAD;
use sedof_core::integrate::StepRecord;
use sedof_core::problem::{Event, Sample};

/// Estimated encoded bytes of one output sample (four messages; measured about 1.0-1.1
/// KiB on the shipped scenarios), of a step and of an event.
const SAMPLE_BYTES: usize = 1024;
const STEP_BYTES: usize = 128;
const EVENT_BYTES: usize = 192;

/// One thing to log, in the order the run produced it.
// Nearly every item is a sample; boxing them to shrink the rare steps and events would
// allocate once per sample.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub(crate) enum Item {
    Sample(Sample),
    Step(StepRecord),
    Event(Event),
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
    /// Adds an item; returns whether the batch has reached `chunk_size` (estimated).
    pub fn push(&mut self, item: Item, chunk_size: usize) -> bool {
        match item {
            Item::Sample(_) => self.counts[..4].iter_mut().for_each(|c| *c += 1),
            Item::Step(_) => self.counts[4] += 1,
            Item::Event(_) => self.counts[5] += 1,
        }
        self.items.push(item);
        let [samples, .., steps, events] = self.counts.map(|n| n as usize);
        samples * SAMPLE_BYTES + steps * STEP_BYTES + events * EVENT_BYTES >= chunk_size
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
    /// the JSON payload bytes written.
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
                    put(chunk, 0, t, &mut |out| enc.state.encode(&mut enc.numbers, out, s));
                    put(chunk, 1, t, &mut |out| enc.forces.encode(&mut enc.numbers, out, s));
                    put(chunk, 2, t, &mut |out| enc.energy.encode(&mut enc.numbers, out, s));
                    put(chunk, 3, t, &mut |out| enc.protocol.encode(&mut enc.numbers, out, s));
                }
                Item::Step(st) => put(chunk, 4, st.t, &mut |out| enc.step.encode(&mut enc.numbers, out, st)),
                Item::Event(e) => put(chunk, 5, e.t, &mut |out| enc.event.encode(&mut enc.numbers, out, e)),
            }
        }
        (chunk.records.len() - MESSAGE_HEAD * chunk.messages as usize) as u64
    }
}

/// Simulation time in s to MCAP time in ns (rounded; never negative).
pub(crate) fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}
