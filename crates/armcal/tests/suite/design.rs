//! Plan design: closed forms with efficiency 1, the exchange, the certificate.

use crate::common;

use armcal::design::{self, certify, design, DesignOptions, PlanMethod};
use armcal::information::planar::criteria::{table1_sums, Criterion};
use armcal::information::Information;
use armcal::model::planar::feasible::Feasible;
use armcal::{PlanarArm, PlanarArmSpec, Region};
use proptest::prelude::*;

fn limited_arm(lengths: &[f64], deg: f64) -> PlanarArm {
    let n = lengths.len();
    let mut lo = vec![-deg.to_radians(); n];
    let mut hi = vec![deg.to_radians(); n];
    lo[0] = -std::f64::consts::PI;
    hi[0] = std::f64::consts::PI;
    PlanarArm::new(PlanarArmSpec {
        lengths: lengths.to_vec(),
        joint_min: Some(lo),
        joint_max: Some(hi),
        ..PlanarArmSpec::default()
    })
    .unwrap()
}

#[test]
fn fourier_plans_have_efficiency_one_for_n_up_to_20_and_m_from_n_to_3n() {
    for n in 1..=20usize {
        let lengths: Vec<f64> = (0..n).map(|k| 100.0 + 10.0 * k as f64).collect();
        for base in [false, true] {
            let arm = PlanarArm::new(PlanarArmSpec {
                lengths: lengths.clone(),
                base_offset: base,
                ..PlanarArmSpec::default()
            })
            .unwrap();
            let pc = arm.complex_params();
            for m in pc..=3 * n.max(pc) {
                let plan = design::fourier(&arm, m, 1).unwrap();
                let info = Information::new(&arm, &plan);
                assert!(
                    info.max_offdiag() <= 1e-12,
                    "n={n} m={m} base={base}: {}",
                    info.max_offdiag()
                );
                assert!((info.d_efficiency() - 1.0).abs() <= 1e-12);
            }
        }
    }
}

