//! The chunks between the simulation thread and the writer thread.
//!
//! Full batches (see [`super::batch`]) enter a queue in file order. Building a chunk
//! (encoding its messages as JSON, then sealing it: CRC and compression) is the work.
//! The writer thread builds the oldest open batch and writes the front chunk as soon as
//! it is built; the simulation thread, when it finds the writer two batches behind,
//! builds the newest open batch itself, and at the end of the run helps with whatever is
//! left. So both cores encode and compress while the run lasts and neither waits for the
//! other at its end. Chunks are written strictly in queue order, and building does not
//! depend on the thread (see [`super::chunk`]), so the file is the same whoever built
//! what.

use super::batch::Batch;
use super::chunk::{ChunkBuf, Packer, SLOTS};
use super::encode::Encoders;
use super::options::{Compression, Encoding};
use super::writer::RecordWriter;
use std::collections::VecDeque;
use std::io;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;

/// Open batches in the queue at which the simulation thread builds one itself.
pub(crate) const BACKLOG: usize = 2;

/// Most batches and chunks in the queue: at this many the simulation thread helps or
/// waits, so memory stays bounded when the disk is slower than the run (a few MiB).
const MAX_SLOTS: usize = 4;

enum Slot {
    /// Waiting to be built.
    Open(Batch),
    /// Being built by one of the threads.
    Sealing,
    /// Built and sealed, waiting to be written.
    Sealed(ChunkBuf),
}

/// What a thread needs to build chunks: the file's channel ids, the compression, and its
/// own encoders and compressor.
struct Builder {
    ids: [u16; SLOTS],
    compression: Compression,
    enc: Encoders,
    packer: Packer,
}

impl Builder {
    fn new(ids: [u16; SLOTS], compression: Compression, encoding: Encoding) -> Self {
        Builder { ids, compression, enc: Encoders::new(encoding), packer: Packer::default() }
    }

    /// Encodes and seals `batch` into `chunk`; returns the payload bytes.
    fn build(&mut self, batch: &Batch, chunk: &mut ChunkBuf) -> io::Result<u64> {
        let payload = batch.build(&self.ids, &mut self.enc, chunk);
        chunk.seal(self.compression, &mut self.packer)?;
        Ok(payload)
    }
}

#[derive(Default)]
struct State {
    /// The queue in file order; `slots[0]` has sequence number `front`.
    slots: VecDeque<Slot>,
    front: u64,
    /// No more chunks will come.
    closed: bool,
    /// Stop without writing what is left (the sink was dropped on an error path).
    abandon: bool,
    /// The writer's first error; once set, chunks are dropped unwritten.
    failed: Option<io::Error>,
    /// Emptied chunks and batches for reuse.
    free: Vec<ChunkBuf>,
    free_batches: Vec<Batch>,
    /// JSON payload bytes of the chunks built so far.
    payload: u64,
    /// Longest the queue has been.
    peak: usize,
}

impl State {
    fn open_count(&self) -> usize {
        self.slots.iter().filter(|s| matches!(s, Slot::Open(_))).count()
    }

    /// Takes an open batch (the oldest or the newest), marks its slot and hands out an
    /// empty chunk to build it into.
    fn take_open(&mut self, newest: bool, capacity: usize) -> Option<Job> {
        let n = self.slots.len();
        let pick = |i: usize| if newest { n - 1 - i } else { i };
        let i = (0..n).map(pick).find(|&i| matches!(self.slots[i], Slot::Open(_)))?;
        let Slot::Open(batch) = std::mem::replace(&mut self.slots[i], Slot::Sealing) else { unreachable!() };
        let chunk = self.free.pop().unwrap_or_else(|| ChunkBuf::with_capacity(capacity));
        Some(Job { seq: self.front + i as u64, batch, chunk })
    }

