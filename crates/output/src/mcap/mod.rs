//! MCAP output for Foxglove: a [`Sink`] that streams a run into an indexed, chunked,
//! compressed MCAP file.
//!
//! Layout of a file:
//!
//! * Eight channels, in one of two encodings ([`Encoding`]): protobuf (the default;
//!   schema a `FileDescriptorSet` from [`proto_schema`], field comments and a `units`
//!   channel metadata entry give the units, messages from [`proto_encode`]) or JSON
//!   (schema encoding `jsonschema`, draft 2020-12; every property has a description
//!   ending in its unit in brackets; messages from [`encode`]):
//!   `/muscle/state`, `/muscle/forces`, `/muscle/energy`, `/protocol` (one message per
//!   output grid point `t_k = k / rate`, `k = 0..=floor(duration · rate)`),
//!   `/solver/step` (one per accepted integrator step), `/events` (one per handled
//!   discontinuity), `/run/info` (one message at `t = 0`: the scenario, the `model`
//!   entries and the run's settings; [`run_info`]) and `/muscle/scene` (Foxglove's
//!   `foxglove.SceneUpdate`: the elements drawn at their lengths, at most
//!   [`SCENE_RATE`] messages per second on output sample times; [`scene`]).
//!   `log_time` = `publish_time` = simulation time in ns from 0.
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
mod chosen;
mod chunk;
mod descriptor_schema;
mod encode;
mod field;
mod file;
pub mod inspect;
mod json;
mod message_file;
mod meta;
mod options;
mod pipe;
mod proto_encode;
mod proto_schema;
mod record;
mod run_info;
mod scene;
mod scene_json;
mod writer;

pub use channels::{jump_unit, SAMPLED_TOPICS, TOPICS};
pub use field::{Field, Get};
pub use message_file::{MessageChannel, MessageFile};
pub(crate) use meta::RunInfo;
pub use options::{Compression, Encoding, McapOptions, ScenarioFile};
pub use scene::{stride as scene_stride, FRAME as SCENE_FRAME, SCENE_RATE};

use crate::atomic::AtomicFile;
use crate::destination::Destination;
use batch::{Batch, Item, Sizes};
use chosen::Writer;
use chunk::SLOTS;
use pipe::Pipe;
use scene::Frame;
use sedof_core::integrate::{Flow, Report, Sink, StepRecord};
use sedof_core::problem::{Event, RunHeader, Sample};
#[cfg(test)]
use std::collections::BTreeMap;
use std::fmt;
use std::io::{self, Write};
use std::path::Path;
use writer::{ChannelDef, RecordWriter};

/// Streams a run into an MCAP file on any [`Destination`] ([`McapSink::create`] for a
/// file that appears under its name only when the run is worth keeping).
///
/// The header, schemas and channels are written when the sink is made; the `scenario`
/// and `model` metadata and the attachment when the run begins (from its
/// [`RunHeader`]); the `run` metadata and the summary when it finishes, and only if
/// [`Report::worth_keeping`]; otherwise the output is dropped (a temporary file is
/// removed).
pub struct McapSink<W: Destination = AtomicFile> {
    /// Before the run begins: the file with its channels.
    opening: Option<(Writer<W>, [u16; SLOTS])>,
    /// The scenario file to attach at the beginning.
    attachment: Option<(String, Vec<u8>)>,
    /// The batches on their way to the writer thread (once the run has begun).
    pipe: Option<Pipe<Writer<W>>>,
    /// The batch being filled: what the run hands over is copied into it.
    batch: Batch,
    chunk_size: usize,
    backlog: usize,
    opts: McapOptions,
    header: Option<RunHeader>,
    messages: u64,
    /// JSON payload bytes of all messages, once finished.
    payload: u64,
    /// What the destination handed back when the file was kept.
    kept: Option<W::Kept>,
    /// Which samples `/muscle/scene` draws (known once the run has begun).
    scene: Option<SceneSampling>,
}

