//! Multi-axis runs in real time: the multi-axis loop
//! ([`AxesRunner::run_with`](haptic_driver::axes::AxesRunner::run_with), the same loop as in
//! virtual time) at absolute deadlines, the VE half on a thread of its own.
//!
//! As for one axis: each step waits for its deadline `start + k·T`, the simulated device
//! advances by the real time that passed, and the haptic side never waits for the VE: `u_r`
//! goes with `try_send`, an answer is taken in the first step after it came back, and until
//! then the hold keeps bridging on its account. A VE thread that falls behind answers the
//! newest message; the VE side's receiver replays the ones it skipped from the running sum the
//! newest carries, as it does for messages lost on a link. The environment's moving bodies
//! come back with each answer, for the scene.

use crate::{wait_until, AnswerCounts, Elevated, LoopTiming, RealTimeRunner, SchedulingReport, TimingStats};
use crossbeam_channel::{bounded, Receiver, Sender, TryRecvError, TrySendError};
use haptic_driver::axes::{
    Answer, AxesError, AxesHaptic, AxesOutcome, AxesRunner, AxesTick, AxesVe, DownAxes, Pace, UpAxes, VeEnd,
    Vector,
};
use haptic_driver::link::Link;
use haptic_hal::axes::MultiAxis;
use haptic_hal::clock::MonotonicClock;
use haptic_hal::Clock;
use haptic_ve::PlanarBodies;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What a multi-axis real-time run reports: how it ended, and how it kept time up to then.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxesRealTimeOutcome<E> {
    /// As in virtual time: the outcome, or why the run stopped (the motors disabled).
    pub outcome: Result<AxesOutcome, AxesError<E>>,
    /// How the loop kept time, over the steps it ran.
    pub timing: TimingStats,
}

/// What the haptic loop sends the VE thread.
enum ToVe<const T: usize> {
    /// Start the environment's port here.
    Start(Vector<T>),
    /// A message, and when it was offered.
    Up(UpAxes<T>, Instant),
}

/// What the VE thread answers: the answer, the environment's bodies after it, and when the
/// message it answers was offered.
type FromVe<const T: usize> = (Answer<T>, PlanarBodies, Instant);

/// The haptic loop's end of a VE half on a thread of its own.
struct ThreadVe<'c, const T: usize> {
    to_ve: Sender<ToVe<T>>,
    from_ve: Receiver<FromVe<T>>,
    counts: &'c mut AnswerCounts,
    bodies: PlanarBodies,
    /// The VE thread has ended (its end of a channel is gone: it panicked).
    gone: bool,
    /// Dropped when the loop ends: wakes the VE thread from its emulated cost at once.
    _running: Sender<()>,
}

impl<const T: usize> VeEnd<T> for ThreadVe<'_, T> {
    fn start(&mut self, at: Vector<T>) {
        // the first message: the queue is empty, so this does not wait
        let _ = self.to_ve.send(ToVe::Start(at));
    }

    fn deliver<F: FnMut(Answer<T>)>(&mut self, up: &UpAxes<T>, _answered: F) {
        // the answer comes back later, through `arrived`
        if std::mem::replace(&mut self.counts.awaiting, true) {
            self.counts.stalls += 1;
        }
        match self.to_ve.try_send(ToVe::Up(*up, Instant::now())) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => self.counts.queue_full += 1,
            Err(TrySendError::Disconnected(_)) => self.gone = true,
        }
    }

    fn arrived<F: FnMut(Answer<T>)>(&mut self, mut answered: F) {
        loop {
            match self.from_ve.try_recv() {
                Ok((answer, bodies, sent)) => {
                    self.counts.awaiting = false;
                    let latency = u64::try_from(sent.elapsed().as_nanos()).unwrap_or(u64::MAX);
                    self.counts.latencies.record(latency);
                    self.bodies = bodies;
                    answered(answer);
                }
                Err(TryRecvError::Disconnected) => {
                    self.gone = true;
                    return;
                }
                Err(TryRecvError::Empty) => return,
            }
        }
    }

    fn bodies(&self, bodies: &mut PlanarBodies) {
        *bodies = self.bodies;
    }

    fn alive(&self) -> bool {
        !self.gone
    }
}

