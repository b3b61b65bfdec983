//! The norm of the scattering matrix of the rate transitions (paper eqs. 5–7 and 23–28).
//!
//! Lifting the fast signals over one VE period turns the rate transitions into an LTI map
//! `y = H(z)·x` between `x = [ẋ̃; f̃_ve]` and `y = [f̃; −ẋ̃_ve]` (each `n` long), with the delays
//! `P = diag(1, z⁻¹, …, z^{−(n−1)})`, `z = e^{jωT}`. The scattering operator is
//! `S = (H − I)(I + H)⁻¹` (6) and the map is passive iff `sup_ω λ_max(S*S) ≤ 1` (7).
//!
//! * Power variables (5): `H = [[0, I], [−P, 0]]`.
//! * Wave variables (23): `H = [[b(2(I+P)⁻¹ − I), 2(I+P)⁻¹], [−2P(I+P)⁻¹, −(2P(I+P)⁻¹ − I)/b]]`.
//!
//! Both are block diagonal once inputs and outputs are interleaved per sample (25), so
//! [`Path::Block`] evaluates `n` closed-form 2×2 blocks per frequency, O(n). [`Path::Dense`]
//! builds the full (2n)×(2n) `H` from `P` with nalgebra, inverts `I + H` and takes the
//! largest singular value of `S`: an independent cross-check of the block algebra.
//!
//! Errata implemented here (re-derived from (4) and (23)): the last entry of `P` in `z_ve`
//! form is `z_ve^{−(n−1)/n}` (the code uses `z^{−(i−1)}` directly); the lower-right entry of
//! each wave block (24)/(25) is `+(w − 1)/(b(w + 1))`, `w = z^{i−1}`, as (23) gives, not the
//! printed minus.
//!
//! # Poles, and the range that shows Fig. 2
//! For power variables `I + H` is singular wherever some `e^{−jωiT} = −1`, at
//! `ω = (2m+1)π/(iT)` for `i = 1, …, n−1` ([`poles`]). Near each one `λ_max` grows without
//! bound, so over a range that holds a pole the supremum is infinite, and the largest value
//! on a grid only says how close a grid point fell to it (it grows with the square of the
//! grid density). [`Sweep::supremum`] therefore reports the poles in range (analytically,
//! not from the grid) and a number only where there are none, refined between grid points
//! so that it converges as the grid grows. The lowest pole is `π/((n−1)T)`, just above the
//! slow Nyquist frequency `π/T_ve`; on `(0, π/T_ve]` the power map is bounded and its
//! supremum grows with `n` (5.8 at n = 2, 161 at n = 10, 4 052 at n = 50 for T = 1 ms): the
//! trend of Fig. 2. That is the default range of `haptic analyze scattering`.
//!
//! # The paper's model and the rules as implemented
//! The lifted model (4) writes the downsampled signal as `P·x̃`, each sample delayed to the
//! start of the period: a diagonal, lossless map in which every sample reaches the VE. The
//! real downsample-and-hold does not do that. The first-sample rule sends sample 0 in all `n`
//! slots of the period (the lifted map is the rank-one `1·e₀ᵀ`, not `P`), so it can send `n`
//! times the energy it received; the mean rule sends `(1/n)·1ᵀx̃`. [`Model::Implemented`]
//! analyses those maps, with the schemes' own timing (the mean is emitted at the last
//! sample; a returning wave acts from the next step, a returning force from the same one),
//! between the lifted haptic port and the VE port (weighted by its period `n·T`):
//!
//! * wave variables, in the waves themselves: `λ_max(Σ*Σ)` of the map from incoming
//!   `(ũ_l, √n·v_r)` to outgoing `(√n·u_r, ṽ_l)`: exactly 1 for the mean (passive), `n`
//!   for the first sample: the energy gain the time-domain audit (`energy_audit`) finds;
//! * power variables, as (5)–(7) with the VE port scaled by `√n`: above 1 for both rules.
//!
//! So the frequency-domain and the time-domain tools agree once they analyse the same
//! rule; the paper's diagonal `P` is the model under which the first-sample rule looks
//! passive.

pub use super::choices::{Block, Path, Variables};

use nalgebra::{Complex, DMatrix};

