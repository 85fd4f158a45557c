//! Closed-form plans with G = m·I (condition (21), efficiency 1) and random plans
//! (docs/theory.md §4):
//! - Fourier plans: θ_k(p) = φ_p + α_k + 2π·f_k·p/m with f_k distinct mod m gives
//!   G_jk = Σ_p e^{2πi(f_k−f_j)p/m} = 0;
//! - two-level plans: q_k ∈ {α_k, α_k + π}, orthogonal ±1 parity vectors.

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::infeasibility::Infeasibility;
use crate::error::Result;
use crate::model::joint::wrap_pi;
use crate::model::joint::JointRange;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::feasible::Feasible;

/// Places `values` (given as fractions j/s of a turn) in a joint range: for a full
/// joint wrapped into (−π, π], otherwise shifted so that the set is centred in the range
/// (offset `t` ∈ [0, 1] moves it within its slack).
pub(super) fn place(range: &JointRange, s: usize, j: usize, t: f64) -> f64 {
    let a = 2.0 * PI * j as f64 / s as f64;
    if range.is_full() {
        wrap_pi(a + 2.0 * PI * t / s as f64)
    } else {
        let span = 2.0 * PI * (1.0 - 1.0 / s as f64);
        let slack = (range.width() - span).max(0.0);
        (range.min + t * slack + a).min(range.max)
    }
}

pub(super) fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// A Fourier plan of m poses (docs/theory.md §4): efficiency 1 whenever the joint ranges
/// admit distinct frequencies. q_1 is chosen per pose to keep the end-effector in the
/// region (without a base offset it does not change G).
pub fn fourier(arm: &PlanarArm, m: usize, seed: u64) -> Result<Plan, Infeasibility> {
    let n = arm.n();
    let base = arm.base_offset();
    let pc = arm.complex_params();
    if m < pc {
        return Err(Infeasibility::TooFewPoses { m, min: pc });
    }
    // Joints that carry a frequency step: 2..n, and 1 with a base offset.
    let first = usize::from(!base);
    let joints: Vec<usize> = (first..n).collect();
    let mut allowed: Vec<Vec<usize>> = Vec::new();
    for &j in &joints {
        let lim = arm.limits()[j];
        let ok: Vec<usize> = (1..m)
            .filter(|&d| {
                let s = m / gcd(d, m);
                lim.is_full() || 2.0 * PI * (1.0 - 1.0 / s as f64) <= lim.width() + 1e-12
            })
            .collect();
        if ok.is_empty() {
            return Err(Infeasibility::FourierJoint {
                joint: j + 1,
                width_deg: lim.width().to_degrees(),
            });
        }
        allowed.push(ok);
    }
    let feas = Feasible::new(arm);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005e_edf0_u64);
    let mut solutions = 0usize;
    let mut nodes = 0usize;
    let mut found_freq = false;
    // Depth-first search over frequency steps; for each complete assignment try a few
    // phase placements until every pose fits the region.
    let mut steps = vec![0usize; joints.len()];
    let mut used = vec![false; m];
    used[0] = true; // f = 0: link 1 without a base offset, the base column with one.
    let mut result: Option<Plan> = None;
    #[allow(clippy::too_many_arguments)]
    fn dfs(
        level: usize,
        f: usize,
        allowed: &[Vec<usize>],
        m: usize,
        used: &mut [bool],
        steps: &mut [usize],
        nodes: &mut usize,
        visit: &mut dyn FnMut(&[usize]) -> bool,
    ) -> bool {
        *nodes += 1;
        if *nodes > 200_000 {
            return true;
        }
        if level == allowed.len() {
            return visit(steps);
        }
        for &d in &allowed[level] {
            let nf = (f + d) % m;
            if used[nf] {
                continue;
            }
            used[nf] = true;
            steps[level] = d;
            let stop = dfs(level + 1, nf, allowed, m, used, steps, nodes, visit);
            used[nf] = false;
            if stop {
                return true;
            }
        }
        false
    }
    let mut visit = |steps: &[usize]| -> bool {
        found_freq = true;
        solutions += 1;
        let tries = if arm.region().is_some() { 12 } else { 1 };
        for attempt in 0..tries {
            let ts: Vec<f64> = (0..joints.len())
                .map(|_| if attempt == 0 { 0.5 } else { rng.random::<f64>() })
                .collect();
            let mut rows = Vec::with_capacity(m);
            let mut ok = true;
            for p in 0..m {
                let mut q = vec![0.0; n];
                for (i, &j) in joints.iter().enumerate() {
                    let d = steps[i];
                    let g = gcd(d, m);
                    let s = m / g;
                    let jj = (d * p) % m / g;
                    q[j] = place(&arm.limits()[j], s, jj, ts[i]);
                }
                if !base {
                    let lim = arm.limits()[0];
                    q[0] = match arm.region() {
                        Some(_) => match feas.choose_q1(&q, 0.5) {
                            Some(v) => v,
                            None => {
                                ok = false;
                                break;
                            }
                        },
                        None => {
                            if lim.is_full() {
                                0.0
                            } else {
                                lim.middle()
                            }
                        }
                    };
                } else if !feas.contains(&q) {
                    ok = false;
                    break;
                }
                rows.push(q);
            }
            if ok {
                result = Plan::from_rows(n, &rows).ok();
                return true;
            }
        }
        solutions >= 64
    };
    dfs(0, 0, &allowed, m, &mut used, &mut steps, &mut nodes, &mut visit);
    match result {
        Some(p) => Ok(p),
        None if found_freq => Err(Infeasibility::Region { method: "Fourier" }),
        None => Err(Infeasibility::FourierFrequencies { m }),
    }
}

