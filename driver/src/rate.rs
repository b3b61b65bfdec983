//! Rate transitions between the fast haptic loop (period T) and the slow environment
//! (period `T_ve = n·T`).
//!
//! * [`Downsampler`] (fast → slow) takes `n` samples and emits one.
//!   [`DownsampleRule::First`] is the paper's (Fig. 4: the first sample of each slow period);
//!   [`DownsampleRule::Mean`] emits the period's mean; [`DownsampleRule::Lowpass`] filters
//!   below the VE's Nyquist frequency first ([`lowpass`]).
//! * [`Hold`] (slow → fast) is the zero-order-hold upsampler: it repeats the last sample.
//!
//! # Energy on wave variables
//! A wave sample `u` carried for a time `τ` carries energy `τ·u²/2`. Over one slow period
//! the downsampler receives `T·Σᵢ uᵢ²/2` and sends `n·T·u_r²/2`. For `Mean`,
//! `n·ū² ≤ Σ uᵢ²` (Cauchy–Schwarz), so it never sends more than it received: it is passive
//! for every input sequence. For `First`, `n·u₀²` exceeds `Σ uᵢ²` whenever the first sample
//! is larger than the period's RMS: the paper's downsampler is *not* passive in the time
//! domain, although its frequency-domain scattering norm is one (see `analysis::scattering` on the paper's model and the
//! property tests). `Lowpass` keeps the mean's account explicitly (its filter alone leaks a
//! little through aliasing; see [`lowpass`]). The hold sends exactly what it receives
//! (`n·T·v²/2` both ways).

pub mod lowpass;

use haptic_hal::OutOfRange;
use libm::{copysign, sqrt};
use lowpass::AntiAlias;

/// What the plain rate transitions carry: a scalar wave (one axis) or a vector of them (an
/// `N`-axis port, [`crate::axes`]). For `f64` every operation is the scalar one, so the
/// one-axis path rounds as it always has.
pub trait Sample: Copy + core::ops::Add<Output = Self> + core::ops::Mul<f64, Output = Self> {
    /// The zero sample.
    fn zero() -> Self;
    /// Its squared norm: twice the energy it carries per unit of time.
    fn norm_sqr(self) -> f64;
}

impl Sample for f64 {
    #[inline]
    fn zero() -> Self {
        0.0
    }
    #[inline]
    fn norm_sqr(self) -> f64 {
        self * self
    }
}

impl<const N: usize> Sample for nalgebra::SVector<f64, N> {
    #[inline]
    fn zero() -> Self {
        Self::zeros()
    }
    #[inline]
    fn norm_sqr(self) -> f64 {
        self.norm_squared()
    }
}

/// Which sample of a slow period the downsampler emits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum DownsampleRule {
    /// The first sample of each period (the paper's downsampler); emitted at once.
    First,
    /// The mean over the period (passive); emitted with the period's last sample.
    #[default]
    Mean,
    /// A second-order Butterworth low-pass at `f_ve/4` (the anti-aliasing rule of Yasrebi &
    /// Constantinescu), sampled with the period's last sample and kept passive by an energy
    /// account (see [`lowpass`]).
    Lowpass,
}

haptic_hal::names!(DownsampleRule { First => "first", Mean => "mean", Lowpass => "lowpass" });

/// A rate ratio `n = T_ve / T >= 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RateRatio(u32);

impl RateRatio {
    /// A ratio of `n` fast periods per slow period.
    ///
    /// # Errors
    /// [`OutOfRange`] for `n = 0`.
    pub fn new(n: u32) -> Result<Self, OutOfRange> {
        if n == 0 {
            Err(OutOfRange::new("n", 0.0, "an integer >= 1"))
        } else {
            Ok(Self(n))
        }
    }

    /// The ratio `n`.
    #[must_use]
    pub fn get(self) -> u32 {
        self.0
    }
}