/// The VE half's thread: answers the newest message waiting (the receiver replays the ones
/// skipped), after the emulated `cost`, until the loop hangs up.
fn serve<V: AxesVe<T>, const T: usize>(
    ve: &mut V,
    inbox: &Receiver<ToVe<T>>,
    outbox: &Sender<FromVe<T>>,
    (cost, loop_ended): (Duration, &Receiver<()>),
) {
    let mut receiver = haptic_driver::axes::Receiver::new();
    let mut bodies = PlanarBodies::new();
    while let Ok(first) = inbox.recv() {
        // everything waiting: the start at once (it comes before any message), and of the
        // messages the newest (behind, the VE answers that one)
        let (mut next, mut newest) = (Some(first), None);
        while let Some(message) = next.take().or_else(|| inbox.try_recv().ok()) {
            match message {
                ToVe::Start(at) => ve.start(at),
                ToVe::Up(up, sent) => newest = Some((up, sent)),
            }
        }
        let Some((up, sent)) = newest else { continue };
        let answer = receiver.answer(ve, &up);
        ve.bodies(&mut bodies);
        if !cost.is_zero() && loop_ended.recv_timeout(cost).is_err_and(|e| e.is_disconnected()) {
            break;
        }
        if outbox.send((answer, bodies, sent)).is_err() {
            break;
        }
    }
}

/// Each step at its deadline, from the clock's start at the first step; `stop` ends the run
/// before the next step.
struct Deadlines<'a> {
    clock: &'a MonotonicClock,
    origin_ns: u64,
    spin: Duration,
    timing: &'a mut LoopTiming,
    stop: &'a AtomicBool,
    steps: u64,
}

impl Pace for Deadlines<'_> {
    fn step(&mut self, tick: u64, time_ns: u64) -> bool {
        if self.stop.load(Ordering::Relaxed) {
            return false;
        }
        if tick == 0 {
            // the device's time starts with the first control step (a clock made
            // `at_first_step` stood still while the VE thread started)
            self.clock.start();
            self.origin_ns = self.clock.now_ns();
        }
        let deadline = self.clock.instant(self.origin_ns + time_ns);
        wait_until(deadline, self.spin);
        self.timing.record_start(deadline);
        self.steps += 1;
        true
    }

    fn end(&mut self, time_ns: u64) {
        wait_until(self.clock.instant(self.origin_ns + time_ns), self.spin);
    }
}

impl RealTimeRunner {
    /// Runs a multi-axis scheme's halves (task space or per joint) against `device` in real
    /// time, the VE half on its own thread for the duration of the call, the halves talking
    /// across `link` (the link's delay and loss on the haptic side, in control steps, as in
    /// virtual time), each step's record passed to `record`. The safety layer's budgets are
    /// [`with_safety`](Self::with_safety)'s (the defaults without it); the velocity limit,
    /// in rad/s, does not apply. `stop` ends the run before its next step, as a run of the
    /// steps it made. The motors are disabled at the end, whatever happened.
    #[allow(clippy::too_many_arguments)]
    pub fn run_axes<const J: usize, const T: usize, D, H, V, L, R>(
        &self,
        device: &mut D,
        clock: &MonotonicClock,
        (haptic, ve): (&mut H, &mut V),
        link: &mut L,
        record: R,
        stop: &AtomicBool,
    ) -> AxesRealTimeOutcome<D::Error>
    where
        D: MultiAxis<J>,
        H: AxesHaptic<J, T>,
        V: AxesVe<T> + Send,
        L: Link<UpAxes<T>, DownAxes<T>>,
        R: FnMut(&AxesTick<J, T>, &PlanarBodies),
    {
        let mut counts = AnswerCounts::new();
        let (outcome, timing, steps, scheduling) = std::thread::scope(|scope| {
            let (to_ve, inbox) = bounded::<ToVe<T>>(4);
            let (outbox, from_ve) = bounded::<FromVe<T>>(4);
            let (running, loop_ended) = bounded::<()>(0);
            let cost = self.ve_cost;
            let serving = scope.spawn(move || serve(ve, &inbox, &outbox, (cost, &loop_ended)));
            let mut end = ThreadVe {
                to_ve,
                from_ve,
                counts: &mut counts,
                bodies: PlanarBodies::new(),
                gone: false,
                _running: running,
            };
            // (after the VE thread is spawned, so that it does not inherit the policy)
            let paced = self.paced(device, clock, haptic, &mut end, link, record, stop);
            // the endpoint is dropped here, before the VE thread is waited for: it sees no more
            // messages, and wakes from an emulated cost at once; a VE that panicked has ended
            // the run already (`AxesError::VeStopped`), and its panic is not the caller's; one
            // the run did not see (after the last step's check) is raised here, the motors off
            drop(end);
            if let Err(panic) = serving.join() {
                if paced.0.is_ok() {
                    std::panic::resume_unwind(panic);
                }
            }
            paced
        });
        let timing = timing.finish(steps, &counts, scheduling, None);
        AxesRealTimeOutcome { outcome, timing }
    }

