//! The multi-axis devices across a link that delays and loses the waves, for 60 s (`haptic run
//! --device … --delay-ms … --loss …`; `haptic_driver::axes::link`): the one-axis rules over
//! vectors (the VE replays lost updates with their mean, the haptic side's hold bridges a
//! missing answer on its energy account).
//!
//! Judged as a haptics reviewer would: passive on the true joint angles throughout, whatever
//! the link does; under delay, the stiffness the hand feels is the wall in series with the
//! wave's drift over the VE period and the round trip, `1/(1/K + (T_ve + 2·delay)/(2b))`.

use haptic_lab::space::run::{run, SpaceReport};
use haptic_lab::space::scenario::{SpaceDevice, SpaceScenario};

fn linked(device: SpaceDevice, delay_ms: f64, loss: f64, seed: u64) -> SpaceReport {
    let s = SpaceScenario { device, delay_ms, loss, seed, duration_s: 60.0, ..SpaceScenario::default() };
    run(&s).unwrap()
}

fn describe(name: &str, r: &SpaceReport) {
    eprintln!(
        "{name}: {} felt {:.1} N/m (closed form {:.1}), {:.3} N, max depth {:.2} mm, settled spread {:.4} mm, lowest true energy {:.3e} J",
        r.verdict, r.felt_stiffness_n_per_m, r.closed_form_n_per_m, r.push_n, r.max_depth_m * 1e3,
        r.settled_spread_m * 1e3, r.min_true_energy_j
    );
}

#[test]
fn a_delayed_link_feels_the_wall_in_series_with_the_round_trips_drift_for_60_s() {
    for device in [SpaceDevice::Pantograph, SpaceDevice::Cartesian] {
        for delay_ms in [50.0, 100.0] {
            let r = linked(device, delay_ms, 0.0, 0);
            let name = format!("{device}, {delay_ms} ms each way");
            describe(&name, &r);
            assert_eq!(r.verdict, "stable", "{name}");
            assert!(
                r.min_true_energy_j > -1e-6,
                "{name}: the device gave out {:.3e} J",
                -r.min_true_energy_j
            );
            assert!(r.settled_spread_m < 1e-4, "{name}: still moving");
            let ratio = r.felt_stiffness_n_per_m / r.closed_form_n_per_m;
            assert!((ratio - 1.0).abs() < 0.01, "{name}: felt {ratio:.4} of the closed form");
        }
    }
}

#[test]
fn a_lossy_link_keeps_the_device_passive_for_60_s() {
    let lossless = linked(SpaceDevice::Pantograph, 0.0, 0.0, 0).felt_stiffness_n_per_m;
    for (loss, delay_ms) in [(0.05, 0.0), (0.2, 0.0), (0.2, 100.0)] {
        for seed in 0..3 {
            let r = linked(SpaceDevice::Pantograph, delay_ms, loss, seed);
            let name = format!("loss {loss}, {delay_ms} ms, seed {seed}");
            describe(&name, &r);
            // passive up to the hold's credit (1 mJ): it never owes more
            assert!(
                r.min_true_energy_j > -1e-3,
                "{name}: the device gave out {:.3e} J",
                -r.min_true_energy_j
            );
            assert!(r.energy.true_j.is_some_and(f64::is_finite), "{name}");
            // the hand's reference ends 20 mm in: nothing pushes the end effector beyond it
            assert!(r.max_depth_m < r.reach_m + 1e-3, "{name}: {:.2} mm deep", r.max_depth_m * 1e3);
            // the losses happened, and cost what the notes say: the hold's shrunk bridges sink
            // the end effector (docs/multi-axis.md, "Delay and loss")
            assert!(
                r.felt_stiffness_n_per_m < 0.9 * lossless,
                "{name}: felt {:.1} of {lossless:.1}",
                r.felt_stiffness_n_per_m
            );
        }
    }
}
