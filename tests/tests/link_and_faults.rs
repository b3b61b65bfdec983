//! Delay and loss on the wave channel, and faults: what the schemes do with them, in virtual
//! time where every bound can be checked exactly.

use haptic_driver::faults::PoisonedVe;
use haptic_driver::link::IdealLink;
use haptic_driver::rate::WaveHold;
use haptic_driver::runner::{RunError, VirtualTimeRunner};
use haptic_driver::scheme::{HapticHalf, SchemeConfig, SchemeKind, SchemeVisitor, VeHalf};
use haptic_driver::telemetry::{EventSample, RunEvent, TelemetrySink, VeSample};
use haptic_hal::{Clock, GroundTruth, VirtualClock};
use haptic_lab::scenario::{Fault, FaultKind};
use haptic_sim::SimHandle;
use haptic_tests::{paper_with, run};
use haptic_ve::VirtualWall;
use std::sync::atomic::AtomicBool;

#[test]
fn a_100_ms_delay_leaves_the_wave_scheme_stable_and_passive() {
    let e = run(&paper_with(SchemeKind::Wave, |s| s.link.delay_ms = 100.0));
    assert!(e.summary.summary.judgement.stable, "{:#?}", e.summary);
    assert!(e.recording.ticks.iter().all(|t| t.energy.device_j >= -1e-12));
}

#[test]
fn the_same_delay_defeats_the_conventional_scheme_and_its_damper() {
    let e = run(&paper_with(SchemeKind::Conventional, |s| {
        s.damping_nms_per_rad = 2.0; // enough without delay (paper_experiment.rs)
        s.link.delay_ms = 100.0;
    }));
    assert!(!e.summary.summary.judgement.stable, "{:#?}", e.summary);
    assert!(e.summary.summary.energy.device_energy_min_j < -0.1, "it hands out energy: {:#?}", e.summary);
}

/// With 20 % of the messages lost each way (a lost `u_r` rebuilt by the VE from the running
/// sum and its update replayed; a lost `v_r` bridged by the energy-supervised hold), the
/// paper's run stays stable, the device never hands out energy, and the rate transitions
/// never owe more than the hold's bounded credit.
#[test]
fn with_20_percent_loss_the_wave_scheme_stays_stable() {
    let e = run(&paper_with(SchemeKind::Wave, |s| s.link.loss = 0.2));
    let s = &e.summary;
    assert!(s.io.lost_up + s.io.lost_down > 20, "{s:#?}");
    assert!(s.summary.judgement.stable, "{s:#?}");
    assert!(e.recording.ticks.iter().all(|t| t.energy.device_j >= -1e-12), "passive");
    let largest_v2 = e.recording.ticks.iter().filter_map(|t| t.wave).map(|w| w.v * w.v).fold(0.0, f64::max);
    let n = f64::from(e.summary.summary.rates.n);
    let credit_j = 0.5 * s.summary.rates.period_s * f64::from(WaveHold::CREDIT_PERIODS) * n * largest_v2;
    let lowest = e.recording.ticks.iter().map(|t| t.energy.transform_j).fold(f64::INFINITY, f64::min);
    assert!(lowest >= -credit_j - 1e-12, "E_transform {lowest} J below the credit {credit_j} J");
}

/// Over twenty loss patterns: never active, and the handle never far into the wall. The
/// paper's configuration has no drift compensation: where a gap during the approach or the
/// impact is longer than the hold's account, the VE and the handle part, and nothing in a
/// wave pulls them together. Measured: 18 of 20 stable (in 15 the handle rests outside the
/// wall, the VE in it at 5 mrad), two through the wall (55 and 68 mrad); none active.
#[test]
fn over_many_loss_patterns_the_wave_scheme_is_passive_and_mostly_stable() {
    let runs: Vec<_> = (0..20)
        .map(|seed| {
            run(&paper_with(SchemeKind::Wave, |s| {
                s.link.loss = 0.2;
                s.seed = seed;
            }))
        })
        .collect();
    for e in &runs {
        let s = &e.summary;
        assert!(s.summary.energy.device_energy_true_min_j.unwrap() >= -1e-12, "{s:#?}");
        assert!(s.summary.contact.max_penetration_rad < 0.5, "{s:#?}");
        assert!(
            ["stable", "through-wall", "oscillating", "growing"]
                .contains(&s.summary.judgement.verdict.name()),
            "{s:#?}"
        );
    }
    let count =
        |verdict: &str| runs.iter().filter(|e| e.summary.summary.judgement.verdict.name() == verdict).count();
    assert!(count("stable") >= 10, "{} of 20 stable", count("stable"));
    assert!(count("through-wall") <= 8, "{} of 20 through the wall", count("through-wall"));
    let mut finals: Vec<f64> = runs.iter().map(|e| e.summary.summary.contact.final_penetration_rad).collect();
    finals.sort_by(f64::total_cmp);
    assert!(finals[10] < 0.05, "median final penetration {} rad", finals[10]);
}

