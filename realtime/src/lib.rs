//! The real-time runner: the haptic loop on the calling thread at absolute deadlines, the VE
//! half on a thread of its own, the halves talking over crossbeam channels.
//!
//! The controller is the same as in virtual time (the runners share one step); only time and the
//! link differ. Each step waits for its deadline `start + k·T` (sleep, then spin for the last
//! stretch, so sleep errors never accumulate), and the simulated handle, read through a
//! [`MonotonicClock`], advances by the real time that passed, so a late step is felt as it
//! would be on hardware. The VE thread answers the newest message waiting for it, after an
//! optional emulated cost (a VE that fell behind skips the older ones; the wave VE rebuilds
//! them from the running sum the newest carries). The haptic side never waits for it:
//! messages go with `try_send`, answers are taken when they have arrived, and until then the
//! haptic half keeps holding the last one (for the wave scheme, on the hold's bounded energy
//! credit). A VE period whose answer had not come back when the next message was due counts
//! as a stall.
//!
//! # Modules
//! * this file: [`RealTimeRunner`] (the loop), [`VeEndpoint`] (where the VE half is), and
//!   [`wait_until`];
//! * `sched`: real-time service for the haptic thread ([`Scheduling`], [`Elevated`]): the
//!   `SCHED_FIFO` policy, `mlockall`, a CPU; what was granted ([`SchedulingReport`]);
//! * `stats`: how the loop kept time ([`TimingStats`], [`Durations`], [`LinkStats`]);
//! * `axes`: multi-axis runs ([`RealTimeRunner::run_axes`], [`AxesRealTimeOutcome`]).
//!
//! The clock is `haptic_hal::clock::MonotonicClock`.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use crossbeam_channel::{bounded, Receiver, Sender, TrySendError};
use haptic_driver::link::Link;
use haptic_driver::link::LinkFault;
use haptic_driver::motors_off::MotorsOff;
use haptic_driver::runner::{read, Answers, Core, HalfPort, RunError, RunOutcome};
use haptic_driver::safety::SafetyLimits;
use haptic_driver::scheme::{HapticHalf, VeHalf, VeOutput};
use haptic_driver::telemetry::{TelemetrySink, TimingSample, VeSample};
use haptic_driver::watch::Watch;
use haptic_hal::clock::MonotonicClock;
use haptic_hal::{Clock, Encoder, GroundTruth, Motor};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

mod axes;
mod sched;
mod stats;

pub use axes::AxesRealTimeOutcome;
pub use sched::{check_cpu, last_allowed_cpu, Elevated, Grant, Scheduling, SchedulingReport};
pub use stats::{Durations, LinkStats, Percentiles, TimingStats};

/// Runs a scheme's halves against a device in real time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RealTimeRunner {
    period_ns: u64,
    ticks: u64,
    velocity_limit_rad_s: f64,
    safety: Option<SafetyLimits>,
    ve_cost: Duration,
    spin: Duration,
    scheduling: Scheduling,
}

/// What a real-time run reports besides its telemetry: how it ended, and how it kept time
/// up to then (also when it faulted: the link's figures matter most when the link failed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RealTimeOutcome {
    /// As in virtual time: the outcome, or why the run stopped (the motor disabled).
    pub outcome: Result<RunOutcome, RunError>,
    /// How the loop kept time, over the steps it ran.
    pub timing: TimingStats,
}

/// Waits until `deadline`: sleeps until `spin` before it, then spins (sleep errors never
/// accumulate: deadlines are absolute).
pub fn wait_until(deadline: Instant, spin: Duration) {
    let now = Instant::now();
    if deadline > now + spin {
        std::thread::sleep(deadline - now - spin);
    }
    while Instant::now() < deadline {
        std::hint::spin_loop();
    }
}

