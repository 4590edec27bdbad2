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
//! Two threads share the work. The simulation thread copies what the run hands over
//! (samples, steps, events) into a batch; a full batch (about one chunk, 1 MiB of JSON,
//! decided from the items alone) is queued. Building a chunk from a batch (record
//! framing, JSON payload, message indexes, then CRC and one-shot compression) is done by
//! the writer thread, or by the simulation thread when the writer is two batches behind
//! and at the end of the run ([`pipe`]). Chunks are written in batch order and building
//! does not depend on the thread, so the file is the same byte for byte however the work
//! was shared (a test forces each schedule). Zstd runs at level 1, one thread per chunk:
//! its output does not depend on the machine's core count.
//!
//! The file framing is written here ([`record`], [`file`]) rather than by the `mcap`
//! crate's writer, which feeds its streaming compressor every record in seven small writes
//! and made that call overhead, not compression, the largest cost of a run (see
//! `docs/benchmarks.md`); the crate's reader checks every file in the tests.

mod batch;
mod channels;
mod chunk;
mod encode;
mod file;
pub mod inspect;
mod json;
mod meta;
mod pipe;
mod record;

pub use channels::{jump_unit, SAMPLED_TOPICS, TOPICS};
pub use meta::RunInfo;

use crate::atomic::AtomicFile;
use batch::{Batch, Item};
use chunk::SLOTS;
use file::FileWriter;
use pipe::Pipe;
use sedof_core::integrate::{Sink, StepRecord};
use sedof_core::problem::{Event, Problem, Sample};
use sedof_core::scenario::Scenario;
#[cfg(test)]
use std::collections::BTreeMap;
use std::fmt;
use std::io::{self, Write};
use std::path::Path;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Uncompressed chunks.
    None,
    /// LZ4 frames: fast to read; on these messages no faster to write than zstd level 1,
    /// and larger (see `docs/benchmarks.md`).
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

/// Streams a run into an MCAP file (any `Write`; [`McapSink::create`] for a file that
/// appears only when finished).
pub struct McapSink<W: Write + Send + 'static = AtomicFile> {
    /// The batches on their way to the writer thread.
    pipe: Option<Pipe<W>>,
    /// The batch being filled: what the run hands over is copied into it.
    batch: Batch,
    chunk_size: usize,
    messages: u64,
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
        sc: &Scenario,
        problem: &Problem,
        scenario: Option<ScenarioFile<'_>>,
        opts: &McapOptions,
    ) -> io::Result<Self> {
        Self::new(AtomicFile::create(path)?, sc, problem, scenario, opts)
    }

    /// Writes the `run` metadata and the summary, then renames the file onto its target.
    pub fn commit(self, run: &RunInfo<'_>) -> io::Result<()> {
        self.finish(run)?.commit()
    }
}

