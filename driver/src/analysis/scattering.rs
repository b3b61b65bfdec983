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
//! Errata implemented here (see `shared/reference/NOTES.md`): the last entry of `P` in
//! `z_ve` form is `z_ve^{−(n−1)/n}` (the code uses `z^{−(i−1)}` directly); the lower-right
//! entry of each wave block (24)/(25) is `+(w − 1)/(b(w + 1))`, `w = z^{i−1}`, as (23) gives,
//! not the printed minus.
//!
//! Where `I + H` is singular (for power variables, where some `e^{−jω(i−1)T} = −1`) the norm
//! is unbounded: such frequencies are reported as singular, never given a number.

use nalgebra::{Complex, DMatrix};

/// Which variables the rate transitions act on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Variables {
    /// Velocity and force (the conventional scheme, eq. 5).
    Power,
    /// Wave variables with impedance `b` (the multirate wave transform, eq. 23).
    Wave {
        /// Wave impedance, N·m·s/rad (> 0).
        b: f64,
    },
}

/// How `λ_max(S*S)` is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// `n` closed-form 2×2 blocks (25)/(26): O(n) per frequency.
    Block,
    /// The dense (2n)×(2n) matrices: O(n³) per frequency, for cross-checking.
    Dense,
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
    /// Every frequency, in increasing order.
    pub samples: Vec<Sample>,
}

/// The result of a sweep, summarized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supremum {
    /// `sup λ_max(S*S)` over the bounded frequencies.
    pub value: f64,
    /// Where it occurs, rad/s.
    pub omega: f64,
    /// Frequencies where `I + H` is singular (the norm is unbounded there).
    pub singular: usize,
}

impl Sweep {
    /// Evaluates `K = points` frequencies evenly spaced on `(0, omega_max]`.
    #[must_use]
    pub fn run(
        variables: Variables,
        n: usize,
        period_s: f64,
        points: usize,
        omega_max: f64,
        path: Path,
    ) -> Self {
        Self::run_every(variables, n, period_s, points, omega_max, path, 1)
    }

    /// As [`run`](Self::run), evaluating only every `stride`-th frequency of the same grid
    /// (so two sweeps of different strides meet at the frequencies they share).
    #[must_use]
    pub fn run_every(
        variables: Variables,
        n: usize,
        period_s: f64,
        points: usize,
        omega_max: f64,
        path: Path,
        stride: usize,
    ) -> Self {
        let samples = (1..=points)
            .step_by(stride.max(1))
            .map(|k| {
                let omega = omega_max * k as f64 / points as f64;
                let lambda = match path {
                    Path::Block => lambda_block(variables, n, period_s, omega),
                    Path::Dense => lambda_dense(variables, n, period_s, omega),
                };
                Sample { omega, lambda }
            })
            .collect();
        Self { samples }
    }

    /// The supremum over the bounded frequencies, and how many were singular.
    #[must_use]
    pub fn supremum(&self) -> Supremum {
        let mut best = Supremum { value: f64::NEG_INFINITY, omega: f64::NAN, singular: 0 };
        for s in &self.samples {
            match s.lambda {
                Some(l) if l > best.value => {
                    best.value = l;
                    best.omega = s.omega;
                }
                Some(_) => {}
                None => best.singular += 1,
            }
        }
        best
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
    fn power_blocks_are_singular_where_a_delay_is_minus_one() {
        // i = 1 (one step of delay) at ω = π/T: e^{−jπ} = −1.
        let t = 1e-3;
        assert_eq!(lambda_block(Variables::Power, 2, t, std::f64::consts::PI / t), None);
        assert_eq!(lambda_dense(Variables::Power, 2, t, std::f64::consts::PI / t), None);
    }
}