/// Where the haptic loop's messages to the VE half go, and its answers come from: a VE
/// thread of this process ([`RealTimeRunner::run`]), or a VE half on the other end of a
/// wire (`haptic_remote::RemoteVe`, through [`RealTimeRunner::run_remote`]). Called from
/// the control step: neither method may block.
pub trait VeEndpoint<Up, Down> {
    /// Offers a message to the VE half at step `tick`; `false` if it could not be queued
    /// (lost, as on a congested link).
    fn offer(&mut self, message: Up, tick: u64) -> bool;
    /// Calls `each` with every answer that has arrived: the message, what the VE computed,
    /// and the time since the message it answers was offered.
    fn answers<F: FnMut(Down, VeOutput, Duration)>(&mut self, each: F);
    /// Checked once per step: an error ends the run (the link failed).
    ///
    /// # Errors
    /// The [`LinkFault`] that ends the run.
    fn check(&mut self) -> Result<(), LinkFault> {
        Ok(())
    }
    /// The link's figures so far, for a link that has them.
    fn link_stats(&self) -> Option<LinkStats> {
        None
    }
    /// Tells the VE half the run is over (called once, whatever the outcome).
    fn close(&mut self) {}
}

/// A VE half on a thread of this process, over bounded channels.
struct ThreadEndpoint<Up, Down> {
    to_ve: Sender<(Up, Instant)>,
    from_ve: Receiver<(Down, VeOutput, Instant)>,
    /// Dropped when the loop ends: wakes the VE thread from its emulated cost at once.
    _running: Sender<()>,
    /// The VE thread has ended (it panicked: during the run only a panic ends it).
    gone: bool,
}

impl<Up, Down> VeEndpoint<Up, Down> for ThreadEndpoint<Up, Down> {
    fn offer(&mut self, message: Up, _tick: u64) -> bool {
        !matches!(
            self.to_ve.try_send((message, Instant::now())),
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_))
        )
    }
    fn answers<F: FnMut(Down, VeOutput, Duration)>(&mut self, mut each: F) {
        loop {
            match self.from_ve.try_recv() {
                Ok((down, ve, sent)) => each(down, ve, sent.elapsed()),
                Err(error) => {
                    self.gone |= error.is_disconnected();
                    break;
                }
            }
        }
    }
    fn check(&mut self) -> Result<(), LinkFault> {
        if self.gone {
            return Err(LinkFault::VeStopped);
        }
        Ok(())
    }
}

/// What the haptic side counts of a VE half's answers (behind an endpoint).
struct AnswerCounts {
    /// A message was offered and its answer has not come back yet.
    awaiting: bool,
    /// From a message offered to its answer taken.
    latencies: Durations,
    /// Messages offered while the previous one was still unanswered.
    stalls: u64,
    /// Messages the endpoint could not queue.
    queue_full: u64,
}

impl AnswerCounts {
    fn new() -> Self {
        Self { awaiting: false, latencies: Durations::new(), stalls: 0, queue_full: 0 }
    }
}

/// The answers of the VE half behind an endpoint, counted: the haptic side's port is a
/// [`HalfPort`] over the link model on this thread, with these as its answers.
struct EndpointAnswers<'a, E> {
    endpoint: &'a mut E,
    counts: &'a mut AnswerCounts,
}

impl<Up, Down, E: VeEndpoint<Up, Down>> Answers<Up, Down> for EndpointAnswers<'_, E> {
    fn deliver<F: FnMut(Down, &mut VeSample)>(&mut self, message: Up, tick: u64, _answer: F) {
        // the answer comes back later, through `arrived`
        if std::mem::replace(&mut self.counts.awaiting, true) {
            self.counts.stalls += 1;
        }
        if !self.endpoint.offer(message, tick) {
            self.counts.queue_full += 1;
        }
    }

    fn arrived<F: FnMut(Down, &mut VeSample)>(&mut self, mut answer: F) {
        let counts = &mut *self.counts;
        self.endpoint.answers(|down, ve, latency| {
            counts.awaiting = false;
            counts.latencies.record(u64::try_from(latency.as_nanos()).unwrap_or(u64::MAX));
            answer(down, &mut VeSample { ve, ..VeSample::default() });
        });
    }
}

