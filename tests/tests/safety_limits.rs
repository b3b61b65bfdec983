//! The device's safety layer never trips what the project publishes: every golden case,
//! the README's tables and the sweeps' grids run to their end, each with its margin to
//! every trip, printed (`cargo test -p haptic-tests --test safety_limits -- --nocapture`).

use haptic_driver::safety::{SafetyLimits, SafetyMargins, CHANNEL_BUDGET_J, ENERGY_BUDGET_J};
use haptic_driver::scheme::SchemeKind;
use haptic_lab::scenario::{Preset, Scenario};
use haptic_lab::scenario_file::load_scenario;
use rayon::prelude::*;
use std::path::Path;

fn example(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples").join(name);
    load_scenario(&path).expect("the example loads")
}

/// The run's margins, or the trip that ended it.
fn margins(scenario: &Scenario) -> Result<SafetyMargins, String> {
    let resolved = scenario.resolve().map_err(|e| e.to_string())?;
    let stop = std::sync::atomic::AtomicBool::new(false);
    haptic_lab::simulate::run_summarized(&resolved, haptic_driver::telemetry::NullSink, &stop)
        .map(|(outcome, _)| outcome.safety)
        .map_err(|e| e.to_string())
}

fn cases() -> Vec<(String, Scenario)> {
    let mut cases = Vec::new();
    let mut add = |name: String, s: Scenario| cases.push((name, s));
    let paper = Scenario::default;
    // the golden summaries
    for scheme in [SchemeKind::Wave, SchemeKind::Conventional, SchemeKind::SingleRate] {
        for duration_s in [5.0, 60.0] {
            add(format!("{scheme} {duration_s} s"), Scenario { scheme, duration_s, ..paper() });
        }
    }
    add("explicit".into(), Scenario { ve_integration: Some(haptic_ve::Integration::Explicit), ..paper() });
    add(
        "conventional damped 600 s".into(),
        Scenario { scheme: SchemeKind::Conventional, damping_nms_per_rad: 2.0, duration_s: 600.0, ..paper() },
    );
    for seed in 0..10 {
        for loss in [0.05, 0.2] {
            let mut s = example("best-wall.toml");
            (s.seed, s.duration_s, s.link.loss) = (seed, 60.0, loss);
            add(format!("best-wall loss {loss} seed {seed} 60 s"), s);
        }
    }
    for delay_ms in [30.0, 100.0] {
        let mut s = example("best-wall.toml");
        (s.link.delay_ms, s.duration_s) = (delay_ms, 60.0);
        add(format!("best-wall delay {delay_ms} ms"), s);
        add(
            format!("paper delay {delay_ms} ms"),
            Scenario { link: haptic_lab::scenario::LinkParams { delay_ms, ..Default::default() }, ..paper() },
        );
    }
    for stiffness in [100.0, 1000.0] {
        let mut s = example("best-wall.toml");
        (s.wall.stiffness_nm_per_rad, s.duration_s) = (stiffness, 600.0);
        add(format!("best-wall K {stiffness} 600 s"), s);
    }
    let mut explicit_tank = example("best-wall.toml");
    explicit_tank.ve_integration = Some(haptic_ve::Integration::Explicit);
    add("best-wall explicit".into(), explicit_tank);
    add("rapier-boxes example".into(), example("rapier-boxes.toml"));
    for preset in [Preset::PaperWall, Preset::FreeSpace, Preset::PushRelease] {
        for ve in ["wall", "detents", "block", "friction", "spring", "rapier-boxes"] {
            for scheme in [SchemeKind::Wave, SchemeKind::Conventional, SchemeKind::SingleRate] {
                let mut s = Scenario { scenario: preset, scheme, duration_s: 60.0, ..paper() };
                s.ve = haptic_lab::environment::VeParams::named(ve).expect("a known environment");
                add(format!("{ve} {preset:?} {scheme} 60 s"), s);
            }
        }
    }
    // the README's stability maps: b × n, and T × b
    for i in 0..20 {
        let b = 0.5 + 2.5 * f64::from(i) / 19.0;
        for j in 0..20 {
            let n = (5.0 + 95.0 * f64::from(j) / 19.0).round() as u32;
            add(format!("map b {b:.3} n {n}"), Scenario { b, n, ..paper() });
            let period_s = 0.0005 + 0.0035 * f64::from(j) / 19.0;
            add(format!("map T {period_s:.5} b {b:.3}"), Scenario { b, period_s, ..paper() });
        }
    }
    // the Z-width search's corners: the stiffest walls of the search, every scheme
    for scheme in [SchemeKind::Wave, SchemeKind::Conventional, SchemeKind::SingleRate] {
        for stiffness in [10.0, 1e3, 1e4, 1e5] {
            for damping in [0.0, 0.25, 2.0] {
                let integrations: &[_] = match scheme {
                    // the explicit wave VE beyond its stable range: see the test below
                    SchemeKind::Wave => &[haptic_ve::Integration::Implicit],
                    _ => &[haptic_ve::Integration::Implicit, haptic_ve::Integration::Explicit],
                };
                for &integration in integrations {
                    let mut s = Scenario {
                        scheme,
                        damping_nms_per_rad: damping,
                        ve_integration: Some(integration),
                        ..paper()
                    };
                    s.wall.stiffness_nm_per_rad = stiffness;
                    add(format!("zwidth {scheme} {integration:?} K {stiffness} D {damping}"), s);
                }
            }
        }
    }
    cases
}

