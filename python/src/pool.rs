//! Worker threads that outlive a call: starting a thread costs about 100 µs on these
//! machines, more than a short run itself, while handing a job to a waiting thread and
//! its result back costs about 5 µs. The pool starts threads on demand (as many as the
//! largest `threads` asked for so far) and keeps them waiting for jobs; a job that
//! panics ends only itself.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex, OnceLock};

type Job = Box<dyn FnOnce() + Send + 'static>;

struct Pool {
    jobs: Mutex<Sender<Job>>,
    queue: Arc<Mutex<Receiver<Job>>>,
    workers: Mutex<usize>,
}

fn pool() -> &'static Pool {
    static POOL: OnceLock<Pool> = OnceLock::new();
    POOL.get_or_init(|| {
        let (tx, rx) = channel::<Job>();
        Pool { jobs: Mutex::new(tx), queue: Arc::new(Mutex::new(rx)), workers: Mutex::new(0) }
    })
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