/// How the loop keeps time, step by step: each step's lateness after its deadline and its
/// period's error, the deadlines missed, the sink's longest queue.
struct LoopTiming {
    period_ns: u64,
    lateness: Durations,
    period_error: Durations,
    misses: u64,
    max_sink_queue: u64,
    previous_start: Option<Instant>,
    /// The current step's lateness, ns.
    late_ns: u64,
    /// The last period's error, ns (0 before the second step).
    period_error_ns: u64,
}

impl LoopTiming {
    fn new(period_ns: u64) -> Self {
        Self {
            period_ns,
            lateness: Durations::new(),
            period_error: Durations::new(),
            misses: 0,
            max_sink_queue: 0,
            previous_start: None,
            late_ns: 0,
            period_error_ns: 0,
        }
    }

    /// A step starts now, for its `deadline`.
    fn record_start(&mut self, deadline: Instant) {
        let started = Instant::now();
        let late = u64::try_from((started - deadline).as_nanos()).unwrap_or(u64::MAX);
        self.misses += u64::from(late >= self.period_ns);
        self.lateness.record(late);
        if let Some(p) = self.previous_start {
            let period = i128::try_from((started - p).as_nanos()).unwrap_or(i128::MAX);
            self.period_error_ns =
                u64::try_from((period - i128::from(self.period_ns)).abs()).unwrap_or(u64::MAX);
            self.period_error.record(self.period_error_ns);
        }
        self.previous_start = Some(started);
        self.late_ns = late;
    }

    /// The step at `tick` is done: the sink's queue, and the step's timing sample.
    fn record_end<S: TelemetrySink>(&mut self, sink: &mut S, tick: u64, time_ns: u64) {
        let queued = sink.queued().unwrap_or(0) as u64;
        self.max_sink_queue = self.max_sink_queue.max(queued);
        sink.timing(&TimingSample {
            tick,
            time_ns,
            lateness_ns: self.late_ns,
            period_error_ns: self.period_error_ns,
            sink_queue: queued,
        });
    }

    /// The figures of a run of `steps` steps, with the VE's answers counted in `answers`.
    fn finish(
        self,
        steps: u64,
        answers: &AnswerCounts,
        scheduling: SchedulingReport,
        link: Option<LinkStats>,
    ) -> TimingStats {
        TimingStats {
            steps,
            lateness: self.lateness.percentiles(),
            period_error: self.period_error.percentiles(),
            deadline_misses: self.misses,
            ve_latency: answers.latencies.percentiles(),
            ve_stalls: answers.stalls,
            ve_queue_full: answers.queue_full,
            max_sink_queue: self.max_sink_queue,
            scheduling,
            link,
            from_device: false,
        }
    }
}

/// Ends the link to the VE half: its figures, then the VE told the run is over, then the
/// endpoint dropped (which ends a VE thread: it sees no more messages, and cannot block on
/// answering).
fn hang_up<Up, Down, E: VeEndpoint<Up, Down>>(endpoint: Option<E>) -> Option<LinkStats> {
    let mut endpoint = endpoint?;
    let stats = endpoint.link_stats();
    endpoint.close();
    stats
}

impl RealTimeRunner {
    /// A runner of `ticks` control steps of `period_ns` each.
    #[must_use]
    pub fn new(period_ns: u64, ticks: u64) -> Self {
        Self {
            period_ns,
            ticks,
            velocity_limit_rad_s: f64::INFINITY,
            safety: None,
            ve_cost: Duration::ZERO,
            // a real-time thread that never sleeps is throttled by the kernel (RT bandwidth)
            spin: Duration::from_micros(200).min(Duration::from_nanos(period_ns / 2)),
            scheduling: Scheduling::default(),
        }
    }

    /// Asks the operating system for real-time service for the haptic thread while it loops
    /// (see [`Scheduling`]); what it grants is in [`TimingStats::scheduling`]. Default: none.
    #[must_use]
    pub fn with_scheduling(mut self, scheduling: Scheduling) -> Self {
        self.scheduling = scheduling;
        self
    }