/// Which map of the rate transitions is analysed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// The paper's lifted model, eqs. (5) and (23): every sample delayed to the period's
    /// start (`P`).
    Paper,
    /// The downsampler and hold as the schemes implement them, with this rule.
    Implemented(haptic_driver::rate::DownsampleRule),
}

/// A pole within this fraction above the top of a range counts as in it (the top is often
/// exactly a pole, `π/T`, and rounding must not decide).
const IN_RANGE: f64 = 1e-12;

/// The frequencies on `(0, omega_max]` where the paper's map is unbounded, in increasing
/// order: for power variables `ω = (2m+1)π/(iT)`, `i = 1, …, n−1` (none for wave variables,
/// none for the implemented maps), each once. At most `limit` are listed; [`pole_count`]
/// counts them all, with multiplicity.
#[must_use]
pub fn poles(variables: Variables, n: usize, period_s: f64, omega_max: f64, limit: usize) -> Vec<f64> {
    if variables != Variables::Power || limit == 0 {
        return Vec::new();
    }
    let pi = core::f64::consts::PI;
    // The `limit` poles π/(iT) of the largest delays i are each below π/((n − limit)T), and
    // a pole (2m+1)π/(iT) below that bound needs i >= n − limit: only those delays matter.
    let lowest_i = n.saturating_sub(limit).max(1);
    let bound = if n > limit { pi / ((n - limit) as f64 * period_s) } else { f64::INFINITY };
    let cap = bound.min(omega_max) * (1.0 + IN_RANGE);
    let mut found = Vec::new();
    for i in lowest_i..n {
        for m in 0..limit as u64 {
            let omega = (2 * m + 1) as f64 * pi / (i as f64 * period_s);
            if omega > cap {
                break;
            }
            found.push(omega);
        }
    }
    found.sort_by(f64::total_cmp);
    found.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    found.truncate(limit);
    found
}

/// How many frequencies on `(0, omega_max]` the paper's map is unbounded at (with
/// multiplicity: two delays `i` sharing a pole count twice).
#[must_use]
pub fn pole_count(variables: Variables, n: usize, period_s: f64, omega_max: f64) -> u64 {
    if variables != Variables::Power {
        return 0;
    }
    (1..n)
        .map(|i| {
            // (2m+1)π/(iT) <= ω_max  ⇔  m <= (ω_max·i·T/π − 1)/2
            let top = omega_max * i as f64 * period_s / core::f64::consts::PI * (1.0 + IN_RANGE);
            if top < 1.0 {
                0
            } else {
                ((top - 1.0) / 2.0).floor() as u64 + 1
            }
        })
        .sum()
}

/// `I + H` whose smallest singular value is below this counts as singular: the norm there
/// is unbounded (or meaninglessly large, from rounding near the pole).
const SINGULAR: f64 = 1e-9;

type C = Complex<f64>;

/// The delay of sample `i` (0-based) of a VE period at `ω`: `z^{−i} = e^{−jωiT}`.
fn delay(omega: f64, period_s: f64, i: usize) -> C {
    C::from_polar(1.0, -omega * period_s * i as f64)
}

/// `λ_max` of the Hermitian 2×2 `S*S` for `S = [[a, b], [c, d]]`.
fn lambda_of(s: [[C; 2]; 2]) -> f64 {
    // S*S = [[p, q], [q̄, r]]: λ_max = (p + r)/2 + √(((p − r)/2)² + |q|²)
    let p = s[0][0].norm_sqr() + s[1][0].norm_sqr();
    let r = s[0][1].norm_sqr() + s[1][1].norm_sqr();
    let q = s[0][0].conj() * s[0][1] + s[1][0].conj() * s[1][1];
    0.5 * (p + r) + (0.25 * (p - r) * (p - r) + q.norm_sqr()).sqrt()
}

