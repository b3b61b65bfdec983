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
//! * `model-mediated`, whatever models arrive (random surfaces, springs, dampers, some
//!   unusable, some periods without one): its reservoir is the port's work less what the
//!   rendered spring holds, `W − ½K·max(0, θ − y)²`; a move of the rendered surface that
//!   stores energy is made only on a positive surplus and stores no more than it; the force
//!   is the model's at the rendered surface, within [0, limit], and zero outside the model's
//!   surface.

use haptic_driver::rate::{DownsampleRule, RateRatio};
use haptic_driver::scheme::conventional::{ForceSample, PowerSample};
use haptic_driver::scheme::eba::EbaHaptic;
use haptic_driver::scheme::model_mediated::ModelMediatedHaptic;
use haptic_driver::scheme::pspm::PspmHaptic;
use haptic_driver::scheme::tdpa::TdpaHaptic;
use haptic_driver::scheme::{HapticHalf, Port};
use haptic_ve::ContactModel;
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

/// A VE answering each period with the next model of a list (or nothing).
struct Models<'a>(&'a [Option<ContactModel>], usize);

impl Port<PowerSample, ContactModel> for Models<'_> {
    fn send(&mut self, _: PowerSample) {}
    fn recv(&mut self) -> Option<ContactModel> {
        self.1 += 1;
        self.0[(self.1 - 1) % self.0.len()]
    }
}

/// Walls near the handle's path (it starts at 1.5 rad), stiff and soft, some unusable.
fn models() -> impl Strategy<Value = Vec<Option<ContactModel>>> {
    let model =
        (1.49..1.51_f64, prop_oneof![Just(-1.0), 0.0..3000.0_f64], 0.0..2.0_f64).prop_map(|(s, k, d)| {
            ContactModel { surface_rad: s, stiffness_nm_per_rad: k, damping_nms_per_rad: d }
        });
    prop::collection::vec(prop::option::weighted(0.3, model), 1..40)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn model_mediated_pays_every_move_of_its_surface_from_the_ports_surplus(
        steps in steps(),
        models in models(),
        initial in prop::option::of((1.49..1.51_f64, 0.0..3000.0_f64, 0.0..2.0_f64)),
        n in 1u32..60,
        limit in 0.5..5.0_f64,
    ) {
        let initial = initial.map(|(s, k, d)| ContactModel { surface_rad: s, stiffness_nm_per_rad: k, damping_nms_per_rad: d });
        let mut h = ModelMediatedHaptic::new(T, RateRatio::new(n).unwrap(), DownsampleRule::Mean)
            .with_initial_model(initial)
            .with_force_limit(limit);
        h.start(1.5);
        let mut port = Models(&models, 0);
        let spring = |m: Option<ContactModel>, theta: f64, y: Option<f64>| match (m, y) {
            (Some(m), Some(y)) => 0.5 * m.stiffness_nm_per_rad * (theta - y).max(0.0).powi(2),
            _ => 0.0,
        };
        let (mut theta, mut work, mut force) = (1.5, 0.0, 0.0);
        for (k, step) in steps.iter().enumerate() {
            let (before, surface_before) = (h.model(), h.surface_rad());
            let previous = theta;
            theta += step;
            let d = theta - previous;
            work += force * d;
            let surplus = work - spring(before, theta, surface_before);
            let out = h.step(theta, &mut port);
            force = out.force_nm;
            let scale = 1e-9 * (1.0 + work.abs());
            let Some(model) = h.model() else {
                prop_assert_eq!(force, 0.0, "{}: no model, no force", k);
                continue;
            };
            prop_assert!(model.stiffness_nm_per_rad >= 0.0, "{}: an unusable model was taken", k);
            let surface = h.surface_rad().unwrap();
            let now = spring(Some(model), theta, Some(surface));
            let stored_by_move = now - spring(before, theta, surface_before);
            if stored_by_move > scale {
                prop_assert!(surplus > 0.0, "{}: a move stored {} on a surplus of {}", k, stored_by_move, surplus);
                prop_assert!(stored_by_move <= surplus + scale, "{}: {} beyond the surplus {}", k, stored_by_move, surplus);
            }
            prop_assert!((h.reservoir_j() - (work - now)).abs() <= scale, "{}: {} vs {}", k, h.reservoir_j(), work - now);
            prop_assert!(surface >= model.surface_rad, "{}: the surface rendered beyond the model's", k);
            let expected = if theta > model.surface_rad {
                let v = d / T;
                (model.stiffness_nm_per_rad * (theta - surface).max(0.0) + model.damping_nms_per_rad * v).clamp(0.0, limit)
            } else {
                0.0
            };
            prop_assert!((force - expected).abs() <= 1e-9 * (1.0 + expected.abs()), "{}: force {} vs {}", k, force, expected);
        }
    }
}
