//! A problem reading or writing a file: every variant names the file.

use std::path::PathBuf;

use crate::error::arm::ArmError;
use crate::error::data::DataError;
use crate::error::planar_chain::NotPlanar;

/// A problem reading or writing a file. Every variant names the file; parse errors also
/// name the line and the field.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The operating system refused (missing file, directory, permissions).
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The path is not a regular file (a FIFO, a device, a socket): armcal reads only
    /// regular files, which cannot block or stream without end.
    #[error("{path}: is {kind}, not a regular file; give the path of a file")]
    NotRegular {
        /// The path.
        path: PathBuf,
        /// What it is ("a FIFO", "a character device", …).
        kind: &'static str,
    },
    /// The file is larger than armcal reads (docs/formats.md "Limits").
    #[error("{path}: {bytes} bytes; armcal reads files of at most {max} bytes here")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size (or the bytes read before the limit was passed).
        bytes: u64,
        /// The limit.
        max: u64,
    },
    /// An output path names a file the same command reads.
    #[error("{path}: is also the input {input}; writing it would destroy the input: give another output path")]
    OutputIsInput {
        /// The output as given.
        path: PathBuf,
        /// The input it aliases, as given.
        input: PathBuf,
    },
    /// The file is not valid UTF-8.
    #[error("{path}:{line}: the file is not valid UTF-8 text")]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
    },
    /// A TOML syntax or schema error.
    #[error("{path}:{line}:{column}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// The 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A planar robot was asked for, and the file describes a spatial one.
    #[error(
        "{path}: a spatial robot ({reason}), not the planar arm of model (1); the commands and `armcal.Arm.from_toml` take it as it is"
    )]
    Spatial {
        /// The robot file.
        path: PathBuf,
        /// Which condition of model (1) its chain fails.
        reason: NotPlanar,
    },
    /// The TOML parsed but a value is not acceptable.
    #[error("{path}: {source}")]
    Arm {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: ArmError,
    },
    /// The CSV has no header row.
    #[error("{path}: the file is empty; expected a header row `{expected}`")]
    MissingHeader {
        /// The file.
        path: PathBuf,
        /// What is expected.
        expected: String,
    },
    /// The CSV header is not the one expected.
    #[error("{path}:{line}: header `{found}` does not match the expected `{expected}`")]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// What was found.
        found: String,
        /// What is expected.
        expected: String,
    },
    /// A column of armcal's table that the file's header or the column map does not
    /// give.
    #[error("{path}:{line}: column `{name}` {what}")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the header (or of the first row).
        line: usize,
        /// armcal's column (`q3`, `x1`) or the map's key.
        name: String,
        /// What is wrong, and what to give.
        what: String,
    },
    /// A CSV row has the wrong number of fields.
    #[error("{path}:{line}: {found} fields, expected {expected} ({header})")]
    RowWidth {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// What was found.
        found: usize,
        /// What is expected.
        expected: usize,
        /// The expected header.
        header: String,
    },
    /// A CSV field is not a finite number.
    #[error("{path}:{line}: column {column} (`{field}`): {problem}")]
    BadField {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// The 1-based column.
        column: usize,
        /// The field (file key, column or vector) at fault.
        field: String,
        /// What is wrong with the field.
        problem: String,
    },
    /// The data rows are fine but the content does not fit the arm.
    #[error("{path}: {source}")]
    Data {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: DataError,
    },
    /// The URDF does not describe a usable serial chain.
    #[error("{path}:{line}: {source}")]
    Urdf {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the element at fault (1 when none is known).
        line: usize,
        /// What is wrong.
        #[source]
        source: crate::error::urdf::UrdfError,
    },
    /// The CSV library reported a structural error.
    #[error("{path}:{line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// The parser's message.
        message: String,
    },
}
