//! Long computations without the GIL, interruptible by Ctrl-C.
//!
//! The work runs on a scoped worker thread with the GIL released; the calling thread
//! waits for it and, every 50 ms, takes the GIL back to run Python's signal handlers
//! (`Python::check_signals`). A `KeyboardInterrupt` raises the library's cancel flag,
//! which the Monte Carlo and the certificate poll; the worker then returns
//! [`armcal::Error::Cancelled`] promptly and the interrupt propagates.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

/// Runs `work(cancel)` with the GIL released, polling for Ctrl-C.
pub fn interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    with_progress(py, None, |cancel, _| work(cancel))
}

/// How far a computation is: `done` of `total` units, set by the worker.
#[derive(Default)]
pub struct Progress {
    /// Units done.
    pub done: AtomicU64,
    /// Units in all.
    pub total: AtomicU64,
}

/// [`interruptible`], calling `callback(done, total)` from the calling thread, with the
/// GIL taken for the call alone, whenever the worker's [`Progress`] has moved (at most
/// every 50 ms), and once at the end. An exception from the callback (a
/// `KeyboardInterrupt`, or any other) stops the work like Ctrl-C and propagates.
pub fn with_progress<T, F>(py: Python<'_>, callback: Option<&Bound<'_, PyAny>>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool, &Progress) -> T + Send,
{
    let callback = callback.filter(|c| !c.is_none()).map(|c| c.clone().unbind());
    let progress = Progress::default();
    // The last (done, total) reported, packed as done·2³²+total (the poll loop alone
    // reads and writes it).
    let last = AtomicU64::new(u64::MAX);
    let report = |progress: &Progress| -> PyResult<()> {
        let Some(cb) = &callback else { return Ok(()) };
        let now = (
            progress.done.load(Ordering::Relaxed),
            progress.total.load(Ordering::Relaxed),
        );
        let packed = (now.0 << 32) | (now.1 & 0xffff_ffff);
        if last.swap(packed, Ordering::Relaxed) == packed {
            return Ok(());
        }
        Python::attach(|py| cb.bind(py).call1(now).map(|_| ()))
    };
    let cancel = AtomicBool::new(false);
    let (result, interrupt) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            let cancel = &cancel;
            let progress = &progress;
            s.spawn(move || {
                // The receiver outlives the scope's threads; a send cannot fail.
                let _ = tx.send(work(cancel, progress));
            });
            let mut interrupt = None;
            loop {
                match rx.recv_timeout(Duration::from_millis(50)) {
                    Ok(r) => return (Some(r), interrupt),
                    Err(mpsc::RecvTimeoutError::Disconnected) => return (None, interrupt),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if interrupt.is_none() {
                            let checked = Python::attach(|py| py.check_signals()).and_then(|_| report(progress));
                            if let Err(e) = checked {
                                cancel.store(true, Ordering::SeqCst);
                                interrupt = Some(e);
                            }
                        }
                    }
                }
            }
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    if result.is_some() {
        let total = progress.total.load(Ordering::Relaxed);
        progress.done.store(total, Ordering::Relaxed);
        report(&progress)?;
    }
    result.ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("the computation panicked (a bug in armcal)"))
}
