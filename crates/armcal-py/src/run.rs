//! Long computations without the GIL, interruptible by Ctrl-C.
//!
//! The work runs on a scoped worker thread with the GIL released; the calling thread
//! waits for it and, every 50 ms, takes the GIL back to run Python's signal handlers
//! (`Python::check_signals`). A `KeyboardInterrupt` raises the library's cancel flag,
//! which the Monte Carlo and the certificate poll; the worker then returns
//! [`armcal::Error::Cancelled`] promptly and the interrupt propagates.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

/// Runs `work(cancel)` with the GIL released, polling for Ctrl-C.
pub fn interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    let cancel = AtomicBool::new(false);
    let (result, interrupt) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            let cancel = &cancel;
            s.spawn(move || {
                // The receiver outlives the scope's threads; a send cannot fail.
                let _ = tx.send(work(cancel));
            });
            let mut interrupt = None;
            loop {
                match rx.recv_timeout(Duration::from_millis(50)) {
                    Ok(r) => return (Some(r), interrupt),
                    Err(mpsc::RecvTimeoutError::Disconnected) => return (None, interrupt),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if interrupt.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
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
    result.ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("the computation panicked (a bug in armcal)"))
}
