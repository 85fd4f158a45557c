//! The noise streams of the Monte Carlo trials: trial t draws from PCG64 with state from
//! the seed and stream t, so results do not depend on the thread count or schedule.

use num_complex::Complex64;
use rand::Rng;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

/// SplitMix64, to spread a 64-bit seed over PCG's 128-bit state.
pub(crate) fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The noise generator of trial `t`: PCG64 with state from `seed` and stream `t`.
pub fn trial_rng(seed: u64, t: u64) -> Pcg64 {
    let state = (u128::from(splitmix(seed)) << 64) | u128::from(splitmix(seed ^ 0xA5A5_A5A5_A5A5_A5A5));
    Pcg64::new(state, u128::from(t))
}

/// Draws the noisy positions of trial `t` into `u`.
pub fn trial_positions(truth_u: &[Complex64], sigma: f64, seed: u64, t: u64, u: &mut [Complex64]) {
    let mut rng = trial_rng(seed, t);
    for (o, c) in u.iter_mut().zip(truth_u) {
        let ex: f64 = rng.sample(StandardNormal);
        let ey: f64 = rng.sample(StandardNormal);
        *o = Complex64::new(c.re + sigma * ex, c.im + sigma * ey);
    }
}
