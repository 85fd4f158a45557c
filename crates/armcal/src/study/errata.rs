//! The errata: every printed figure that the computation contradicts, each with the
//! computed value (docs/theory.md §6).

use crate::information::Information;
use crate::model::planar::arm::{PlanarArm, PlanarArmSpec};

use crate::study::figures::*;
use crate::study::paper::*;
use crate::study::results::*;
use crate::study::tables::*;

/// A list as printed in the paper (shortest round-trip form: 0.058, not 0.0580).
pub(crate) fn printed_list(v: &[f64], unit: &str) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("{} {unit}", s.join(", "))
}

pub(crate) fn fmt_list(v: &[f64], unit: &str) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("{} {unit}", s.join(", "))
}

/// The errata: every printed figure that the computation contradicts, each with the
/// computed value (docs/theory.md §6 and what the computation finds besides).
pub fn errata(table3: &[Table3Entry], minimum: &MinimumExperiments) -> Vec<Erratum> {
    let mut out = table3_errata(table3);
    out.extend(dq_column_erratum(table3));
    out.extend(section6_errata(minimum));
    out.extend(criterion_errata());
    out.extend(model_errata());
    out
}

/// Table III, entry by entry against the prediction (one unit in the last printed
/// digit, 0.001, is allowed for rounding).
fn table3_errata(table3: &[Table3Entry]) -> Vec<Erratum> {
    let mut out = Vec::new();
    // Table III, checked entry by entry against the prediction (one unit in the last
    // printed digit, 0.001, is allowed for rounding).
    for e in table3 {
        let loc = format!("Table III, {}-link arm, {} points", e.n, e.m);
        match &e.predicted {
            None => out.push(Erratum {
                location: loc,
                paper: format!(
                    "ΔL = {}; Δq = {}",
                    printed_list(&e.paper.dl_std, "mm"),
                    printed_list(&e.paper.dq_std, "deg")
                ),
                computed: "not identifiable".into(),
                explanation: e.reason.clone().unwrap_or_default()
                    + ": 2n unknowns need n orthogonal columns of E, so m ≥ n (docs/theory.md §6)",
            }),
            Some(p) => {
                let bad_l: Vec<usize> = (0..e.n)
                    .filter(|&k| (e.paper.dl_std[k] - p.dl_std[k]).abs() > 0.001 + 1e-9)
                    .collect();
                if !bad_l.is_empty() {
                    out.push(Erratum {
                        location: format!("{loc}, ΔL"),
                        paper: printed_list(&e.paper.dl_std, "mm"),
                        computed: fmt_list(&p.dl_std, "mm"),
                        explanation: format!(
                            "σ/√m = 0.1/√{} = {:.4} mm under an optimal plan (formula 25)",
                            e.m, p.dl_std[0]
                        ),
                    });
                }
                let bad_t: Vec<usize> = (0..e.n)
                    .filter(|&k| (e.paper.dq_std[k] - p.dtheta_std[k]).abs() > 0.001 + 1e-9)
                    .collect();
                if !bad_t.is_empty() {
                    out.push(Erratum {
                        location: format!("{loc}, Δq"),
                        paper: printed_list(&e.paper.dq_std, "deg"),
                        computed: fmt_list(&p.dtheta_std, "deg"),
                        explanation: "σ/(√m·l_k) under an optimal plan (formula 25)".into(),
                    });
                }
            }
        }
    }
    out
}

/// Table III's Δq column holds Δθ figures.
fn dq_column_erratum(table3: &[Table3Entry]) -> Vec<Erratum> {
    let mut out = Vec::new();
    // The Δq column holds Δθ figures.
    if let Some(e) = table3.iter().find(|e| e.n == 4 && e.m == 20) {
        if let Some(p) = &e.predicted {
            out.push(Erratum {
                location: "Table III, column \"Δq\" (all rows)".into(),
                paper: format!("Δq = {} (4 links, 20 points)", printed_list(&e.paper.dq_std, "deg")),
                computed: format!(
                    "σ(Δθ) = {}; σ(Δq) = {}",
                    fmt_list(&p.dtheta_std, "deg"),
                    fmt_list(&p.dq_std, "deg")
                ),
                explanation: "formula (25) gives the accuracy of the link orientation offsets Δθ_k; the joint offsets \
                              Δq_k = Δθ_k − Δθ_(k−1) have σ(Δq_k) = (σ/√m)·√(1/l_k² + 1/l_(k−1)²) (docs/theory.md §1)"
                    .into(),
            });
        }
    }
    out
}

/// §VI: the experiments for 0.001 mm and the reduction from 4 to 20 experiments.
fn section6_errata(minimum: &MinimumExperiments) -> Vec<Erratum> {
    let mut out = Vec::new();
    out.push(Erratum {
        location: "§VI, experiments for 0.001 mm".into(),
        paper: format!(
            "{} experiments, giving {} for the angles",
            minimum.paper_m,
            printed_list(&SEC6_PRINTED_ANGLES_DEG, "deg")
        ),
        computed: format!(
            "{} experiments; {} experiments give σ(Δl) = {:.4} mm and σ(Δθ) = {}",
            minimum.computed_m,
            minimum.paper_m,
            minimum.dl_std_at_paper_m,
            fmt_list(&minimum.dtheta_std_at_paper_m, "deg")
        ),
        explanation: format!(
            "σ/√m ≤ {} needs m ≥ (0.1/{})² = {}; the printed angular figures are those of m = {}",
            SEC6_TARGET_MM, SEC6_TARGET_MM, minimum.computed_m, minimum.paper_m
        ),
    });
    let (m0, m1) = SEC6_PRINTED_REDUCTION_M;
    let s = |m: usize| PAPER_SIGMA / (m as f64).sqrt();
    out.push(Erratum {
        location: "§VI, reduction of the length error from 4 to 20 experiments".into(),
        paper: format!(
            "{} mm → {} mm",
            SEC6_PRINTED_REDUCTION_MM.0, SEC6_PRINTED_REDUCTION_MM.1
        ),
        computed: format!("{:.4} mm → {:.4} mm", s(m0), s(m1)),
        explanation: format!("σ/√m with σ = 0.1 mm at m = {m0} and m = {m1}"),
    });
    out
}

