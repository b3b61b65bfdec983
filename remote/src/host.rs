//! The host of a device on the other end of a wire: the VE half, and the recording of the
//! telemetry the device streams.

use super::protocol::run_error;
use super::ve_client::{handshake_keeping, link_stats};
use super::LinkFault;
use haptic_driver::energy::EnergySample;
use haptic_driver::runner::RunError;
use haptic_driver::scheme::{Message, VeHalf};
use haptic_driver::telemetry::{RunEnd, TelemetrySink};
use haptic_driver::watch::Watch;
use haptic_realtime::{Durations, LinkStats};
use haptic_wire::{
    Body, Down, Heartbeat, Hello, Session, Stop, StopReason, Telemetry, Transport, Up, Welcome,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What a device run reports besides its telemetry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HostOutcome {
    /// What the device said when it welcomed the host.
    pub welcome: Welcome,
    /// How the device said the run ended (`None` if it never said: the link was lost).
    pub stop: Option<Stop>,
    /// Telemetry frames received.
    pub telemetry: u64,
    /// How late the device started each step it sent telemetry of, after its deadline.
    pub lateness: haptic_realtime::Percentiles,
    /// Of those, the steps that started a whole period or more late.
    pub deadline_misses: u64,
    /// The link's figures (the round trip from the device's heartbeats is not measured:
    /// the device's clock is its own).
    pub link: LinkStats,
    /// Why the run stopped early: the device's failure as it reported it, or the link (the
    /// device silent for the timeout); `None` for a run that ended as planned or was
    /// interrupted. The figures above cover the steps before it.
    pub error: Option<RunError>,
}

/// Runs the VE half for a device and records what it streams.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceHost {
    /// How long to repeat the hello before giving up.
    pub wait: Duration,
}

impl DeviceHost {
    /// Opens the run on the device with `hello`, answers its up messages with `ve`, records
    /// its telemetry and the VE's updates into `sink`, until the device stops. Setting `stop`
    /// asks the device to stop. The sink's [`end`](TelemetrySink::end) is called last in
    /// every case.
    ///
    /// # Errors
    /// [`RunError::Link`] when the hello was refused or unanswered (no step ran). A run that
    /// started and then failed returns its outcome, with the failure in
    /// [`HostOutcome::error`].
    pub fn run<V, T, S>(
        &self,
        transport: &mut T,
        hello: Hello,
        ve: &mut V,
        sink: &mut S,
        stop: &AtomicBool,
    ) -> Result<HostOutcome, RunError>
    where
        V: VeHalf,
        T: Transport,
        S: TelemetrySink,
    {
        let mut session = Session::new(0);
        let mut after_welcome = Vec::new();
        let welcome =
            match handshake_keeping(transport, &mut session, hello, &[], self.wait, &mut after_welcome) {
                Ok(welcome) => welcome,
                Err(fault) => {
                    let error = RunError::Link { tick: 0, fault };
                    sink.end(&RunEnd { error: Some(error), ..RunEnd::default() });
                    return Err(error);
                }
            };
        ve.start(welcome.position_rad);
        let mut liveness = Liveness::new(Duration::from_millis(u64::from(hello.timeout_ms)));
        let mut half = HostHalf::new(ve, sink, hello.period_ns);
        // the device's first frames may have come with its welcome: taken first
        let transport = &mut Prefixed { first: after_welcome, transport };
        let ended = exchange(&mut half, &mut session, transport, &mut liveness, stop);
        let link = link_stats(&session.counters, &Durations::new(), 0, liveness.longest_silence());
        let end = half.end(ended.as_ref(), hello.timeout_ms);
        half.sink.end(&end);
        Ok(HostOutcome {
            welcome,
            stop: ended,
            telemetry: half.telemetry,
            lateness: half.lateness.percentiles(),
            deadline_misses: half.deadline_misses,
            link,
            error: end.error,
        })
    }
}

