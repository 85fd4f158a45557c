//! Plans under a field of view: the continuous refinement reaches the best known
//! designs with default options, and the region-aware certificate is sound and
//! stronger than the Hadamard-relative efficiency.

use armcal::design::{design, random_plan, DesignOptions, PlanMethod};
use armcal::information::Information;
use armcal::{PlanarArm, PlanarArmSpec, Region};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn arm(lengths: &[f64], limit_deg: Option<[f64; 2]>, base: bool, x: [f64; 2], y: [f64; 2]) -> PlanarArm {
    let n = lengths.len();
    PlanarArm::new(PlanarArmSpec {
        lengths: lengths.to_vec(),
        joint_min: limit_deg.map(|l| {
            (0..n)
                .map(|j| if j == 0 { -180f64 } else { l[0] }.to_radians())
                .collect()
        }),
        joint_max: limit_deg.map(|l| {
            (0..n)
                .map(|j| if j == 0 { 180f64 } else { l[1] }.to_radians())
                .collect()
        }),
        base_offset: base,
        region: Some(Region { x, y }),
        ..PlanarArmSpec::default()
    })
    .unwrap()
}

/// The two cases of the design issue, with the best designs known for them (15 SLSQP
/// starts on all angles: 0.720; penalty multistarts: 0.9849).
fn cases() -> Vec<(PlanarArm, usize, f64)> {
    vec![
        (
            arm(&[300.0, 200.0], None, true, [100.0, 500.0], [100.0, 500.0]),
            20,
            0.720,
        ),
        (
            arm(
                &[260.0, 180.0, 120.0, 100.0],
                Some([-120.0, 120.0]),
                false,
                [400.0, 600.0],
                [-100.0, 100.0],
            ),
            12,
            0.9849,
        ),
    ]
}

#[test]
fn default_plans_reach_the_best_known_designs_and_are_certified_against_the_region() {
    for (arm, m, best_known) in cases() {
        let d = design(&arm, m, &DesignOptions::default()).unwrap();
        assert!(d.inside_region);
        assert!(d.d_efficiency >= best_known - 1e-3, "{} < {best_known}", d.d_efficiency);
        let c = d.certificate.unwrap();
        // The region makes efficiency 1 impossible, and the certificate proves it
        // (best_possible < 1) while certifying the plan far above its
        // Hadamard-relative efficiency.
        assert!(c.best_possible < 0.999, "{c:?}");
        assert!(d.d_efficiency <= c.best_possible + 1e-12);
        assert!(
            c.lower_bound > d.d_efficiency + 1e-3 && c.lower_bound >= 0.98,
            "{c:?} eff {}",
            d.d_efficiency
        );
    }
}

#[test]
fn refinement_is_never_worse_than_the_exchange() {
    for (arm, m, _) in cases() {
        let opts = DesignOptions {
            method: PlanMethod::Optimize,
            certify: false,
            ..DesignOptions::default()
        };
        let refined = design(&arm, m, &opts).unwrap();
        let exchange = design(&arm, m, &DesignOptions { refine: false, ..opts }).unwrap();
        assert!(refined.d_efficiency >= exchange.d_efficiency - 1e-12);
        assert!(refined.inside_region && exchange.inside_region);
    }
}

#[test]
fn the_region_certificate_is_sound_on_random_arms_with_small_regions() {
    // No plan found by 100 starts of the exchange (with refinement) or by 100 random
    // plans beats what the certificate allows: eff(other) ≤ eff(plan)/lower_bound and
    // eff(other) ≤ best_possible.
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for trial in 0..6 {
        let n = 2 + trial % 2;
        let base = trial % 3 == 0;
        let lengths: Vec<f64> = (0..n).map(|_| rng.random_range(80.0..300.0)).collect();
        let reach: f64 = lengths.iter().sum();
        let (cx, cy) = (rng.random_range(0.3..0.7) * reach, rng.random_range(-0.3..0.3) * reach);
        let half = rng.random_range(0.08..0.2) * reach;
        let a = arm(
            &lengths,
            Some([-150.0, 150.0]),
            base,
            [cx - half, cx + half],
            [cy - half, cy + half],
        );
        let m = 2 * a.complex_params() + 2;
        let Ok(d) = design(&a, m, &DesignOptions::default()) else {
            continue;
        };
        let c = d.certificate.clone().unwrap();
        let ceiling = (d.d_efficiency / c.lower_bound).min(c.best_possible) * (1.0 + 1e-9);
        let many = design(
            &a,
            m,
            &DesignOptions {
                method: PlanMethod::Optimize,
                starts: 100,
                seed: 99,
                certify: false,
                ..DesignOptions::default()
            },
        )
        .unwrap();
        assert!(
            many.d_efficiency <= ceiling,
            "trial {trial}: 100 starts found {} above {ceiling} ({c:?})",
            many.d_efficiency
        );
        for s in 0..100 {
            if let Ok(p) = random_plan(&a, m, 1000 + s) {
                let e = Information::new(&a, &p).d_efficiency();
                assert!(e <= ceiling, "trial {trial}: a random plan {e} above {ceiling}");
            }
        }
    }
}
