//! Second-order sections: the Butterworth low- and high-pass pair, made digital by the
//! bilinear transform with the cut-off pre-warped, in the transposed direct form II with the
//! output substituted into the state update (`s1 ← (b1 − a1·b0)·x − a1·s1 + s2`), so that the
//! next state waits on the input only, not on this step's output: the filter bank's loop
//! runs through two of them every step.
//!
//! The pair is power complementary on the unit circle, `|L|² + |H|² = 1` at every frequency
//! (`|L|² = 1/(1 + Ω⁴)`, `|H|² = Ω⁴/(1 + Ω⁴)` with `Ω` the pre-warped frequency over the
//! cut-off): as a one-input, two-output system it is lossless, so splitting a wave into its
//! low and high bands neither creates nor loses energy ([`crate::scheme::filter_bank`]). Each
//! filter's gain is at most 1, so alone it is passive on a wave ([`crate::rate::lowpass`]).

use crate::rate::Sample;
use libm::{cos, sin, sqrt, tan};

/// A second-order section `H(z) = (b0 + b1·z⁻¹ + b2·z⁻²)/(1 + a1·z⁻¹ + a2·z⁻²)` over samples
/// `S` (a wave, or a vector of them), at rest until it is fed.
#[derive(Clone, Copy, Debug)]
pub struct Biquad<S = f64> {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    /// `b1 − a1·b0` and `b2 − a2·b0`: the input's share of the next state.
    c1: f64,
    c2: f64,
    s1: S,
    s2: S,
}

impl<S: Sample> Biquad<S> {
    /// The Butterworth low-pass with its cut-off at `cutoff` (a fraction of the sampling rate,
    /// `f_c·T`, in `(0, 0.5)`).
    #[must_use]
    pub fn butterworth_lowpass(cutoff: f64) -> Self {
        let (k, poles) = Self::prototype(cutoff);
        let b0 = k * k * poles.0;
        Self::with(b0, 2.0 * b0, b0, poles)
    }

    /// The Butterworth high-pass with its cut-off at `cutoff` (`f_c·T`, in `(0, 0.5)`), the
    /// power complement of [`Self::butterworth_lowpass`] at the same cut-off.
    #[must_use]
    pub fn butterworth_highpass(cutoff: f64) -> Self {
        let (_, poles) = Self::prototype(cutoff);
        let b0 = poles.0;
        Self::with(b0, -2.0 * b0, b0, poles)
    }

    /// The pre-warped `K = tan(π·f_c·T)`, and the normalization and denominator shared by the
    /// pair.
    fn prototype(cutoff: f64) -> (f64, (f64, f64, f64)) {
        let k = tan(core::f64::consts::PI * cutoff);
        let (k2, root2) = (k * k, core::f64::consts::SQRT_2);
        let norm = 1.0 / (1.0 + root2 * k + k2);
        (k, (norm, 2.0 * (k2 - 1.0) * norm, (1.0 - root2 * k + k2) * norm))
    }

    fn with(b0: f64, b1: f64, b2: f64, (_, a1, a2): (f64, f64, f64)) -> Self {
        Self { b0, b1, b2, a1, a2, c1: b1 - a1 * b0, c2: b2 - a2 * b0, s1: S::zero(), s2: S::zero() }
    }

    /// Filters one sample.
    #[inline]
    pub fn filter(&mut self, x: S) -> S {
        let y = x * self.b0 + self.s1;
        self.advance(x);
        y
    }

    /// Takes one sample whose output is not needed (its state advances as by
    /// [`Self::filter`]).
    #[inline]
    pub fn advance(&mut self, x: S) {
        let s1 = self.s1;
        self.s1 = x * self.c1 + (s1 * -self.a1 + self.s2);
        self.s2 = x * self.c2 + s1 * -self.a2;
    }

    /// Its next output before the next input is known: `feedthrough()·x + pending()`.
    #[inline]
    #[must_use]
    pub fn feedthrough(&self) -> f64 {
        self.b0
    }

    /// See [`Self::feedthrough`].
    #[inline]
    #[must_use]
    pub fn pending(&self) -> S {
        self.s1
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        (self.s1, self.s2) = (S::zero(), S::zero());
    }

    /// The gain at `f` as a fraction of the sampling rate (`f·T`): `|H(e^{j2πfT})|`.
    #[must_use]
    pub fn gain(&self, f_times_t: f64) -> f64 {
        let w = 2.0 * core::f64::consts::PI * f_times_t;
        let (c1, s1, c2, s2) = (cos(w), sin(w), cos(2.0 * w), sin(2.0 * w));
        let num = (self.b0 + self.b1 * c1 + self.b2 * c2, -(self.b1 * s1 + self.b2 * s2));
        let den = (1.0 + self.a1 * c1 + self.a2 * c2, -(self.a1 * s1 + self.a2 * s2));
        sqrt((num.0 * num.0 + num.1 * num.1) / (den.0 * den.0 + den.1 * den.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pair_is_butterworth_and_power_complementary() {
        for cutoff in [0.4, 0.1, 0.005, 1.0 / 200.0, 1.0 / 4000.0] {
            let (low, high) =
                (Biquad::<f64>::butterworth_lowpass(cutoff), Biquad::<f64>::butterworth_highpass(cutoff));
            // evaluating 1 + a1 + a2 cancels to about 1e-16/cut-off²
            let tolerance = 1e-12_f64.max(1e-15 / (cutoff * cutoff));
            assert!((low.gain(0.0) - 1.0).abs() < tolerance && high.gain(0.0) < 1e-12, "{cutoff}");
            assert!(low.gain(0.5) < 1e-6 && (high.gain(0.5) - 1.0).abs() < 1e-12, "{cutoff}");
            for g in [low.gain(cutoff), high.gain(cutoff)] {
                assert!((g - core::f64::consts::FRAC_1_SQRT_2).abs() < tolerance.max(1e-9), "−3 dB: {g}");
            }
            for k in 0..=1000 {
                let f = 0.5 * f64::from(k) / 1000.0;
                let sum = low.gain(f).powi(2) + high.gain(f).powi(2);
                assert!(
                    (sum - 1.0).abs() < tolerance.max(1e-9),
                    "cut-off {cutoff}, f·T = {f}: |L|² + |H|² = {sum}"
                );
            }
        }
    }

    /// Time domain: the split's output energy never exceeds its input's, at any instant
    /// (a lossless system from rest), and over a long input it equals it.
    #[test]
    fn splitting_a_signal_keeps_its_energy() {
        let cutoff = 1.0 / 200.0;
        let (mut low, mut high) =
            (Biquad::<f64>::butterworth_lowpass(cutoff), Biquad::<f64>::butterworth_highpass(cutoff));
        let (mut input, mut output) = (0.0, 0.0);
        let mut seed = 12345_u64;
        for k in 0..20_000 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let x = if k < 10_000 { (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5 } else { 0.0 };
            let (l, h) = (low.filter(x), high.filter(x));
            input += x * x;
            output += l * l + h * h;
            assert!(output <= input * (1.0 + 1e-12) + 1e-300, "step {k}: {output} > {input}");
        }
        assert!((output - input).abs() < 1e-9 * input, "all of it comes out: {output} vs {input}");
    }
}
