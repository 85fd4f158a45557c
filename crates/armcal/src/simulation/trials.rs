//! The one Monte Carlo loop: N trials in fixed chunks of [`CHUNK`] run in parallel
//! (rayon), each chunk with its own sums and scratch, merged in chunk order. Trial t
//! draws from its own stream, so the result does not depend on the thread count or the
//! schedule. A cancel flag, polled per chunk, stops the run with [`Error::Cancelled`].

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result};

/// Trials per parallel work unit (fixed, so that sums are added in the same order
/// whatever the thread count).
pub const CHUNK: usize = 512;

/// Runs trials 0..`trials`: `state` makes a chunk's sums and scratch, `trial(state, t)`
/// runs trial t, and `merge(acc, state)` folds the chunks' states into `init` in chunk
/// order. `progress` is called with the number of trials each finished chunk ran.
pub fn run_trials<St: Send, Acc>(
    trials: usize,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
    state: impl Fn() -> St + Sync,
    trial: impl Fn(&mut St, usize) + Sync,
    merge: impl Fn(Acc, &St) -> Acc,
    init: Acc,
) -> Result<Acc> {
    let chunks: Vec<(usize, usize)> = (0..trials)
        .step_by(CHUNK)
        .map(|s| (s, (s + CHUNK).min(trials)))
        .collect();
    let partial: Vec<Option<St>> = chunks
        .par_iter()
        .map(|&(a, b)| {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            let mut st = state();
            for t in a..b {
                trial(&mut st, t);
            }
            progress(b - a);
            Some(st)
        })
        .collect();
    let mut acc = init;
    for p in &partial {
        match p {
            Some(s) => acc = merge(acc, s),
            None => return Err(Error::Cancelled),
        }
    }
    Ok(acc)
}
