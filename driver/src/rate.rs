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
//! domain, although its frequency-domain scattering norm is one (see NOTES.md and the
//! property tests). The hold sends exactly what it receives (`n·T·v²/2` both ways).

use haptic_hal::OutOfRange;

/// Which sample of a slow period the downsampler emits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "std", serde(rename_all = "kebab-case"))]
pub enum DownsampleRule {
    /// The first sample of each period (the paper's downsampler); emitted at once.
    First,
    /// The mean over the period (passive); emitted with the period's last sample.
    #[default]
    Mean,
}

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

/// The hold upsampler for wave variables: each sample is held for at most `n` control steps
/// (one VE period), then zero until the next one arrives.
///
/// Held exactly `n` steps, a sample delivers exactly the energy `n·T·v²/2` the VE side paid
/// for it, which is the energy neutrality of the plain [`Hold`]. Held longer (a VE answering
/// late, or stalled), it would deliver more than was paid: not passive. Zero carries no
/// energy, so a late VE costs the operator some rendering, never stability. With answers on
/// time (virtual time, or a healthy real-time VE) the two holds are identical.
///
/// ```
/// use haptic_driver::rate::{RateRatio, WaveHold};
/// let mut hold = WaveHold::new(RateRatio::new(2).unwrap());
/// hold.set(3.0);
/// assert_eq!([hold.take(), hold.take(), hold.take()], [3.0, 3.0, 0.0]);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct WaveHold {
    value: f64,
    remaining: u32,
    n: u32,
}

impl WaveHold {
    /// A hold for VE periods of `n` steps, starting at zero.
    #[must_use]
    pub fn new(n: RateRatio) -> Self {
        Self { value: 0.0, remaining: 0, n: n.get() }
    }

    /// A new sample, to be held for the next `n` steps.
    #[inline]
    pub fn set(&mut self, value: f64) {
        self.value = value;
        self.remaining = self.n;
    }

    /// The sample for this step (zero once it has been held `n` steps).
    #[inline]
    pub fn take(&mut self) -> f64 {
        if self.remaining == 0 {
            return 0.0;
        }
        self.remaining -= 1;
        self.value
    }
}