    /// Spins (instead of sleeping) for the last `spin` before each deadline, to absorb the
    /// sleep's wake-up latency. Default 200 µs, or half the period if that is shorter: a
    /// `SCHED_FIFO` thread that never sleeps is throttled by the kernel's real-time bandwidth
    /// limit (50 ms in every second, by default), which misses deadlines by the dozen.
    #[must_use]
    pub fn with_spin(mut self, spin: Duration) -> Self {
        self.spin = spin;
        self
    }

    /// As [`VirtualTimeRunner::with_safety`](haptic_driver::runner::VirtualTimeRunner::with_safety).
    #[must_use]
    pub fn with_safety(mut self, limits: SafetyLimits) -> Self {
        self.safety = Some(limits);
        self
    }

    /// As [`VirtualTimeRunner::with_velocity_limit`](haptic_driver::runner::VirtualTimeRunner::with_velocity_limit).
    #[must_use]
    pub fn with_velocity_limit(mut self, limit_rad_s: f64) -> Self {
        self.velocity_limit_rad_s = limit_rad_s;
        self
    }

    /// Makes every VE update take at least `cost` (heavy physics). Default: none.
    #[must_use]
    pub fn with_ve_cost(mut self, cost: Duration) -> Self {
        self.ve_cost = cost;
        self
    }

    /// Waits until `deadline`: sleeps until shortly before it, then spins.
    fn wait_until(&self, deadline: Instant) {
        wait_until(deadline, self.spin);
    }

    /// Runs the loop. The VE half runs on its own thread for the duration of the call.
    /// The outcome is a [`RunError`] on a device failure, a non-finite force or the velocity
    /// watchdog, or [`LinkFault::VeStopped`] at the step after the VE thread died (a panic in
    /// the environment: printed by the panic hook, not raised again unless the run ended
    /// without seeing it); the motor is disabled in every case, a panic on the calling
    /// thread included ([`MotorsOff`]).
    #[allow(clippy::too_many_arguments)]
    pub fn run<D, H, V, L, S>(
        &self,
        device: &mut D,
        clock: &MonotonicClock,
        haptic: &mut H,
        ve: &mut V,
        link: &mut L,
        sink: &mut S,
        stop: &AtomicBool,
    ) -> RealTimeOutcome
    where
        D: Encoder + Motor + GroundTruth,
        H: HapticHalf,
        H::Up: Send,
        H::Down: Send,
        V: VeHalf<Up = H::Up, Down = H::Down> + Send,
        L: Link<H::Up, H::Down>,
        S: TelemetrySink,
    {
        std::thread::scope(|scope| {
            let cost = self.ve_cost;
            let mut ve_thread = None;
            let connect = |start_rad: f64| {
                ve.start(start_rad);
                let (to_ve, ve_inbox) = bounded::<(H::Up, Instant)>(4);
                let (ve_outbox, from_ve) = bounded(4);
                let (running, loop_ended) = bounded::<()>(0);
                ve_thread = Some(scope.spawn(move || {
                    while let Ok(mut next) = ve_inbox.recv() {
                        // behind? answer the newest; the wave VE rebuilds the ones skipped
                        while let Ok(newer) = ve_inbox.try_recv() {
                            next = newer;
                        }
                        let (message, sent) = next;
                        let (down, out) = ve.step(message);
                        if !cost.is_zero()
                            && loop_ended.recv_timeout(cost).is_err_and(|e| e.is_disconnected())
                        {
                            break;
                        }
                        if ve_outbox.send((down, out, sent)).is_err() {
                            break;
                        }
                    }
                }));
                Ok(ThreadEndpoint { to_ve, from_ve, _running: running, gone: false })
            };
            // the endpoint is dropped, and the motor off, before the scope waits for the VE
            // thread: a VE inside a long update of its own does not keep the motor on
            let outcome = self.run_remote(device, clock, haptic, connect, link, sink, stop);
            // a VE thread that panicked ended the run already (`LinkFault::VeStopped`), and
            // its panic (printed by the hook) is not the caller's; one the run did not see (in
            // the last update, after the last step's check) is raised here, the motor off
            if let Some(Err(panic)) = ve_thread.map(std::thread::ScopedJoinHandle::join) {
                if outcome.outcome.is_ok() {
                    std::panic::resume_unwind(panic);
                }
            }
            outcome
        })
    }

