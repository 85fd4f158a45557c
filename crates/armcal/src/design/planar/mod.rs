//! The planar arm's optimal plans (docs/theory.md §4): closed forms with efficiency 1, a numerical
//! exact design by coordinate exchange, random plans, and a certificate of efficiency
//! from the equivalence theorem.
//!
//! Every criterion is a function of the complex information matrix G = EᴴE, whose
//! diagonal is fixed at m; G = m·I (condition (21)) is optimal for D, A, E and G at once.
//!
//! - **Fourier plans**: θ_k(p) = φ_p + α_k + 2π·f_k·p/m with f_k distinct mod m gives
//!   G_jk = Σ_p e^{2πi(f_k−f_j)p/m} = 0. Joint k then takes the values
//!   α + 2π·j/s, s = m/gcd(f_k − f_(k−1), m): they fit a joint range of width w when
//!   2π(1 − 1/s) ≤ w.
//! - **Two-level plans**: q_k ∈ {α_k, α_k + π} gives e^{i(θ_k−θ_j)} = ±e^{iconst}; with
//!   P_k the parity of the choices up to link k, G_jk = 0 iff the ±1 vectors (−1)^{P_k}
//!   are orthogonal. They need joint ranges of width ≥ π (|q_j| ≤ 90° when centred).
//! - **Exchange**: each pose's joints are moved in turn to the best value on a line
//!   search; moving one pose is the rank-2 change G' = G − eᴴe + e'ᴴe', so det G' and G'⁻¹
//!   follow from the matrix determinant lemma and Sherman–Morrison at O(p²).
//! - **Certificate**: for the approximate design ξ_a found by a multiplicative algorithm,
//!   det G(ξ*) ≤ det G(ξ_a)·(max_x d(x, ξ_a)/p)^p with d(x, ξ) = e_x G(ξ)⁻¹ e_xᴴ
//!   (AM–GM on the eigenvalues of G(ξ_a)⁻¹G(ξ*)); the maximum is bounded rigorously by
//!   branch and bound over the joint box with a second-order Taylor margin. Since the
//!   best exact m-point plan has G ≤ m·G(ξ*) in determinant, the plan's efficiency
//!   against it is at least (det G/m^p)^{1/p} / (det G(ξ_a)^{1/p}·max d/p).

pub mod certificate;
pub mod closed_form;
pub mod designer;
pub mod exchange;
pub(crate) mod refine;
pub mod target;
pub(crate) mod weighted_exchange;
