//! Every file armcal writes goes through [`Outputs`]: the files of one run, committed
//! together and only once the whole result is known to be usable.
//!
//! - **Atomic.** A regular file is written to a temporary file beside its destination,
//!   flushed to disk and renamed over it, so a reader never sees a half-written file and
//!   a failed command leaves none behind (nor a temporary one).
//! - **Inputs kept.** A destination that is one of the run's inputs (the same file by
//!   its canonical path, or by device and inode for a hard link) is refused before
//!   anything is written: `identify --urdf-out` over the URDF its robot file reads,
//!   `-o` over `--data`.
//! - **Links followed, special files kept.** A symbolic link is followed to the file it
//!   names, which is replaced and the link kept. A destination that exists and is not a
//!   regular file (a FIFO, `/dev/null`, `/dev/stdout`, a terminal) is written in place,
//!   never replaced by a regular file.
//! - **One run's outputs together.** The renames of one commit happen while every
//!   destination folder is locked (`flock`, in path order, so two runs cannot deadlock):
//!   two runs writing the same pair of files leave both files from the same run.
//! - **Messages name the user's path,** never the temporary one.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::FileError;

/// The outputs of one run and the inputs they may not overwrite.
#[derive(Debug, Default)]
pub struct Outputs {
    inputs: Vec<PathBuf>,
    files: Vec<(PathBuf, Vec<u8>)>,
}

/// An input as given, its canonical path and its device and inode (when it exists).
type InputFile<'a> = (&'a PathBuf, Option<PathBuf>, Option<(u64, u64)>);

/// Where a destination's bytes go.
struct Target {
    /// The destination as given (for messages).
    given: PathBuf,
    /// The file a regular destination resolves to (symbolic links followed).
    real: PathBuf,
    /// An existing destination that is not a regular file: written in place.
    special: bool,
}

/// A destination that names the process's own standard output or error
/// (`/dev/stdout`, `/dev/fd/1`, `/proc/self/fd/1`, and 2 for stderr): written to that
/// stream, whatever it is (a terminal, a pipe, a file the shell redirected to).
fn standard_stream(path: &Path) -> Option<u8> {
    match path.to_str()? {
        "/dev/stdout" | "/dev/fd/1" | "/proc/self/fd/1" => Some(1),
        "/dev/stderr" | "/dev/fd/2" | "/proc/self/fd/2" => Some(2),
        _ => None,
    }
}

fn io_error(path: &Path, kind: std::io::ErrorKind, message: Option<&str>) -> FileError {
    let source = match message {
        Some(m) => std::io::Error::new(kind, m.to_string()),
        // The kind alone: the operating system's error may name the temporary file.
        None => {
            use std::io::ErrorKind as K;
            let what = match kind {
                K::NotFound => "its folder does not exist".to_string(),
                K::PermissionDenied => "permission denied: the folder or the file is not writable".to_string(),
                K::StorageFull => "no space left on the device".to_string(),
                K::ReadOnlyFilesystem => "the file system is read-only".to_string(),
                other => other.to_string(),
            };
            std::io::Error::new(kind, what)
        }
    };
    FileError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The identity of an existing file: its device and inode (Unix), for hard links.
#[cfg(unix)]
fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn identity(_path: &Path) -> Option<(u64, u64)> {
    None
}

/// The absolute path a destination names: canonical when it exists (links followed),
/// else its canonical folder joined with its name (a dangling link is followed to the
/// file it would create).
fn resolve(path: &Path) -> std::io::Result<PathBuf> {
    if let Ok(real) = std::fs::canonicalize(path) {
        return Ok(real);
    }
    let mut path = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::read_link(&path) {
            Ok(to) => {
                let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
                path = dir.join(to);
            }
            Err(_) => break,
        }
    }
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "names no file"))?
        .to_owned();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok(std::fs::canonicalize(dir)?.join(name))
}

impl Outputs {
    /// No outputs yet.
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Records a file the run reads: no output may be it.
    pub fn input(&mut self, path: &Path) -> &mut Outputs {
        self.inputs.push(path.to_path_buf());
        self
    }

