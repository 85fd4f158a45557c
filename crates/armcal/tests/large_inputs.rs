//! Large inputs are streamed (issue 24, problem 20): `identify` and `evaluate` of a
//! spatial arm need memory that grows with the number of poses m only by the data
//! itself, not by the m·d × p stacked Jacobian (whose 3·27 doubles per pose of a UR5
//! are 648 bytes, nine times a pose's 72 bytes of data). A counting allocator measures
//! the peak heap of each command at two sizes, and the test bounds the growth per pose;
//! and a cancel flag set beforehand stops both at once.
//!
//! Speed is the benchmark `benches/large.rs`'s, not this test's.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use armcal::commands::{EvaluateRequest, IdentifyRequest, SynthRequest};
use armcal::{Error, Plan, Robot};
use rand::{Rng, SeedableRng};

struct Counting;

static NOW: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = NOW.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        NOW.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The peak heap above the current one while `f` runs.
fn peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = NOW.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed) - base)
}

fn ur5() -> Robot {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    armcal::io::read_robot_file(&examples.join("ur5.toml")).unwrap()
}

fn plan(m: usize) -> Plan {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| {
            (0..6)
                .map(|_| rng.random_range(-160.0..160.0f64).to_radians())
                .collect()
        })
        .collect();
    Plan::from_rows(6, &rows).unwrap()
}

#[test]
fn identify_and_evaluate_grow_by_the_data_alone() {
    let robot = ur5();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let truth = armcal::io::read_errors_file(&examples.join("ur5-errors.toml"), &robot).unwrap();
    // What a first call computes once per robot (the warnings' reference design) is
    // not growth: both commands run once before anything is measured.
    let small = plan(100);
    let warm = armcal::commands::synth(&robot, &small, &truth, &SynthRequest::default())
        .unwrap()
        .data;
    assert!(armcal::commands::identify(&robot, &warm, &IdentifyRequest::default()).is_ok());
    assert!(armcal::commands::evaluate(&robot, &small, &EvaluateRequest::default()).is_ok());
    let mut peaks = vec![];
    for m in [6_000, 18_000] {
        let plan = plan(m);
        let data = armcal::commands::synth(&robot, &plan, &truth, &SynthRequest::default())
            .unwrap()
            .data;
        let (fit, identify) = peak_during(|| armcal::commands::identify(&robot, &data, &IdentifyRequest::default()));
        assert!(fit.is_ok());
        let (doc, evaluate) = peak_during(|| armcal::commands::evaluate(&robot, &plan, &EvaluateRequest::default()));
        assert!(doc.is_ok());
        peaks.push((m, identify, evaluate));
    }
    let (m0, i0, e0) = peaks[0];
    let (m1, i1, e1) = peaks[1];
    let per_pose = |a: usize, b: usize| (b.saturating_sub(a)) as f64 / (m1 - m0) as f64;
    // A pose's data is 9 doubles (72 bytes); its CSV line about 170 bytes. Three times
    // the file's size is about 500 bytes per pose; the stacked Jacobian alone was 648.
    let (gi, ge) = (per_pose(i0, i1), per_pose(e0, e1));
    eprintln!("bytes per pose: identify {gi:.0}, evaluate {ge:.0} ({peaks:?})");
    assert!(gi < 500.0, "identify grows by {gi:.0} bytes per pose ({peaks:?})");
    assert!(ge < 500.0, "evaluate grows by {ge:.0} bytes per pose ({peaks:?})");
}

#[test]
fn a_set_cancel_flag_stops_identify_and_evaluate() {
    let robot = ur5();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let truth = armcal::io::read_errors_file(&examples.join("ur5-errors.toml"), &robot).unwrap();
    let plan = plan(5_000);
    let data = armcal::commands::synth(&robot, &plan, &truth, &SynthRequest::default())
        .unwrap()
        .data;
    let cancel = AtomicBool::new(true);
    let r = armcal::commands::identify_with(&robot, &data, &IdentifyRequest::default(), &cancel);
    assert!(matches!(r, Err(Error::Cancelled)));
    let r = armcal::commands::evaluate_with(&robot, &plan, &EvaluateRequest::default(), &cancel);
    assert!(matches!(r, Err(Error::Cancelled)));
}
