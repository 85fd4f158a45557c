//! The library's typed errors as Python exceptions, with the CLI's messages.
//!
//! | library | CLI exit | Python |
//! |---|---|---|
//! | a file the OS refuses | 2 | the matching `OSError` (`FileNotFoundError`, …) |
//! | any other bad input ([`armcal::Error::is_input_error`]) | 2 | [`InputError`] (a `ValueError`) |
//! | a result that is not usable | 1 | [`UnusableResultError`] |
//! | Ctrl-C ([`armcal::Error::Cancelled`]) | 130 | `KeyboardInterrupt` |

use armcal::error::FileError;
use armcal::Error;
use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyIsADirectoryError, PyKeyboardInterrupt, PyOSError, PyPermissionError,
    PyRuntimeError, PyValueError,
};
use pyo3::PyErr;

pyo3::create_exception!(
    armcal,
    InputError,
    PyValueError,
    "Bad input: a file, an array or an argument is wrong (the CLI exits 2). The message says what and where."
);
pyo3::create_exception!(
    armcal,
    UnusableResultError,
    PyRuntimeError,
    "The input was valid but the result is not usable (the CLI exits 1): a plan that is not identifiable, an identification that did not converge, an unreachable target."
);

/// The message of an error and its sources, each once (a source whose text the message
/// already holds is not repeated): the CLI's message, without its `armcal: error:`.
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        cause = c.source();
    }
    msg
}

/// The Python exception of a library error.
pub fn to_py(e: Error) -> PyErr {
    let msg = message(&e);
    match &e {
        Error::Cancelled => PyKeyboardInterrupt::new_err(msg),
        Error::File(FileError::Io { source, .. }) => match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
            std::io::ErrorKind::AlreadyExists => PyFileExistsError::new_err(msg),
            std::io::ErrorKind::IsADirectory => PyIsADirectoryError::new_err(msg),
            _ => PyOSError::new_err(msg),
        },
        e if e.is_input_error() => InputError::new_err(msg),
        _ => UnusableResultError::new_err(msg),
    }
}

/// An [`InputError`] with a message.
pub fn input(msg: impl Into<String>) -> PyErr {
    InputError::new_err(msg.into())
}

/// Converts library results.
pub trait IntoPy<T> {
    /// The value, or the Python exception of the error.
    fn py(self) -> pyo3::PyResult<T>;
}

impl<T, E: Into<Error>> IntoPy<T> for Result<T, E> {
    fn py(self) -> pyo3::PyResult<T> {
        self.map_err(|e| to_py(e.into()))
    }
}
