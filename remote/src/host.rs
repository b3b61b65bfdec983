//! The host of a device on the other end of a wire: the VE half, and the recording of the
//! telemetry the device streams.

use super::convert::{energy_sample, report, run_error, tick_sample};
use super::ve_client::{handshake_keeping, link_stats};
use super::LinkFault;
use haptic_driver::link::Link;
use haptic_driver::runner::RunError;
use haptic_driver::scheme::{Message, VeHalf};
use haptic_driver::telemetry::{RunEnd, TelemetrySink};
use haptic_driver::watch::Watch;
use haptic_realtime::{Durations, LinkStats};
use haptic_wire::{Body, Down, Heartbeat, Hello, Session, Stop, StopReason, Transport, Welcome};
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

/// The down message the watch lets through.
struct Passed<D>(Option<D>);

impl<U, D> Link<U, D> for Passed<D> {
    fn send_up(&mut self, _tick: u64, _message: U) {}
    fn take_up(&mut self, _tick: u64) -> Option<U> {
        None
    }
    fn send_down(&mut self, _tick: u64, message: D) {
        self.0 = Some(message);
    }
    fn take_down(&mut self, _tick: u64) -> Option<D> {
        self.0.take()
    }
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
        let period_ns = hello.period_ns;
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
        let timeout = Duration::from_millis(u64::from(hello.timeout_ms));
        let (mut heard, mut last_sent) = (Instant::now(), Instant::now());
        let mut longest_silence = Duration::ZERO;
        let (mut watch, mut passed) = (Watch::default(), Passed(None));
        let (mut telemetry, mut last_tick, mut asked_to_stop, mut refused) = (0_u64, 0_u64, false, false);
        let mut ve_energy_j = 0.0;
        let (mut lateness, mut deadline_misses) = (Box::new(Durations::new()), 0_u64);
        // the replies one poll produces (several up messages may arrive at once)
        let mut replies = Vec::with_capacity(16);
        // the device's first frames may have come with its welcome: taken first
        let transport = &mut Prefixed { first: after_welcome, transport };
        let ended = loop {
            let mut ended = None;
            let mut heard_now = false;
            session.poll(transport, |body| {
                heard_now = true;
                match body {
                    Body::Telemetry(t) => {
                        telemetry += 1;
                        lateness.record(t.lateness_ns);
                        deadline_misses += u64::from(t.lateness_ns >= period_ns);
                        last_tick = t.tick;
                        watch.step(sink, &tick_sample(&t));
                    }
                    Body::Up(up) => {
                        let Some(message) = V::Up::from_wire(up.message) else { return };
                        let (down, out) = ve.step(message);
                        watch.answer::<V::Up, V::Down, _, _>(
                            &mut passed,
                            sink,
                            &mut ve_energy_j,
                            up.tick,
                            up.tick * period_ns,
                            down,
                            out,
                        );
                        match Link::<V::Up, V::Down>::take_down(&mut passed, up.tick) {
                            Some(down) => replies.push(Body::Down(Down {
                                echo_ns: up.sent_ns,
                                message: down.to_wire(),
                                report: report(&out),
                            })),
                            None => refused = true,
                        }
                    }
                    Body::Stop(stop) => ended = Some(stop),
                    _ => {}
                }
            });
            for body in replies.drain(..) {
                session.send(transport, body);
                last_sent = Instant::now();
            }
            if let Some(stop) = ended {
                break Some(stop);
            }
            if heard_now {
                longest_silence = longest_silence.max(heard.elapsed());
                heard = Instant::now();
            } else if heard.elapsed() > timeout {
                break None;
            } else {
                transport.wait(1_000_000);
            }
            if (refused || stop.load(Ordering::Relaxed)) && !asked_to_stop {
                asked_to_stop = true;
                session.send(transport, Body::Stop(host_stop(StopReason::Interrupted)));
            }
            if last_sent.elapsed() > timeout / 4 {
                session.send(transport, Body::Heartbeat(Heartbeat { sent_ns: 0, echo_ns: 0 }));
                last_sent = Instant::now();
            }
        };
        let silence = longest_silence.max(heard.elapsed());
        let link = link_stats(&session.counters, &Durations::new(), 0, silence);
        let end = match ended {
            Some(s) => RunEnd {
                ticks: s.ticks,
                time_ns: s.ticks * period_ns,
                final_angle_rad: s.final_angle_rad,
                energy: energy_sample(&s.energy),
                interrupted: s.reason == StopReason::Interrupted,
                error: run_error(s.reason, hello.timeout_ms),
            },
            None => RunEnd {
                ticks: last_tick + 1,
                time_ns: (last_tick + 1) * period_ns,
                error: Some(RunError::Link {
                    tick: last_tick,
                    fault: LinkFault::Timeout { timeout_ms: hello.timeout_ms },
                }),
                ..RunEnd::default()
            },
        };
        // the VE refused a non-finite answer and asked the device to stop: say why
        let end = if refused && end.error.is_none() {
            RunEnd { error: Some(RunError::NonFiniteVe { tick: end.ticks }), ..end }
        } else {
            end
        };
        sink.end(&end);
        Ok(HostOutcome {
            welcome,
            stop: ended,
            telemetry,
            lateness: lateness.percentiles(),
            deadline_misses,
            link,
            error: end.error,
        })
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
}

/// A stop frame from the host.
fn host_stop(reason: StopReason) -> Stop {
    Stop {
        reason,
        ticks: 0,
        final_angle_rad: None,
        energy: haptic_wire::Energy::default(),
        saturated_ticks: 0,
        telemetry_dropped: 0,
    }
}
