//! The baselines' ports are passive in their own accounting under random inputs: whatever
//! the handle does (random steps, encoder-like zero steps among them) and whatever the VE
//! answers (random forces, some periods without an answer),
//!
//! * `tdpa`: the passivity observer, after the controller, is never negative after a step
//!   that moved (the controller cancels any deficit it can act on), and its measured part
//!   is the plain sum `Σ f_{k−1}·Δθ_k`;
//! * `eba`: its second bound's energy is the plain sum `W = Σ f_{k−1}·Δθ_k`, and with the
//!   coming period's motion predicted as the last one's it never goes negative after a step
//!   that moved;
//! * `pspm`: `W + Σ b·Δθ²/T = ½K_c·(θ − y)² + R`, and the reservoir owes at most one
//!   crossing's `½K_c·Δθ²` (of the widest step so far: a debt waits for the damping).

use haptic_driver::rate::{DownsampleRule, RateRatio};
use haptic_driver::scheme::conventional::{ForceSample, PowerSample};
use haptic_driver::scheme::eba::EbaHaptic;
use haptic_driver::scheme::pspm::PspmHaptic;
use haptic_driver::scheme::tdpa::TdpaHaptic;
use haptic_driver::scheme::{HapticHalf, Port};
use proptest::prelude::*;

const T: f64 = 1e-3;

/// A VE answering each period with the next force of a list (or nothing).
struct Answers<'a>(&'a [Option<f64>], usize);

impl Port<PowerSample, ForceSample> for Answers<'_> {
    fn send(&mut self, _: PowerSample) {}
    fn recv(&mut self) -> Option<ForceSample> {
        self.1 += 1;
        self.0[(self.1 - 1) % self.0.len()].map(ForceSample)
    }
}

/// The handle's path: steps of up to six encoder counts, zero among them.
fn steps() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec((-6i32..=6).prop_map(|c| f64::from(c) * 1.57e-4), 1..400)
}

fn answers() -> impl Strategy<Value = Vec<Option<f64>>> {
    prop::collection::vec(prop::option::weighted(0.7, -3.0..3.0_f64), 1..40)
}

/// Runs `haptic` along `steps`, calling `check(k, θ, W, Σ b·Δθ²/T, haptic)` after each step.
fn drive<H: HapticHalf<Up = PowerSample, Down = ForceSample>>(
    mut haptic: H,
    steps: &[f64],
    answers: &[Option<f64>],
    b: f64,
    mut check: impl FnMut(usize, f64, f64, f64, f64, &H),
) {
    haptic.start(1.5);
    let mut port = Answers(answers, 0);
    let (mut theta, mut force, mut work, mut dissipated) = (1.5, 0.0, 0.0, 0.0);
    for (k, step) in steps.iter().enumerate() {
        let d = (theta + step) - theta; // the step as the half sees it, rounded
        theta += step;
        work += force * d;
        dissipated += b * d * d / T;
        force = haptic.step(theta, &mut port).force_nm;
        check(k, theta, work, dissipated, d, &haptic);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn tdpa_leaves_no_deficit(steps in steps(), answers in answers(), n in 1u32..60, damping in 0.0..2.0_f64) {
        let tdpa = TdpaHaptic::new(T, RateRatio::new(n).unwrap(), DownsampleRule::Mean, damping);
        drive(tdpa, &steps, &answers, 0.0, |k, _, work, _, d, h| {
            assert!((h.measured_j() - work).abs() <= 1e-12 * (1.0 + work.abs()), "{k}");
            if d != 0.0 {
                // (to rounding: the controller cancels a sum as large as the work observed)
                let rounding = 1e-12 * (1.0 + h.measured_j().abs());
                assert!(h.observed_j() >= -rounding, "{k}: {} of {}", h.observed_j(), h.measured_j());
            }
        });
    }

    #[test]
    fn eba_bounds_the_energy(steps in steps(), answers in answers(), n in 1u32..60, b in 0.0..0.5_f64) {
        let eba = EbaHaptic::new(T, RateRatio::new(n).unwrap(), DownsampleRule::Mean, 0.0, b);
        drive(eba, &steps, &answers, b, |k, _, work, _, d, h| {
            assert!((h.energy_j() - work).abs() <= 1e-12 * (1.0 + work.abs()), "{k}: {} vs {work}", h.energy_j());
            if d != 0.0 {
                // to rounding, relative to the energies summed (an absolute 1e-12 J failed on a
                // random case at −1.8e-12 J)
                let rounding = 1e-12 * (1.0 + h.energy_j().abs());
                assert!(h.predicted_j() >= -rounding, "{k}: {} of {}", h.predicted_j(), h.energy_j());
            }
        });
    }

    #[test]
    fn pspm_keeps_its_reservoir(steps in steps(), answers in answers(), n in 1u32..60, b in 0.0..0.5_f64, k_c in 10.0..3000.0_f64) {
        let pspm = PspmHaptic::new(T, RateRatio::new(n).unwrap(), DownsampleRule::Mean, 0.0, b, k_c);
        let mut widest: f64 = 0.0;
        drive(pspm, &steps, &answers, b, |k, theta, work, dissipated, d, h| {
            widest = widest.max(d * d);
            let spring = 0.5 * k_c * (theta - h.set_position_rad()).powi(2);
            let sum = spring + h.reservoir_j();
            assert!((work + dissipated - sum).abs() <= 1e-9 * (1.0 + sum.abs()), "{k}: {work} + {dissipated} vs {sum}");
            assert!(h.reservoir_j() >= -0.5 * k_c * widest * (1.0 + 1e-9) - 1e-15, "{k}: {}", h.reservoir_j());
        });
    }
}
