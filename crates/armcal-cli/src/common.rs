//! Shared pieces of the commands: argument resolution, output, exit codes.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use armcal::error::{DataError, FileError};
use armcal::{Arm, Error};

/// Exit code of an error: 2 for bad input or usage, 1 for an unusable result, 130 for
/// an interruption (128 + SIGINT, the shell convention).
pub fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if let Some(Error::Cancelled) = cause.downcast_ref::<Error>() {
            return 130;
        }
        if let Some(err) = cause.downcast_ref::<Error>() {
            return if err.is_input_error() { 2 } else { 1 };
        }
        if cause.downcast_ref::<FileError>().is_some() || cause.downcast_ref::<DataError>().is_some() {
            return 2;
        }
    }
    2
}

/// The process-wide cancel flag, set by Ctrl-C (SIGINT) once the handler is installed.
pub fn cancel_flag() -> &'static std::sync::atomic::AtomicBool {
    static FLAG: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        // If a handler cannot be installed the default action (terminate) remains, which
        // is still safe: outputs are only ever written by an atomic rename.
        let _ = ctrlc::set_handler(|| FLAG.store(true, std::sync::atomic::Ordering::SeqCst));
    });
    &FLAG
}

/// Reads the robot file given by --robot.
pub fn robot(path: &Path) -> Result<Arm> {
    Ok(armcal::io::read_robot(path).map_err(Error::from)?)
}

/// The measurement sigma: --sigma if given, else the robot's. `allow_zero` admits 0
/// (noise-free synthesis).
pub fn sigma(arg: Option<f64>, arm: &Arm, allow_zero: bool) -> Result<f64> {
    let from_noise = arm.noise().map(|nm| nm.covariance[0][0].sqrt());
    let s = arg
        .or(arm.sigma())
        .or(from_noise)
        .ok_or(Error::Data(DataError::NoSigma))?;
    let ok = s.is_finite() && (s > 0.0 || (allow_zero && s == 0.0));
    if !ok {
        return Err(Error::Data(DataError::BadSigma { value: s }).into());
    }
    Ok(s)
}

/// Writes a command's file result atomically, or to stdout when no path is given.
pub fn emit(output: Option<&PathBuf>, text: &str) -> Result<()> {
    match output {
        Some(p) => armcal::io::write_atomic(p, text.as_bytes())
            .map_err(Error::from)
            .with_context(|| format!("writing {}", p.display()))?,
        None => {
            let mut out = std::io::stdout().lock();
            // A closed pipe (e.g. `| head`) is not an error worth a message.
            let _ = out.write_all(text.as_bytes());
        }
    }
    Ok(())
}

/// Prints a JSON value on stdout.
pub fn print_json(v: &serde_json::Value) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// Degrees of a radian slice.
pub fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|r| r.to_degrees()).collect()
}

/// A JSON number, or null when not finite.
pub fn num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}
