//! Time-domain energy audits of the rate-transition block alone, driven by random and
//! adversarial inputs.
//!
//! The block sits between a haptic port (sampled every T) and a VE port (every `n·T`). Its
//! *absorbed energy* after step `k` is everything that went in minus everything that came
//! out, over both ports; a passive block never lets it go below zero. Energies are in units
//! of `T` (the period drops out).
//!
//! * Wave variables: `u` comes in at the haptic port and is downsampled out at the VE port;
//!   `v` comes in at the VE port and is held out at the haptic port. A wave `s` carried for a
//!   time `τ` carries `τ·s²/2`.
//! * Power variables (the conventional scheme): the velocity comes in at the haptic port and is
//!   downsampled out to the VE; the VE's force is held out at the haptic port. Power in is
//!   `ẋ·f` at the haptic port and `−ẋ_ve·f_ve·n` at the VE port.
//!
//! Timing is the schemes': the downsampler emits at the first (`First`) or last (`Mean`)
//! sample of a period; a returning wave acts from the next step, a returning force from
//! the same step.

use haptic_driver::rate::{DownsampleRule, Downsampler, Hold, RateRatio};
use rand::{Rng, SeedableRng};

pub use super::choices::Block;

/// The lowest absorbed energy over a run of the block, in units of `T`.
///
/// `fast` is the haptic port's input (one per step: `u_l` or `ẋ`), `slow` the VE port's
/// (one per VE update: `v_r` or `f_ve`, used in turn, repeating if short).
#[must_use]
pub fn min_absorbed(block: Block, rule: DownsampleRule, n: RateRatio, fast: &[f64], slow: &[f64]) -> f64 {
    let n_f = f64::from(n.get());
    let mut downsampler = Downsampler::new(rule, n);
    let mut hold = Hold::new(0.0);
    let mut updates = 0_usize;
    let (mut absorbed, mut minimum) = (0.0_f64, 0.0_f64);
    for &x in fast {
        let emitted = downsampler.push(x);
        let answer = emitted.map(|_| {
            let a = slow.get(updates % slow.len().max(1)).copied().unwrap_or(0.0);
            updates += 1;
            a
        });
        match block {
            Block::Wave => {
                // the held v of this step was decided before this step's update
                absorbed += 0.5 * (x * x - hold.get() * hold.get());
                if let (Some(u_r), Some(v_r)) = (emitted, answer) {
                    absorbed += 0.5 * n_f * (v_r * v_r - u_r * u_r);
                    hold.set(v_r);
                }
            }
            Block::Power => {
                // a returning force acts in the same step
                if let (Some(velocity), Some(force)) = (emitted, answer) {
                    absorbed -= n_f * velocity * force;
                    hold.set(force);
                }
                absorbed += x * hold.get();
            }
        }
        minimum = minimum.min(absorbed);
    }
    minimum
}

/// The worst case found by [`audit`].
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// The lowest absorbed energy over every input tried, in units of `T`.
    pub min_absorbed: f64,
    /// The input that produced it: `random #k` or the name of an adversarial input.
    pub input: String,
    /// Inputs tried.
    pub inputs: usize,
}

/// Drives the block with `trials` random inputs (uniform in [−1, 1], 20 VE periods long,
/// seeded) and the adversarial inputs below, and reports the worst.
///
/// Adversarial inputs: a pulse on the first step of every period (what the first-sample rule
/// over-sends), a pulse on the last step, a sign that alternates every step, and a ramp.
#[must_use]
pub fn audit(block: Block, rule: DownsampleRule, n: RateRatio, trials: usize, seed: u64) -> Finding {
    audit_counted(block, rule, n, trials, seed, || {})
}

/// The inputs of an [`audit`] of `trials` random ones: the adversarial ones and those.
#[must_use]
pub fn inputs_of(trials: usize) -> usize {
    ADVERSARIAL + trials
}

/// How many adversarial inputs an [`audit`] tries.
const ADVERSARIAL: usize = 5;

/// As [`audit`], calling `evaluated` after each input (a progress bar's count; there are
/// [`inputs_of`]`(trials)`).
#[must_use]
pub fn audit_counted(
    block: Block,
    rule: DownsampleRule,
    n: RateRatio,
    trials: usize,
    seed: u64,
    mut evaluated: impl FnMut(),
) -> Finding {
    let len = 20 * n.get() as usize;
    let periods = 20;
    let pulse = |at: usize| (0..len).map(move |k| f64::from(u8::from(k % n.get() as usize == at))).collect();
    let mut inputs: Vec<(String, Vec<f64>, Vec<f64>)> = vec![
        ("pulse at each period's first step".into(), pulse(0), vec![0.0]),
        ("pulse at each period's last step".into(), pulse(n.get() as usize - 1), vec![0.0]),
        ("pulse with the VE pushing back".into(), pulse(0), vec![1.0]),
        (
            "alternating sign".into(),
            (0..len).map(|k| if k % 2 == 0 { 1.0 } else { -1.0 }).collect(),
            vec![0.5, -0.5],
        ),
        ("ramp".into(), (0..len).map(|k| k as f64 / len as f64).collect(), vec![0.3]),
    ];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    for k in 0..trials {
        let fast = (0..len).map(|_| rng.random_range(-1.0..=1.0)).collect();
        let slow = (0..periods).map(|_| rng.random_range(-1.0..=1.0)).collect();
        inputs.push((format!("random #{k}"), fast, slow));
    }
    let count = inputs.len();
    let (input, min_absorbed) = inputs
        .into_iter()
        .map(|(name, fast, slow)| {
            let absorbed = min_absorbed(block, rule, n, &fast, &slow);
            evaluated();
            (name, absorbed)
        })
        .fold((String::new(), f64::INFINITY), |best, next| if next.1 < best.1 { next } else { best });
    Finding { min_absorbed, input, inputs: count }
}
