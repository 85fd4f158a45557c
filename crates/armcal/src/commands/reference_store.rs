//! The reference designs kept between runs: a [`ReferenceStore`] in files, one per key,
//! in the user's cache folder (`$ARMCAL_CACHE_DIR`, else `$XDG_CACHE_HOME/armcal`, else
//! `~/.cache/armcal`; `ARMCAL_CACHE_DIR=off` turns it off).
//!
//! The D-efficiency of a box plan is measured against an approximate design over 1000
//! random poses of the box (`commands::efficiency`), which takes most of `evaluate`'s
//! time and depends on the robot alone. Its weights are kept under a key hashed from the
//! candidates' factors bit for bit, so a changed robot file, URDF, σ or seed never
//! reads another's; the numbers are the same with or without the store. A file holds
//! `armcal reference 1 <count>` and then each weight's 64 bits in hexadecimal, one per
//! line (exact); a file that does not read so is ignored. Files are written to a
//! temporary file in the folder and renamed, so that two runs at once never see half a
//! file; any failure to read or write only means computing the design again.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::design::options::ReferenceStore;

/// The first word of a store file, and its format's version.
const MAGIC: &str = "armcal reference 1";

/// The most weights a store file may hold (a pool of 10⁶ candidates).
const MOST: usize = 1_000_000;

/// A [`ReferenceStore`] in a folder of files (module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileStore {
    dir: PathBuf,
}

impl FileStore {
    /// The store in `dir` (created when first written to).
    pub fn at(dir: impl Into<PathBuf>) -> FileStore {
        FileStore { dir: dir.into() }
    }

    /// The user's store (module docs), or `None` when `ARMCAL_CACHE_DIR` is `off` (or
    /// empty) or no folder is known.
    pub fn user() -> Option<FileStore> {
        let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
        if let Some(dir) = std::env::var_os("ARMCAL_CACHE_DIR") {
            return (!dir.is_empty() && dir != "off").then(|| FileStore::at(dir));
        }
        let base = var("XDG_CACHE_HOME")
            .map(PathBuf::from)
            .or_else(|| var("HOME").map(|h| Path::new(&h).join(".cache")))?;
        Some(FileStore::at(base.join("armcal")))
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path(&self, key: u128) -> PathBuf {
        self.dir.join(format!("reference-{key:032x}.txt"))
    }

    fn write(&self, key: u128, weights: &[f64]) -> std::io::Result<()> {
        std::fs::create_dir_all(&self.dir)?;
        let mut text = String::with_capacity(20 * (weights.len() + 1));
        text.push_str(&format!("{MAGIC} {}\n", weights.len()));
        for w in weights {
            text.push_str(&format!("{:016x}\n", w.to_bits()));
        }
        let mut tmp = tempfile::Builder::new()
            .prefix(".armcal-")
            .suffix(".tmp")
            .tempfile_in(&self.dir)?;
        tmp.write_all(text.as_bytes())?;
        tmp.persist(self.path(key)).map_err(|e| e.error)?;
        Ok(())
    }
}

/// The weights of a store file's text, or `None` when it is not one.
fn parse(text: &str) -> Option<Vec<f64>> {
    let mut lines = text.lines();
    let count: usize = lines.next()?.strip_prefix(MAGIC)?.trim().parse().ok()?;
    if count > MOST {
        return None;
    }
    let mut weights = Vec::with_capacity(count);
    for line in lines {
        if line.len() != 16 {
            return None;
        }
        weights.push(f64::from_bits(u64::from_str_radix(line, 16).ok()?));
    }
    (weights.len() == count && weights.iter().all(|w| w.is_finite() && *w >= 0.0)).then_some(weights)
}

impl ReferenceStore for FileStore {
    fn load(&self, key: u128) -> Option<Vec<f64>> {
        let path = self.path(key);
        // A file larger than the most weights can fill is not a store file.
        let size = std::fs::metadata(&path).ok()?.len();
        if size > (MOST as u64 + 1) * 17 + 64 {
            return None;
        }
        parse(&std::fs::read_to_string(path).ok()?)
    }

    fn save(&self, key: u128, weights: &[f64]) {
        if weights.len() <= MOST {
            let _ = self.write(key, weights);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Weights read back bit for bit; another key, a damaged file or a wrong count
    /// read as nothing.
    #[test]
    fn weights_read_back_exactly_and_damage_reads_as_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let store = FileStore::at(dir.path().join("cache"));
        let w = vec![0.1, 1.0 / 3.0, 0.0, 5e-324, 0.5666666666666667];
        store.save(7, &w);
        let back = store.load(7).unwrap();
        assert_eq!(
            back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            w.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(store.load(8), None);
        let path = store.path(7);
        let text = std::fs::read_to_string(&path).unwrap();
        for bad in [
            text.replacen("reference 1 5", "reference 1 6", 1),
            text.replacen("reference 1", "reference 2", 1),
            text[..text.len() - 5].to_string(),
            text.replace("3fb999999999999a", "zzzzzzzzzzzzzzzz"),
            text.replace("3fb999999999999a", "fff0000000000000"),
        ] {
            std::fs::write(&path, bad).unwrap();
            assert_eq!(store.load(7), None);
        }
        // No temporary file is left behind.
        let names: Vec<String> = std::fs::read_dir(store.dir())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, [format!("reference-{:032x}.txt", 7)]);
    }
}
