//! Rate transitions between the fast haptic loop (period T) and the slow environment
//! (period `T_ve = n·T`).
//!
//! * [`Downsampler`] (fast → slow) takes `n` samples and emits one.
//!   [`DownsampleRule::First`] is the paper's (Fig. 4: the first sample of each slow period);
//!   [`DownsampleRule::Mean`] emits the period's mean.
//! * [`Hold`] (slow → fast) is the zero-order-hold upsampler: it repeats the last sample.
//!
//! # Energy on wave variables
//! A wave sample `u` carried for a time `τ` carries energy `τ·u²/2`. Over one slow period
//! the downsampler receives `T·Σᵢ uᵢ²/2` and sends `n·T·u_r²/2`. For `Mean`,
//! `n·ū² ≤ Σ uᵢ²` (Cauchy–Schwarz), so it never sends more than it received: it is passive
//! for every input sequence. For `First`, `n·u₀²` exceeds `Σ uᵢ²` whenever the first sample
//! is larger than the period's RMS: the paper's downsampler is *not* passive in the time
//! domain, although its frequency-domain scattering norm is one (see `analysis::scattering` on the paper's model and the
//! property tests). The hold sends exactly what it receives (`n·T·v²/2` both ways).

use haptic_hal::OutOfRange;
use libm::{copysign, sqrt};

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
}

haptic_hal::names!(DownsampleRule { First => "first", Mean => "mean" });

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
pub struct Downsampler {
    rule: DownsampleRule,
    n: u32,
    inv_n: f64,
    index: u32,
    sum: f64,
}

impl Downsampler {
    /// A downsampler by `n` with the given rule, at the start of a period.
    #[must_use]
    pub fn new(rule: DownsampleRule, n: RateRatio) -> Self {
        Self { rule, n: n.get(), inv_n: 1.0 / f64::from(n.get()), index: 0, sum: 0.0 }
    }

    /// Takes one fast sample; returns the slow sample when this one completes it.
    #[inline]
    pub fn push(&mut self, sample: f64) -> Option<f64> {
        let index = self.index;
        self.index = if index + 1 == self.n { 0 } else { index + 1 };
        match self.rule {
            DownsampleRule::First => (index == 0).then_some(sample),
            DownsampleRule::Mean => {
                self.sum += sample;
                (index + 1 == self.n).then(|| {
                    let mean = self.sum * self.inv_n;
                    self.sum = 0.0;
                    mean
                })
            }
        }
    }

    /// The rule in use.
    #[must_use]
    pub fn rule(&self) -> DownsampleRule {
        self.rule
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
pub struct Hold {
    value: f64,
}

impl Hold {
    /// A hold starting at `initial`.
    #[must_use]
    pub const fn new(initial: f64) -> Self {
        Self { value: initial }
    }

    /// Replaces the held sample.
    #[inline]
    pub fn set(&mut self, value: f64) {
        self.value = value;
    }

    /// The held sample.
    #[inline]
    #[must_use]
    pub fn get(&self) -> f64 {
        self.value
    }
}

/// The hold upsampler for wave variables, supervised by energy: each sample is held for its
/// own VE period (`n` control steps), and, if the next one has not arrived by then (lost, or
/// a VE answering late), for up to [`WaveHold::CREDIT_PERIODS`] periods more on credit; then
/// zero.
///
/// Held exactly `n` steps, a sample delivers the energy `n·T·v²/2` the VE side paid for it.
/// The periods on credit deliver energy nobody has paid for yet. Every sample therefore
/// comes with the total its sender emitted before it ([`WaveHold::set`]), and the hold keeps
/// an account of what it delivered: a sample arriving with the account overdrawn is shrunk
/// until it is settled, and no new credit is given while a debt is left. The hold never
/// owes more than `CREDIT_PERIODS` periods of one sample, `CREDIT_PERIODS·n·T·v²/2`: it is
/// passive up to that bounded credit. In steady contact a lost sample equals the one held in
/// its place, so the credit costs nothing and, unlike a zero, the handle does not move (a
/// zero lets it sink about `f·T_ve/(2b)` into the wall per lost sample, for good: wave
/// variables carry no position).
///
/// ```
/// use haptic_driver::rate::{RateRatio, WaveHold};
/// let mut hold = WaveHold::new(RateRatio::new(2).unwrap());
/// hold.set(3.0, 0.0);
/// // its own period (2 steps), three more on credit, then nothing
/// let taken: Vec<f64> = (0..9).map(|_| hold.take()).collect();
/// assert_eq!(taken, [3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 0.0]);
/// // the sender had emitted only the 3.0 before this one: the 6 steps on credit are unpaid,
/// // so this sample is shrunk (2² − 6·3²/2 < 0: to nothing)
/// hold.set(2.0, 9.0);
/// assert_eq!(hold.take(), 0.0);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct WaveHold {
    value: f64,
    remaining: u32,
    credit: u32,
    n: u32,
    /// The sender's `Σ v²` through the sample held now.
    received: f64,
    /// `Σ v²` delivered beyond what was paid for (negative: paid for and not delivered, which
    /// later credit may use).
    owed: f64,
}

impl WaveHold {
    /// How many VE periods a sample may be held beyond its own, on credit. Three periods
    /// bridge four missing samples in a row; at 20 % loss each way (36 % of VE periods
    /// without a fresh `v`) that is most gaps.
    pub const CREDIT_PERIODS: u32 = 3;

    /// A hold for VE periods of `n` steps, starting at zero.
    #[must_use]
    pub fn new(n: RateRatio) -> Self {
        Self { value: 0.0, remaining: 0, credit: 0, n: n.get(), received: 0.0, owed: 0.0 }
    }

    /// A new sample `value`, to be held for the next `n` steps, from a sender that had emitted
    /// samples whose squares sum to `emitted_before` before it.
    #[inline]
    pub fn set(&mut self, value: f64, emitted_before: f64) {
        let n = f64::from(self.n);
        // the steps of its own period the last sample did not get to were paid for
        self.owed -= f64::from(self.remaining) * self.value * self.value;
        // the samples lost since the last one pay for what was delivered on credit; a debt
        // left over is taken off this sample (a NaN passes through: never a quiet zero)
        let account = n * (emitted_before - self.received) - self.owed;
        self.received = emitted_before + value * value;
        (self.value, self.owed) = if account < 0.0 {
            let left = value * value + account / n;
            if left >= 0.0 {
                (copysign(sqrt(left), value), 0.0)
            } else {
                (0.0, -left * n)
            }
        } else {
            (value, -account)
        };
        self.remaining = self.n;
        // credit again only once no debt is left
        self.credit = if self.owed > 0.0 { 0 } else { self.n.saturating_mul(Self::CREDIT_PERIODS) };
    }

    /// The sample for this step: held `n` steps, up to `CREDIT_PERIODS·n` more on credit,
    /// then zero.
    #[inline]
    pub fn take(&mut self) -> f64 {
        if self.remaining > 0 {
            self.remaining -= 1;
        } else if self.credit > 0 {
            self.credit -= 1;
            self.owed += self.value * self.value;
        } else {
            return 0.0;
        }
        self.value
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
        assert_eq!(DownsampleRule::ALL.map(DownsampleRule::name), ["first", "mean"]);
        for wrong in ["", "x", "Mean", "last"] {
            let error = wrong.parse::<DownsampleRule>().unwrap_err();
            assert_eq!(error.to_string(), "expected one of: first, mean", "{wrong:?}");
        }
    }
}