    /// [`run_axes`](Self::run_axes) with the VE half behind `end`, wherever it is (another
    /// process: `haptic_remote::RemoteAxesVe`), in this thread: the end's
    /// [`start`](VeEnd::start) before the first deadline, its answers taken step by step.
    /// The report's answer latencies and link figures are the end's to give (none here).
    #[allow(clippy::too_many_arguments)]
    pub fn run_axes_at<const J: usize, const T: usize, D, H, E, L, R>(
        &self,
        device: &mut D,
        clock: &MonotonicClock,
        haptic: &mut H,
        end: &mut E,
        link: &mut L,
        record: R,
        stop: &AtomicBool,
    ) -> AxesRealTimeOutcome<D::Error>
    where
        D: MultiAxis<J>,
        H: AxesHaptic<J, T>,
        E: VeEnd<T>,
        L: Link<UpAxes<T>, DownAxes<T>>,
        R: FnMut(&AxesTick<J, T>, &PlanarBodies),
    {
        let (outcome, timing, steps, scheduling) = self.paced(device, clock, haptic, end, link, record, stop);
        let timing = timing.finish(steps, &AnswerCounts::new(), scheduling, None);
        AxesRealTimeOutcome { outcome, timing }
    }

    /// The loop at deadlines, the VE half behind `end`, at the scheduling asked for: the
    /// outcome, the loop's timing so far, the steps it made and the scheduling it got.
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn paced<const J: usize, const T: usize, D, H, E, L, R>(
        &self,
        device: &mut D,
        clock: &MonotonicClock,
        haptic: &mut H,
        end: &mut E,
        link: &mut L,
        mut record: R,
        stop: &AtomicBool,
    ) -> (Result<AxesOutcome, AxesError<D::Error>>, LoopTiming, u64, SchedulingReport)
    where
        D: MultiAxis<J>,
        H: AxesHaptic<J, T>,
        E: VeEnd<T>,
        L: Link<UpAxes<T>, DownAxes<T>>,
        R: FnMut(&AxesTick<J, T>, &PlanarBodies),
    {
        let runner =
            AxesRunner::new(self.period_ns, self.ticks).with_budgets(self.safety.unwrap_or_default());
        let mut timing = LoopTiming::new(self.period_ns);
        let elevated = Elevated::new(self.scheduling);
        let scheduling = elevated.report();
        let mut pace =
            Deadlines { clock, origin_ns: 0, spin: self.spin, timing: &mut timing, stop, steps: 0 };
        let outcome = runner.run_with(device, &mut pace, haptic, end, link, |tick, end| {
            let mut bodies = PlanarBodies::new();
            end.bodies(&mut bodies);
            record(tick, &bodies);
        });
        let steps = pace.steps;
        drop(elevated);
        (outcome, timing, steps, scheduling)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_driver::axes::{AxesConfig, TaskVe};
    use haptic_ve::space::HalfSpace;

    /// A VE thread that finds the start and two messages waiting starts its port first and
    /// answers the newest, the one before it replayed.
    #[test]
    fn a_start_waiting_with_messages_is_never_skipped() {
        let config = AxesConfig::paper(10.0).unwrap();
        // a wall far away: free space
        let far =
            HalfSpace::new(Vector::<2>::new(0.0, 10.0), Vector::<2>::new(0.0, -1.0), 1000.0, 0.0).unwrap();
        let mut ve = TaskVe::new(far, &config);
        let at = Vector::<2>::new(0.03, 0.1);
        let u = Vector::<2>::new(0.0, 0.2);
        let (to_ve, inbox) = bounded(4);
        let (outbox, answers) = bounded(4);
        let (_running, loop_ended) = bounded::<()>(0);
        to_ve.send(ToVe::Start(at)).unwrap();
        let (up0, up1) =
            (UpAxes { u, seq: 0, sum: u, sent_at: at }, UpAxes { u, seq: 1, sum: u * 2.0, sent_at: at });
        to_ve.send(ToVe::Up(up0, Instant::now())).unwrap();
        to_ve.send(ToVe::Up(up1, Instant::now())).unwrap();
        drop(to_ve);
        serve(&mut ve, &inbox, &outbox, (Duration::ZERO, &loop_ended));
        assert_eq!(answers.try_iter().count(), 1, "the newest answered, the one before replayed");
        // two updates in free space from the start: the port moved from `at`, along `u`
        let moved = ve.position_m() - at;
        assert!(moved.y > 0.0 && moved.x.abs() < 1e-15 && moved.norm() < 0.01, "{moved}");
    }
}
