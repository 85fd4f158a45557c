//! The whole study in one call.

use std::sync::atomic::AtomicBool;

use crate::error::Result;

use crate::study::errata::*;
use crate::study::figures::*;
use crate::study::results::*;
use crate::study::tables::*;

/// Runs the whole study.
pub fn run(opts: &StudyOptions, progress: &(dyn Fn(usize) + Sync), cancel: &AtomicBool) -> Result<Study> {
    if opts.trials < 2 || opts.fig2_trials < 2 || opts.fig1_plans == 0 || opts.fig2_random_plans == 0 {
        return Err(crate::error::OptionsError::OutOfRange {
            name: "trials",
            value: opts.trials as f64,
            requirement: "at least 2 trials and 1 plan",
        }
        .into());
    }
    let table2 = table2(20);
    let table3 = table3(opts, progress, cancel)?;
    let fig1 = fig1(opts);
    let fig2 = fig2(opts, cancel)?;
    let minimum_experiments = minimum_experiments()?;
    let errata = errata(&table3, &minimum_experiments);
    Ok(Study {
        trials: opts.trials,
        seed: opts.seed,
        table2,
        table3,
        fig1,
        fig2,
        minimum_experiments,
        errata,
    })
}