#[test]
fn nothing_the_project_publishes_trips_and_every_margin_is_printed() {
    let cases = cases();
    let results: Vec<_> = cases.par_iter().map(|(name, s)| (name, margins(s))).collect();
    let limits = SafetyLimits::for_device(haptic_sim::DeviceParams::default().speed_limit_rad_s);
    let mut worst = SafetyMargins::default();
    let mut tripped = Vec::new();
    for (name, result) in &results {
        match result {
            Ok(m) => {
                println!(
                    "{name:48} peak |v| {:8.2} rad/s  lowest E {:10.4} J  recent {:10.4} J  channel excess {:10.4} J",
                    m.peak_velocity_rad_s, m.lowest_energy_j, m.lowest_recent_energy_j, m.peak_channel_excess_j
                );
                worst.lowest_recent_energy_j = worst.lowest_recent_energy_j.min(m.lowest_recent_energy_j);
                worst.peak_velocity_rad_s = worst.peak_velocity_rad_s.max(m.peak_velocity_rad_s);
                worst.lowest_energy_j = worst.lowest_energy_j.min(m.lowest_energy_j);
                worst.peak_channel_excess_j = worst.peak_channel_excess_j.max(m.peak_channel_excess_j);
            }
            Err(e) => tripped.push(format!("{name}: {e}")),
        }
    }
    println!("worst of {} runs: {worst:?}; limits {limits:?}", results.len());
    assert!(tripped.is_empty(), "{tripped:#?}");
    // not only no trip: a margin of two on the budgets, of a quarter on the speed (the
    // baseline's runaways on the simulated device reach 71.5 rad/s)
    assert!(worst.lowest_recent_energy_j > -ENERGY_BUDGET_J / 2.0, "{worst:?}");
    assert!(worst.peak_channel_excess_j < CHANNEL_BUDGET_J / 2.0, "{worst:?}");
    assert!(worst.peak_velocity_rad_s < 0.8 * limits.velocity_rad_s, "{worst:?}");
}

/// What the VE's explicit evaluation does where it is unstable: it generates energy without
/// bound (its wave answers grow tenfold per second), and the channel's account trips the run
/// long before a number overflows; run for a minute where it is stable at 5 s, it keeps
/// generating and trips too. The Z-width search's figures do not change: a tripped probe is as
/// unstable as a diverged one was.
#[test]
fn the_explicit_wave_ve_that_generates_energy_is_tripped_by_the_channels_account() {
    let explicit = |stiffness: f64, duration_s: f64| {
        let mut s = Scenario {
            ve_integration: Some(haptic_ve::Integration::Explicit),
            duration_s,
            ..Scenario::default()
        };
        s.wall.stiffness_nm_per_rad = stiffness;
        margins(&s)
    };
    for (stiffness, duration_s) in [(1e3, 5.0), (1e5, 5.0), (100.0, 60.0)] {
        let error = explicit(stiffness, duration_s).unwrap_err();
        assert!(error.contains("wave energy beyond what it was sent"), "K {stiffness}: {error}");
    }
    assert!(explicit(100.0, 5.0).is_ok(), "the golden 5-s run holds");
}

/// A sweep reports a point the safety layer tripped as its own verdict, beside the points
/// that ran to their end.
#[test]
fn a_sweep_reports_a_tripped_point_as_its_own_verdict() {
    use haptic_lab::axis::Axis;
    use haptic_lab::sweep::{stability_map, Parallelism};
    let base = Scenario { ve_integration: Some(haptic_ve::Integration::Explicit), ..Scenario::default() };
    let axis = |name, values: &[f64]| Axis { name, values: values.to_vec() };
    let map = stability_map(
        &base,
        &axis("period", &[1e-3]),
        &axis("n", &[10.0, 100.0]),
        &axis("b", &[1.5]),
        Parallelism::default(),
    )
    .expect("a valid sweep");
    let verdicts: Vec<_> = map.iter().map(|p| (p.n, p.summary.summary.judgement.verdict.name())).collect();
    // the explicit wall at 100 Hz holds; at 10 Hz it generates until the channel trips
    assert_eq!(verdicts, vec![(10, "stable"), (100, "tripped")], "{verdicts:?}");
    let tripped = &map[1].summary.summary;
    assert!(!tripped.judgement.stable);
    assert!(tripped.end.fault.as_deref().is_some_and(|f| f.contains("safety trip")), "{:?}", tripped.end);
}