    /// Runs the loop against a VE half behind `endpoint` (in another process: see
    /// `haptic_remote::RemoteVe`). `connect` is called with the angle the VE starts at,
    /// read with the motor still disabled, and returns the endpoint ready (for a remote VE:
    /// the hello answered). Then the clock starts (see [`MonotonicClock::at_first_step`]),
    /// the motor is enabled, and the haptic half starts from a fresh reading: the first
    /// control step sees the device as the virtual-time runner's does, however long the
    /// connection took. The endpoint's [`check`](VeEndpoint::check) ends the run when the
    /// link fails.
    ///
    /// The outcome is as [`run`](Self::run)'s, or [`RunError::Link`] when the link fails or
    /// the hello is refused; the motor is disabled in every case.
    #[allow(clippy::too_many_arguments)]
    pub fn run_remote<D, H, E, C, L, S>(
        &self,
        device: &mut D,
        clock: &MonotonicClock,
        haptic: &mut H,
        connect: C,
        link: &mut L,
        sink: &mut S,
        stop: &AtomicBool,
    ) -> RealTimeOutcome
    where
        D: Encoder + Motor + GroundTruth,
        H: HapticHalf,
        E: VeEndpoint<H::Up, H::Down>,
        C: FnOnce(f64) -> Result<E, LinkFault>,
        L: Link<H::Up, H::Down>,
        S: TelemetrySink,
    {
        let mut guard = MotorsOff::motor(device);
        let device = guard.device();
        let period_s = self.period_ns as f64 * 1e-9;
        let mut timing = LoopTiming::new(self.period_ns);
        let mut counts = AnswerCounts::new();
        let mut core = None;
        let mut endpoint = None;
        let mut watch = Watch::default();
        let mut scheduling = SchedulingReport::default();
        let run = || -> Result<f64, RunError> {
            // where the VE starts, read with the motor still off
            let position_rad = read(device, 0)?;
            let endpoint =
                endpoint.insert(connect(position_rad).map_err(|fault| RunError::Link { tick: 0, fault })?);
            // after the VE thread is spawned, so that it does not inherit the policy
            let elevated = Elevated::new(self.scheduling);
            scheduling = elevated.report();
            // the device's time starts with the first control step (a clock made
            // `at_first_step` stood still until now), and the haptic half starts from a
            // reading taken here, not from one taken before the connection
            clock.start();
            let origin_ns = clock.now_ns();
            let (core, start) =
                core.insert(Core::begin(device, haptic, period_s, self.velocity_limit_rad_s)?);
            if let Some(limits) = self.safety {
                core.tighten_safety(limits);
            }
            for tick in 0..self.ticks {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let time_ns = tick * self.period_ns;
                let deadline = clock.instant(origin_ns + time_ns);
                self.wait_until(deadline);
                timing.record_start(deadline);
                endpoint.check().map_err(|fault| RunError::Link { tick, fault })?;
                let angle_rad = if tick == 0 { *start } else { read(device, tick)? };
                let answers = EndpointAnswers { endpoint: &mut *endpoint, counts: &mut counts };
                let mut port = HalfPort::new(&mut *link, answers, &mut *sink, &mut watch, tick, time_ns);
                core.step(device, haptic, &mut port, tick, time_ns, angle_rad)?;
                timing.record_end(&mut *sink, tick, time_ns);
            }
            self.wait_until(clock.instant(origin_ns + core.ticks_done * self.period_ns));
            core.measure_final(device)
        };
        let result = run();
        let link_stats = hang_up::<H::Up, H::Down, E>(endpoint);
        let steps = core.as_ref().map_or(0, |(core, _)| core.ticks_done);
        let outcome =
            Core::finish(core.take().map(|(core, _)| core), device, sink, result, self.ticks, self.period_ns);
        guard.disarm();
        let timing = timing.finish(steps, &counts, scheduling, link_stats);
        RealTimeOutcome { outcome, timing }
    }
}
