//! The real-time runner on its own (short runs, generous bounds): it keeps time, reports the
//! real-time service it asked for, and gives the calling thread back as it found it.
#![cfg(target_os = "linux")]

mod common;

use common::one_at_a_time;
use haptic_driver::link::{IdealLink, LinkFault};
use haptic_driver::rate::{DownsampleRule, RateRatio};
use haptic_driver::runner::RunError;
use haptic_driver::scheme::wave::{WaveHaptic, WaveVe};
use haptic_driver::telemetry::NullSink;
use haptic_driver::wave::WaveImpedance;
use haptic_hal::clock::MonotonicClock;
use haptic_realtime::{Grant, RealTimeRunner, Scheduling};
use haptic_sim::SimHandle;
use haptic_ve::VirtualWall;
use std::sync::atomic::AtomicBool;
use thread_priority::{thread_schedule_policy, ThreadSchedulePolicy};

/// The wave scheme's halves at the paper's rates (T = 1 ms, n = 50, b = 1.5) around a wall.
fn paper_halves() -> (WaveHaptic, WaveVe<VirtualWall>) {
    let n = RateRatio::new(50).unwrap();
    let b = WaveImpedance::new(1.5).unwrap();
    let haptic = WaveHaptic::new(b, 1e-3, n, DownsampleRule::Mean);
    (haptic, WaveVe::new(b, 0.05, VirtualWall::new(1.5, 100.0, 0.5).unwrap()))
}

#[test]
fn a_short_run_reports_its_scheduling_and_restores_the_thread() {
    let _one = one_at_a_time();
    let before = thread_schedule_policy().unwrap();
    let cpus_before = rustix::thread::sched_getaffinity(None).unwrap();
    let clock = MonotonicClock::at_first_step();
    let mut handle = SimHandle::builder().initial_angle_rad(1.4).build(&clock);
    let (mut haptic, mut ve) = paper_halves();
    let scheduling = Scheduling { fifo_priority: Some(10), cpu: Some(0), lock_memory: true };
    let outcome = RealTimeRunner::new(1_000_000, 300).with_scheduling(scheduling).run(
        &mut handle,
        &clock,
        &mut haptic,
        &mut ve,
        &mut IdealLink::default(),
        &mut NullSink,
        &AtomicBool::new(false),
    );
    outcome.outcome.unwrap();
    let report = outcome.timing.scheduling;
    assert_eq!(outcome.timing.steps, 300);
    // granted (root, CAP_SYS_NICE) or refused with a reason: asked for, so never "not asked"
    for refusal in [report.fifo_priority.refusal(), report.cpu.refusal(), report.memory_lock.refusal()] {
        assert!(refusal.is_none_or(|why| !why.is_empty()));
    }
    assert!(!matches!(report.fifo_priority, Grant::NotAsked), "{report:?}");
    if report.fifo_priority == Grant::Granted(10) {
        assert!(matches!(before, ThreadSchedulePolicy::Normal(_)), "the test thread started normal");
    }
    assert_eq!(thread_schedule_policy().unwrap(), before, "the thread's policy is restored: {report:?}");
    assert_eq!(rustix::thread::sched_getaffinity(None).unwrap(), cpus_before, "and its CPUs: {report:?}");
}

/// A VE half whose second update takes 1.5 s of its own (a heavy engine step).
struct SlowOnce<V>(V, u32);

impl<V: haptic_driver::scheme::VeHalf> haptic_driver::scheme::VeHalf for SlowOnce<V> {
    type Up = V::Up;
    type Down = V::Down;
    fn start(&mut self, position_rad: f64) {
        self.0.start(position_rad);
    }
    fn update(&mut self, message: V::Up, out: &mut haptic_driver::scheme::VeOutput) -> V::Down {
        self.1 += 1;
        if self.1 == 2 {
            std::thread::sleep(std::time::Duration::from_millis(1500));
        }
        self.0.update(message, out)
    }
    fn period_s(&self) -> f64 {
        self.0.period_s()
    }
}