    /// Puts a chunk built by either thread into its slot and keeps its batch for reuse.
    fn put_built(&mut self, job: Job, result: io::Result<u64>) {
        let i = (job.seq - self.front) as usize;
        self.slots[i] = Slot::Sealed(job.chunk);
        if self.free_batches.len() < MAX_SLOTS {
            self.free_batches.push(job.batch);
        }
        match result {
            Ok(p) => self.payload += p,
            Err(e) => {
                self.failed.get_or_insert(e);
            }
        }
    }
}

/// A batch taken out of the queue to be built.
struct Job {
    seq: u64,
    batch: Batch,
    chunk: ChunkBuf,
}

struct Shared {
    state: Mutex<State>,
    changed: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding the lock leaves plain data behind; carry on with it.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The simulation thread's end of the pipeline.
pub(crate) struct Pipe<F: RecordWriter + Send + 'static> {
    shared: Arc<Shared>,
    worker: Option<JoinHandle<(F, io::Result<()>)>>,
    builder: Builder,
    capacity: usize,
    /// Open batches at which this thread builds one itself ([`BACKLOG`] in every sink;
    /// 1 or `usize::MAX` make one thread build everything).
    backlog: usize,
}

impl<F: RecordWriter + Send + 'static> Pipe<F> {
    /// Starts the writer thread on `file`; chunks get `capacity` bytes of room, and this
    /// thread builds a batch itself once `backlog` open batches wait (1: always; a huge
    /// number: only when the queue is full).
    pub fn start(
        file: F,
        ids: [u16; SLOTS],
        compression: Compression,
        encoding: Encoding,
        capacity: usize,
        backlog: usize,
    ) -> io::Result<Self> {
        let shared = Arc::new(Shared { state: Mutex::new(State::default()), changed: Condvar::new() });
        let s = shared.clone();
        let worker = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || writer(file, &s, Builder::new(ids, compression, encoding), capacity))?;
        let builder = Builder::new(ids, compression, encoding);
        Ok(Pipe { shared, worker: Some(worker), builder, capacity, backlog })
    }

    /// An empty batch (a reused one when there is one), starting at sequence numbers
    /// `seq0`.
    pub fn fresh(&self, seq0: [u32; SLOTS]) -> Batch {
        let mut b = self.shared.lock().free_batches.pop().unwrap_or_default();
        b.reset(seq0);
        b
    }

    /// Queues a full batch; builds one here if the writer is behind.
    pub fn push(&mut self, batch: Batch) -> io::Result<()> {
        let mut st = self.shared.lock();
        loop {
            if let Some(e) = &st.failed {
                return Err(io::Error::new(e.kind(), e.to_string()));
            }
            if st.slots.len() < MAX_SLOTS {
                break;
            }
            // Full: build an open batch if there is one, else wait for the writer.
            match st.take_open(true, self.capacity) {
                Some(job) => {
                    drop(st);
                    self.build_here(job);
                    st = self.shared.lock();
                }
                None => st = self.shared.changed.wait(st).unwrap_or_else(|e| e.into_inner()),
            }
        }
        st.slots.push_back(Slot::Open(batch));
        st.peak = st.peak.max(st.slots.len());
        let behind = st.open_count() >= self.backlog;
        let job = if behind { st.take_open(true, self.capacity) } else { None };
        drop(st);
        self.shared.changed.notify_all();
        if let Some(job) = job {
            self.build_here(job);
        }
        Ok(())
    }

    fn build_here(&mut self, mut job: Job) {
        let r = self.builder.build(&job.batch, &mut job.chunk);
        self.shared.lock().put_built(job, r);
        self.shared.changed.notify_all();
    }

    /// Builds whatever is still open (beside the writer), waits for the writer to write
    /// everything, and returns the file and the JSON payload bytes of all chunks.
    pub fn finish(mut self) -> io::Result<(F, u64)> {
        loop {
            let job = {
                let mut st = self.shared.lock();
                if st.failed.is_some() {
                    break;
                }
                st.take_open(true, self.capacity)
            };
            match job {
                Some(job) => self.build_here(job),
                None => break,
            }
        }
        self.shared.lock().closed = true;
        self.shared.changed.notify_all();
        let (f, r) = self.join();
        r?;
        let payload = self.shared.lock().payload;
        Ok((f.ok_or_else(|| io::Error::other("MCAP writer thread stopped"))?, payload))
    }

    /// Longest the queue has been so far.
    #[cfg(test)]
    pub fn peak(&self) -> usize {
        self.shared.lock().peak
    }

    /// The queue bound.
    #[cfg(test)]
    pub const MAX_SLOTS: usize = MAX_SLOTS;

    fn join(&mut self) -> (Option<F>, io::Result<()>) {
        match self.worker.take() {
            Some(h) => match h.join() {
                Ok((f, r)) => (Some(f), r),
                Err(_) => (None, Err(io::Error::other("MCAP writer thread panicked"))),
            },
            None => (None, Ok(())),
        }
    }
}

