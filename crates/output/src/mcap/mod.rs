//! MCAP output for Foxglove: a [`Sink`] that streams a run into an indexed, chunked,
//! compressed MCAP file.
//!
//! Layout of a file:
//!
//! * Six channels, message encoding `json`, schema encoding `jsonschema` (draft 2020-12;
//!   every property has a description ending in its unit in brackets):
//!   `/muscle/state`, `/muscle/forces`, `/muscle/energy`, `/protocol` (one message per
//!   output grid point `t_k = k / rate`, `k = 0..=floor(duration · rate)`),
//!   `/solver/step` (one per accepted integrator step) and `/events` (one per handled
//!   discontinuity). `log_time` = `publish_time` = simulation time in ns from 0.
//! * Metadata records `scenario` (name, resolved scenario JSON), `model` (the closed-form
//!   Hill parameters `A`, `B`, `l_M,max` of Eqs. 13-15 at `F_M,0 = F_AE,max`, the closure and
//!   its `kappa`, `c_h0` of Eqs. 22-25) and `run` (version, solver statistics, status and
//!   the error if any; wall-clock time only when asked for, so that a scenario always
//!   gives the same bytes).
//! * The scenario file as given, as an attachment.
//! * Summary section with statistics, chunk, metadata and attachment indexes, and
//!   message indexes after every chunk, so readers can seek.
//!
//! Messages are written as they come: memory use does not grow with the run (at most a
//! few chunks of 1 MiB are in flight between the threads, plus the indexes).
//!
//! Two threads share the work. The simulation thread encodes each message straight into
//! the current chunk (record framing, JSON payload, message index entry). A full chunk
//! goes to the writer thread, which seals it (CRC, one-shot compression of the whole
//! chunk; see [`chunk`]) and writes it with its message indexes; when the writer is
//! already a chunk behind, the simulation thread seals the chunk itself before handing it
//! over, so compression runs on both cores. Sealing is a pure function of the chunk's
//! bytes, and chunks are written in the order they were filled, so the file is the same
//! byte for byte whichever thread sealed what. Zstd runs at level 1 with one thread per
//! chunk: its output does not depend on the machine's core count.
//!
//! The file framing is written here ([`record`], [`file`]) rather than by the `mcap`
//! crate's writer, which feeds its streaming compressor every record in seven small writes
//! and made that call overhead, not compression, the largest cost of a run (see
//! `docs/benchmarks.md`); the crate's reader checks every file in the tests.

mod channels;
mod chunk;
mod file;
pub mod inspect;
mod json;
mod meta;
mod record;

pub use channels::{jump_unit, SAMPLED_TOPICS, TOPICS};
pub use meta::RunInfo;

use crate::atomic::AtomicFile;
use channels::Field;
use chunk::{ChunkBuf, Packer};
use file::FileWriter;
use sedof_core::integrate::{Sink, StepRecord};
use sedof_core::problem::{Event, Problem, Sample};
use std::fmt;
use std::io::{self, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Uncompressed chunks.
    None,
    /// LZ4 frames: fastest to write and read.
    Lz4,
    /// Zstandard at level 1: the default. Measured on JSON muscle samples it writes
    /// smaller files than zstd's own default level 3, and faster; see
    /// `docs/benchmarks.md` ("MCAP logging").
    #[default]
    Zstd,
}

impl Compression {
    /// Every choice, in the order `--help` lists them.
    pub const ALL: [Compression; 3] = [Compression::None, Compression::Lz4, Compression::Zstd];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Compression::None => "none",
            Compression::Lz4 => "lz4",
            Compression::Zstd => "zstd",
        }
    }

    /// The compressor's level (zstd 1; LZ4 and none ignore it).
    fn level(self) -> u32 {
        match self {
            Compression::Zstd => 1,
            Compression::Lz4 | Compression::None => 0,
        }
    }

    /// The chunk record's `compression` string.
    fn mcap_name(self) -> &'static str {
        match self {
            Compression::None => "",
            Compression::Lz4 => "lz4",
            Compression::Zstd => "zstd",
        }
    }
}

impl fmt::Display for Compression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The scenario file as given, stored as an attachment.
#[derive(Debug, Clone, Copy)]
pub struct ScenarioFile<'a> {
    /// Attachment name (the file name, without folders, so that the bytes do not depend
    /// on where the run was started).
    pub name: &'a str,
    /// The file's bytes.
    pub bytes: &'a [u8],
}

/// Writer settings.
#[derive(Debug, Clone, Copy)]
pub struct McapOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Target uncompressed chunk size in bytes.
    pub chunk_size: u64,
}

impl Default for McapOptions {
    fn default() -> Self {
        Self { compression: Compression::default(), chunk_size: 1 << 20 }
    }
}

#[derive(Debug, Clone, Copy)]
struct Chan {
    id: u16,
    seq: u32,
}

/// Bytes of a message record before its payload (opcode, length, channel, sequence,
/// log and publish time).
const MESSAGE_HEAD: usize = 31;
/// Full chunks waiting for the writer thread before the simulation thread seals the next
/// one itself.
const QUEUED: usize = 3;