/// The scattering block of one sample with delay `p = z^{−i}`, or `None` where it is
/// unbounded.
///
/// Power variables: `H_i = [[0, 1], [−p, 0]]` and `S_i = (H_i − I)(I + H_i)⁻¹` numerically;
/// `I + H_i` is singular where `p = −1`.
///
/// Wave variables: the closed form (26)/(A1) with `w = 1/p = z^i`,
/// `S_i = [[(b²−1)(w−1), 4bw], [−4b, −(b²−1)(w−1)]] / C`, `C = (b+1)²w − (b−1)²`, which is
/// bounded on the whole unit circle (`C = 0` only at `|w| = ((b−1)/(b+1))² < 1`). `H_i`
/// itself has a pole where `p = −1`, but `S_i` does not: the closed form is the honest
/// value there.
fn block_scattering(variables: Variables, p: C) -> Option<[[C; 2]; 2]> {
    let one = C::new(1.0, 0.0);
    match variables {
        Variables::Power => {
            let (a, b, c, d) = (C::new(0.0, 0.0), one, -p, C::new(0.0, 0.0));
            let det = (a + one) * (d + one) - b * c;
            // σ_min·σ_max = |det| for a 2×2 matrix
            let sigma_max = lambda_of([[a + one, b], [c, d + one]]).sqrt();
            if det.norm() / sigma_max < SINGULAR {
                return None;
            }
            let inv = [[(d + one) / det, -b / det], [-c / det, (a + one) / det]];
            let m = [[a - one, b], [c, d - one]];
            Some([
                [m[0][0] * inv[0][0] + m[0][1] * inv[1][0], m[0][0] * inv[0][1] + m[0][1] * inv[1][1]],
                [m[1][0] * inv[0][0] + m[1][1] * inv[1][0], m[1][0] * inv[0][1] + m[1][1] * inv[1][1]],
            ])
        }
        Variables::Wave { b } => {
            let w = one / p;
            let c = w * (b + 1.0) * (b + 1.0) - (b - 1.0) * (b - 1.0);
            let diagonal = (w - one) * (b * b - 1.0) / c;
            Some([[diagonal, w * (4.0 * b) / c], [-(4.0 * b) / c, -diagonal]])
        }
    }
}

/// `λ_max(S*S)` at `ω` by the block path, or `None` where it is unbounded.
#[must_use]
pub fn lambda_block(variables: Variables, n: usize, period_s: f64, omega: f64) -> Option<f64> {
    (0..n).try_fold(0.0_f64, |worst, i| {
        Some(worst.max(lambda_of(block_scattering(variables, delay(omega, period_s, i))?)))
    })
}

/// `λ_max(S*S)` at `ω` by the dense path, or `None` where it is unbounded.
#[must_use]
pub fn lambda_dense(variables: Variables, n: usize, period_s: f64, omega: f64) -> Option<f64> {
    let zero = C::new(0.0, 0.0);
    let identity = DMatrix::<C>::identity(n, n);
    let p = DMatrix::<C>::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| delay(omega, period_s, i)));
    let (upper_left, upper_right, lower_left, lower_right) = match variables {
        Variables::Power => (DMatrix::zeros(n, n), identity.clone(), -p.clone(), DMatrix::zeros(n, n)),
        Variables::Wave { b } => {
            // H has a pole where some 1 + z^{−i} = 0: it cannot be built there
            let sum = &identity + &p;
            if sum.diagonal().iter().any(|x| x.norm() < SINGULAR) {
                return None;
            }
            let inv = sum.try_inverse()?;
            let two_inv = &inv * C::new(2.0, 0.0);
            let two_p_inv = &p * &two_inv;
            (
                (&two_inv - &identity) * C::new(b, 0.0),
                two_inv.clone(),
                -two_p_inv.clone(),
                -(&two_p_inv - &identity) / C::new(b, 0.0),
            )
        }
    };
    let mut h = DMatrix::<C>::from_element(2 * n, 2 * n, zero);
    h.view_mut((0, 0), (n, n)).copy_from(&upper_left);
    h.view_mut((0, n), (n, n)).copy_from(&upper_right);
    h.view_mut((n, 0), (n, n)).copy_from(&lower_left);
    h.view_mut((n, n), (n, n)).copy_from(&lower_right);
    let eye = DMatrix::<C>::identity(2 * n, 2 * n);
    let sum = &eye + &h;
    let inverse = sum.clone().try_inverse()?;
    // ∞-norm condition number: beyond 1/SINGULAR the inverse is rounding, not a value
    let norm_inf =
        |m: &DMatrix<C>| m.row_iter().map(|r| r.iter().map(|x| x.norm()).sum::<f64>()).fold(0.0, f64::max);
    if norm_inf(&sum) * norm_inf(&inverse) > 1.0 / SINGULAR {
        return None;
    }
    let s = (&h - &eye) * inverse;
    let sigma = s.svd(false, false).singular_values.max();
    Some(sigma * sigma)
}