#[test]
fn two_level_plans_have_efficiency_one() {
    for n in 1..=8usize {
        let lengths: Vec<f64> = (0..n).map(|k| 300.0 - 20.0 * k as f64).collect();
        let arm = limited_arm(&lengths, 90.0);
        let (m0, _) = design::two_level_fraction(n).unwrap();
        for m in [m0, 2 * m0, 1usize << (n - 1)] {
            if m < n || m % m0 != 0 {
                continue;
            }
            let plan = design::two_level(&arm, m).unwrap();
            plan.check(&arm).unwrap();
            let info = Information::new(&arm, &plan);
            assert!(info.max_offdiag() <= 1e-12, "n={n} m={m}");
            for q in plan.poses() {
                for a in &q[1..] {
                    assert!((a.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
                }
            }
        }
    }
    // docs/theory.md §4: n = 4 has a balanced fraction of 4 poses.
    assert_eq!(design::two_level_fraction(4).unwrap().0, 4);
    assert_eq!(design::two_level_fraction(8).unwrap().0, 8);
    assert_eq!(design::two_level_fraction(2).unwrap().0, 2);
}

#[test]
fn table_1_conditions_hold_for_closed_forms() {
    let arm = common::paper_arm(4);
    for plan in [
        design::fourier(&arm, 20, 1).unwrap(),
        design::two_level(&limited_arm(arm.lengths(), 90.0), 8).unwrap(),
    ] {
        let sums = table1_sums(&plan);
        assert_eq!(sums.len(), 6);
        for s in sums {
            assert!(s.cos_sum.abs() < 1e-12 && s.sin_sum.abs() < 1e-12, "{s:?}");
        }
    }
}

#[test]
fn optimize_reaches_efficiency_one_when_limits_allow() {
    let arm = limited_arm(&[260.0, 180.0, 120.0, 100.0], 100.0);
    for seed in [1, 2, 3] {
        let opts = DesignOptions {
            method: PlanMethod::Optimize,
            seed,
            starts: 4,
            certify: false,
            ..Default::default()
        };
        let d = design(&arm, 12, &opts).unwrap();
        assert!(d.d_efficiency >= 0.999, "seed {seed}: {}", d.d_efficiency);
        d.plan.check(&arm).unwrap();
    }
}

#[test]
fn paper_arm_with_60_degree_limits_is_certified_and_beats_random_plans() {
    let arm = limited_arm(&[260.0, 180.0, 120.0, 100.0], 60.0);
    assert_eq!(design::efficiency_limitations(&arm).len(), 3);
    let opts = DesignOptions {
        method: PlanMethod::Auto,
        seed: 7,
        ..Default::default()
    };
    let d = design(&arm, 20, &opts).unwrap();
    assert_eq!(d.method, PlanMethod::Optimize);
    d.plan.check(&arm).unwrap();
    let cert = d.certificate.as_ref().unwrap();
    assert!(cert.lower_bound >= 0.98, "certified {cert:?}, eff {}", d.d_efficiency);
    assert!(cert.lower_bound <= 1.0);
    let mut best_random: f64 = 0.0;
    for s in 0..1000 {
        let p = design::random_plan(&arm, 20, s).unwrap();
        best_random = best_random.max(Information::new(&arm, &p).d_efficiency());
    }
    assert!(
        d.d_efficiency > best_random,
        "{} vs random {best_random}",
        d.d_efficiency
    );
}

#[test]
fn certificate_is_one_for_closed_forms_and_below_for_random_plans() {
    let arm = common::paper_arm(3);
    let p = design::fourier(&arm, 9, 1).unwrap();
    assert_eq!(certify(&arm, &p, 1).lower_bound, 1.0);
    let limited = limited_arm(&[260.0, 180.0, 120.0], 45.0);
    let r = design::random_plan(&limited, 12, 5).unwrap();
    let c = certify(&limited, &r, 1);
    let eff = Information::new(&limited, &r).d_efficiency();
    assert!(c.lower_bound >= eff - 1e-12 && c.lower_bound < 1.0, "{c:?} eff {eff}");
}

#[test]
fn same_seed_same_plan() {
    let arm = limited_arm(&[260.0, 180.0, 120.0], 70.0);
    let opts = DesignOptions {
        method: PlanMethod::Optimize,
        seed: 42,
        starts: 3,
        certify: false,
        ..Default::default()
    };
    let a = design(&arm, 9, &opts).unwrap();
    let b = design(&arm, 9, &opts).unwrap();
    assert_eq!(a.plan, b.plan);
}

#[test]
fn other_criteria_improve_on_random_starts() {
    let arm = limited_arm(&[260.0, 180.0, 120.0], 60.0);
    for crit in [Criterion::A, Criterion::E, Criterion::G] {
        let opts = DesignOptions {
            method: PlanMethod::Optimize,
            criterion: crit,
            seed: 3,
            starts: 2,
            certify: false,
            ..Default::default()
        };
        let d = design(&arm, 9, &opts).unwrap();
        let r = design::random_plan(&arm, 9, 3).unwrap();
        let gd = Information::new(&arm, &d.plan);
        let gr = Information::new(&arm, &r);
        let (vd, vr) = match crit {
            Criterion::A => (
                -armcal::information::planar::criteria::a_value(gd.complex_matrix()),
                -armcal::information::planar::criteria::a_value(gr.complex_matrix()),
            ),
            Criterion::E => (
                armcal::information::planar::criteria::e_value(gd.complex_matrix()),
                armcal::information::planar::criteria::e_value(gr.complex_matrix()),
            ),
            _ => (gd.d_efficiency(), gr.d_efficiency()),
        };
        assert!(vd > vr, "{crit:?}: {vd} vs {vr}");
    }
}

#[test]
fn target_accuracy_gives_10000_poses_for_the_paper() {
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0, 100.0],
        sigma: Some(0.1),
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let opts = DesignOptions {
        certify: false,
        ..Default::default()
    };
    let target = design::AccuracyTarget {
        sigma: 0.1,
        dl_std: Some(0.001),
        dtheta_std_rad: None,
    };
    let t = design::poses_for_target(&arm, &target, &opts).unwrap();
    assert_eq!(t.m, 10_000);
    assert_eq!(t.designed.plan.m(), 10_000);
    assert!((t.designed.d_efficiency - 1.0).abs() < 1e-12);
}

fn region_arm(seed: u64) -> (PlanarArm, u64) {
    let mut r = common::rng(seed);
    use rand::Rng;
    let n = r.random_range(2..=5usize);
    let lengths: Vec<f64> = (0..n).map(|_| r.random_range(50.0..300.0)).collect();
    let reach: f64 = lengths.iter().sum();
    let deg: f64 = r.random_range(60.0..180.0);
    let mut lo = vec![-deg.to_radians(); n];
    let mut hi = vec![deg.to_radians(); n];
    lo[0] = r.random_range(-180.0f64..0.0).to_radians();
    hi[0] = r.random_range(0.0f64..180.0).to_radians();
    let x0 = r.random_range(-reach..0.0);
    let y0 = r.random_range(-reach * 0.5..0.2 * reach);
    let region = Region {
        x: [x0, x0 + r.random_range(0.8..2.0) * reach],
        y: [y0, y0 + r.random_range(0.8..2.0) * reach],
    };
    (
        PlanarArm::new(PlanarArmSpec {
            lengths,
            joint_min: Some(lo),
            joint_max: Some(hi),
            region: Some(region),
            ..PlanarArmSpec::default()
        })
        .unwrap(),
        seed,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Every pose of every method honours the joint limits and the region.
    #[test]
    fn every_pose_is_feasible(seed in any::<u64>(), m in 5usize..16) {
        let (arm, seed) = region_arm(seed);
        let feas = Feasible::new(&arm);
        for method in [PlanMethod::Auto, PlanMethod::Fourier, PlanMethod::TwoLevel, PlanMethod::Optimize, PlanMethod::Random] {
            let opts = DesignOptions { method, seed, starts: 2, max_sweeps: 5, certify: false, ..Default::default() };
            match design(&arm, m.max(arm.n()), &opts) {
                Ok(d) => {
                    prop_assert!(d.inside_region);
                    for q in d.plan.poses() {
                        prop_assert!(feas.contains(q), "{method:?} pose {q:?}");
                    }
                    d.plan.check(&arm).unwrap();
                }
                // Only a closed form may not fit the limits and the region; the exchange
                // and random plans find feasible poses whenever the feasible set has one.
                Err(armcal::Error::Infeasible(_)) if matches!(method, PlanMethod::Fourier | PlanMethod::TwoLevel) => {}
                Err(armcal::Error::Infeasible(armcal::design::Infeasibility::NoFeasiblePose)) => {
                    let mut rng = common::rng(seed ^ 0x5eed);
                    prop_assert!(feas.sample(&mut rng, 200_000).is_none(), "{method:?} found no pose where sampling does");
                }
                Err(e) => prop_assert!(false, "{method:?}: {e}"),
            }
        }
    }
}

#[test]
fn a_optimal_plan_has_the_trace_it_reports_and_beats_random() {
    // The A-criterion exchange's plan: its tr G⁻¹ equals the one computed from scratch,
    // and beats random. The rank-1 and rank-2 updates themselves are unit-tested beside
    // them in design.rs (rank_two_updates_match_recomputation,
    // sherman_morrison_matches_the_inverse_of_the_updated_matrix,
    // applied_moves_keep_g_and_its_inverse_exact).
    let arm = limited_arm(&[260.0, 180.0, 120.0], 70.0);
    let opts = DesignOptions {
        method: PlanMethod::Optimize,
        criterion: Criterion::A,
        seed: 9,
        starts: 2,
        certify: false,
        ..Default::default()
    };
    let d = design(&arm, 8, &opts).unwrap();
    let g = Information::new(&arm, &d.plan);
    let a = armcal::information::planar::criteria::a_value(g.complex_matrix());
    let inv = g.inverse().unwrap();
    let tr: f64 = (0..3).map(|k| inv[(k, k)].re).sum();
    assert!((a - tr).abs() < 1e-12 * tr);
    // Under ±70° no plan reaches tr G⁻¹ = n/m; the optimum is above it.
    assert!(a > 3.0 / 8.0);
    let r = design::random_plan(&arm, 8, 9).unwrap();
    assert!(a < armcal::information::planar::criteria::a_value(Information::new(&arm, &r).complex_matrix()));
}

#[test]
fn test_pose_criterion_beats_d_optimal_plans_at_the_test_poses() {
    // Test poses crowded in one corner of the workspace; the test-pose plan improves the
    // worst ρ₀ there over the D-optimal plan, while keeping G of full rank.
    let arm = limited_arm(&[260.0, 180.0, 120.0], 60.0);
    let rows: Vec<Vec<f64>> = (0..5)
        .map(|k| vec![0.0, 0.2 + 0.05 * k as f64, -0.3, 0.4])
        .map(|mut v| {
            v.truncate(3);
            v
        })
        .collect();
    let test = armcal::Plan::from_rows(3, &rows).unwrap();
    let opts = DesignOptions {
        method: PlanMethod::Optimize,
        seed: 2,
        starts: 4,
        certify: false,
        ..Default::default()
    };
    let d = design(&arm, 9, &opts).unwrap();
    let t = design::design_for_test_poses(&arm, 9, &opts, &test).unwrap();
    let worst = |p: &armcal::Plan| {
        let info = Information::new(&arm, p);
        armcal::information::planar::criteria::test_pose_accuracy(&arm, &info, 0.1, &test)
            .unwrap()
            .into_iter()
            .fold(0.0, f64::max)
    };
    let (wd, wt) = (worst(&d.plan), worst(&t.plan));
    assert!(wt < wd, "test-pose plan {wt} vs D-optimal {wd}");
    assert!(Information::new(&arm, &t.plan).identifiability().identifiable());
    // docs/theory.md §5 under an optimal plan: ρ₀² = 2nσ²/m at every pose.
    let arm4 = common::paper_arm(4);
    let p = design::fourier(&arm4, 20, 1).unwrap();
    let r = armcal::information::planar::criteria::test_pose_accuracy(&arm4, &Information::new(&arm4, &p), 0.1, &p)
        .unwrap();
    for v in r {
        assert!((v - (8.0 * 0.01 / 20.0f64).sqrt()).abs() < 1e-12);
    }
}

#[test]
fn a_smaller_certificate_budget_gives_a_looser_but_sound_bound() {
    // The budget decides only how tight the certificate is: a tiny one stops early
    // (complete = false) with a bound no higher than the full one's, and never below
    // the plan's Hadamard-relative efficiency.
    let arm = limited_arm(&[260.0, 180.0, 120.0, 100.0], 60.0);
    let plan = design(
        &arm,
        20,
        &DesignOptions {
            certify: false,
            ..DesignOptions::default()
        },
    )
    .unwrap()
    .plan;
    let full = certify(&arm, &plan, 1);
    let tiny = design::certify_with(
        &arm,
        &plan,
        &design::CertifyOptions {
            work: 1e6,
            ..design::CertifyOptions::new(1)
        },
    )
    .unwrap();
    let eff = Information::new(&arm, &plan).d_efficiency();
    assert!(full.complete && !tiny.complete, "{full:?} {tiny:?}");
    assert!(tiny.lower_bound <= full.lower_bound + 1e-12 && tiny.lower_bound >= eff - 1e-12);
    assert!(full.lower_bound >= 0.997, "the README's promise: {full:?}");
    // A set cancel flag ends the certificate with Cancelled.
    let flag = std::sync::atomic::AtomicBool::new(true);
    let r = design::certify_with(
        &arm,
        &plan,
        &design::CertifyOptions {
            cancel: Some(&flag),
            ..design::CertifyOptions::new(1)
        },
    );
    assert!(matches!(r, Err(armcal::Error::Cancelled)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// armcal accepts every plan it writes (docs/formats.md): over random arms with
    /// random limits in radians (as a URDF gives them), a plan whose poses sit exactly
    /// at the limits, and inside them, written as CSV in degrees and read back under the
    /// same robot, is accepted and reproduces every angle to a few units of rounding.
    #[test]
    fn a_written_plan_reads_back_within_its_limits(seed in any::<u64>(), n in 1usize..=7) {
        use rand::Rng;
        let mut r = common::rng(seed);
        let lo: Vec<f64> = (0..n).map(|_| -r.random_range(0.1f64..3.1)).collect();
        let hi: Vec<f64> = (0..n).map(|_| r.random_range(0.1f64..3.1)).collect();
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: (0..n).map(|k| 100.0 + k as f64).collect(),
            joint_min: Some(lo.clone()),
            joint_max: Some(hi.clone()),
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let mut rows = vec![lo.clone(), hi.clone()];
        rows.extend((0..5).map(|_| (0..n).map(|j| r.random_range(lo[j]..hi[j])).collect::<Vec<f64>>()));
        let plan = armcal::Plan::from_rows(n, &rows).unwrap();
        let robot = armcal::Robot::from_arm(arm);
        let csv = armcal::io::robot_plan_csv(&robot, &plan);
        let back = armcal::io::parse_robot_plan(&csv, std::path::Path::new("plan.csv"), &robot);
        prop_assert!(back.is_ok(), "{:?}\n{csv}", back.err());
        for (a, b) in plan.as_flat().iter().zip(back.unwrap().as_flat()) {
            prop_assert!((a - b).abs() <= 8.0 * f64::EPSILON * a.abs().max(1.0), "{a} vs {b}");
        }
    }
}