/// Fast-to-slow rate transition: `n` samples in, one out.
///
/// ```
/// use haptic_driver::rate::{DownsampleRule, Downsampler, RateRatio};
/// let mut first = Downsampler::new(DownsampleRule::First, RateRatio::new(3).unwrap());
/// let mut mean = Downsampler::new(DownsampleRule::Mean, RateRatio::new(3).unwrap());
/// let out_first: Vec<_> = [1.0, 2.0, 6.0].iter().map(|&u| first.push(u)).collect();
/// let out_mean: Vec<_> = [1.0, 2.0, 6.0].iter().map(|&u| mean.push(u)).collect();
/// assert_eq!(out_first, [Some(1.0), None, None]);
/// assert_eq!(out_mean, [None, None, Some(3.0)]);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Downsampler<S = f64> {
    rule: DownsampleRule,
    n: u32,
    inv_n: f64,
    index: u32,
    sum: S,
    lowpass: AntiAlias<S>,
}

impl Downsampler {
    /// A downsampler of scalar samples by `n` with the given rule, at the start of a period.
    #[must_use]
    pub fn new(rule: DownsampleRule, n: RateRatio) -> Self {
        Self::of(rule, n)
    }
}

impl<S: Sample> Downsampler<S> {
    /// A downsampler of samples `S` (a vector of waves: `Downsampler::<Vector<3>>::of`) by
    /// `n` with the given rule, at the start of a period.
    #[must_use]
    pub fn of(rule: DownsampleRule, n: RateRatio) -> Self {
        Self {
            rule,
            n: n.get(),
            inv_n: 1.0 / f64::from(n.get()),
            index: 0,
            sum: S::zero(),
            lowpass: AntiAlias::new(n.get()),
        }
    }

    /// Takes one fast sample; returns the slow sample when this one completes it.
    #[inline]
    pub fn push(&mut self, sample: S) -> Option<S> {
        let index = self.index;
        self.index = if index + 1 == self.n { 0 } else { index + 1 };
        match self.rule {
            DownsampleRule::First => (index == 0).then_some(sample),
            DownsampleRule::Mean => {
                self.sum = self.sum + sample;
                (index + 1 == self.n).then(|| {
                    let mean = self.sum * self.inv_n;
                    self.sum = S::zero();
                    mean
                })
            }
            DownsampleRule::Lowpass => {
                let filtered = self.lowpass.filter(sample);
                (index + 1 == self.n).then(|| self.lowpass.emit(filtered))
            }
        }
    }

    /// How many slow samples the low-pass rule's energy account scaled down since the start
    /// (0 for the other rules; see [`lowpass`]).
    #[must_use]
    pub fn clipped(&self) -> u64 {
        self.lowpass.clipped()
    }

    /// The rule in use.
    #[must_use]
    pub fn rule(&self) -> DownsampleRule {
        self.rule
    }

    /// Back to the start of a period, nothing accumulated.
    pub fn reset(&mut self) {
        self.index = 0;
        self.sum = S::zero();
        self.lowpass.reset();
    }
}

/// Slow-to-fast rate transition: holds the last slow sample (zero-order hold).
///
/// ```
/// use haptic_driver::rate::Hold;
/// let mut hold = Hold::new(0.0);
/// assert_eq!(hold.get(), 0.0);
/// hold.set(2.5);
/// assert_eq!(hold.get(), 2.5);
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct Hold<S = f64> {
    value: S,
}

impl<S: Copy> Hold<S> {
    /// A hold starting at `initial`.
    #[must_use]
    pub const fn new(initial: S) -> Self {
        Self { value: initial }
    }

    /// Replaces the held sample.
    #[inline]
    pub fn set(&mut self, value: S) {
        self.value = value;
    }

    /// The held sample.
    #[inline]
    #[must_use]
    pub fn get(&self) -> S {
        self.value
    }
}

