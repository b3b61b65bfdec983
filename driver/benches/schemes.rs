//! The cost of one control step of each baseline's haptic half (`tdpa`, `eba`, `pspm`,
//! `model-mediated`) alone, next to the conventional half they build on. Target: under 20 ns
//! each, like the wave step.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use haptic_driver::rate::{DownsampleRule, RateRatio};
use haptic_driver::scheme::conventional::{ForceSample, PowerHaptic, PowerSample};
use haptic_driver::scheme::eba::EbaHaptic;
use haptic_driver::scheme::model_mediated::ModelMediatedHaptic;
use haptic_driver::scheme::pspm::PspmHaptic;
use haptic_driver::scheme::tdpa::TdpaHaptic;
use haptic_driver::scheme::{HapticHalf, Port};
use haptic_ve::ContactModel;

/// A VE that answers every message at once with a constant force.
struct Echo;

impl Port<PowerSample, ForceSample> for Echo {
    fn send(&mut self, _message: PowerSample) {}
    fn recv(&mut self) -> Option<ForceSample> {
        Some(ForceSample(black_box(0.1)))
    }
}

/// A VE that answers every message at once with the paper's wall as a contact model.
struct Model;

impl Port<PowerSample, ContactModel> for Model {
    fn send(&mut self, _message: PowerSample) {}
    fn recv(&mut self) -> Option<ContactModel> {
        Some(ContactModel {
            surface_rad: black_box(core::f64::consts::FRAC_PI_2),
            stiffness_nm_per_rad: 100.0,
            damping_nms_per_rad: 0.5,
        })
    }
}

/// One step of `haptic` answered through `port`, the handle moving in by one count a step.
fn step<H: HapticHalf<Up = PowerSample>, P: Port<PowerSample, H::Down>>(
    c: &mut Criterion,
    name: &str,
    mut haptic: H,
    mut port: P,
) {
    haptic.start(1.5);
    let mut position = 1.5;
    c.bench_function(name, |b| {
        b.iter(|| {
            position += 1.5e-4;
            black_box(haptic.step(black_box(position), &mut port))
        });
    });
}

fn schemes(c: &mut Criterion) {
    let n = RateRatio::new(50).expect("valid");
    let rule = DownsampleRule::Mean;
    step(c, "conventional_haptic_step_mean", PowerHaptic::new(1e-3, n, rule, 0.0), Echo);
    step(c, "tdpa_haptic_step", TdpaHaptic::new(1e-3, n, rule, 0.0), Echo);
    step(c, "eba_haptic_step", EbaHaptic::new(1e-3, n, rule, 0.0, 2e-3), Echo);
    step(c, "pspm_haptic_step", PspmHaptic::new(1e-3, n, rule, 0.0, 2e-3, 100.0), Echo);
    step(
        c,
        "model_mediated_haptic_step",
        ModelMediatedHaptic::new(1e-3, n, rule).with_force_limit(2.0),
        Model,
    );
}

criterion_group!(benches, schemes);
criterion_main!(benches);