/// §V: the normalisation of C′ and S′, the odd-n S′, and the D criterion.
fn criterion_errata() -> Vec<Erratum> {
    let mut out = Vec::new();
    // C' = C/m, not C/n.
    let arm = paper_arm(4);
    let plan = paper_plan(&arm, 20);
    let info = Information::new(&arm, &plan);
    let det_c_over_n = (info.c() / 4.0).determinant();
    out.push(Erratum {
        location: "§V, eq. (20): C′ = [c_jk/n], S′ = [s_jk/n]".into(),
        paper: "normalisation by n".into(),
        computed: format!(
            "optimal plan, n = 4, m = 20: det(C/n) = {det_c_over_n:.1}, det(C/m) = {:.6}",
            info.det_c_prime()
        ),
        explanation:
            "the diagonal of C is m, so the normalisation that makes the optimum det C′ = 1 is C/m (docs/theory.md §3)"
                .into(),
    });
    // det S' vanishes for odd n.
    let arm3 = paper_arm(3);
    let max_det_s3 = (0..200)
        .map(|i| {
            let p = random_plan_stream(&arm3, 10, 1, i);
            (Information::new(&arm3, &p).s() / 10.0).determinant().abs()
        })
        .fold(0.0, f64::max);
    out.push(Erratum {
        location: "§V, eq. (20): |det S′| → min".into(),
        paper: "a criterion for every n".into(),
        computed: format!("3 links, 200 random plans: max |det S′| = {max_det_s3:.1e}"),
        explanation:
            "S is skew-symmetric, so det S′ = 0 for every plan when n is odd: the criterion says nothing (docs/theory.md §3)"
                .into(),
    });
    // The D criterion does apply.
    out.push(Erratum {
        location: "§V: \"the D-criterion is also not applicable here in its direct form\"".into(),
        paper: "D-criterion not applicable".into(),
        computed: format!(
            "det ΣJᵀJ = Πl_k²·det(G)² ≤ Πl_k²·m^(2n); optimal plan: D-efficiency = {:.12}",
            info.d_efficiency()
        ),
        explanation:
            "with G = EᴴE, Hadamard's inequality bounds det G by m^n with equality iff (21): the plain D criterion \
                      applies and agrees with D* (docs/theory.md §3)"
                .into(),
    });
    out
}

/// §II, §III and §IV and the typos: the base frame, the sizes in (15) and (18), the sign
/// of P_0i and the Table I label.
fn model_errata() -> Vec<Erratum> {
    let mut out = Vec::new();
    let arm = paper_arm(4);
    let plan = paper_plan(&arm, 20);
    let info = Information::new(&arm, &plan);
    // Base frame.
    let arm_b = PlanarArm::new(PlanarArmSpec {
        lengths: PAPER_LENGTHS.to_vec(),
        base_offset: true,
        ..PlanarArmSpec::default()
    })
    .expect("valid arm");
    let info_b = Information::new(&arm_b, &plan);
    out.push(Erratum {
        location: "§II, model (1)".into(),
        paper: "no base frame".into(),
        computed: format!(
            "with a base offset (x₀, y₀) the paper's optimal plan (q₁ constant) has rank {} of {}",
            info_b.rank(),
            arm_b.params()
        ),
        explanation:
            "a laser tracker measures in its own frame; the base position must be identified too, and a plan \
                      with constant q₁ cannot separate it from link 1 (docs/theory.md §2; armcal's Fourier plans use f_k = k)"
                .into(),
    });
    out.push(Erratum {
        location: "§IV, after eq. (15): E(ε_a·ε_aᵀ) = σ²·I_2n".into(),
        paper: "identity of size 2n × 2n".into(),
        computed: format!("ε_a stacks 2m = {} errors for m = 20", 2 * 20),
        explanation: "the noise covariance is σ²·I_2m; (16) follows with that size".into(),
    });
    out.push(Erratum {
        location: "§IV, eq. (18): A_jj = m·l_j·l_k".into(),
        paper: "m·l_j·l_k".into(),
        computed: {
            let a = info.real_matrix();
            format!("ΣJᵀJ_11 = {:.1} = m·l_1² = {:.1}", a[(0, 0)], 20.0 * 260f64.powi(2))
        },
        explanation: "on the diagonal j = k, so A_jj = m·l_j²".into(),
    });
    out.push(Erratum {
        location: "§III, P_0i after eq. (6)".into(),
        paper: "P_0i = [Σ l_k cos θ_k, −Σ l_k sin θ_k]ᵀ".into(),
        computed: "y = +Σ l_k sin θ_k (model 1)".into(),
        explanation: "a sign typo: the nominal position is model (1) with zero errors".into(),
    });
    out.push(Erratum {
        location: "Table I, 3-link notation".into(),
        paper: "s_3i = sin(q_2i + q_3i)".into(),
        computed: "s_23i = sin(q_2i + q_3i)".into(),
        explanation: "a label typo: s_3i is sin q_3i, defined just before".into(),
    });
    out
}
