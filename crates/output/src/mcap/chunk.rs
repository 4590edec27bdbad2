//! One chunk of messages: its records built uncompressed from a batch, then sealed (CRC
//! and compression of the whole chunk in one call), both by whichever thread has time.
//!
//! Sealing a chunk is a pure function of its bytes (fixed level, one-shot compression of
//! the whole buffer), so the file does not depend on which thread sealed which chunk.
//! Compressing whole chunks instead of feeding a streaming compressor each record piece by
//! piece (what the `mcap` crate's writer does: seven small writes per message) is what
//! makes the compressor, not its call overhead, the cost of writing a file.

use super::record;
use super::Compression;
use std::io::{self, Write};

/// Channel slots of a file (the eight topics, in channel-id order).
pub(crate) const SLOTS: usize = 8;

/// A chunk's records and message indexes, and once sealed, its compressed bytes.
#[derive(Debug, Default)]
pub(crate) struct ChunkBuf {
    /// The uncompressed records (message records only).
    pub records: Vec<u8>,
    /// Per channel slot: `(log_time, offset of the record in `records`)`.
    pub index: [Vec<(u64, u64)>; SLOTS],
    /// Smallest and largest log time (valid when `messages > 0`).
    pub start: u64,
    pub end: u64,
    pub messages: u64,
    /// Filled by [`ChunkBuf::seal`].
    pub sealed: Option<Sealed>,
    /// The compressed bytes (or empty for uncompressed chunks).
    pub packed: Vec<u8>,
}

/// What sealing adds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sealed {
    pub uncompressed_crc: u32,
    pub compression: Compression,
}

/// A compression context kept by each thread that seals chunks.
#[derive(Default)]
pub(crate) struct Packer {
    zstd: Option<zstd::bulk::Compressor<'static>>,
}

impl std::fmt::Debug for Packer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Packer").finish_non_exhaustive()
    }
}

impl ChunkBuf {
    /// A chunk with room for `bytes` of records.
    pub fn with_capacity(bytes: usize) -> Self {
        ChunkBuf { records: Vec::with_capacity(bytes), ..ChunkBuf::default() }
    }

    /// Empties the chunk for reuse, keeping its buffers.
    pub fn clear(&mut self) {
        self.records.clear();
        self.index.iter_mut().for_each(Vec::clear);
        self.packed.clear();
        self.sealed = None;
        self.messages = 0;
        self.start = 0;
        self.end = 0;
    }

    /// Appends one message record; `data` writes its payload into the buffer.
    pub fn message(&mut self, slot: usize, channel_id: u16, sequence: u32, time: u64, data: impl FnOnce(&mut Vec<u8>)) {
        let at = record::message_head(&mut self.records, channel_id, sequence, time);
        data(&mut self.records);
        record::end(&mut self.records, at);
        self.index[slot].push((time, at as u64));
        if self.messages == 0 {
            self.start = time;
            self.end = time;
        } else {
            self.start = self.start.min(time);
            self.end = self.end.max(time);
        }
        self.messages += 1;
    }

    /// The bytes that go into the file as the chunk's data.
    pub fn data(&self) -> &[u8] {
        match self.sealed.map(|s| s.compression) {
            Some(Compression::None) | None => &self.records,
            Some(_) => &self.packed,
        }
    }

    /// Computes the CRC of the records and compresses them (once).
    pub fn seal(&mut self, compression: Compression, packer: &mut Packer) -> io::Result<()> {
        if self.sealed.is_some() {
            return Ok(());
        }
        let uncompressed_crc = crc32fast::hash(&self.records);
        self.packed.clear();
        match compression {
            Compression::None => {}
            Compression::Zstd => {
                let z = match &mut packer.zstd {
                    Some(z) => z,
                    empty => empty.insert(zstd::bulk::Compressor::new(compression.level() as i32)?),
                };
                self.packed.reserve(zstd::zstd_safe::compress_bound(self.records.len()));
                z.compress_to_buffer(&self.records, &mut self.packed)?;
            }
            Compression::Lz4 => {
                let out = std::mem::take(&mut self.packed);
                let mut enc = lz4::EncoderBuilder::new()
                    .level(compression.level())
                    .block_checksum(lz4::liblz4::BlockChecksum::NoBlockChecksum)
                    .build(out)?;
                enc.write_all(&self.records)?;
                let (out, result) = enc.finish();
                self.packed = out;
                result?;
            }
        }
        self.sealed = Some(Sealed { uncompressed_crc, compression });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn filled() -> ChunkBuf {
        let mut c = ChunkBuf::with_capacity(1 << 16);
        for k in 0..500u64 {
            c.message((k % 3) as usize, (k % 3) as u16 + 1, k as u32, 1000 - k, |b| {
                b.extend_from_slice(format!("{{\"k\":{k}}}").as_bytes())
            });
        }
        c
    }

    #[test]
    fn sealing_is_the_same_on_any_packer_and_decompresses_to_the_records() {
        for comp in Compression::ALL {
            let (mut a, mut b) = (filled(), filled());
            let mut used = Packer::default();
            // A packer that has sealed other chunks gives the same bytes as a fresh one.
            let mut other = filled();
            other.records.extend_from_slice(b"different");
            other.seal(comp, &mut used).unwrap();
            a.seal(comp, &mut used).unwrap();
            b.seal(comp, &mut Packer::default()).unwrap();
            assert_eq!(a.data(), b.data(), "{comp}");
            let back = match comp {
                Compression::None => a.data().to_vec(),
                Compression::Zstd => zstd::stream::decode_all(a.data()).unwrap(),
                Compression::Lz4 => {
                    let mut v = Vec::new();
                    lz4::Decoder::new(a.data()).unwrap().read_to_end(&mut v).unwrap();
                    v
                }
            };
            assert_eq!(back, a.records, "{comp}");
            assert_eq!(a.sealed.unwrap().uncompressed_crc, crc32fast::hash(&a.records));
        }
    }

    #[test]
    fn the_index_points_at_each_message_record_and_bounds_cover_all_times() {
        let c = filled();
        assert_eq!(c.messages, 500);
        assert_eq!((c.start, c.end), (501, 1000));
        for slot in 0..3 {
            for &(t, off) in &c.index[slot] {
                let at = off as usize;
                assert_eq!(c.records[at], record::MESSAGE);
                let time = u64::from_le_bytes(c.records[at + 15..at + 23].try_into().unwrap());
                assert_eq!(time, t);
            }
        }
    }
}