impl<W: Write + Send + 'static> McapSink<W> {
    /// Writes the header, schemas, channels, the `scenario` and `model` metadata and the
    /// scenario attachment. `sc` is the scenario `problem` was set up from (its name,
    /// description and resolved JSON go into the `scenario` metadata).
    pub fn new(
        out: W,
        sc: &Scenario,
        problem: &Problem,
        scenario: Option<ScenarioFile<'_>>,
        opts: &McapOptions,
    ) -> io::Result<Self> {
        Self::with_backlog(out, sc, problem, scenario, opts, pipe::BACKLOG)
    }

    /// [`McapSink::new`] with the pipeline's backlog chosen (see `Pipe::start`); the tests
    /// use it to make the simulation thread or the writer thread build every chunk.
    pub(crate) fn with_backlog(
        out: W,
        sc: &Scenario,
        problem: &Problem,
        scenario: Option<ScenarioFile<'_>>,
        opts: &McapOptions,
        backlog: usize,
    ) -> io::Result<Self> {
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
        let mut ids = [0u16; SLOTS];
        for (i, (topic, schema_name, schema)) in specs.iter().enumerate() {
            let data = serde_json::to_vec(schema).map_err(io::Error::other)?;
            ids[i] = f.add_channel(i, topic, schema_name, &data, "json")?;
        }
        for m in meta::start_records(sc, problem) {
            f.metadata(&m.name, &m.metadata)?;
        }
        if let Some(sf) = scenario {
            f.attachment(sf.name, "application/json", sf.bytes)?;
        }
        // Up to 4 chunks wait between the threads: keep one chunk at most 64 MiB.
        let chunk_size = opts.chunk_size.clamp(1 << 10, 1 << 26) as usize;
        // Room for a chunk's records: the target size and the sample that crosses it.
        let pipe = Pipe::start(f, ids, opts.compression, chunk_size + (64 << 10), backlog)?;
        Ok(Self { batch: pipe.fresh([0; SLOTS]), pipe: Some(pipe), chunk_size, messages: 0 })
    }

    /// Messages handed to the file so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    fn put(&mut self, item: Item, messages: u64) -> io::Result<()> {
        self.messages += messages;
        if self.batch.push(item, self.chunk_size) {
            self.send_batch()?;
        }
        Ok(())
    }

    /// Queues the current batch for the writer thread and starts an empty one.
    fn send_batch(&mut self) -> io::Result<()> {
        if self.batch.items.is_empty() {
            return Ok(());
        }
        let Some(pipe) = &mut self.pipe else { return Err(io::Error::other("MCAP writer already finished")) };
        let next = pipe.fresh(self.batch.next_seq0());
        pipe.push(std::mem::replace(&mut self.batch, next))
    }

    /// Writes the `run` metadata and the summary section; returns the output and the
    /// JSON payload bytes of all messages.
    pub fn finish_counted(mut self, run: &RunInfo<'_>) -> io::Result<(W, u64)> {
        self.send_batch()?;
        let pipe = self.pipe.take().ok_or_else(|| io::Error::other("MCAP writer already finished"))?;
        let (mut f, payload) = pipe.finish()?;
        let m = meta::run_record(run);
        f.metadata(&m.name, &m.metadata)?;
        Ok((f.finish()?, payload))
    }

    /// Writes the `run` metadata and the summary section; returns the output.
    pub fn finish(self, run: &RunInfo<'_>) -> io::Result<W> {
        self.finish_counted(run).map(|(w, _)| w)
    }
}