/// When the run ends.
struct EndedAt(Option<std::time::Instant>);

impl haptic_driver::telemetry::TelemetrySink for EndedAt {
    fn end(&mut self, _: &haptic_driver::telemetry::RunEnd) {
        self.0 = Some(std::time::Instant::now());
    }
}

/// The motor goes off (and the sink hears the end) when the loop ends, not when a VE busy
/// with a long update of its own returns: the runner waits for the VE thread only after.
#[test]
fn the_motor_is_off_when_the_loop_ends_whatever_the_ve_is_doing() {
    let _one = one_at_a_time();
    let clock = MonotonicClock::at_first_step();
    let mut handle = SimHandle::builder().initial_angle_rad(1.4).build(&clock);
    let (mut haptic, ve) = paper_halves();
    let mut ve = SlowOnce(ve, 0);
    let mut ended = EndedAt(None);
    let started = std::time::Instant::now();
    RealTimeRunner::new(1_000_000, 300)
        .run(
            &mut handle,
            &clock,
            &mut haptic,
            &mut ve,
            &mut IdealLink::default(),
            &mut ended,
            &AtomicBool::new(false),
        )
        .outcome
        .unwrap();
    let returned = started.elapsed();
    let ended = ended.0.unwrap() - started;
    assert!(!handle.is_enabled());
    assert!(returned.as_secs_f64() > 1.4, "the VE's update was waited for: {returned:?}");
    assert!(ended.as_secs_f64() < 1.0, "ended at {ended:?}, the VE returned at {returned:?}");
}

/// A VE half whose third update panics (a bug in an environment).
struct FailsThird<V>(V, u32);

impl<V: haptic_driver::scheme::VeHalf> haptic_driver::scheme::VeHalf for FailsThird<V> {
    type Up = V::Up;
    type Down = V::Down;
    fn start(&mut self, position_rad: f64) {
        self.0.start(position_rad);
    }
    fn update(&mut self, message: V::Up, out: &mut haptic_driver::scheme::VeOutput) -> V::Down {
        self.1 += 1;
        assert!(self.1 < 3, "the environment failed (a test's panic)");
        self.0.update(message, out)
    }
    fn period_s(&self) -> f64 {
        self.0.period_s()
    }
}

/// A VE thread that dies ends the run at the next step with an error and the motor off: the
/// loop neither runs on unanswered nor takes the thread's panic for its own (the call
/// returns).
#[test]
fn a_ve_thread_that_dies_ends_the_run_with_the_motor_off() {
    let _one = one_at_a_time();
    let clock = MonotonicClock::at_first_step();
    let mut handle = SimHandle::builder().initial_angle_rad(1.4).build(&clock);
    let (mut haptic, ve) = paper_halves();
    let mut ve = FailsThird(ve, 0);
    let out = RealTimeRunner::new(1_000_000, 5_000).run(
        &mut handle,
        &clock,
        &mut haptic,
        &mut ve,
        &mut IdealLink::default(),
        &mut NullSink,
        &AtomicBool::new(false),
    );
    // the third update is the third VE period's, at about 100 ms
    let Err(RunError::Link { tick, fault: LinkFault::VeStopped }) = out.outcome else {
        panic!("{:?}", out.outcome)
    };
    assert!((100..1_000).contains(&tick), "stopped at step {tick}");
    assert!(!handle.is_enabled());
}

/// A recorder that fails at step `.0`.
struct FailsAt(u64);

impl haptic_driver::telemetry::TelemetrySink for FailsAt {
    fn tick(&mut self, sample: &haptic_driver::telemetry::TickSample) {
        assert!(sample.tick < self.0, "the recorder failed (a test's panic)");
    }
}

