//! Worker threads that outlive a call: starting a thread costs about 100 µs on these
//! machines, more than a short run itself, while handing a job to a waiting thread and
//! its result back costs about 5 µs. The pool starts threads on demand (as many as the
//! largest `threads` asked for so far) and keeps them waiting for jobs; a job that
//! panics ends only itself.

//!
//! A pool does not survive `fork`: the child has only the thread that forked, so the
//! pool's workers are gone while its count says they exist, and the child's jobs would
//! wait forever (`multiprocessing` with the fork start method after any run). The pool
//! therefore remembers the process that made it, and a call in another process (a forked
//! child) makes a new pool there; the parent's is left alone (never dropped in the child:
//! its queue's lock may be held by a parent thread that the child does not have).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};

type Job = Box<dyn FnOnce() + Send + 'static>;

struct Pool {
    jobs: Mutex<Sender<Job>>,
    queue: Arc<Mutex<Receiver<Job>>>,
    workers: Mutex<usize>,
}

/// The pool and the process it belongs to.
static POOL: Mutex<Option<(u32, &'static Pool)>> = Mutex::new(None);

/// This process's pool (a new one in a forked child).
fn pool() -> &'static Pool {
    let pid = std::process::id();
    // A forked child inherits this lock as it was: it is held only for these few lines,
    // never while a job runs, and Python forks with the GIL held, which every caller
    // holds here, so no other thread of the parent can be inside.
    let mut slot = POOL.lock().unwrap_or_else(|e| e.into_inner());
    match *slot {
        Some((owner, p)) if owner == pid => p,
        _ => {
            let (tx, rx) = channel::<Job>();
            // Leaked on purpose: a pool lives as long as its process.
            let p: &'static Pool = Box::leak(Box::new(Pool {
                jobs: Mutex::new(tx),
                queue: Arc::new(Mutex::new(rx)),
                workers: Mutex::new(0),
            }));
            *slot = Some((pid, p));
            p
        }
    }
}
/// Makes sure at least `n` workers exist.
fn grow(p: &'static Pool, n: usize) -> std::io::Result<()> {
    let mut workers = p.workers.lock().unwrap_or_else(|e| e.into_inner());
    while *workers < n {
        let queue = p.queue.clone();
        std::thread::Builder::new().name(format!("sedof-run-{}", *workers)).spawn(move || loop {
            let job = {
                let rx = queue.lock().unwrap_or_else(|e| e.into_inner());
                rx.recv()
            };
            match job {
                Ok(job) => {
                    let _ = catch_unwind(AssertUnwindSafe(job));
                }
                Err(_) => return,
            }
        })?;
        *workers += 1;
    }
    Ok(())
}

/// Runs each job on a worker (at least `jobs.len()` workers exist afterwards).
pub fn submit(jobs: Vec<Job>) -> std::io::Result<()> {
    let p = pool();
    grow(p, jobs.len())?;
    let tx = p.jobs.lock().unwrap_or_else(|e| e.into_inner());
    for job in jobs {
        tx.send(job).map_err(|_| std::io::Error::other("the worker pool is gone"))?;
    }
    Ok(())
}
