//! Multi-axis runs in real time (short runs, generous bounds: a loaded 2-core machine must not
//! make them flaky): the VE half answers from its own thread, a slow one never stalls the
//! loop, a stop ends the run, and the motors are off at the end.
#![cfg(target_os = "linux")]

mod common;

use common::one_at_a_time;
use haptic_driver::axes::{AxesConfig, AxesError, AxesVe, TaskHaptic, TaskVe, Vector};
use haptic_driver::link::IdealLink;
use haptic_hal::axes::MultiAxis;
use haptic_hal::clock::MonotonicClock;
use haptic_realtime::{AxesRealTimeOutcome, RealTimeRunner};
use haptic_sim::pantograph::{PantographParams, SimPantograph};
use haptic_sim::task_hand::TaskHand;
use haptic_ve::space::HalfSpace;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

type SimError = haptic_hal::axes::AxisError<haptic_hal::encoder::ErrorKind, haptic_hal::motor::ErrorKind>;

/// The pantograph pushed 30 mm at 5 cm/s into a 1 000 N/m wall 14 mm ahead (b = 10 N·s/m,
/// n = 50), in real time on `runner`, stopped after `stop_after` if it is given; the outcome,
/// the deepest the end effector went into the wall, and the motors' torques after the run.
fn pushed(
    runner: RealTimeRunner,
    stop_after: Option<Duration>,
) -> (AxesRealTimeOutcome<SimError>, f64, [f64; 2]) {
    let clock = MonotonicClock::at_first_step();
    let params = PantographParams::default();
    let hand = TaskHand::pushing([0.0, 1.0], 0.05, 0.03);
    let mut device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
    let wall = HalfSpace::new(Vector::<2>::new(0.0, 0.11), Vector::<2>::new(0.0, -1.0), 1000.0, 0.0).unwrap();
    let config = AxesConfig::paper(10.0).unwrap();
    let (mut haptic, mut ve) = (TaskHaptic::new(params.kinematics, &config), TaskVe::new(wall, &config));
    let stop = AtomicBool::new(false);
    let mut deepest_m = 0.0_f64;
    let out = std::thread::scope(|scope| {
        if let Some(after) = stop_after {
            let stop = &stop;
            scope.spawn(move || {
                std::thread::sleep(after);
                stop.store(true, Ordering::Relaxed);
            });
        }
        runner.run_axes(
            &mut device,
            &clock,
            (&mut haptic, &mut ve),
            &mut IdealLink::default(),
            |tick, _| deepest_m = deepest_m.max(tick.position_m.y - 0.11),
            &stop,
        )
    });
    (out, deepest_m, device.truth().unwrap().motor_torque_nm)
}

#[test]
fn the_ve_answers_from_its_thread_and_a_stop_ends_the_run_with_the_motors_off() {
    let _one = one_at_a_time();
    // 10 s asked for, stopped after 1.5 s: in contact from about 0.3 s
    let (out, deepest_m, torques) =
        pushed(RealTimeRunner::new(1_000_000, 10_000), Some(Duration::from_millis(1500)));
    let outcome = out.outcome.unwrap();
    assert!((1_000..10_000).contains(&outcome.ticks), "stopped after {} steps", outcome.ticks);
    assert_eq!(out.timing.steps, outcome.ticks);
    assert_eq!(torques, [0.0; 2], "the motors are off");
    // answered: the wall held the end effector well short of the hand's reference, 16 mm in
    // (an unanswered loop renders nothing, and the end effector follows the hand)
    assert!(deepest_m > 0.0 && deepest_m < 0.012, "{deepest_m} m deep");
    assert!(out.timing.ve_latency.max_us > 0.0, "{:?}", out.timing);
    assert!(outcome.energy.true_j.unwrap() >= -1e-9, "passive: {:?}", outcome.energy);
}

#[test]
fn a_ve_slower_than_its_period_never_stalls_the_loop() {
    let _one = one_at_a_time();
    // each VE update takes 80 ms, longer than its 50 ms period
    let runner = RealTimeRunner::new(1_000_000, 1_500).with_ve_cost(Duration::from_millis(80));
    let (out, _, torques) = pushed(runner, None);
    let outcome = out.outcome.unwrap();
    assert_eq!(outcome.ticks, 1_500);
    assert!(out.timing.ve_stalls > 5, "{:?}", out.timing);
    // a loop that waited for the VE would miss most steps (80 ms of every 50)
    assert!(out.timing.deadline_misses < 750, "{:?}", out.timing);
    assert!(
        outcome.energy.true_j.unwrap() >= -1e-9,
        "the hold's credit hands out no energy: {:?}",
        outcome.energy
    );
    assert_eq!(torques, [0.0; 2]);
}

/// A VE half that panics at its third update.
struct Failing<V> {
    ve: V,
    updates: u32,
}

impl<V: AxesVe<2>> AxesVe<2> for Failing<V> {
    fn start(&mut self, at: Vector<2>) {
        self.ve.start(at);
    }
    fn step(&mut self, u_r: &Vector<2>, sent_at: &Vector<2>) -> haptic_driver::axes::step::VeUpdate<2> {
        self.updates += 1;
        assert!(self.updates < 3, "the environment failed (a test's panic)");
        self.ve.step(u_r, sent_at)
    }
    fn period_s(&self) -> f64 {
        self.ve.period_s()
    }
}

/// A VE thread that dies ends the run at the next step with an error, the motors off: the
/// loop neither runs on unanswered nor takes the thread's panic for its own.
#[test]
fn a_ve_thread_that_dies_ends_the_run_with_the_motors_off() {
    let _one = one_at_a_time();
    let clock = MonotonicClock::at_first_step();
    let params = PantographParams::default();
    let hand = TaskHand::pushing([0.0, 1.0], 0.05, 0.03);
    let mut device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
    let wall = HalfSpace::new(Vector::<2>::new(0.0, 0.11), Vector::<2>::new(0.0, -1.0), 1000.0, 0.0).unwrap();
    let config = AxesConfig::paper(10.0).unwrap();
    let mut haptic = TaskHaptic::new(params.kinematics, &config);
    let mut ve = Failing { ve: TaskVe::new(wall, &config), updates: 0 };
    let out = RealTimeRunner::new(1_000_000, 5_000).run_axes(
        &mut device,
        &clock,
        (&mut haptic, &mut ve),
        &mut IdealLink::default(),
        |_, _| {},
        &AtomicBool::new(false),
    );
    // the third update is the third VE period's, at about 150 ms
    let Err(AxesError::VeStopped { tick }) = out.outcome else { panic!("{:?}", out.outcome) };
    assert!((100..1_000).contains(&tick), "stopped at step {tick}");
    assert_eq!(device.truth().unwrap().motor_torque_nm, [0.0; 2]);
}