/// What is analysed: the variables, the model, the rate ratio and the control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// Power or wave variables.
    pub variables: Variables,
    /// The paper's lifted model or the rules as implemented.
    pub model: Model,
    /// Rate ratio n.
    pub n: usize,
    /// Control period T, s.
    pub period_s: f64,
}

impl Setup {
    /// The paper's model of `variables` at ratio `n` and period `period_s`.
    #[must_use]
    pub fn paper(variables: Variables, n: usize, period_s: f64) -> Self {
        Self { variables, model: Model::Paper, n, period_s }
    }

    /// `λ_max(S*S)` at `ω`, or `None` where it is unbounded.
    #[must_use]
    pub fn lambda(&self, omega: f64, path: Path) -> Option<f64> {
        match (self.model, path) {
            (Model::Paper, Path::Block) => lambda_block(self.variables, self.n, self.period_s, omega),
            (Model::Paper, Path::Dense) => lambda_dense(self.variables, self.n, self.period_s, omega),
            (Model::Implemented(rule), _) => {
                super::implemented::lambda(self.variables, rule, self.n, self.period_s, omega, path)
            }
        }
    }

    /// The lowest `limit` frequencies on `(0, omega_max]` where the map is unbounded.
    #[must_use]
    pub fn poles(&self, omega_max: f64, limit: usize) -> Vec<f64> {
        match self.model {
            Model::Paper => poles(self.variables, self.n, self.period_s, omega_max, limit),
            Model::Implemented(_) => Vec::new(),
        }
    }

    /// How many frequencies on `(0, omega_max]` the map is unbounded at.
    #[must_use]
    pub fn pole_count(&self, omega_max: f64) -> u64 {
        match self.model {
            Model::Paper => pole_count(self.variables, self.n, self.period_s, omega_max),
            Model::Implemented(_) => 0,
        }
    }
}

/// One evaluated frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Frequency, rad/s.
    pub omega: f64,
    /// `λ_max(S*S)`, `None` where `I + H` is singular (unbounded).
    pub lambda: Option<f64>,
}

/// A sweep of `λ_max(S*S)` over a frequency grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// What was analysed.
    pub setup: Setup,
    /// Which path evaluated it.
    pub path: Path,
    /// The top of the range, rad/s.
    pub omega_max: f64,
    /// Every frequency, in increasing order.
    pub samples: Vec<Sample>,
}

/// How many of the lowest poles a [`Supremum`] lists.
pub const POLES_LISTED: usize = 8;

/// The supremum of `λ_max(S*S)` over a sweep's range.
#[derive(Clone, Debug, PartialEq)]
pub struct Supremum {
    /// `sup λ_max(S*S)` over `(0, ω_max]`; `None` when the range holds a pole (unbounded).
    pub value: Option<f64>,
    /// Where it occurs, rad/s (NaN when unbounded).
    pub omega: f64,
    /// The lowest poles in range (at most [`POLES_LISTED`]), rad/s.
    pub poles: Vec<f64>,
    /// How many poles the range holds, with multiplicity (one per block `i` and odd multiple
    /// `2m + 1`: two blocks sharing a frequency count twice).
    pub pole_count: u64,
}

/// Golden-section steps of the refinement: the bracket of two grid spacings shrinks by
/// 0.618 each, to 1e-12 of itself.
const REFINE_STEPS: usize = 58;

impl Sweep {
    /// Evaluates `K = points` frequencies evenly spaced on `(0, omega_max]`.
    #[must_use]
    pub fn run(setup: Setup, points: usize, omega_max: f64, path: Path) -> Self {
        Self::run_every(setup, points, omega_max, path, 1)
    }

    /// As [`run`](Self::run), evaluating only every `stride`-th frequency of the same grid
    /// (so two sweeps of different strides meet at the frequencies they share).
    #[must_use]
    pub fn run_every(setup: Setup, points: usize, omega_max: f64, path: Path, stride: usize) -> Self {
        Self::run_every_counted(setup, points, omega_max, path, stride, || {})
    }

