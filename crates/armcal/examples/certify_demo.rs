//! Prints the plan and certificate for the paper's 4-link arm with ±60° limits.
use armcal::design::{design, DesignOptions};
use armcal::{PlanarArm, PlanarArmSpec};
fn main() {
    let d = 60f64.to_radians();
    let pi = std::f64::consts::PI;
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0, 100.0],
        joint_min: Some(vec![-pi, -d, -d, -d]),
        joint_max: Some(vec![pi, d, d, d]),
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let t = std::time::Instant::now();
    let r = design(&arm, 20, &DesignOptions::default()).unwrap();
    println!(
        "{:?} eff {} cert {:?} in {:?}",
        r.method,
        r.d_efficiency,
        r.certificate,
        t.elapsed()
    );
    for q in r.plan.poses() {
        println!("{:?}", q.iter().map(|a| a.to_degrees().round()).collect::<Vec<_>>());
    }
}