/// Answers the device's up messages and records its telemetry until it stops (its stop
/// frame), or falls silent for the timeout (`None`); asks it to stop once `stop` is set or
/// a VE answer was refused, and keeps the link alive with heartbeats.
fn exchange<V, S, T>(
    half: &mut HostHalf<'_, V, S>,
    session: &mut Session,
    transport: &mut T,
    liveness: &mut Liveness,
    stop: &AtomicBool,
) -> Option<Stop>
where
    V: VeHalf,
    S: TelemetrySink,
    T: Transport,
{
    // the replies one poll produces (several up messages may arrive at once)
    let mut replies = Vec::with_capacity(16);
    let mut asked_to_stop = false;
    loop {
        let (heard_now, ended) = half.take(session, transport, &mut replies);
        for body in replies.drain(..) {
            session.send(transport, body);
            liveness.sent();
        }
        if ended.is_some() {
            return ended;
        }
        if heard_now {
            liveness.heard();
        } else if liveness.timed_out() {
            return None;
        } else {
            transport.wait(1_000_000);
        }
        if (half.refused || stop.load(Ordering::Relaxed)) && !asked_to_stop {
            asked_to_stop = true;
            session.send(transport, Body::Stop(host_stop(StopReason::Interrupted)));
        }
        if liveness.heartbeat_due() {
            let beat = Heartbeat { sent_ns: 0, echo_ns: half.device_sent_ns };
            session.send(transport, Body::Heartbeat(beat));
            liveness.sent();
        }
    }
}

/// When the device was last heard from and sent to, against the hello's timeout.
struct Liveness {
    timeout: Duration,
    heard: Instant,
    last_sent: Instant,
    longest_silence: Duration,
}

impl Liveness {
    fn new(timeout: Duration) -> Self {
        Self { timeout, heard: Instant::now(), last_sent: Instant::now(), longest_silence: Duration::ZERO }
    }

    /// A frame from the device has just arrived.
    fn heard(&mut self) {
        self.longest_silence = self.longest_silence.max(self.heard.elapsed());
        self.heard = Instant::now();
    }

    /// A frame has just gone to the device.
    fn sent(&mut self) {
        self.last_sent = Instant::now();
    }

    /// Whether the device has been silent for longer than the timeout.
    fn timed_out(&self) -> bool {
        self.heard.elapsed() > self.timeout
    }

    /// Whether the host has been silent long enough to send a heartbeat.
    fn heartbeat_due(&self) -> bool {
        self.last_sent.elapsed() > self.timeout / 4
    }

    /// The longest the device was silent, up to now.
    fn longest_silence(&self) -> Duration {
        self.longest_silence.max(self.heard.elapsed())
    }
}

/// The host's half of the run: the VE answering the device's up messages, and the record of
/// what the device streams.
struct HostHalf<'a, V, S> {
    ve: &'a mut V,
    sink: &'a mut S,
    watch: Watch,
    period_ns: u64,
    /// What the VE's answers did, J (the device accounts it: unused here).
    ve_energy_j: f64,
    /// Telemetry frames received.
    telemetry: u64,
    /// The step of the last one.
    last_tick: u64,
    lateness: Box<Durations>,
    deadline_misses: u64,
    /// A VE answer was refused for a non-finite number: the device is asked to stop.
    refused: bool,
    /// The newest `sent_ns` of the device's clock heard (an up message's or a heartbeat's):
    /// the host's heartbeats echo it, so that the device can tell a fresh one from one
    /// that waited in a queue.
    device_sent_ns: u64,
}

impl<'a, V: VeHalf, S: TelemetrySink> HostHalf<'a, V, S> {
    fn new(ve: &'a mut V, sink: &'a mut S, period_ns: u64) -> Self {
        Self {
            ve,
            sink,
            watch: Watch::default(),
            period_ns,
            ve_energy_j: 0.0,
            telemetry: 0,
            last_tick: 0,
            lateness: Box::new(Durations::new()),
            deadline_misses: 0,
            refused: false,
            device_sent_ns: 0,
        }
    }

