//! Running problems off the interpreter: the runs go on Rust worker threads
//! (`pool.rs`) with the GIL released, while the calling thread waits in slices of
//! [`POLL`] and asks Python whether a signal arrived (`PyErr_CheckSignals`). On Ctrl-C
//! the runs are cancelled through [`Control::cancel`], which the driver checks after
//! every accepted step (they end within one step), and the signal's exception
//! (`KeyboardInterrupt`) is raised.
//!
//! Several problems share `threads` runners that take the next problem in input order;
//! each result lands in its problem's slot, so the results come back in input order and
//! each is the run one `integrate::run` of that problem gives on its own.

use crate::pool;
use crate::recorder::Recorder;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use sedof_core::integrate::{self, Control, Report};
use sedof_core::problem::Problem;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

/// How often the waiting thread looks for signals.
pub const POLL: Duration = Duration::from_millis(20);

/// One finished run.
pub struct Done {
    /// What the sink kept.
    pub recorder: Recorder,
    /// The run's report.
    pub report: Report,
}

/// What a runner reports.
enum Message {
    /// Problem `i` was run.
    Ran(usize, Done),
    /// A runner has no more work (or its job panicked).
    Ended,
}

/// Sends `Ended` when dropped, also when the runner panics.
struct EndGuard(mpsc::Sender<Message>);

impl Drop for EndGuard {
    fn drop(&mut self) {
        let _ = self.0.send(Message::Ended);
    }
}

/// Runs every problem on `threads` runners (GIL released); results in input order.
pub fn execute(py: Python<'_>, problems: &Arc<Vec<Problem>>, keep: bool, threads: usize) -> PyResult<Vec<Done>> {
    let n = problems.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    let runners = threads.clamp(1, n);
    let cancel = Arc::new(AtomicBool::new(false));
    let next = Arc::new(AtomicUsize::new(0));
    let (tx, rx) = mpsc::channel::<Message>();
    let jobs = (0..runners)
        .map(|_| {
            let (problems, cancel, next, guard) =
                (problems.clone(), cancel.clone(), next.clone(), EndGuard(tx.clone()));
            Box::new(move || {
                let control = Control { cancel: Some(cancel) };
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= problems.len() || control.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed)) {
                        break;
                    }
                    let mut recorder = Recorder::new(keep);
                    let report = integrate::run(&problems[i], &mut recorder, &control);
                    if guard.0.send(Message::Ran(i, Done { recorder, report })).is_err() {
                        break;
                    }
                }
                drop(guard);
            }) as Box<dyn FnOnce() + Send>
        })
        .collect();
    drop(tx);
    pool::submit(jobs).map_err(|e| PyRuntimeError::new_err(format!("cannot start run threads: {e}")))?;
    let mut slots: Vec<Option<Done>> = (0..n).map(|_| None).collect();
    let (mut got, mut ended) = (0, 0);
    let mut rx = rx;
    while got < n && ended < runners {
        let (back, msg) = py.detach(move || {
            let msg = rx.recv_timeout(POLL);
            (rx, msg)
        });
        rx = back;
        match msg {
            Ok(Message::Ran(i, done)) => {
                slots[i] = Some(done);
                got += 1;
            }
            Ok(Message::Ended) => ended += 1,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::SeqCst);
                    return Err(e);
                }
            }
        }
    }
    slots
        .into_iter()
        .map(|d| d.ok_or_else(|| PyRuntimeError::new_err("a run did not finish (its thread ended early)")))
        .collect()
}

/// Runs `job` on a worker (GIL released) and waits for its value, polling for signals;
/// on Ctrl-C `cancel` is set (the job is expected to watch it and end soon) and the
/// signal's exception is raised.
pub fn offload<T: Send + 'static>(
    py: Python<'_>,
    cancel: Arc<AtomicBool>,
    job: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = mpsc::channel::<T>();
    pool::submit(vec![Box::new(move || {
        let _ = tx.send(job());
    })])
    .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    let mut rx = rx;
    loop {
        let (back, msg) = py.detach(move || {
            let msg = rx.recv_timeout(POLL);
            (rx, msg)
        });
        rx = back;
        match msg {
            Ok(v) => return Ok(v),
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err("the worker thread ended without a result"))
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::SeqCst);
                    return Err(e);
                }
            }
        }
    }
}