/// How `/muscle/scene` samples the run: every `stride`-th output sample.
#[derive(Debug, Clone, Copy)]
struct SceneSampling {
    stride: u64,
    /// Draw the mass (an inertial protocol).
    mass: bool,
    /// Drawing width, from the first sample.
    width: Option<f64>,
    /// Output samples seen so far.
    seen: u64,
}

impl<W: Destination> fmt::Debug for McapSink<W> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("McapSink").field("messages", &self.messages).finish_non_exhaustive()
    }
}

impl McapSink<AtomicFile> {
    /// Starts `path` under a temporary name beside it (see [`AtomicFile`]).
    pub fn create(path: &Path, scenario: Option<ScenarioFile<'_>>, opts: &McapOptions) -> io::Result<Self> {
        Self::new(AtomicFile::create(path)?, scenario, opts)
    }
}

impl<W: Destination> McapSink<W> {
    /// Writes the header, schemas and channels into `out`; `scenario` is attached when
    /// the run begins.
    pub fn new(out: W, scenario: Option<ScenarioFile<'_>>, opts: &McapOptions) -> io::Result<Self> {
        Self::with_backlog(out, scenario, opts, pipe::BACKLOG)
    }

    /// [`McapSink::new`] with the pipeline's backlog chosen (see `Pipe::start`); the tests
    /// use it to make the simulation thread or the writer thread build every chunk.
    pub(crate) fn with_backlog(
        out: W,
        scenario: Option<ScenarioFile<'_>>,
        opts: &McapOptions,
        backlog: usize,
    ) -> io::Result<Self> {
        let mut f = Writer::start(out, &format!("sedof {}", env!("CARGO_PKG_VERSION")))?;
        let ids = add_channels(&mut f, opts.encoding)?;
        // Up to 4 chunks wait between the threads: keep one chunk at most 64 MiB.
        let chunk_size = opts.chunk_size.clamp(1 << 10, 1 << 26) as usize;
        Ok(Self {
            opening: Some((f, ids)),
            attachment: scenario.map(|sf| (sf.name.to_string(), sf.bytes.to_vec())),
            pipe: None,
            batch: Batch::default(),
            chunk_size,
            backlog,
            opts: *opts,
            header: None,
            messages: 0,
            payload: 0,
            kept: None,
            scene: None,
        })
    }

    /// Messages handed to the file so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// JSON payload bytes of all messages (known once the file is finished).
    pub fn payload_bytes(&self) -> u64 {
        self.payload
    }

    /// What the destination handed back when the run was kept (`None` before `finish`,
    /// or when the run was not worth keeping).
    pub fn into_kept(self) -> Option<W::Kept> {
        self.kept
    }

    fn put(&mut self, item: Item, messages: u64) -> io::Result<Flow> {
        self.messages += messages;
        if self.batch.push(item, self.chunk_size, Sizes::of(self.opts.encoding)) {
            self.send_batch()?;
        }
        Ok(Flow::Continue)
    }

    /// Queues the current batch for the writer thread and starts an empty one.
    fn send_batch(&mut self) -> io::Result<()> {
        if self.batch.items.is_empty() {
            return Ok(());
        }
        let Some(pipe) = &mut self.pipe else { return Err(io::Error::other("MCAP writer not running")) };
        let next = pipe.fresh(self.batch.next_seq0());
        pipe.push(std::mem::replace(&mut self.batch, next))
    }

    /// Writes the `run` metadata and the summary section; returns the output.
    fn close(&mut self, report: &Report) -> io::Result<W> {
        self.send_batch()?;
        let pipe = self.pipe.take().ok_or_else(|| io::Error::other("MCAP writer not running"))?;
        let (mut f, payload) = pipe.finish()?;
        self.payload = payload;
        let header = self.header.as_ref().ok_or_else(|| io::Error::other("MCAP sink finished before it began"))?;
        let info = RunInfo {
            report,
            expected_samples: header.expected_samples,
            version: header.version,
            wall_time_s: self.opts.record_timing.then_some(report.wall_time_s),
        };
        let m = meta::run_record(&info);
        f.metadata(&m.name, &m.metadata)?;
        f.finish()
    }
}