type Worker<W> = JoinHandle<(FileWriter<W>, io::Result<()>)>;

/// Streams a run into an MCAP file (any `Write`; [`McapSink::create`] for a file that
/// appears only when finished).
pub struct McapSink<W: Write + Send + 'static = AtomicFile> {
    /// Full chunks to the writer thread.
    to_writer: Option<SyncSender<ChunkBuf>>,
    /// Emptied chunks back from it, for reuse.
    free: Receiver<ChunkBuf>,
    /// Set by the writer thread on its first error.
    failed: Arc<AtomicBool>,
    worker: Option<Worker<W>>,
    /// The chunk being filled: messages are encoded straight into it.
    chunk: ChunkBuf,
    chunk_size: usize,
    compression: Compression,
    /// The simulation thread's compressor, for chunks it seals itself.
    packer: Packer,
    chans: [Chan; 6],
    messages: u64,
    payload_bytes: u64,
}

/// The writer thread: seals (if not yet sealed) and writes every chunk in the order it
/// comes, returns the emptied chunks for reuse, and hands the file back when the channel
/// closes. After a write error it keeps draining (so the sender never blocks), raises
/// `failed`, and reports the first error.
fn writer_loop<W: Write>(
    mut f: FileWriter<W>,
    chunks: Receiver<ChunkBuf>,
    free: SyncSender<ChunkBuf>,
    failed: Arc<AtomicBool>,
    compression: Compression,
) -> (FileWriter<W>, io::Result<()>) {
    let mut packer = Packer::default();
    let mut result = Ok(());
    for mut c in chunks {
        if result.is_ok() {
            result = c.seal(compression, &mut packer).and_then(|()| f.chunk(&c));
            if result.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
        }
        c.clear();
        // The sink may already be gone (dropped after an error): nothing to return to.
        let _ = free.try_send(c);
    }
    (f, result)
}

impl<W: Write + Send + 'static> fmt::Debug for McapSink<W> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("McapSink").field("messages", &self.messages).finish_non_exhaustive()
    }
}

impl McapSink<AtomicFile> {
    /// Starts `path` under a temporary name beside it (see [`AtomicFile`]).
    pub fn create(
        path: &Path,
        problem: &Problem,
        scenario: Option<ScenarioFile<'_>>,
        opts: &McapOptions,
    ) -> io::Result<Self> {
        Self::new(AtomicFile::create(path)?, problem, scenario, opts)
    }

    /// Writes the `run` metadata and the summary, then renames the file onto its target.
    pub fn commit(self, run: &RunInfo<'_>) -> io::Result<()> {
        self.finish(run)?.commit()
    }
}

