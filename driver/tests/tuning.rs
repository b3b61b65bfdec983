//! Tuning the wall during a run: a softer wall or any damping at once, a stiffer wall only out
//! of contact (so no energy appears that the hand did not put in), each change reported once.

use haptic_driver::scheme::wave::{UpWave, WaveVe};
use haptic_driver::scheme::VeHalf;
use haptic_driver::tuning::{TunedVe, TuningOutcome, TuningRefusal, TuningSource};
use haptic_driver::wave::WaveImpedance;
use haptic_ve::{Environment, Tuning, VirtualWall};
use std::cell::RefCell;

const SURFACE: f64 = core::f64::consts::FRAC_PI_2;

#[test]
fn the_wall_stiffens_only_out_of_contact() {
    let mut wall = VirtualWall::paper();
    assert_eq!(wall.tune("stiffness_nm_per_rad", 300.0, SURFACE + 0.01), Ok(Tuning::Deferred));
    assert_eq!(wall.stiffness(), 100.0);
    assert_eq!(wall.tune("stiffness_nm_per_rad", 50.0, SURFACE + 0.01), Ok(Tuning::Applied));
    assert_eq!(wall.tune("stiffness_nm_per_rad", 300.0, SURFACE - 0.01), Ok(Tuning::Applied));
    assert_eq!(wall.tune("damping_nms_per_rad", 2.0, SURFACE + 0.01), Ok(Tuning::Applied));
    assert_eq!((wall.stiffness(), wall.damping()), (300.0, 2.0));
    assert!(wall.tune("stiffness_nm_per_rad", -1.0, 0.0).is_err());
    assert!(wall.tune("mass", 1.0, 0.0).is_err());
    assert_eq!(wall.parameter("stiffness_nm_per_rad"), Some(300.0));
}

/// Requests handed out once.
struct Requests(RefCell<Vec<(&'static str, f64)>>);

impl TuningSource for Requests {
    fn poll(&self, take: &mut dyn FnMut(&str, f64) -> bool) {
        let mut queue = self.0.borrow_mut();
        let taken = queue.iter().take_while(|(name, value)| take(name, *value)).count();
        queue.drain(..taken);
    }
}

#[test]
fn a_stiffer_wall_waits_for_the_handle_to_leave_and_is_reported() {
    let b = WaveImpedance::new(1.5).unwrap();
    let requests = Requests(RefCell::new(vec![("stiffness_nm_per_rad", 400.0), ("unknown", 1.0)]));
    let mut ve = TunedVe::new(WaveVe::new(b, 0.05, VirtualWall::paper()), &requests);
    ve.start(SURFACE + 0.01);
    let (mut seq, mut sum) = (0, 0.0);
    let mut step = |ve: &mut TunedVe<_, _>, u: f64| {
        sum += u;
        seq += 1;
        ve.step(UpWave { u, seq: seq - 1, sum, position_rad: SURFACE })
    };
    // pressing in: the request waits, and says so once
    let (_, first) = step(&mut ve, 0.4);
    let tuned = first.tuned.unwrap();
    assert_eq!(
        (tuned.name, tuned.value, tuned.outcome),
        ("stiffness_nm_per_rad", 400.0, TuningOutcome::Waiting)
    );
    for _ in 0..5 {
        let (_, out) = step(&mut ve, 0.4);
        assert!(out.penetration_rad > 0.0 && out.tuned.is_none());
        assert_eq!(ve.tunable_environment().unwrap().0.parameter("stiffness_nm_per_rad"), Some(100.0));
    }
    // pulled out: it takes effect at the first update out of contact
    let mut applied = None;
    for _ in 0..40 {
        let (_, out) = step(&mut ve, -2.0);
        if let Some(t) = out.tuned {
            applied = Some((t, out.penetration_rad));
            break;
        }
    }
    let (tuned, penetration) = applied.expect("applied once out of contact");
    assert!(tuned.applied() && penetration == 0.0);
    assert_eq!(ve.tunable_environment().unwrap().0.parameter("stiffness_nm_per_rad"), Some(400.0));
}

/// Steps a wave VE on the paper's wall with the handle at `position_rad`.
fn stepper(
) -> impl FnMut(&mut TunedVe<WaveVe<VirtualWall>, &Requests>, f64, f64) -> haptic_driver::scheme::VeOutput {
    let (mut seq, mut sum) = (0, 0.0);
    move |ve, u, position_rad| {
        sum += u;
        seq += 1;
        ve.step(UpWave { u, seq: seq - 1, sum, position_rad }).1
    }
}

#[test]
fn twenty_requests_at_once_are_each_applied_in_order_and_the_last_is_in_effect() {
    let b = WaveImpedance::new(1.5).unwrap();
    let values: Vec<f64> = (0..20).map(|i| 50.0 - f64::from(i)).collect();
    let requests = Requests(RefCell::new(values.iter().map(|&v| ("stiffness_nm_per_rad", v)).collect()));
    let mut ve = TunedVe::new(WaveVe::new(b, 0.05, VirtualWall::paper()), &requests);
    ve.start(SURFACE - 0.5);
    let mut step = stepper();
    let mut said = Vec::new();
    for _ in 0..100 {
        if let Some(t) = step(&mut ve, 0.0, SURFACE - 0.5).tuned {
            said.push((t.value, t.outcome));
        }
    }
    let expected: Vec<_> = values.iter().map(|&v| (v, TuningOutcome::Applied)).collect();
    assert_eq!(said, expected, "every request reported, in order, none dropped");
    assert!(requests.0.borrow().is_empty());
    assert_eq!(ve.tunable_environment().unwrap().0.parameter("stiffness_nm_per_rad"), Some(31.0));
}

#[test]
fn a_stiffness_below_the_live_minimum_is_refused_and_a_softer_request_cancels_a_waiting_stiffer_one() {
    let b = WaveImpedance::new(1.5).unwrap();
    let requests = Requests(RefCell::new(vec![
        ("stiffness_nm_per_rad", 0.0),
        ("stiffness_nm_per_rad", 9.0),
        ("stiffness_nm_per_rad", 400.0),
    ]));
    let mut ve = TunedVe::new(WaveVe::new(b, 0.05, VirtualWall::paper()), &requests);
    ve.start(SURFACE + 0.01);
    let mut step = stepper();
    let mut said = Vec::new();
    let mut run = |ve: &mut TunedVe<_, _>, said: &mut Vec<_>, updates| {
        for _ in 0..updates {
            if let Some(t) = step(ve, 0.4, SURFACE).tuned {
                said.push((t.value, t.outcome));
            }
        }
    };
    run(&mut ve, &mut said, 10);
    let below = TuningOutcome::Refused(TuningRefusal::BelowMinimum { minimum: 10.0 });
    assert_eq!(said, [(0.0, below), (9.0, below), (400.0, TuningOutcome::Waiting)]);
    assert_eq!(ve.tunable_environment().unwrap().0.parameter("stiffness_nm_per_rad"), Some(100.0));
    // in contact, the stiffer wall waits; a softer one asked for now replaces it
    requests.0.borrow_mut().push(("stiffness_nm_per_rad", 60.0));
    said.clear();
    run(&mut ve, &mut said, 10);
    let superseded = TuningOutcome::Refused(TuningRefusal::Superseded { by: 60.0 });
    assert_eq!(said, [(400.0, superseded), (60.0, TuningOutcome::Applied)]);
    assert_eq!(ve.tunable_environment().unwrap().0.parameter("stiffness_nm_per_rad"), Some(60.0));
}