/// A panic in the loop's own thread (the recorder's) unwinds through the runner with the
/// motor switched off on the way, and the VE thread ended.
#[test]
fn a_recorder_that_panics_leaves_the_motor_off() {
    let _one = one_at_a_time();
    let clock = MonotonicClock::at_first_step();
    let mut handle = SimHandle::builder().initial_angle_rad(1.4).build(&clock);
    let (mut haptic, mut ve) = paper_halves();
    let unwound = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        RealTimeRunner::new(1_000_000, 1_000).run(
            &mut handle,
            &clock,
            &mut haptic,
            &mut ve,
            &mut IdealLink::default(),
            &mut FailsAt(200),
            &AtomicBool::new(false),
        )
    }));
    assert!(unwound.is_err(), "the recorder's panic reaches the caller");
    assert!(!handle.is_enabled(), "and the motor is off");
}

/// A VE half whose start takes `.1` (a slow connection: a thread to spawn, a hello to answer).
struct SlowStart<V>(V, std::time::Duration);

impl<V: haptic_driver::scheme::VeHalf> haptic_driver::scheme::VeHalf for SlowStart<V> {
    type Up = V::Up;
    type Down = V::Down;
    fn start(&mut self, position_rad: f64) {
        std::thread::sleep(self.1);
        self.0.start(position_rad);
    }
    fn update(&mut self, message: V::Up, out: &mut haptic_driver::scheme::VeOutput) -> V::Down {
        self.0.update(message, out)
    }
    fn period_s(&self) -> f64 {
        self.0.period_s()
    }
}

/// The steps of a real-time run and how late each started.
#[derive(Default)]
struct Timed {
    ticks: Vec<haptic_driver::telemetry::TickSample>,
    lateness_s: Vec<f64>,
}

impl haptic_driver::telemetry::TelemetrySink for Timed {
    fn tick(&mut self, sample: &haptic_driver::telemetry::TickSample) {
        self.ticks.push(*sample);
    }
    fn timing(&mut self, sample: &haptic_driver::telemetry::TimingSample) {
        self.lateness_s.push(sample.lateness_ns as f64 * 1e-9);
    }
}

/// The hand's push over the handle's inertia: the fastest the handle can speed up while the
/// motor does not push with it (free space, 0.5 N·m on 1.5 g·m²), rad/s².
const PUSH_RAD_S2: f64 = 0.5 / 1.5e-3;

/// The first 30 steps of the paper's push, in real time behind an 80-ms connection, on
/// `clock`, with the handle built on it; and in virtual time.
fn first_steps_behind_a_slow_connection(
    clock: &MonotonicClock,
) -> (Timed, Vec<haptic_driver::telemetry::TickSample>) {
    use haptic_driver::telemetry::Recorder;
    use haptic_hal::VirtualClock;
    let builder = || {
        SimHandle::builder()
            .initial_angle_rad(1.3708)
            .intent(haptic_sim::Intent::ConstantPush { torque_nm: 0.5 })
    };
    let mut handle = builder().build(clock);
    let (mut haptic, ve) = paper_halves();
    let mut ve = SlowStart(ve, std::time::Duration::from_millis(80));
    let mut real = Timed::default();
    RealTimeRunner::new(1_000_000, 30)
        .run(
            &mut handle,
            clock,
            &mut haptic,
            &mut ve,
            &mut IdealLink::default(),
            &mut real,
            &AtomicBool::new(false),
        )
        .outcome
        .unwrap();
    let virtual_clock = VirtualClock::new();
    let mut handle = builder().build(&virtual_clock);
    let (mut haptic, mut ve) = paper_halves();
    let mut reference = Recorder::default();
    haptic_driver::runner::VirtualTimeRunner::new(1_000_000, 30)
        .run(&mut handle, &virtual_clock, &mut haptic, &mut ve, &mut reference)
        .unwrap();
    (real, reference.ticks)
}