    /// Records every input of `paths` ([`Outputs::input`]).
    pub fn inputs<'a>(&mut self, paths: impl IntoIterator<Item = &'a Path>) -> &mut Outputs {
        for p in paths {
            self.input(p);
        }
        self
    }

    /// Queues `bytes` for `path`.
    pub fn add(&mut self, path: &Path, bytes: impl Into<Vec<u8>>) -> &mut Outputs {
        self.files.push((path.to_path_buf(), bytes.into()));
        self
    }

    /// True when nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Writes every queued file (module docs): all are checked first (an input, a path
    /// given twice, a folder, a missing folder), then every regular file is staged, then
    /// they are renamed into place together and special files written in place. On an
    /// error before the renames no destination is touched.
    pub fn commit(self) -> Result<(), FileError> {
        let targets = self.targets()?;
        let mut staged = Vec::with_capacity(targets.len());
        for (t, (_, bytes)) in targets.iter().zip(&self.files) {
            if t.special {
                staged.push(None);
            } else {
                let tmp = stage(&t.real, bytes).map_err(|e| io_error(&t.given, e.kind(), None))?;
                staged.push(Some(tmp));
            }
        }
        let _locks = lock_folders(&targets);
        for ((t, (_, bytes)), tmp) in targets.iter().zip(&self.files).zip(staged) {
            match tmp {
                Some(tmp) => {
                    tmp.persist(&t.real)
                        .map_err(|e| io_error(&t.given, e.error.kind(), None))?;
                }
                None => write_in_place(&t.given, bytes).map_err(|e| io_error(&t.given, e.kind(), None))?,
            }
        }
        Ok(())
    }

    /// The destinations resolved and checked against the inputs and each other.
    fn targets(&self) -> Result<Vec<Target>, FileError> {
        let inputs: Vec<InputFile<'_>> = self
            .inputs
            .iter()
            .map(|p| (p, std::fs::canonicalize(p).ok(), identity(p)))
            .collect();
        let mut targets: Vec<Target> = Vec::with_capacity(self.files.len());
        for (given, _) in &self.files {
            let meta = std::fs::metadata(given).ok();
            if meta.as_ref().is_some_and(|m| m.is_dir()) {
                return Err(io_error(
                    given,
                    std::io::ErrorKind::IsADirectory,
                    Some("is a directory"),
                ));
            }
            // Under /dev and /proc nothing is replaced: a device, or a process's file.
            let special = meta.as_ref().is_some_and(|m| !m.is_file())
                || standard_stream(given).is_some()
                || given.starts_with("/dev/")
                || given.starts_with("/proc/");
            let real = if special {
                given.clone()
            } else {
                resolve(given).map_err(|e| io_error(given, e.kind(), None))?
            };
            let id = identity(given);
            for (input, canonical, input_id) in &inputs {
                let same_path = canonical.as_ref() == Some(&real);
                let same_file = id.is_some() && id == *input_id;
                if !special && (same_path || same_file) {
                    return Err(FileError::OutputIsInput {
                        path: given.clone(),
                        input: (*input).clone(),
                    });
                }
            }
            if targets.iter().any(|t| t.real == real && !(special && t.special)) {
                return Err(io_error(
                    given,
                    std::io::ErrorKind::InvalidInput,
                    Some("named for two outputs of one command"),
                ));
            }
            targets.push(Target {
                given: given.clone(),
                real,
                special,
            });
        }
        Ok(targets)
    }
}

/// Locks the folders of the regular destinations, each once, in path order (the order
/// makes two runs that share folders unable to deadlock). A folder that cannot be
/// locked (a file system without `flock`) is written unlocked.
fn lock_folders(targets: &[Target]) -> Vec<File> {
    let mut folders: Vec<&Path> = targets
        .iter()
        .filter(|t| !t.special)
        .filter_map(|t| t.real.parent())
        .collect();
    folders.sort();
    folders.dedup();
    folders
        .into_iter()
        .filter_map(|d| {
            let f = File::open(d).ok()?;
            f.lock().ok()?;
            Some(f)
        })
        .collect()
}

/// Writes a special file (a FIFO, a device) in place: opened for writing, never
/// created, replaced or truncated; the process's own stdout or stderr is written to
/// that stream.
fn write_in_place(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    match standard_stream(path) {
        Some(1) => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes)?;
            return out.flush();
        }
        Some(_) => {
            let mut err = std::io::stderr().lock();
            err.write_all(bytes)?;
            return err.flush();
        }
        None => {}
    }
    let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
    f.write_all(bytes)?;
    f.flush()
}

/// Writes `bytes` to `path` ([`Outputs`], with no inputs to keep).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_all_atomic(&[(path, bytes)])
}

/// Writes several files together ([`Outputs`], with no inputs to keep). A path given
/// twice is refused.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<(), FileError> {
    let mut out = Outputs::new();
    for &(p, b) in files {
        out.add(p, b);
    }
    out.commit()
}

/// A flushed temporary file beside `path` holding `bytes`, with the destination's mode
/// (or 0644 for a new file); removed when dropped unpersisted.
fn stage(path: &Path, bytes: &[u8]) -> std::io::Result<tempfile::NamedTempFile> {
    let dir: PathBuf = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_input_is_never_an_output_by_any_name() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("robot.urdf");
        std::fs::write(&input, "<robot/>").unwrap();
        let link = dir.path().join("link.urdf");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        let hard = dir.path().join("hard.urdf");
        std::fs::hard_link(&input, &hard).unwrap();
        let dotted = dir.path().join(".").join("robot.urdf");
        for dest in [&input, &link, &hard, &dotted] {
            let mut out = Outputs::new();
            out.input(&input).add(dest, "x");
            assert!(
                matches!(out.commit(), Err(FileError::OutputIsInput { .. })),
                "{}",
                dest.display()
            );
            assert_eq!(std::fs::read_to_string(&input).unwrap(), "<robot/>");
        }
    }

    #[test]
    fn a_link_is_followed_and_kept() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.csv");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
    }

    #[test]
    fn a_device_is_written_in_place() {
        write_atomic(Path::new("/dev/null"), b"nothing").unwrap();
        let meta = std::fs::metadata("/dev/null").unwrap();
        use std::os::unix::fs::FileTypeExt;
        assert!(meta.file_type().is_char_device());
    }

    #[test]
    fn errors_name_the_users_path() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no-such-folder").join("out.csv");
        let e = write_atomic(&missing, b"x").unwrap_err().to_string();
        assert!(e.contains("no-such-folder/out.csv") && !e.contains(".armcal-"), "{e}");
    }
}