    /// Takes what has arrived: records the telemetry, answers the up messages (the replies
    /// into `replies`). Whether anything was heard, and the device's stop if it came.
    fn take<T: Transport>(
        &mut self,
        session: &mut Session,
        transport: &mut T,
        replies: &mut Vec<Body>,
    ) -> (bool, Option<Stop>) {
        let (mut heard, mut ended) = (false, None);
        session.poll(transport, |body| {
            heard = true;
            match body {
                Body::Telemetry(t) => self.record(&t),
                Body::Up(up) => {
                    self.device_sent_ns = self.device_sent_ns.max(up.sent_ns);
                    replies.extend(self.answer(&up));
                }
                Body::Heartbeat(beat) => self.device_sent_ns = self.device_sent_ns.max(beat.sent_ns),
                Body::Stop(stop) => ended = Some(stop),
                _ => {}
            }
        });
        (heard, ended)
    }

    /// A control step the device ran.
    fn record(&mut self, t: &Telemetry) {
        self.telemetry += 1;
        self.lateness.record(t.lateness_ns);
        self.deadline_misses += u64::from(t.lateness_ns >= self.period_ns);
        self.last_tick = t.sample.tick;
        self.watch.step(self.sink, &t.sample);
    }

    /// The VE's answer to an up message, to send back; `None` for a message of another
    /// scheme (ignored) or an answer refused (non-finite: [`refused`](Self::refused) is set).
    fn answer(&mut self, up: &Up) -> Option<Body> {
        let message = V::Up::from_wire(up.message)?;
        let (down, out) = self.ve.step(message);
        let time_ns = up.tick * self.period_ns;
        let passed = self.watch.answer(self.sink, &mut self.ve_energy_j, up.tick, time_ns, down, &out);
        if passed.is_none() {
            self.refused = true;
        }
        let down = passed?;
        Some(Body::Down(Down { echo_ns: up.sent_ns, message: down.to_wire(), report: out }))
    }

    /// How the run ended: as the device's stop says, or, without one, the link lost after the
    /// last step heard of; a VE answer refused while the device did not fail is why it
    /// stopped.
    fn end(&self, ended: Option<&Stop>, timeout_ms: u32) -> RunEnd {
        let period_ns = self.period_ns;
        let end = match ended {
            Some(s) => RunEnd {
                ticks: s.ticks,
                time_ns: s.ticks * period_ns,
                final_angle_rad: s.final_angle_rad,
                energy: s.energy,
                interrupted: s.reason == StopReason::Interrupted,
                error: run_error(s.reason, timeout_ms),
            },
            None => RunEnd {
                ticks: self.last_tick + 1,
                time_ns: (self.last_tick + 1) * period_ns,
                error: Some(RunError::Link {
                    tick: self.last_tick,
                    fault: LinkFault::Timeout { timeout_ms },
                }),
                ..RunEnd::default()
            },
        };
        // the VE refused a non-finite answer and asked the device to stop: say why
        if self.refused && end.error.is_none() {
            RunEnd { error: Some(RunError::NonFiniteVe { tick: end.ticks }), ..end }
        } else {
            end
        }
    }
}

/// A transport whose next poll first hands on frames taken earlier.
struct Prefixed<'a, T> {
    first: Vec<haptic_wire::Frame>,
    transport: &'a mut T,
}

impl<T: Transport> Transport for Prefixed<'_, T> {
    fn send(&mut self, frame: &[u8]) -> bool {
        self.transport.send(frame)
    }
    fn poll<F: FnMut(Result<haptic_wire::Frame, haptic_wire::FrameError>)>(&mut self, mut each: F) {
        self.first.drain(..).for_each(|frame| each(Ok(frame)));
        self.transport.poll(each);
    }
    fn wait(&mut self, timeout_ns: u64) {
        if self.first.is_empty() {
            self.transport.wait(timeout_ns);
        }
    }
    fn key(&self) -> Option<&haptic_wire::Key> {
        self.transport.key()
    }
}

/// A stop frame from the host.
fn host_stop(reason: StopReason) -> Stop {
    Stop {
        reason,
        ticks: 0,
        final_angle_rad: None,
        energy: EnergySample::default(),
        saturated_ticks: 0,
        telemetry_dropped: 0,
    }
}
