//! Running library work while Python stays responsive: the work runs on a
//! thread of its own; the calling thread, detached from the interpreter,
//! wakes every [`TICK`] to check for signals (Ctrl-C) and to report progress.
//! Python code (signal handlers, the progress callback) thus only ever runs on
//! the thread that called stochray, never on a render worker.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use crate::errors::to_py_err;

/// How often the waiting thread checks for Ctrl-C and reports progress: a
/// KeyboardInterrupt stops a render within this plus the samples in flight.
const TICK: Duration = Duration::from_millis(100);

/// Where the work stands, written by its threads and read by the waiter.
#[derive(Default)]
pub struct Progress {
    done: AtomicU64,
    total: AtomicU64,
}

impl Progress {
    /// Records that `done` of `total` units (pixels) are finished.
    pub fn report(&self, done: u64, total: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(done, Ordering::Relaxed);
    }

    fn call(&self, callback: &Bound<'_, PyAny>) -> PyResult<()> {
        let done = self.done.load(Ordering::Relaxed);
        let total = self.total.load(Ordering::Relaxed);
        callback.call1((done, total)).map(drop)
    }
}

/// Runs `work(cancel, progress)` to its end. When Ctrl-C arrives (a pending
/// signal handler raises) or `callback` raises, `cancel` is set, the work is
/// waited for (it stops within a tile), and that exception is raised.
/// `callback(done, total)` is called every tick and once at the end.
pub fn run_interruptible<T: Send>(
    py: Python<'_>,
    callback: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&AtomicBool, &Progress) -> stochray::Result<T> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let progress = Progress::default();
    let finished = Finished::default();
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            // Set even if the work panics, so the waiter never waits forever.
            let _done = SetOnDrop(&finished);
            work(&cancel, &progress)
        });
        let mut raised: Option<PyErr> = None;
        loop {
            if py.detach(|| finished.wait(TICK)) {
                break;
            }
            if raised.is_some() {
                continue;
            }
            let checked = py
                .check_signals()
                .and_then(|()| callback.map_or(Ok(()), |c| progress.call(c)));
            if let Err(e) = checked {
                cancel.store(true, Ordering::Relaxed);
                raised = Some(e);
            }
        }
        let result = worker
            .join()
            .map_err(|_| PyRuntimeError::new_err("stochray: the render panicked"))?;
        if let Some(e) = raised {
            return Err(e);
        }
        let value = result.map_err(to_py_err)?;
        if let Some(c) = callback {
            progress.call(c)?;
        }
        Ok(value)
    })
}

/// Whether the work has ended, and a way to wait for it.
#[derive(Default)]
struct Finished {
    done: Mutex<bool>,
    changed: Condvar,
}

impl Finished {
    fn set(&self) {
        *self.done.lock().unwrap_or_else(|e| e.into_inner()) = true;
        self.changed.notify_all();
    }

    /// True once the work has ended; waits at most `timeout` for it.
    fn wait(&self, timeout: Duration) -> bool {
        let done = self.done.lock().unwrap_or_else(|e| e.into_inner());
        let (done, _) = self
            .changed
            .wait_timeout_while(done, timeout, |done| !*done)
            .unwrap_or_else(|e| e.into_inner());
        *done
    }
}

struct SetOnDrop<'a>(&'a Finished);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.set();
    }
}