/// On a simulated device whose clock starts with the loop, nothing moves while the VE
/// connects: the first step sees the handle where the virtual-time run's does, at rest.
#[test]
fn a_slow_connection_costs_the_simulated_device_no_motion() {
    let _one = one_at_a_time();
    let clock = MonotonicClock::at_first_step();
    let (real, reference) = first_steps_behind_a_slow_connection(&clock);
    let first = real.ticks[0].truth.unwrap();
    // (its truth is read after the step's torque command: a preemption of a 100-µs sub-step
    // or more between the clock's start and that read moves it by a few µrad and ~0.03 rad/s
    // a sub-step; 80 ms of pushing would be ~1 rad and ~26 rad/s)
    assert!((first.angle_rad - 1.3708).abs() < 1e-4, "the handle moved before the first step: {first:?}");
    assert!(first.velocity_rad_s.abs() < 0.5, "the handle moved before the first step: {first:?}");
    // while the loop keeps time it is the virtual-time run, a late step aside: a step that
    // starts late reads a handle that moved on, and its backward difference over the nominal
    // period reads that as a fast move the wave damps (saturating the motor on a loaded
    // machine), so the comparison stops at the first step that started late; 80 ms of
    // pushing before the first step would be ~1 rad
    let on_time = real.lateness_s.iter().take_while(|&&late_s| late_s < 1e-4).count();
    for (r, v) in real.ticks.iter().zip(&reference).take(on_time) {
        assert!(
            (r.angle_rad - v.angle_rad).abs() < 2e-3,
            "step {}: {} vs {}",
            r.tick,
            r.angle_rad,
            v.angle_rad
        );
        assert!(!r.saturated, "step {} saturated", r.tick);
    }
}

/// On hardware the device moves on whatever the loop does (a clock that runs before the
/// loop): the velocity estimate then starts from a reading taken in the loop, not from one
/// taken before the connection, so it reads the hand's motion and no jump.
///
/// The estimate is the encoder's displacement since the previous step over the nominal
/// period: it is bounded by how fast the handle moved over the time that really passed
/// between the two readings (longer than a period when a step starts late on a loaded
/// machine). A reading from before the connection would put ~80 ms of motion, ~1 rad, into
/// one step.
#[test]
fn a_slow_connection_gives_no_stale_first_reading_on_a_running_device() {
    let _one = one_at_a_time();
    let clock = MonotonicClock::new();
    let (real, _) = first_steps_behind_a_slow_connection(&clock);
    // one count of the default 40 000 per revolution
    let count_rad = std::f64::consts::TAU / 40_000.0;
    // 80 ms of a 0.5 N·m push on 1.5 g·m² (~330 rad/s²): over 10 rad/s by the first step
    // (the steps after it brake the handle at the motor's limit, 1 000 rad/s², and more so
    // across a step that starts late: seen down to 1 rad/s by step 3 after 8 ms late)
    let first = real.ticks[0].truth.unwrap();
    assert!(first.velocity_rad_s > 5.0, "the handle was moving: {first:?}");
    for i in 1..6 {
        let (before, r) = (real.ticks[i - 1].truth.unwrap(), real.ticks[i].truth.unwrap());
        let seen_rad = real.ticks[i].velocity_rad_s * 1e-3;
        // the time between the two readings, and a margin for the work between a step's
        // start and its reading (the first step's reading is taken before it starts), for the
        // device's whole 100-µs sub-steps, and for a preemption between the two (1 ms in all:
        // a stale first reading would be some 20 times over it)
        let previous_late_s = if i == 1 { 0.0 } else { real.lateness_s[i - 1] };
        let between_s = 1e-3 + real.lateness_s[i] - previous_late_s + 1e-3;
        let fastest = before.velocity_rad_s.max(r.velocity_rad_s) + PUSH_RAD_S2 * between_s;
        assert!(
            seen_rad > -count_rad && seen_rad < fastest * between_s + count_rad,
            "step {}: the estimate saw {seen_rad} rad in {between_s} s at under {fastest} rad/s",
            real.ticks[i].tick
        );
    }
}