impl<W: Write + Send + 'static> McapSink<W> {
    /// Writes the header, schemas, channels, the `scenario` and `model` metadata and the
    /// scenario attachment.
    pub fn new(out: W, problem: &Problem, scenario: Option<ScenarioFile<'_>>, opts: &McapOptions) -> io::Result<Self> {
        let mut f = FileWriter::new(out, &format!("sedof {}", env!("CARGO_PKG_VERSION")))?;
        let specs: [(&str, &str, serde_json::Value); 6] = [
            (
                "/muscle/state",
                "sedof.MuscleState",
                channels::schema(
                    "sedof.MuscleState",
                    "Lengths, velocities and activation of the three-element muscle at one output time",
                    channels::STATE,
                ),
            ),
            (
                "/muscle/forces",
                "sedof.MuscleForces",
                channels::schema(
                    "sedof.MuscleForces",
                    "Forces of the muscle and its elements at one output time",
                    channels::FORCES,
                ),
            ),
            (
                "/muscle/energy",
                "sedof.MuscleEnergy",
                channels::schema(
                    "sedof.MuscleEnergy",
                    "Powers, energies and the energy balance (Section 3.2) at one output time",
                    channels::ENERGY,
                ),
            ),
            (
                "/protocol",
                "sedof.Protocol",
                channels::schema(
                    "sedof.Protocol",
                    "What the protocol commands at the outer end, and the activation, at one output time",
                    channels::PROTOCOL,
                ),
            ),
            (
                "/solver/step",
                "sedof.SolverStep",
                channels::schema("sedof.SolverStep", "One accepted integrator step", channels::STEP),
            ),
            (
                "/events",
                "sedof.Event",
                channels::schema("sedof.Event", "One discontinuity handled between integrations", channels::EVENT),
            ),
        ];
        let mut chans = [Chan { id: 0, seq: 0 }; 6];
        for (i, (topic, schema_name, schema)) in specs.iter().enumerate() {
            let data = serde_json::to_vec(schema).map_err(io::Error::other)?;
            chans[i].id = f.add_channel(i, topic, schema_name, &data, "json")?;
        }
        for m in meta::start_records(problem) {
            f.metadata(&m.name, &m.metadata)?;
        }
        if let Some(sf) = scenario {
            f.attachment(sf.name, "application/json", sf.bytes)?;
        }
        let chunk_size = opts.chunk_size.clamp(1 << 10, 1 << 30) as usize;
        let (to_writer, chunks) = mpsc::sync_channel::<ChunkBuf>(QUEUED);
        let (give_back, free) = mpsc::sync_channel::<ChunkBuf>(QUEUED + 3);
        let failed = Arc::new(AtomicBool::new(false));
        let compression = opts.compression;
        let flag = failed.clone();
        let worker = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || writer_loop(f, chunks, give_back, flag, compression))?;
        Ok(Self {
            to_writer: Some(to_writer),
            free,
            failed,
            worker: Some(worker),
            chunk: ChunkBuf::with_capacity(chunk_size + (64 << 10)),
            chunk_size,
            compression,
            packer: Packer::default(),
            chans,
            messages: 0,
            payload_bytes: 0,
        })
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// Uncompressed message payload written so far, in bytes.
    pub fn payload_bytes(&self) -> u64 {
        self.payload_bytes
    }

    fn put<T>(&mut self, ch: usize, t: f64, fields: &[Field<T>], v: &T) -> io::Result<()> {
        let before = self.chunk.records.len();
        let c = &mut self.chans[ch];
        let (id, seq) = (c.id, c.seq);
        c.seq = c.seq.wrapping_add(1);
        self.chunk.message(ch, id, seq, ns(t), |out| channels::encode(out, fields, v));
        self.messages += 1;
        self.payload_bytes += (self.chunk.records.len() - before - MESSAGE_HEAD) as u64;
        if self.chunk.records.len() >= self.chunk_size {
            self.send_chunk()?;
        }
        Ok(())
    }

    /// Hands the current chunk to the writer thread (sealed here first if the writer is
    /// busy) and starts an empty one.
    fn send_chunk(&mut self) -> io::Result<()> {
        if self.failed.load(Ordering::Relaxed) {
            return Err(self.writer_error());
        }
        if self.chunk.messages == 0 {
            return Ok(());
        }
        let next = self.free.try_recv().unwrap_or_else(|_| ChunkBuf::with_capacity(self.chunk_size + (64 << 10)));
        let full = std::mem::replace(&mut self.chunk, next);
        let Some(tx) = &self.to_writer else { return Err(io::Error::other("MCAP writer already finished")) };
        let sent = match tx.try_send(full) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(mut full)) => {
                full.seal(self.compression, &mut self.packer)?;
                tx.send(full).map_err(|_| ())
            }
            Err(TrySendError::Disconnected(_)) => Err(()),
        };
        sent.map_err(|()| self.writer_error())
    }

    /// Stops the writer thread and returns its error (or says it stopped).
    fn writer_error(&mut self) -> io::Error {
        self.stop_writer().1.err().unwrap_or_else(|| io::Error::other("MCAP writer thread stopped"))
    }

    /// Closes the channel and waits for the writer thread.
    fn stop_writer(&mut self) -> (Option<FileWriter<W>>, io::Result<()>) {
        self.to_writer = None;
        match self.worker.take() {
            Some(h) => match h.join() {
                Ok((w, r)) => (Some(w), r),
                Err(_) => (None, Err(io::Error::other("MCAP writer thread panicked"))),
            },
            None => (None, Ok(())),
        }
    }

    /// Writes the `run` metadata and the summary section; returns the output.
    pub fn finish(mut self, run: &RunInfo<'_>) -> io::Result<W> {
        // The last chunk is sealed here, beside the writer still busy with earlier ones,
        // rather than after them on the writer thread.
        if self.chunk.messages > 0 {
            self.chunk.seal(self.compression, &mut self.packer)?;
        }
        self.send_chunk()?;
        let (f, result) = self.stop_writer();
        result?;
        let mut f = f.ok_or_else(|| io::Error::other("MCAP writer thread stopped"))?;
        let m = meta::run_record(run);
        f.metadata(&m.name, &m.metadata)?;
        f.finish()
    }
}

impl<W: Write + Send + 'static> Drop for McapSink<W> {
    /// Without [`McapSink::finish`] (an error path), the writer thread is stopped and its
    /// output dropped here, so an [`AtomicFile`] removes its temporary file before the
    /// process goes on.
    fn drop(&mut self) {
        let _ = self.stop_writer();
    }
}

/// Simulation time in s to MCAP time in ns (rounded; never negative).
fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

impl<W: Write + Send + 'static> Sink for McapSink<W> {
    fn sample(&mut self, s: &Sample) -> io::Result<()> {
        let t = s.s.t;
        self.put(0, t, channels::STATE, s)?;
        self.put(1, t, channels::FORCES, s)?;
        self.put(2, t, channels::ENERGY, s)?;
        self.put(3, t, channels::PROTOCOL, s)
    }
    fn step(&mut self, s: &StepRecord) -> io::Result<()> {
        self.put(4, s.t, channels::STEP, s)
    }
    fn event(&mut self, e: &Event) -> io::Result<()> {
        self.put(5, e.t, channels::EVENT, e)
    }
}