/// The smallest set of `c` mutually orthogonal balanced ±1 columns of length m₀ (the
/// first being all +1), found by depth-first search over m₀ = 1, 2, 4, 8, 12, 16, or by
/// Sylvester's construction beyond. Columns are bit masks (bit p set: −1 at pose p).
pub fn two_level_fraction(c: usize) -> Option<(usize, Vec<u64>)> {
    if c == 1 {
        return Some((1, vec![0]));
    }
    for m0 in [2usize, 4, 8, 12, 16] {
        if m0 < c {
            continue;
        }
        let half = m0 / 2;
        let cands: Vec<u64> = (0u64..(1u64 << m0))
            .filter(|v| v & 1 == 0 && v.count_ones() as usize == half)
            .collect();
        let mut chosen = vec![0u64];
        if search_fraction(&cands, &mut chosen, c, half, 0, &mut 0usize) {
            return Some((m0, chosen));
        }
    }
    // Sylvester–Hadamard: column k of H_{2^r} is the parity of (p & k).
    let m0 = c.next_power_of_two();
    if m0 > 64 {
        return None;
    }
    let cols = (0..c as u64)
        .map(|k| {
            (0..m0 as u64)
                .filter(|p| (p & k).count_ones() % 2 == 1)
                .fold(0u64, |acc, p| acc | (1 << p))
        })
        .collect();
    Some((m0, cols))
}

pub(super) fn search_fraction(
    cands: &[u64],
    chosen: &mut Vec<u64>,
    c: usize,
    half: usize,
    from: usize,
    nodes: &mut usize,
) -> bool {
    if chosen.len() == c {
        return true;
    }
    *nodes += 1;
    if *nodes > 2_000_000 {
        return false;
    }
    for i in from..cands.len() {
        let v = cands[i];
        if chosen.iter().skip(1).all(|&u| (u ^ v).count_ones() as usize == half) {
            chosen.push(v);
            if search_fraction(cands, chosen, c, half, i + 1, nodes) {
                return true;
            }
            chosen.pop();
        }
    }
    false
}

