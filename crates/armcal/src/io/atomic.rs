//! Atomic writes: every output goes to a temporary file in its destination folder and
//! is renamed into place, so a reader never sees a half-written file and a failed
//! command leaves none behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::FileError;

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed to
/// disk, then renamed over the destination. On error nothing is left behind and an
/// existing file is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_all_atomic(&[(path, bytes)])
}

/// Writes several files together: every temporary file is written and flushed first
/// (any failure removes them all and leaves every destination untouched), then each is
/// renamed over its destination. A path given twice is refused.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<(), FileError> {
    let io = |path: &Path, source: std::io::Error| FileError::Io {
        path: path.to_path_buf(),
        source,
    };
    for (i, (p, _)) in files.iter().enumerate() {
        if files[..i].iter().any(|(q, _)| q == p) {
            return Err(io(
                p,
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "named for two outputs of one command"),
            ));
        }
    }
    let mut staged = Vec::with_capacity(files.len());
    for &(path, bytes) in files {
        staged.push(stage(path, bytes).map_err(|e| io(path, e))?);
    }
    for ((path, _), tmp) in files.iter().zip(staged) {
        tmp.persist(path).map_err(|e| io(path, e.error))?;
    }
    Ok(())
}

/// A flushed temporary file beside `path` holding `bytes`, with the destination's mode
/// (or 0644 for a new file); removed when dropped unpersisted.
pub(crate) fn stage(path: &Path, bytes: &[u8]) -> std::io::Result<tempfile::NamedTempFile> {
    let dir: PathBuf = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if path.is_dir() {
        return Err(std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"));
    }
    let mut tmp = tempfile::Builder::new()
        .prefix(".armcal-")
        .suffix(".tmp")
        .tempfile_in(&dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    // A temporary file is private (0600); give the result the destination's mode, or
    // the usual 0644 for a new file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path)
            .map(|m| m.permissions().mode() & 0o7777)
            .unwrap_or(0o644);
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(mode))?;
    }
    Ok(tmp)
}