/// The eight channels with their schemas in `encoding` (from the quantity table, the
/// `/run/info` fields and Foxglove's scene schema); returns their ids by slot.
fn add_channels<W: Write>(f: &mut Writer<W>, encoding: Encoding) -> io::Result<[u16; SLOTS]> {
    let mut ids = [0u16; SLOTS];
    for (i, ch) in channels::schemas(encoding).iter().enumerate() {
        ids[i] = f.channel(&ChannelDef {
            topic: ch.topic,
            schema_name: ch.schema_name,
            schema_encoding: encoding.schema_encoding(),
            schema: &ch.schema,
            message_encoding: encoding.name(),
            metadata: &ch.metadata,
        })?;
    }
    Ok(ids)
}

impl<W: Destination> Sink for McapSink<W> {
    fn begin(&mut self, run: &RunHeader) -> io::Result<()> {
        let (mut f, ids) = self.opening.take().ok_or_else(|| io::Error::other("MCAP sink began twice"))?;
        for m in meta::start_records(run) {
            f.metadata(&m.name, &m.metadata)?;
        }
        if let Some((name, bytes)) = self.attachment.take() {
            f.attachment(&name, "application/json", &bytes)?;
        }
        // Room for a chunk's records: the target size and the sample that crosses it.
        let pipe =
            Pipe::start(f, ids, self.opts.compression, self.opts.encoding, self.chunk_size + (64 << 10), self.backlog)?;
        self.batch = pipe.fresh([0; SLOTS]);
        self.pipe = Some(pipe);
        self.header = Some(run.clone());
        self.scene = Some(SceneSampling {
            stride: scene::stride(run.rate),
            mass: run.protocol == "inertial",
            width: None,
            seen: 0,
        });
        let _ = self.put(Item::Info(Box::new(run.clone())), 1)?;
        Ok(())
    }
    fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
        let flow = self.put(Item::Sample(*s), 4)?;
        if let Some(sc) = &mut self.scene {
            let k = sc.seen;
            sc.seen += 1;
            if k % sc.stride == 0 {
                let width = *sc.width.get_or_insert_with(|| Frame::width_for(s));
                let frame = Frame::of(s, sc.mass, width);
                return self.put(Item::Scene(frame), 1);
            }
        }
        Ok(flow)
    }
    fn step(&mut self, s: &StepRecord) -> io::Result<Flow> {
        self.put(Item::Step(*s), 1)
    }
    fn event(&mut self, e: &Event) -> io::Result<Flow> {
        self.put(Item::Event(e.clone()), 1)
    }
    fn finish(&mut self, report: &Report) -> io::Result<()> {
        if !report.worth_keeping() {
            // Stop the writer and drop the output (a temporary file disappears).
            self.pipe = None;
            self.opening = None;
            return Ok(());
        }
        let out = self.close(report)?;
        self.kept = Some(out.keep()?);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sedof_core::integrate::{self, Control};
    use sedof_core::problem::Problem;
    use std::io::Cursor;

    fn problem() -> Problem {
        let text = include_str!("../../../../bench/scenarios/quick-release-1s.json");
        let sc = sedof_core::scenario::Scenario::from_json(text).unwrap().with("duration", 0.25).unwrap();
        Problem::new(&sc).unwrap()
    }

    /// Runs `p` into a sink on `out`; `backlog` as in `Pipe::start` (`None`: the default).
    fn write<W: Destination>(
        p: &Problem,
        out: W,
        opts: &McapOptions,
        backlog: Option<usize>,
    ) -> (sedof_core::integrate::Report, Option<(W::Kept, u64)>) {
        let mut sink = McapSink::with_backlog(out, None, opts, backlog.unwrap_or(super::pipe::BACKLOG)).unwrap();
        let report = integrate::run(p, &mut sink, &Control::default());
        let payload = sink.payload_bytes();
        (report, sink.into_kept().map(|k| (k, payload)))
    }

    #[test]
    fn the_bytes_do_not_depend_on_which_thread_builds_the_chunks() {
        let p = problem();
        for compression in Compression::ALL {
            // Small chunks, so there are many and the queue fills.
            let opts =
                McapOptions { compression, chunk_size: 32 << 10, record_timing: false, encoding: Encoding::Json };
            let mut files = Vec::new();
            for backlog in [None, Some(1), Some(usize::MAX)] {
                let (report, r) = write(&p, Cursor::new(Vec::new()), &opts, backlog);
                assert!(report.outcome.is_ok());
                let (out, payload) = r.unwrap();
                files.push((out, payload));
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

    impl Destination for Slow {
        type Kept = Vec<u8>;
        fn keep(self) -> io::Result<Vec<u8>> {
            Ok(self.0)
        }
    }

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
        let p = problem();
        let opts = McapOptions {
            compression: Compression::Lz4,
            chunk_size: 16 << 10,
            record_timing: false,
            encoding: Encoding::Json,
        };
        // The queue's peak is read just before the run finishes.
        struct Peek<'a>(&'a mut McapSink<Slow>, usize);
        impl Sink for Peek<'_> {
            fn begin(&mut self, run: &RunHeader) -> io::Result<()> {
                self.0.begin(run)
            }
            fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
                self.0.sample(s)
            }
            fn step(&mut self, s: &StepRecord) -> io::Result<Flow> {
                self.0.step(s)
            }
            fn event(&mut self, e: &Event) -> io::Result<Flow> {
                self.0.event(e)
            }
            fn finish(&mut self, report: &Report) -> io::Result<()> {
                self.1 = self.0.pipe.as_ref().unwrap().peak();
                self.0.finish(report)
            }
        }
        let mut sink = McapSink::new(Slow(Vec::new()), None, &opts).unwrap();
        let mut peek = Peek(&mut sink, 0);
        let report = integrate::run(&p, &mut peek, &Control::default());
        assert!(report.outcome.is_ok());
        let peak = peek.1;
        let slow = sink.into_kept().unwrap();
        assert!(peak <= Pipe::<Writer<Slow>>::MAX_SLOTS, "queue grew to {peak}");
        let (_, fast) = write(&p, Cursor::new(Vec::new()), &opts, None);
        assert!(slow == fast.unwrap().0, "a slow disk changed the file");
    }

    /// Panics once `limit` bytes are written.
    struct Panics(usize);

    impl Destination for Panics {
        type Kept = ();
        fn keep(self) -> io::Result<()> {
            Ok(())
        }
    }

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
        let p = problem();
        for backlog in [None, Some(1), Some(usize::MAX)] {
            let opts = McapOptions {
                compression: Compression::Zstd,
                chunk_size: 4 << 10,
                record_timing: false,
                encoding: Encoding::Json,
            };
            let (tx, rx) = std::sync::mpsc::channel();
            let p = p.clone();
            std::thread::spawn(move || {
                let (report, r) = write(&p, Panics(100 << 10), &opts, backlog);
                let _ = tx.send((report.outcome.is_err(), r.is_none()));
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

    impl Destination for Full {
        type Kept = ();
        fn keep(self) -> io::Result<()> {
            Ok(())
        }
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
        let p = problem();
        for backlog in [None, Some(1), Some(usize::MAX)] {
            let opts = McapOptions {
                compression: Compression::Zstd,
                chunk_size: 32 << 10,
                record_timing: false,
                encoding: Encoding::Json,
            };
            let (report, r) = write(&p, Full { written: 0, limit: 200 << 10 }, &opts, backlog);
            // A failure while finishing (the last chunks, the summary) is the run's
            // outcome too: the sink's `finish` reports it.
            assert!(r.is_none(), "{backlog:?}: a failed file was kept");
            let err = match report.outcome {
                Err(sedof_core::integrate::RunError::Output(e)) => e.to_string(),
                other => panic!("{backlog:?}: the error was lost: {other:?}"),
            };
            assert!(err.contains("disk full"), "{backlog:?}: {err}");
        }
    }
}