/// A two-level plan (docs/theory.md §4): q_j ∈ {α_j, α_j + π} for j ≥ 2 (and j = 1 with a
/// base offset), α_j centring the pair in the joint's range (±90° for a symmetric or
/// unrestricted joint). For m = 2^(c−1) it is the full factorial; otherwise the smallest
/// balanced fraction found by search, repeated m/m₀ times with q_1 spread over the
/// admissible rotations.
pub fn two_level(arm: &PlanarArm, m: usize) -> Result<Plan, Infeasibility> {
    let n = arm.n();
    let base = arm.base_offset();
    let pc = arm.complex_params();
    if m < pc {
        return Err(Infeasibility::TooFewPoses { m, min: pc });
    }
    let first = usize::from(!base);
    for j in first..n {
        let l = arm.limits()[j];
        if l.width() < PI - 1e-12 {
            return Err(Infeasibility::TwoLevelJoint {
                joint: j + 1,
                width_deg: l.width().to_degrees(),
            });
        }
    }
    let alpha = |j: usize| -> f64 {
        let l = arm.limits()[j];
        if l.is_full() {
            -PI / 2.0
        } else {
            l.min + 0.5 * (l.width() - PI)
        }
    };
    // Parity columns P: without a base, P_1 ≡ 0 is the constant column; with a base, the
    // base column is the constant and P_1..P_n are free.
    let c = pc;
    // Column parities P_col(p): the full factorial uses the bits of p directly (any
    // size); a fraction stores its columns as bit masks over its m₀ ≤ 64 poses.
    let full = c > 1 && c <= 24 && m == 1usize << (c - 1);
    let (m0, cols): (usize, Vec<u64>) = if full {
        (m, Vec::new())
    } else {
        two_level_fraction(c).ok_or(Infeasibility::TwoLevelFraction { columns: c })?
    };
    let column_parity = |col: usize, p: usize| -> u64 {
        if col == 0 {
            0
        } else if full {
            ((p >> (col - 1)) & 1) as u64
        } else {
            (cols[col] >> p) & 1
        }
    };
    if !m.is_multiple_of(m0) {
        return Err(Infeasibility::TwoLevelSize { m, fraction: m0 });
    }
    let reps = m / m0;
    let feas = Feasible::new(arm);
    let mut rows = Vec::with_capacity(m);
    for r in 0..reps {
        for p in 0..m0 {
            // Parities of the links: column index 0 is the constant.
            let parity = |link: usize| column_parity(if base { link + 1 } else { link }, p);
            let mut q = vec![0.0; n];
            for j in first..n {
                let b = if j == 0 { parity(0) } else { parity(j) ^ parity(j - 1) };
                q[j] = alpha(j) + PI * b as f64;
            }
            if !base {
                let t = (r as f64 + 0.5) / reps as f64;
                let lim = arm.limits()[0];
                q[0] = match arm.region() {
                    Some(_) => feas
                        .choose_q1(&q, t)
                        .ok_or(Infeasibility::Region { method: "two-level" })?,
                    None if lim.is_full() => wrap_pi(2.0 * PI * (t - 0.5)),
                    None => lim.min + t * lim.width(),
                };
            } else if !feas.contains(&q) {
                return Err(Infeasibility::Region { method: "two-level" });
            }
            rows.push(q);
        }
    }
    Plan::from_rows(n, &rows).map_err(|_| Infeasibility::NoFeasiblePose)
}

/// m poses drawn uniformly from the feasible set.
pub fn random_plan(arm: &PlanarArm, m: usize, seed: u64) -> Result<Plan, Infeasibility> {
    let feas = Feasible::new(arm);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rows: Option<Vec<Vec<f64>>> = (0..m).map(|_| feas.sample(&mut rng, 100_000)).collect();
    let rows = rows.ok_or(Infeasibility::NoFeasiblePose)?;
    Plan::from_rows(arm.n(), &rows).map_err(|_| Infeasibility::NoFeasiblePose)
}