impl<W: Write + Send + 'static> Sink for McapSink<W> {
    fn sample(&mut self, s: &Sample) -> io::Result<()> {
        self.put(Item::Sample(*s), 4)
    }
    fn step(&mut self, s: &StepRecord) -> io::Result<()> {
        self.put(Item::Step(*s), 1)
    }
    fn event(&mut self, e: &Event) -> io::Result<()> {
        self.put(Item::Event(e.clone()), 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sedof_core::integrate::{self, Control};
    use std::io::Cursor;

    fn problem() -> (Scenario, Problem) {
        let text = include_str!("../../../../bench/scenarios/quick-release-1s.json");
        let sc = Scenario::from_json(text).unwrap().with("duration", 0.25).unwrap();
        let p = Problem::new(&sc).unwrap();
        (sc, p)
    }

    /// Runs `p` into a sink on `out`; `backlog` as in `Pipe::start` (`None`: the default).
    fn write<W: Write + Send + 'static>(
        sc: &Scenario,
        p: &Problem,
        out: W,
        opts: &McapOptions,
        backlog: Option<usize>,
    ) -> (sedof_core::integrate::Report, io::Result<(W, u64)>) {
        let mut sink = McapSink::with_backlog(out, sc, p, None, opts, backlog.unwrap_or(super::pipe::BACKLOG)).unwrap();
        let report = integrate::run(p, &mut sink, &Control::default());
        let info = RunInfo { report: &report, expected_samples: p.sample_count(), version: "test", wall_time_s: None };
        let r = sink.finish_counted(&info);
        (report, r)
    }

    #[test]
    fn the_bytes_do_not_depend_on_which_thread_builds_the_chunks() {
        let (sc, p) = problem();
        for compression in Compression::ALL {
            // Small chunks, so there are many and the queue fills.
            let opts = McapOptions { compression, chunk_size: 32 << 10 };
            let mut files = Vec::new();
            for backlog in [None, Some(1), Some(usize::MAX)] {
                let (report, r) = write(&sc, &p, Cursor::new(Vec::new()), &opts, backlog);
                assert!(report.outcome.is_ok());
                let (out, payload) = r.unwrap();
                files.push((out.into_inner(), payload));
            }
            assert!(files.windows(2).all(|w| w[0] == w[1]), "{compression}: schedules change the file");
            let buf = &files[0].0;
            let summary = mcap::Summary::read(buf).unwrap().unwrap();
            assert!(summary.chunk_indexes.len() > 20, "{compression}: {} chunks", summary.chunk_indexes.len());
            let mut seqs: BTreeMap<u16, Vec<u32>> = BTreeMap::new();
            let mut payload = 0;
            for m in mcap::MessageStream::new(buf).unwrap() {
                let m = m.unwrap();
                payload += m.data.len() as u64;
                seqs.entry(m.channel.id).or_default().push(m.sequence);
            }
            assert_eq!(payload, files[0].1, "{compression}: payload count");
            for (id, s) in seqs {
                assert!(s.iter().enumerate().all(|(i, &q)| q as usize == i), "{compression}: channel {id} sequence");
            }
        }
    }

    /// A disk slower than the run: every write sleeps.
    struct Slow(Vec<u8>);

    impl Write for Slow {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            std::thread::sleep(std::time::Duration::from_micros(300));
            self.0.extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_slow_disk_holds_the_run_back_instead_of_piling_up_chunks() {
        let (sc, p) = problem();
        let opts = McapOptions { compression: Compression::Lz4, chunk_size: 16 << 10 };
        let mut sink = McapSink::new(Slow(Vec::new()), &sc, &p, None, &opts).unwrap();
        let report = integrate::run(&p, &mut sink, &Control::default());
        assert!(report.outcome.is_ok());
        let peak = sink.pipe.as_ref().unwrap().peak();
        let info = RunInfo { report: &report, expected_samples: p.sample_count(), version: "test", wall_time_s: None };
        let slow = sink.finish(&info).unwrap().0;
        assert!(peak <= Pipe::<Slow>::MAX_SLOTS, "queue grew to {peak}");
        let (_, fast) = write(&sc, &p, Cursor::new(Vec::new()), &opts, None);
        assert!(slow == fast.unwrap().0.into_inner(), "a slow disk changed the file");
    }

    /// Panics once `limit` bytes are written.
    struct Panics(usize);

    impl Write for Panics {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            self.0 = self.0.saturating_sub(b.len());
            assert!(self.0 > 0, "test writer panics");
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_panicking_writer_ends_the_run_with_an_error_instead_of_hanging() {
        let (sc, p) = problem();
        for backlog in [None, Some(1), Some(usize::MAX)] {
            let opts = McapOptions { compression: Compression::Zstd, chunk_size: 4 << 10 };
            let (tx, rx) = std::sync::mpsc::channel();
            let (sc, p) = (sc.clone(), p.clone());
            std::thread::spawn(move || {
                let (report, r) = write(&sc, &p, Panics(100 << 10), &opts, backlog);
                let _ = tx.send((report.outcome.is_err(), r.is_err()));
            });
            let got = rx.recv_timeout(std::time::Duration::from_secs(30)).expect("the run hung");
            assert!(got.0 || got.1, "{backlog:?}: the panic was not reported: {got:?}");
        }
    }

    /// Accepts `limit` bytes, then fails every write.
    struct Full {
        written: usize,
        limit: usize,
    }

    impl Write for Full {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            if self.written + b.len() > self.limit {
                return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full (test)"));
            }
            self.written += b.len();
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_write_error_reaches_the_run_and_nothing_hangs() {
        let (sc, p) = problem();
        for backlog in [None, Some(1), Some(usize::MAX)] {
            let opts = McapOptions { compression: Compression::Zstd, chunk_size: 32 << 10 };
            let (report, r) = write(&sc, &p, Full { written: 0, limit: 200 << 10 }, &opts, backlog);
            let err = match (report.outcome, r) {
                (Err(sedof_core::integrate::RunError::Output(e)), _) => e.to_string(),
                (Ok(()), Err(e)) => e.to_string(),
                (a, b) => panic!("{backlog:?}: the error was lost: {a:?} / {:?}", b.map(|_| ())),
            };
            assert!(err.contains("disk full"), "{backlog:?}: {err}");
        }
    }
}