    /// As [`run_every`](Self::run_every), calling `evaluated` after each frequency (a
    /// progress bar's count).
    #[must_use]
    pub fn run_every_counted(
        setup: Setup,
        points: usize,
        omega_max: f64,
        path: Path,
        stride: usize,
        mut evaluated: impl FnMut(),
    ) -> Self {
        let samples = (1..=points)
            .step_by(stride.max(1))
            .map(|k| {
                let omega = omega_max * k as f64 / points as f64;
                let sample = Sample { omega, lambda: setup.lambda(omega, path) };
                evaluated();
                sample
            })
            .collect();
        Self { setup, path, omega_max, samples }
    }

    /// The supremum over the range: unbounded (with the poles' locations) when the range
    /// holds a pole, found analytically, never from the grid; else the largest grid value,
    /// refined between its neighbours by golden-section search, so that it converges as the
    /// grid grows.
    #[must_use]
    pub fn supremum(&self) -> Supremum {
        let poles = self.setup.poles(self.omega_max, POLES_LISTED);
        let pole_count = self.setup.pole_count(self.omega_max);
        if pole_count > 0 {
            return Supremum { value: None, omega: f64::NAN, poles, pole_count };
        }
        let best = self
            .samples
            .iter()
            .enumerate()
            .filter_map(|(k, s)| Some((k, s.omega, s.lambda?)))
            .max_by(|a, b| a.2.total_cmp(&b.2));
        let Some((k, mut omega, mut value)) = best else {
            return Supremum { value: None, omega: f64::NAN, poles, pole_count };
        };
        let lo = if k > 0 { self.samples[k - 1].omega } else { 0.0 };
        let hi = self.samples.get(k + 1).map_or(self.omega_max, |s| s.omega);
        let at = |w: f64| self.setup.lambda(w, self.path).unwrap_or(f64::NEG_INFINITY);
        let ratio = 0.5 * (5.0_f64.sqrt() - 1.0);
        let (mut a, mut b) = (lo, hi);
        let (mut c, mut d) = (b - ratio * (b - a), a + ratio * (b - a));
        let (mut fc, mut fd) = (at(c), at(d));
        for _ in 0..REFINE_STEPS {
            if fc > fd {
                (b, d, fd) = (d, c, fc);
                c = b - ratio * (b - a);
                fc = at(c);
            } else {
                (a, c, fc) = (c, d, fd);
                d = a + ratio * (b - a);
                fd = at(d);
            }
        }
        for (w, f) in [(c, fc), (d, fd)] {
            if f > value {
                (omega, value) = (w, f);
            }
        }
        Supremum { value: Some(value), omega, poles, pole_count }
    }

    /// The largest `|λ_self − λ_other|` at frequencies both evaluated.
    #[must_use]
    pub fn max_disagreement(&self, other: &Sweep) -> f64 {
        let mut worst = 0.0_f64;
        let mut others = other.samples.iter().peekable();
        for a in &self.samples {
            while others.peek().is_some_and(|b| b.omega < a.omega) {
                others.next();
            }
            if let Some(b) = others.peek().filter(|b| b.omega == a.omega) {
                if let (Some(x), Some(y)) = (a.lambda, b.lambda) {
                    worst = worst.max((x - y).abs());
                }
            }
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_single_sample_wave_block_is_lossless() {
        // n = 1 is no rate transition at all: S*S = I.
        let l = lambda_block(Variables::Wave { b: 2.0 }, 1, 1e-3, 123.0).unwrap();
        assert!((l - 1.0).abs() < 1e-12, "{l}");
    }

    #[test]
    fn a_counted_sweep_calls_back_once_a_frequency_and_finds_what_the_plain_one_does() {
        let setup =
            Setup { variables: Variables::Wave { b: 1.5 }, model: Model::Paper, n: 10, period_s: 1e-3 };
        for stride in [1, 3, 7] {
            let mut calls = 0;
            let counted = Sweep::run_every_counted(setup, 100, 300.0, Path::Block, stride, || calls += 1);
            assert_eq!(calls, 100_usize.div_ceil(stride), "stride {stride}");
            assert_eq!(counted, Sweep::run_every(setup, 100, 300.0, Path::Block, stride));
        }
    }

    #[test]
    fn power_blocks_are_singular_where_a_delay_is_minus_one() {
        // i = 1 (one step of delay) at ω = π/T: e^{−jπ} = −1.
        let t = 1e-3;
        assert_eq!(lambda_block(Variables::Power, 2, t, std::f64::consts::PI / t), None);
        assert_eq!(lambda_dense(Variables::Power, 2, t, std::f64::consts::PI / t), None);
    }
}
