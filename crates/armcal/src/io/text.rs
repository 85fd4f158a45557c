//! Reading text files: UTF-8 (with or without a byte-order mark), positions (line,
//! column) for the messages, and TOML errors that name them.

use std::ops::Range;
use std::path::Path;

use crate::error::FileError;

/// Reads a file as UTF-8 text, dropping a leading byte-order mark.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    if path.is_dir() {
        let e = std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory, not a file");
        return Err(FileError::Io {
            path: path.to_path_buf(),
            source: e,
        });
    }
    let bytes = std::fs::read(path).map_err(|source| FileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode_text(&bytes, path)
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
