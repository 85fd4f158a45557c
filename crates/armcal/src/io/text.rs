//! Reading text files: UTF-8 (with or without a byte-order mark), positions (line,
//! column) for the messages, and TOML errors that name them.

use std::io::Read;
use std::ops::Range;
use std::path::Path;

use crate::error::FileError;
use crate::limits::{MAX_TABLE_BYTES, MAX_TEXT_BYTES};

/// Reads a robot, errors or URDF file as UTF-8 text, dropping a leading byte-order
/// mark: a regular file of at most [`MAX_TEXT_BYTES`] ([`read_bounded`]).
pub fn read_text(path: &Path) -> Result<String, FileError> {
    read_bounded(path, MAX_TEXT_BYTES)
}

/// Reads a plan, measurement or targets CSV as UTF-8 text: a regular file, or a pipe
/// (`--data <(…)`, a FIFO another program writes), of at most [`MAX_TABLE_BYTES`]
/// ([`read_bounded`]; a pipe is read until it ends or passes the limit).
pub fn read_table_text(path: &Path) -> Result<String, FileError> {
    read_limited(path, MAX_TABLE_BYTES, true)
}

/// Reads a file of at most `max` bytes as UTF-8 text. Only a regular file is read
/// (symbolic links followed): a FIFO would block, a device (`/dev/zero`) would stream
/// without end. The size is checked before reading, and the read itself stops past
/// `max`, so a file that grows meanwhile cannot exhaust memory either.
pub fn read_bounded(path: &Path, max: u64) -> Result<String, FileError> {
    read_limited(path, max, false)
}

fn read_limited(path: &Path, max: u64, pipes: bool) -> Result<String, FileError> {
    let io = |source| FileError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        let e = std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory, not a file");
        return Err(io(e));
    }
    if !(meta.is_file() || (pipes && is_fifo(&meta))) {
        return Err(FileError::NotRegular {
            path: path.to_path_buf(),
            kind: special_kind(&meta),
        });
    }
    let too_large = |bytes| FileError::TooLarge {
        path: path.to_path_buf(),
        bytes,
        max,
    };
    if meta.len() > max {
        return Err(too_large(meta.len()));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::with_capacity(meta.len().min(max) as usize);
    file.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(too_large(bytes.len() as u64));
    }
    decode_text(&bytes, path)
}

fn is_fifo(meta: &std::fs::Metadata) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        meta.file_type().is_fifo()
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        false
    }
}

/// What a path that is not a regular file is, for messages.
pub(crate) fn special_kind(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if meta.is_dir() {
        "a directory"
    } else {
        "a special file"
    }
}

/// Decodes file bytes as UTF-8 text, dropping a leading byte-order mark; an invalid
/// byte is reported with its line.
pub fn decode_text(bytes: &[u8], path: &Path) -> Result<String, FileError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.to_owned()),
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            Err(FileError::NotUtf8 {
                path: path.to_path_buf(),
                line,
            })
        }
    }
}

pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = 1 + before.matches('\n').count();
    let col = 1 + before.rfind('\n').map_or(offset, |i| offset - i - 1);
    (line, col)
}

pub(crate) fn toml_error(path: &Path, text: &str, e: ::toml::de::Error, field: Option<String>) -> FileError {
    let span = e.span();
    let (line, column) = span.clone().map_or((1, 1), |s| line_col(text, s.start));
    let mut message = e.message().trim().to_string();
    if message == "duplicate key" {
        // Name the key: the error's span covers it.
        if let Some(key) = span.and_then(|s| text.get(s)).map(|k| k.trim().trim_matches('"')) {
            message = format!("duplicate key `{key}`");
        }
    }
    if let Some(field) = field.filter(|f| !f.is_empty() && f != ".") {
        message = format!("`{field}`: {message}");
    }
    FileError::Toml {
        path: path.to_path_buf(),
        line,
        column,
        message,
    }
}

/// Deserializes TOML text; a type error names the key (`lengths`, `noise.covariance`)
/// besides the line and column.
pub(crate) fn from_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, FileError> {
    let de = ::toml::Deserializer::parse(text).map_err(|e| toml_error(path, text, e, None))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        // toml's Spanned wrapper adds a private segment to the path: drop it.
        let field: Vec<String> = e
            .path()
            .to_string()
            .split('.')
            .filter(|p| !p.starts_with("$__"))
            .map(str::to_string)
            .collect();
        let field = field.join(".");
        toml_error(path, text, e.into_inner(), Some(field))
    })
}

pub(crate) fn at(path: &Path, text: &str, span: Range<usize>, message: String) -> FileError {
    let (line, column) = line_col(text, span.start);
    FileError::Toml {
        path: path.to_path_buf(),
        line,
        column,
        message,
    }
}

/// Exactly N numbers in a TOML array: deserialised from a list of any length, so that a
/// list of another length is an error naming the length (`[x, y, z]` read as two
/// numbers would otherwise lose the third without a word).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Exact<const N: usize>(pub [f64; N]);

impl<'de, const N: usize> serde::Deserialize<'de> for Exact<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        let found = v.len();
        v.try_into()
            .map(Exact)
            .map_err(|_| serde::de::Error::custom(format!("expected a list of {N} numbers, found {found}")))
    }
}