impl<F: RecordWriter + Send + 'static> Drop for Pipe<F> {
    /// Without [`Pipe::finish`] (an error path) the writer stops at once, leaving the rest
    /// unwritten; the file itself is the caller's to discard.
    fn drop(&mut self) {
        if self.worker.is_some() {
            {
                let mut st = self.shared.lock();
                st.closed = true;
                st.abandon = true;
            }
            self.shared.changed.notify_all();
            let _ = self.join();
        }
    }
}

/// The writer thread: writes built chunks from the front, builds the oldest open batch
/// otherwise, and sleeps when neither is possible. Ends when the queue is closed and
/// empty (or abandoned); returns the file and its first error.
fn writer<F: RecordWriter>(mut file: F, shared: &Shared, mut builder: Builder, capacity: usize) -> (F, io::Result<()>) {
    // If this thread panics (a `Write` that panics, say), the guard marks the pipe as
    // failed on the way out, so a simulation thread waiting for room wakes up and stops.
    let _guard = PanicGuard(shared);
    let mut st = shared.lock();
    loop {
        if st.abandon {
            return (file, Ok(()));
        }
        // After an error nothing more is written: drop what is queued instead of building it.
        if st.failed.is_some() && matches!(st.slots.front(), Some(Slot::Open(_))) {
            let Some(Slot::Open(batch)) = st.slots.pop_front() else { unreachable!() };
            st.front += 1;
            if st.free_batches.len() < MAX_SLOTS {
                st.free_batches.push(batch);
            }
            shared.changed.notify_all();
            continue;
        }
        if matches!(st.slots.front(), Some(Slot::Sealed(_))) {
            let Some(Slot::Sealed(mut c)) = st.slots.pop_front() else { unreachable!() };
            st.front += 1;
            let failed = st.failed.is_some();
            drop(st);
            let r = if failed { Ok(()) } else { file.chunk(&c) };
            c.clear();
            st = shared.lock();
            if let Err(e) = r {
                st.failed.get_or_insert(e);
            }
            if st.free.len() < MAX_SLOTS {
                st.free.push(c);
            }
            // The simulation thread may be waiting for room.
            shared.changed.notify_all();
            continue;
        }
        if let Some(mut job) = st.failed.is_none().then(|| st.take_open(false, capacity)).flatten() {
            drop(st);
            let r = builder.build(&job.batch, &mut job.chunk);
            st = shared.lock();
            st.put_built(job, r);
            continue;
        }
        if st.closed && st.slots.is_empty() {
            let r = match st.failed.take() {
                Some(e) => Err(e),
                None => Ok(()),
            };
            return (file, r);
        }
        st = shared.changed.wait(st).unwrap_or_else(|e| e.into_inner());
    }
}

/// Marks the pipe failed if the writer thread unwinds.
struct PanicGuard<'a>(&'a Shared);

impl Drop for PanicGuard<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let mut st = self.0.lock();
            st.failed.get_or_insert_with(|| io::Error::other("MCAP writer thread panicked"));
            st.abandon = true;
            drop(st);
            self.0.changed.notify_all();
        }
    }
}