/// The hold upsampler for wave variables, supervised by energy: each sample is held for its
/// own VE period (`n` control steps) and, if the next one has not arrived by then (lost, or a
/// VE answering late), for as long as the hold's energy account allows.
///
/// Held exactly `n` steps, a sample delivers the energy `n·T·v²/2` the VE side paid for it.
/// Every sample comes with the total its sender paid into the channel before it
/// ([`WaveHold::set`]: the `Σ v²` of its answers, and what the sender chose to grant besides),
/// so the hold knows what the samples it never received had paid, and keeps a *balance*: what
/// was paid for and not delivered, beyond the held sample's own remaining steps (negative:
/// owed, delivered on credit). The balance is capped (savings beyond the cap are
/// dissipated). The rule, at every step: the held sample is displayed in full as long as the
/// balance after the step stays above `−credit`, `credit = min(CREDIT_PERIODS·n·v², cap)`;
/// beyond that it is shrunk to what keeps the balance there, to zero at worst. So the hold
/// never owes more than its credit (in units of `T/2`): passive up to that bound.
///
/// A debt is settled by what the samples it bridged had paid when their account arrives
/// (in steady contact a lost sample equals the one held in its place, and the credit costs
/// nothing) and by the sender's grants; otherwise it is left standing: a sample is shrunk
/// only as far as the bound needs, never zeroed for whole periods to repay a debt at once. A
/// zero lets the handle sink about `f·T_ve/(2b)` into the wall per VE period, for good (wave
/// variables carry no position), so the hold avoids one wherever the account allows.
///
/// ```
/// use haptic_driver::rate::{RateRatio, WaveHold};
/// let mut hold = WaveHold::new(RateRatio::new(2).unwrap());
/// hold.set(3.0, 0.0);
/// // its own period (2 steps), then on credit: CREDIT_PERIODS·n·3² = 6·9, spent in 6 steps
/// let taken: Vec<f64> = (0..9).map(|_| hold.take()).collect();
/// assert_eq!(taken, [3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 0.0]);
/// // the sender had emitted only the 3.0 before this one: the hold owes 6·3² = 54, more
/// // than this sample's own step and credit (2² + 6·2²): shrunk to nothing, its own period
/// // pays 2² of the debt per step
/// hold.set(2.0, 9.0);
/// assert_eq!(hold.take(), 0.0);
/// // the next comes with 25 more paid (the 2² and a grant of 21 from the sender): the debt
/// // is settled, and this one is held in full
/// hold.set(1.0, 9.0 + 4.0 + 21.0);
/// assert_eq!(hold.take(), 1.0);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct WaveHold<S = f64> {
    value: S,
    /// Steps of its own period the held sample has left.
    remaining: u32,
    n: u32,
    /// The sender's `Σ v²` through the sample held now.
    received: f64,
    /// `Σ v²` paid for and not delivered, beyond the held sample's remaining own steps
    /// (negative: delivered on credit).
    balance: f64,
    /// The most the hold may owe, `Σ v²` (units of `T/2`).
    credit_cap: f64,
    /// The most the balance keeps, `Σ v²` (units of `T/2`).
    savings: f64,
}

/// A sample [`WaveHold`] holds: a wave variable, one (`f64`) or a vector of them, whose
/// energy is its square (in units of `T/2` per step) and which the hold shrinks along itself.
pub trait HeldWave: Copy {
    /// The zero sample.
    fn zero() -> Self;
    /// `k` times its square (`k·v·v`, in that order for `f64`).
    fn scaled_square(&self, k: f64) -> f64;
    /// The sample along itself with the square `square` (`< ` its own, `> 0`).
    #[must_use]
    fn shrunk_to(&self, square: f64) -> Self;
}

impl HeldWave for f64 {
    #[inline]
    fn zero() -> Self {
        0.0
    }
    #[inline]
    fn scaled_square(&self, k: f64) -> f64 {
        k * self * self
    }
    #[inline]
    fn shrunk_to(&self, square: f64) -> Self {
        copysign(sqrt(square), *self)
    }
}

impl<const N: usize> HeldWave for nalgebra::SVector<f64, N> {
    #[inline]
    fn zero() -> Self {
        Self::zeros()
    }
    #[inline]
    fn scaled_square(&self, k: f64) -> f64 {
        k * self.norm_squared()
    }
    #[inline]
    fn shrunk_to(&self, square: f64) -> Self {
        self * sqrt(square / self.norm_squared())
    }
}

