//! Running problems off the interpreter: the runs go on Rust worker threads
//! (`pool.rs`) with the GIL released, while the calling thread waits in slices of
//! [`POLL`] and asks Python whether a signal arrived (`PyErr_CheckSignals`). On Ctrl-C
//! the runs are cancelled through [`Control::cancel`], which the driver checks after
//! every accepted step (they end within one step), and the signal's exception
//! (`KeyboardInterrupt`) is raised.
//!
//! Several scenarios share `threads` runners that take the next one in input order, set
//! up its problem, run it and build its summary; each result lands in its scenario's
//! slot, so the results come back in input order and each is the run one
//! `integrate::run` of that problem gives on its own.
//!
//! With a progress reporter, the waiting thread passes it the count of finished runs at
//! each wake (every [`POLL`] at most), so a bar costs nothing on the runners.

use crate::pool;
use crate::recorder::Recorder;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use sedof_core::integrate::{self, Control, Report};
use sedof_core::problem::{Problem, SetupError};
use sedof_core::scenario::Scenario;
use serde_json::Value;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::Duration;

/// How often the waiting thread looks for signals.
pub const POLL: Duration = Duration::from_millis(20);

/// One finished run.
pub struct Done {
    /// What the sink kept.
    pub recorder: Recorder,
    /// The run's report.
    pub report: Report,
    /// Its summary (`sedof run --json`), built on the worker.
    pub summary: Value,
}

/// What became of one scenario: its run, or why it could not be set up.
pub type Outcome = Result<Done, SetupError>;

/// Sends a note when dropped (when its runner ends, also by a panic).
struct EndGuard(mpsc::Sender<()>);

impl Drop for EndGuard {
    fn drop(&mut self) {
        let _ = self.0.send(());
    }
}

/// Sets up and runs every scenario on `threads` runners (GIL released: the problems are
/// set up and the summaries built on the workers too); results in input order.
///
/// Each runner puts its results straight into their slots and tells the calling thread
/// only when it has no more work: the calling thread sleeps until then (waking every
/// [`POLL`] for signals), instead of waking, taking the GIL and giving it back once per
/// run, which cost a context switch per run and took CPU from the runners on a machine
/// with as many cores as runners.
pub fn execute(
    py: Python<'_>,
    scenarios: Vec<Arc<Scenario>>,
    keep: bool,
    threads: usize,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<Outcome>> {
    let scenarios = Arc::new(scenarios);
    let n = scenarios.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    let runners = threads.clamp(1, n);
    let cancel = Arc::new(AtomicBool::new(false));
    let next = Arc::new(AtomicUsize::new(0));
    let finished = Arc::new(AtomicUsize::new(0));
    let slots: Arc<Mutex<Vec<Option<Outcome>>>> = Arc::new(Mutex::new((0..n).map(|_| None).collect()));
    let (tx, rx) = mpsc::channel::<()>();
    let jobs = (0..runners)
        .map(|_| {
            let (scenarios, cancel, next, slots, finished, guard) = (
                scenarios.clone(),
                cancel.clone(),
                next.clone(),
                slots.clone(),
                finished.clone(),
                EndGuard(tx.clone()),
            );
            Box::new(move || {
                let control = Control { cancel: Some(cancel) };
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= scenarios.len() || control.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed)) {
                        break;
                    }
                    let outcome = Problem::new(&scenarios[i]).map(|problem| {
                        let mut recorder = Recorder::new(keep);
                        let report = integrate::run(&problem, &mut recorder, &control);
                        let summary =
                            sedof_core::summary::summary(&scenarios[i], &problem, &report, report.wall_time_s);
                        Done { recorder, report, summary }
                    });
                    slots.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(outcome);
                    finished.fetch_add(1, Ordering::Relaxed);
                }
                drop(guard);
            }) as Box<dyn FnOnce() + Send>
        })
        .collect();
    drop(tx);
    pool::submit(jobs).map_err(|e| PyRuntimeError::new_err(format!("cannot start run threads: {e}")))?;
    let mut ended = 0;
    let mut rx = rx;
    let report = |done: usize| -> PyResult<()> {
        match progress {
            Some(p) => p.call1((done, n)).map(drop),
            None => Ok(()),
        }
    };
    report(0).inspect_err(|_| cancel.store(true, Ordering::SeqCst))?;
    while ended < runners {
        let (back, msg) = py.detach(move || {
            let msg = rx.recv_timeout(POLL);
            (rx, msg)
        });
        rx = back;
        match msg {
            Ok(()) => ended += 1,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::SeqCst);
                    return Err(e);
                }
            }
        }
        // A reporter that raises stops the batch as Ctrl-C does.
        report(finished.load(Ordering::Relaxed)).inspect_err(|_| cancel.store(true, Ordering::SeqCst))?;
    }
    let slots = std::mem::take(&mut *slots.lock().unwrap_or_else(|e| e.into_inner()));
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