#[test]
fn loss_is_seeded() {
    let with_seed = |seed| {
        let mut summary = run(&paper_with(SchemeKind::Wave, |s| {
            s.link.loss = 0.2;
            s.seed = seed;
            s.duration_s = 2.0;
        }))
        .summary;
        summary.wall_seconds = 0.0;
        summary
    };
    assert_eq!(with_seed(5), with_seed(5));
    assert_ne!(
        (with_seed(5).io.lost_up, with_seed(5).io.lost_down),
        (with_seed(6).io.lost_up, with_seed(6).io.lost_down)
    );
}

/// Remembers when the runner first refused a NaN answer of the VE, and whether a NaN ever
/// reached the sink (it must not).
#[derive(Default)]
struct FirstNan(Option<u64>, bool);

impl TelemetrySink for FirstNan {
    fn ve(&mut self, sample: &VeSample) {
        self.1 |= !sample.ve.is_finite();
    }
    fn event(&mut self, event: &EventSample) {
        if event.event == RunEvent::NonFiniteVe && self.0.is_none() {
            self.0 = Some(event.time_ns);
        }
    }
}

/// Runs the paper's wave experiment with a fault and returns the error, when the fault
/// showed (the fault time, or the VE's first NaN answer), the clock's time when the run
/// returned, and whether the motor was left disabled with zero torque.
struct Faulty {
    fault: Fault,
}

impl SchemeVisitor for Faulty {
    type Output = (RunError, u64, u64, bool);
    fn visit<H: HapticHalf, V: VeHalf<Up = H::Up, Down = H::Down>>(self, mut h: H, v: V) -> Self::Output {
        let clock = VirtualClock::new();
        let at_ns = (self.fault.at_s * 1e9) as u64;
        let builder = SimHandle::builder().initial_angle_rad(VirtualWall::paper().surface_rad() - 0.2);
        let builder = match self.fault.kind {
            FaultKind::Encoder => builder.encoder_fault_at_ns(at_ns),
            FaultKind::Motor => builder.motor_fault_at_ns(at_ns),
            FaultKind::NanVe => builder,
        };
        let mut handle = builder.build(&clock);
        let from_update = match self.fault.kind {
            FaultKind::NanVe => (self.fault.at_s / v.period_s()).ceil() as u64,
            _ => u64::MAX,
        };
        let mut ve = PoisonedVe::new(v, from_update);
        let runner = VirtualTimeRunner::for_duration(1_000_000, 5.0);
        let stop = AtomicBool::new(false);
        let mut nan = FirstNan::default();
        let error = runner
            .run_until(&mut handle, &clock, &mut h, &mut ve, &mut IdealLink::default(), &mut nan, &stop)
            .expect_err("the fault ends the run");
        let safe = !handle.is_enabled()
            && handle.applied_torque().0 == 0.0
            && handle.truth().unwrap().motor_torque_nm == 0.0;
        assert!(!nan.1, "a NaN answer reached the sink");
        (error, nan.0.unwrap_or(at_ns), clock.now_ns(), safe)
    }
}

#[test]
fn every_fault_disables_the_motor_within_one_control_period() {
    let period_ns = 1_000_000;
    for (kind, at_s) in [(FaultKind::Encoder, 1.0), (FaultKind::Motor, 1.5), (FaultKind::NanVe, 2.0)] {
        let fault = Fault { kind, at_s };
        let (error, showed_ns, stopped_ns, safe) =
            SchemeConfig::paper().build(VirtualWall::paper(), Faulty { fault });
        assert!(safe, "{kind:?}: motor left enabled or with torque");
        assert!(showed_ns >= (at_s * 1e9) as u64, "{kind:?}");
        let delay = stopped_ns - showed_ns;
        assert!(delay <= period_ns, "{kind:?}: disabled {delay} ns after the fault showed");
        match (kind, error) {
            (FaultKind::Encoder, RunError::Encoder { tick, .. })
            | (FaultKind::Motor, RunError::Motor { tick, .. }) => {
                assert_eq!(tick * period_ns, showed_ns, "{kind:?}: the failing step itself");
            }
            // the VE answers NaN at its update: refused, and the run stops at that step
            (FaultKind::NanVe, RunError::NonFiniteVe { tick }) => {
                assert_eq!(tick * period_ns, showed_ns);
            }
            other => panic!("unexpected {other:?}"),
        }
    }
}

#[test]
fn the_velocity_watchdog_stops_the_run_safely() {
    let scenario = paper_with(SchemeKind::Wave, |s| s.watchdog_rad_s = Some(1.0));
    match haptic_lab::simulate::simulate(&scenario.resolve().unwrap()).map(|e| e.summary) {
        Err(RunError::Watchdog { velocity_rad_s, .. }) => assert!(velocity_rad_s.abs() > 1.0),
        other => panic!("expected the watchdog, got {other:?}"),
    }
}