impl WaveHold {
    /// The hold's credit in VE periods of the held sample's energy (at most
    /// [`WaveHold::CREDIT_J`] in the wave controller): with nothing saved, it bridges that many
    /// missing samples in a row. Savings bridge more.
    pub const CREDIT_PERIODS: u32 = 3;

    /// The most the wave controller's hold owes whatever the sample, J (with
    /// [`WaveHold::with_energy_limits`]): the tolerance of its passivity.
    pub const CREDIT_J: f64 = 1e-3;

    /// The most the wave controller's hold keeps paid for and not delivered, J: what its
    /// sender pays beyond it is dissipated, so that a long run cannot bank energy for a large
    /// burst later. In steady contact under 0.5 N·m at `b = 1.5`, `T_ve = 50 ms`, it bridges a
    /// gap of about 24 VE periods.
    pub const SAVINGS_J: f64 = 0.05;
}

impl<S: HeldWave> WaveHold<S> {
    /// A hold for VE periods of `n` steps, starting at zero.
    #[must_use]
    pub fn new(n: RateRatio) -> Self {
        Self {
            value: S::zero(),
            remaining: 0,
            n: n.get(),
            received: 0.0,
            balance: 0.0,
            credit_cap: f64::INFINITY,
            savings: f64::INFINITY,
        }
    }

    /// The same hold for control period `period_s`, owing at most `credit_j` (beyond the
    /// relative credit's own bound) and keeping at most `savings_j` paid for and not delivered.
    #[must_use]
    pub fn with_energy_limits(mut self, period_s: f64, credit_j: f64, savings_j: f64) -> Self {
        let per_unit_j = 0.5 * period_s;
        (self.credit_cap, self.savings) = (credit_j / per_unit_j, savings_j / per_unit_j);
        self
    }

    /// A new sample `value`, to be held for the next `n` steps, from a sender that had emitted
    /// samples whose squares sum to `emitted_before` before it.
    #[inline]
    pub fn set(&mut self, value: S, emitted_before: f64) {
        let n = f64::from(self.n);
        // the steps of its own period the last sample did not get to were paid for, and so
        // were the samples lost since it (a NaN passes through: never a quiet zero)
        let unused = self.value.scaled_square(f64::from(self.remaining));
        self.balance += unused + n * (emitted_before - self.received);
        // savings are capped, so that a long run cannot bank energy for a large burst later
        if self.balance > self.savings {
            self.balance = self.savings;
        }
        self.received = emitted_before + value.scaled_square(1.0);
        self.value = value;
        self.remaining = self.n;
    }

    /// The sample for this step: the held one, or less where the credit is spent.
    #[inline]
    pub fn take(&mut self) -> S {
        let (value, v2) = (self.value, self.value.scaled_square(1.0));
        let own = if self.remaining > 0 { v2 } else { 0.0 };
        let credit = (f64::from(WaveHold::CREDIT_PERIODS) * f64::from(self.n) * v2).min(self.credit_cap);
        let available = self.balance + credit + own;
        // in full unless the account is short (a NaN passes through: never a quiet zero)
        let short = v2.partial_cmp(&available) == Some(core::cmp::Ordering::Greater);
        let taken = if !short {
            value
        } else if available > 0.0 {
            value.shrunk_to(available)
        } else {
            S::zero()
        };
        self.remaining = self.remaining.saturating_sub(1);
        self.balance -= taken.scaled_square(1.0) - own;
        taken
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn a_rule_parses_from_its_name_and_displays_it() {
        for rule in DownsampleRule::ALL {
            assert_eq!(rule.to_string(), rule.name());
            assert_eq!(rule.name().parse::<DownsampleRule>(), Ok(rule));
        }
        assert_eq!(DownsampleRule::ALL.map(DownsampleRule::name), ["first", "mean", "lowpass"]);
        for wrong in ["", "x", "Mean", "last"] {
            let error = wrong.parse::<DownsampleRule>().unwrap_err();
            assert_eq!(error.to_string(), "expected one of: first, mean, lowpass", "{wrong:?}");
        }
    }
}
