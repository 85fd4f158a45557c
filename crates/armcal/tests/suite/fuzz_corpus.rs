//! Every input the fuzzers saved (`fuzz/corpus/<target>/`) replayed through the fuzz
//! targets' bodies (`fuzz/harness.rs`): an input that once found a panic, or reached new
//! code, is checked on every change without the fuzzer's toolchain. Long fuzzing runs:
//! `fuzz/run.sh SECONDS`.

use std::path::PathBuf;

#[path = "../../../../fuzz/harness.rs"]
#[allow(dead_code)]
mod harness;

fn replay(target: &str, body: fn(&[u8]) -> bool) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{} holds no inputs", dir.display());
    let mut through = 0;
    for f in &files {
        let data = std::fs::read(f).expect("a corpus file");
        match std::panic::catch_unwind(|| body(&data)) {
            Ok(all_the_way) => through += usize::from(all_the_way),
            Err(_) => panic!("{target}: the input {} panics", f.display()),
        }
    }
    assert!(
        through > 0,
        "{target}: none of {} inputs is read all the way",
        files.len()
    );
    eprintln!("{target}: {through} of {} inputs read all the way", files.len());
}

#[test]
fn robot_toml() {
    replay("robot_toml", harness::robot_toml);
}

#[test]
fn errors_toml() {
    replay("errors_toml", harness::errors_toml);
}

#[test]
fn plan_csv() {
    replay("plan_csv", harness::plan_csv);
}

#[test]
fn measurements_csv() {
    replay("measurements_csv", harness::measurements_csv);
}

#[test]
fn identify_pipeline() {
    replay("identify_pipeline", harness::identify_pipeline);
}

#[test]
fn urdf_chain() {
    replay("urdf_chain", harness::urdf_chain);
}

#[test]
fn urdf_nesting() {
    replay("urdf_nesting", harness::urdf_nesting);
}

#[test]
fn spatial_robot() {
    replay("spatial_robot", harness::spatial_robot);
}
