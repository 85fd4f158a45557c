//! Reading text files: UTF-8 (with or without a byte-order mark), and positions
//! (line, column) for the messages.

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
