//! The device side of a wire: the haptic half, the motor and the safety next to the device.
//!
//! A board runs it from two places: the control timer's interrupt calls
//! [`DeviceCore::step`] every T, and the link's receive handler (a UART or USB interrupt)
//! hands the bytes it got to the [`Transport`] that `step` polls (for a byte stream, through
//! a [`haptic_wire::StreamDecoder`]). No allocation, no blocking, static dispatch.
//!
//! Safety: the host is alive as long as it answers what the device sent recently. Its down
//! messages echo the `sent_ns` of the up message they answer, its heartbeats the newest
//! `sent_ns` it heard, both on the device's own clock; the device takes the newest echo (not
//! the arrival) as the last time the host was heard from. When that is older than the
//! hello's timeout, the step fails with [`LinkFault::DeviceTimeout`] and [`DeviceCore::end`]
//! drops the torque and disables the motor, then tells the host why in a stop frame; so do
//! every other failure (the safety layer's trips included: [`haptic_driver::safety`]), the
//! host's stop and the last planned step. Judging by echoes makes a stall of the device's
//! own process (SIGSTOP, a debugger) as long as the timeout end the run at the first step
//! after it: the frames that queued up during the stall echo times from before it. A
//! shorter stall is ridden out.

use super::protocol::{report_is_finite, stop_reason};
use super::LinkFault;
use haptic_driver::link::{Parameter, Refusal};
use haptic_driver::runner::{read, Core, RunError, StepPort};
use haptic_driver::safety::SafetyLimits;
use haptic_driver::scheme::{HapticHalf, Message, Port, SchemeConfig, UpMessage};
use haptic_driver::telemetry::{RunEnd, TelemetrySink, TickSample};
use haptic_hal::{Encoder, GroundTruth, Motor};
use haptic_wire::{Body, Frame, Heartbeat, Hello, Session, Stop, Telemetry, Transport, Welcome};

/// What a device is, as far as a host's hello must agree with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceConfig {
    /// The control period the device's timer runs at, ns.
    pub period_ns: u64,
    /// The longest run it accepts, control steps.
    pub max_ticks: u64,
    /// The longest link timeout it accepts, ms: a host that vanishes leaves the motor on for
    /// at most this long.
    pub max_timeout_ms: u32,
}

impl DeviceConfig {
    /// The scheme a hello asks for, or why the device refuses it.
    ///
    /// # Errors
    /// The [`Refusal`] to send back.
    pub fn check(&self, hello: &Hello) -> Result<SchemeConfig, Refusal> {
        if hello.period_ns != self.period_ns {
            return Err(Refusal::Mismatch {
                parameter: Parameter::Period,
                ours: self.period_ns as f64 * 1e-9,
            });
        }
        if hello.ticks == 0 || hello.ticks > self.max_ticks {
            return Err(Refusal::Invalid { parameter: Parameter::Duration });
        }
        if hello.timeout_ms == 0 || hello.timeout_ms > self.max_timeout_ms {
            return Err(Refusal::Invalid { parameter: Parameter::Timeout });
        }
        if hello.velocity_limit_rad_s.is_nan() || hello.velocity_limit_rad_s <= 0.0 {
            return Err(Refusal::Invalid { parameter: Parameter::VelocityLimit });
        }
        super::scheme_config(hello).map_err(|parameter| Refusal::Invalid { parameter })
    }
}

/// The haptic half of a scheme running on a device, talking to its host over a wire.
#[derive(Debug)]
pub struct DeviceCore<H: HapticHalf> {
    haptic: H,
    hello: Hello,
    period_ns: u64,
    session: Session,
    core: Option<Core>,
    start_rad: f64,
    welcome: Option<Welcome>,
    heard_ns: u64,
    sent_ns: u64,
    inbox: Inbox<H::Down>,
    next_tick: u64,
    telemetry_dropped: u64,
    safety: Option<SafetyLimits>,
}

/// What the receive path left for the next step.
#[derive(Clone, Copy, Debug)]
struct Inbox<D> {
    down: Option<D>,
    ve_energy_j: f64,
    non_finite_ve: bool,
    wrong_scheme: bool,
    stop_requested: bool,
}

impl<H: HapticHalf> DeviceCore<H> {
    /// The core for a connection `conn` the device accepted with `hello`, running `haptic`
    /// (built from [`DeviceConfig::check`]'s scheme).
    #[must_use]
    pub fn new(haptic: H, hello: Hello, conn: u32) -> Self {
        Self {
            haptic,
            hello,
            period_ns: hello.period_ns,
            session: Session::new(conn),
            core: None,
            start_rad: 0.0,
            welcome: None,
            heard_ns: 0,
            sent_ns: 0,
            inbox: Inbox {
                down: None,
                ve_energy_j: 0.0,
                non_finite_ve: false,
                wrong_scheme: false,
                stop_requested: false,
            },
            next_tick: 0,
            telemetry_dropped: 0,
            safety: None,
        }
    }

    /// Tightens the device's safety limits to `limits` where they are tighter (the board's
    /// own configuration; a host cannot loosen them).
    #[must_use]
    pub fn with_safety(mut self, limits: SafetyLimits) -> Self {
        self.safety = Some(limits);
        self
    }

    /// What the connection sent, took and dropped.
    #[must_use]
    pub fn counters(&self) -> haptic_wire::Counters {
        self.session.counters
    }

    /// Control steps run.
    #[must_use]
    pub fn ticks(&self) -> u64 {
        self.next_tick
    }

    /// Enables the motor, measures the first angle, starts the haptic half, and welcomes the
    /// host with that angle (the VE starts there). `now_ns` is the device's clock.
    ///
    /// # Errors
    /// [`RunError`] if the motor or the encoder failed.
    pub fn begin<D, T>(&mut self, device: &mut D, transport: &mut T, now_ns: u64) -> Result<(), RunError>
    where
        D: Encoder + Motor + GroundTruth,
        T: Transport,
    {
        let period_s = self.period_ns as f64 * 1e-9;
        let (mut core, start) =
            Core::begin(device, &mut self.haptic, period_s, self.hello.velocity_limit_rad_s)?;
        if let Some(limits) = self.safety {
            core.tighten_safety(limits);
        }
        self.core = Some(core);
        self.start_rad = start;
        let welcome = Welcome {
            nonce: self.hello.nonce,
            position_rad: start,
            counts_per_rev: device.counts_per_rev(),
            torque_limit_nm: device.torque_limit().0,
        };
        self.welcome = Some(welcome);
        self.session.send(transport, Body::Welcome(welcome));
        (self.heard_ns, self.sent_ns) = (now_ns, now_ns);
        Ok(())
    }

    /// Takes what has arrived: the newest down message, the VE's energy, a stop; repeats
    /// the welcome for a hello repeated because it was lost.
    fn receive<T: Transport>(&mut self, transport: &mut T, now_ns: u64) {
        let (session, inbox, hello) = (&mut self.session, &mut self.inbox, &self.hello);
        let mut repeat_welcome = false;
        let mut heard_ns = self.heard_ns;
        // an echo of a time the device has not reached yet proves nothing
        let echoed = |echo_ns: u64| if echo_ns <= now_ns { echo_ns } else { 0 };
        transport.poll(|result| match result {
            Ok(Frame { conn: 0, body: Body::Hello(again), .. }) if again.nonce == hello.nonce => {
                repeat_welcome = true
            }
            Ok(frame) => match session.accept(frame) {
                Some(Body::Down(down)) => {
                    heard_ns = heard_ns.max(echoed(down.echo_ns));
                    match H::Down::from_wire(down.message) {
                        Some(message) if report_is_finite(&down) => {
                            inbox.down = Some(message);
                            inbox.ve_energy_j += down.report.work_j;
                        }
                        Some(_) => inbox.non_finite_ve = true,
                        None => inbox.wrong_scheme = true,
                    }
                }
                Some(Body::Stop(_)) => inbox.stop_requested = true,
                Some(Body::Heartbeat(beat)) => heard_ns = heard_ns.max(echoed(beat.echo_ns)),
                Some(_) | None => {}
            },
            Err(error) => session.counters.bad(error),
        });
        self.heard_ns = heard_ns;
        if let (true, Some(welcome)) = (repeat_welcome, self.welcome) {
            self.session.send(transport, Body::Welcome(welcome));
        }
    }

    /// One control step at `now_ns` on the device's clock, `lateness_ns` after its deadline:
    /// takes what arrived, checks the link, and runs the haptic half. `Ok(false)` when the
    /// run is over (its last step ran, or the host asked it to stop): call [`end`](Self::end).
    ///
    /// # Errors
    /// [`RunError`]: a device failure, a non-finite force or VE answer, the watchdog, or the
    /// link silent for the timeout ([`LinkFault::DeviceTimeout`]). Call [`end`](Self::end).
    pub fn step<D, T>(
        &mut self,
        device: &mut D,
        transport: &mut T,
        now_ns: u64,
        lateness_ns: u64,
    ) -> Result<bool, RunError>
    where
        D: Encoder + Motor + GroundTruth,
        T: Transport,
    {
        self.receive(transport, now_ns);
        let tick = self.next_tick;
        if self.inbox.stop_requested || tick >= self.hello.ticks {
            return Ok(false);
        }
        let timeout_ns = u64::from(self.hello.timeout_ms) * 1_000_000;
        if now_ns.saturating_sub(self.heard_ns) > timeout_ns {
            return Err(RunError::Link {
                tick,
                fault: LinkFault::DeviceTimeout { timeout_ms: self.hello.timeout_ms },
            });
        }
        if self.inbox.wrong_scheme {
            return Err(RunError::Link { tick, fault: LinkFault::WrongScheme });
        }
        let Some(core) = self.core.as_mut() else {
            return Ok(false);
        };
        let angle_rad = if tick == 0 { self.start_rad } else { read(device, tick)? };
        let mut port = DevicePort {
            session: &mut self.session,
            transport,
            inbox: &mut self.inbox,
            tick,
            now_ns,
            lateness_ns,
            every: u64::from(self.hello.telemetry_every),
            sent_ns: &mut self.sent_ns,
            telemetry_dropped: &mut self.telemetry_dropped,
        };
        core.step(device, &mut self.haptic, &mut port, tick, tick * self.period_ns, angle_rad)?;
        self.next_tick = tick + 1;
        if now_ns.saturating_sub(self.sent_ns) > timeout_ns / 4 {
            self.session.send(transport, Body::Heartbeat(Heartbeat { sent_ns: now_ns, echo_ns: 0 }));
            self.sent_ns = now_ns;
        }
        Ok(true)
    }

    /// Ends the run however it went: measures the last angle (after a clean end), disables
    /// the motor, and tells the host in a stop frame (sent three times: a datagram may be
    /// lost), which it returns.
    pub fn end<D, T>(&mut self, device: &mut D, transport: &mut T, result: Result<(), RunError>) -> Stop
    where
        D: Encoder + Motor + GroundTruth,
        T: Transport,
    {
        let saturated_ticks = self.core.as_ref().map_or(0, |c| c.saturated_ticks);
        let result = result.and_then(|()| match self.core.as_mut() {
            Some(core) => core.measure_final(device),
            None => Ok(self.start_rad),
        });
        let mut end = LastEnd(None);
        let _ = Core::finish(self.core.take(), device, &mut end, result, self.hello.ticks, self.period_ns);
        let end = end.0.unwrap_or_default();
        let stop = Stop {
            reason: stop_reason(end.error, end.interrupted),
            ticks: end.ticks,
            final_angle_rad: end.final_angle_rad,
            energy: end.energy,
            saturated_ticks,
            telemetry_dropped: self.telemetry_dropped,
        };
        for _ in 0..3 {
            self.session.send(transport, Body::Stop(stop));
        }
        stop
    }
}

/// Keeps the run's end.
struct LastEnd(Option<RunEnd>);

impl TelemetrySink for LastEnd {
    fn end(&mut self, end: &RunEnd) {
        self.0 = Some(*end);
    }
}

/// The haptic half's port on a device: up messages and telemetry go out as frames, the
/// newest down message that arrived comes in.
///
/// Not the runners' [`HalfPort`](haptic_driver::runner::HalfPort): on this side of the wire
/// there is no VE half to deliver messages to, nor a [`Watch`](haptic_driver::watch::Watch)
/// over its answers and a sink for them (the host watches and records the answers as they
/// leave its VE). The answers arrive before the step: the receive path judges them by the
/// wire's rule (the message's own numbers too, as it crossed a wire) and accounts their
/// work. And the step's record is a telemetry frame on the session the up messages go out
/// on (one sequence, one transport), not a sink of its own.
struct DevicePort<'a, D, T> {
    session: &'a mut Session,
    transport: &'a mut T,
    inbox: &'a mut Inbox<D>,
    tick: u64,
    now_ns: u64,
    lateness_ns: u64,
    every: u64,
    sent_ns: &'a mut u64,
    telemetry_dropped: &'a mut u64,
}

impl<U: Message<Wire = UpMessage>, D: Copy, T: Transport> Port<U, D> for DevicePort<'_, D, T> {
    fn send(&mut self, message: U) {
        let up = haptic_wire::Up { tick: self.tick, sent_ns: self.now_ns, message: message.to_wire() };
        self.session.send(self.transport, Body::Up(up));
        *self.sent_ns = self.now_ns;
    }
    fn recv(&mut self) -> Option<D> {
        self.inbox.down.take()
    }
}

impl<U: Message<Wire = UpMessage>, D: Copy, T: Transport> StepPort<U, D> for DevicePort<'_, D, T> {
    fn take_ve_energy(&mut self) -> f64 {
        core::mem::take(&mut self.inbox.ve_energy_j)
    }
    fn record(&mut self, sample: &TickSample) {
        if self.every > 0 && sample.tick.is_multiple_of(self.every) {
            let body = Body::Telemetry(Telemetry { sample: *sample, lateness_ns: self.lateness_ns });
            if self.session.send(self.transport, body) {
                *self.sent_ns = self.now_ns;
            } else {
                *self.telemetry_dropped += 1;
            }
        }
    }
    fn non_finite_ve(&self) -> bool {
        self.inbox.non_finite_ve
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use haptic_driver::energy::EnergySample;
    use haptic_driver::rate::{DownsampleRule, RateRatio};
    use haptic_driver::scheme::wave::WaveHaptic;
    use haptic_driver::scheme::{DownMessage, SchemeKind, VeOutput};
    use haptic_driver::wave::WaveImpedance;
    use haptic_hal::VirtualClock;
    use haptic_sim::SimHandle;
    use haptic_wire::{codec, Down, StopReason, StreamDecoder, MAX_ENCODED};
    use std::collections::VecDeque;

    /// Frames in memory: what the host "sent" waits in `inbox`, what the device sent
    /// lands in `sent`.
    #[derive(Default)]
    struct Memory {
        inbox: VecDeque<Vec<u8>>,
        sent: Vec<Frame>,
    }

    impl Transport for Memory {
        fn send(&mut self, frame: &[u8]) -> bool {
            let mut copy = frame.to_vec();
            self.sent.push(codec::decode(&mut copy).expect("the device sends valid frames"));
            true
        }
        fn poll<F: FnMut(Result<Frame, haptic_wire::FrameError>)>(&mut self, mut each: F) {
            let mut decoder = StreamDecoder::new();
            while let Some(bytes) = self.inbox.pop_front() {
                decoder.feed(&bytes, &mut each);
            }
        }
    }

    impl Memory {
        /// Queues `body` as the host's frame on connection `conn`, number `seq`.
        fn host(&mut self, conn: u32, seq: u32, body: Body) {
            let mut out = [0; MAX_ENCODED];
            let frame = Frame { version: haptic_wire::VERSION, conn, seq, body };
            let len = codec::encode(&frame, &mut out).unwrap();
            self.inbox.push_back(out[..len].to_vec());
        }
        fn stops(&self) -> Vec<Stop> {
            self.sent.iter().filter_map(|f| if let Body::Stop(s) = f.body { Some(s) } else { None }).collect()
        }
    }

    const CONN: u32 = 42;

    fn hello() -> Hello {
        Hello {
            nonce: 5,
            scheme: SchemeKind::Wave,
            period_ns: 1_000_000,
            n: 10,
            b: 1.5,
            damping_nms_per_rad: 0.0,
            tuning: haptic_wire::Tuning::DEFAULT,
            downsample: haptic_wire::Downsample::Mean,
            velocity: haptic_wire::Velocity::Backward,
            position_rad: None,
            ticks: 1_000,
            timeout_ms: 20,
            telemetry_every: 1,
            velocity_limit_rad_s: f64::INFINITY,
            config_len: 0,
            config_crc: 0,
        }
    }

    fn fresh() -> DeviceCore<WaveHaptic> {
        let b = WaveImpedance::new(1.5).unwrap();
        let haptic = WaveHaptic::new(b, 1e-3, RateRatio::new(10).unwrap(), DownsampleRule::Mean);
        DeviceCore::new(haptic, hello(), CONN)
    }

    /// Steps until the run ends; the result and the steps run.
    fn run(
        core: &mut DeviceCore<WaveHaptic>,
        link: &mut Memory,
        every_step: impl Fn(&mut Memory, u64),
    ) -> Result<(), RunError> {
        let clock = VirtualClock::new();
        let mut handle = SimHandle::builder().build(&clock);
        core.begin(&mut handle, link, 0).unwrap();
        assert!(handle.is_enabled());
        let mut result = Ok(());
        for tick in 0..2_000_u64 {
            clock.set_ns(tick * 1_000_000);
            every_step(link, tick);
            match core.step(&mut handle, link, tick * 1_000_000, 0) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        let stop = core.end(&mut handle, link, result);
        assert_eq!(link.stops(), vec![stop; 3], "the stop goes out three times");
        assert!(!handle.is_enabled(), "the motor is off whatever ended the run");
        result
    }

    /// The host's answer at step `tick`, echoing the device's clock then.
    fn down(v: f64, tick: u64) -> Body {
        Body::Down(Down {
            echo_ns: tick * 1_000_000,
            message: DownMessage::Wave { v, emitted_before: 0.0 },
            report: VeOutput { work_j: 1e-3, ..VeOutput::default() },
        })
    }

    #[test]
    fn a_silent_host_stops_the_device_just_after_the_timeout() {
        let (mut core, mut link) = (fresh(), Memory::default());
        let result = run(&mut core, &mut link, |_, _| {});
        let fault = LinkFault::DeviceTimeout { timeout_ms: 20 };
        // heard at 0 ms (the welcome); 20 ms of silence are allowed, the step at 21 ms is not
        assert_eq!(result, Err(RunError::Link { tick: 21, fault }));
        assert!(matches!(link.sent[0].body, Body::Welcome(w) if w.nonce == 5));
        let telemetry = link.sent.iter().filter(|f| matches!(f.body, Body::Telemetry(_))).count();
        let ups = link.sent.iter().filter(|f| matches!(f.body, Body::Up(_))).count();
        assert_eq!((telemetry, ups), (21, 2), "a telemetry frame per step, an up per 10");
        assert_eq!(link.stops()[0].reason, StopReason::LinkTimeout { tick: 21 });
    }

    #[test]
    fn a_host_that_answers_keeps_the_run_going_to_its_end() {
        let (mut core, mut link) = (fresh(), Memory::default());
        let result = run(&mut core, &mut link, |link, tick| link.host(CONN, tick as u32, down(0.0, tick)));
        assert_eq!(result, Ok(()));
        let stop = link.stops()[0];
        assert_eq!((stop.reason, stop.ticks), (StopReason::Finished, 1_000));
        // every report's work reached the device's VE energy
        assert!((stop.energy.ve_j - 1e-3 * 1_000.0).abs() < 1e-9, "{}", stop.energy.ve_j);
    }

    #[test]
    fn frames_that_queued_during_a_stall_of_the_device_do_not_keep_it_alive() {
        let (mut core, mut link) = (fresh(), Memory::default());
        let clock = VirtualClock::new();
        let mut handle = SimHandle::builder().build(&clock);
        core.begin(&mut handle, &mut link, 0).unwrap();
        let step =
            |core: &mut DeviceCore<WaveHaptic>, link: &mut Memory, handle: &mut SimHandle<_>, ms: u64| {
                clock.set_ns(ms * 1_000_000);
                core.step(handle, link, ms * 1_000_000, 0)
            };
        // a host answering every step: fresh echoes keep the run going
        for ms in 0..50 {
            link.host(CONN, ms as u32, down(0.0, ms));
            assert_eq!(step(&mut core, &mut link, &mut handle, ms), Ok(true));
        }
        // heartbeats echoing the device's clock keep it going too; one from its future does not
        for ms in 50..60 {
            link.host(CONN, ms as u32, Body::Heartbeat(Heartbeat { sent_ns: 0, echo_ns: ms * 1_000_000 }));
            assert_eq!(step(&mut core, &mut link, &mut handle, ms), Ok(true));
        }
        // the device's process stops for 30 ms (the timeout is 20): what the host sent
        // meanwhile waited in the queue, echoing times before the stall
        for seq in 60..90 {
            link.host(CONN, seq, down(0.0, 59));
        }
        let after = step(&mut core, &mut link, &mut handle, 90);
        let fault = LinkFault::DeviceTimeout { timeout_ms: 20 };
        assert_eq!(after, Err(RunError::Link { tick: 60, fault }), "the first step after the stall");
        let stop = core.end(&mut handle, &mut link, after.map(|_| ()));
        assert_eq!(stop.ticks, 60, "no step ran after the stall");
        assert!(!handle.is_enabled());
        // a heartbeat from the device's future is no proof of life
        let (mut core, mut link) = (fresh(), Memory::default());
        core.begin(&mut handle, &mut link, 100_000_000).unwrap();
        let future = Heartbeat { sent_ns: 0, echo_ns: u64::MAX };
        let mut result = Ok(true);
        for ms in 0..40 {
            link.host(CONN, ms as u32, Body::Heartbeat(future));
            result = step(&mut core, &mut link, &mut handle, 100 + ms);
            if result.is_err() {
                break;
            }
        }
        assert_eq!(result, Err(RunError::Link { tick: 21, fault }));
    }

    #[test]
    fn frames_of_another_connection_do_not_keep_the_device_alive() {
        let (mut core, mut link) = (fresh(), Memory::default());
        let result =
            run(&mut core, &mut link, |link, tick| link.host(CONN + 1, tick as u32, down(0.0, tick)));
        assert!(matches!(result, Err(RunError::Link { fault: LinkFault::DeviceTimeout { .. }, .. })));
        assert!(core.counters().foreign >= 20);
    }

    #[test]
    fn the_hosts_stop_a_nan_answer_and_another_schemes_answer_each_end_the_run() {
        let (mut core, mut link) = (fresh(), Memory::default());
        let result = run(&mut core, &mut link, |link, tick| {
            link.host(CONN, tick as u32, if tick == 30 { Body::Stop(link_stop()) } else { down(0.0, tick) })
        });
        assert_eq!(
            (result, link.stops()[0].reason, link.stops()[0].ticks),
            (Ok(()), StopReason::Interrupted, 30)
        );
        let (mut core, mut link) = (fresh(), Memory::default());
        let result = run(&mut core, &mut link, |link, tick| {
            link.host(CONN, tick as u32, down(if tick == 7 { f64::NAN } else { 0.0 }, tick))
        });
        assert_eq!(result, Err(RunError::NonFiniteVe { tick: 7 }));
        let (mut core, mut link) = (fresh(), Memory::default());
        let power = Body::Down(Down {
            echo_ns: 0,
            message: DownMessage::Power { force_nm: 1.0 },
            report: VeOutput::default(),
        });
        let result = run(&mut core, &mut link, |link, tick| link.host(CONN, tick as u32, power));
        assert_eq!(result, Err(RunError::Link { tick: 0, fault: LinkFault::WrongScheme }));
    }

    #[test]
    fn a_repeated_hello_is_welcomed_again_and_bad_hellos_are_refused() {
        let (mut core, mut link) = (fresh(), Memory::default());
        let _ = run(&mut core, &mut link, |link, tick| {
            if tick == 3 {
                link.host(0, 0, Body::Hello(hello()));
            }
            link.host(CONN, tick as u32, down(0.0, tick));
        });
        let welcomes = link.sent.iter().filter(|f| matches!(f.body, Body::Welcome(_))).count();
        assert_eq!(welcomes, 2);
        let config = DeviceConfig { period_ns: 1_000_000, max_ticks: 10_000, max_timeout_ms: 1_000 };
        assert!(config.check(&hello()).is_ok());
        assert!(config.check(&Hello { timeout_ms: 1_000, ..hello() }).is_ok(), "the bound itself");
        // the hello's haptic options are the device's
        let asked = Hello {
            downsample: haptic_wire::Downsample::First,
            velocity: haptic_wire::Velocity::AdaptiveWindow { max_window: 16, noise_rad: 1e-4 },
            ..hello()
        };
        let scheme = config.check(&asked).unwrap();
        assert_eq!(scheme.downsample, haptic_driver::rate::DownsampleRule::First);
        assert_eq!(
            scheme.velocity,
            haptic_driver::velocity::VelocityFilter::Foaw { max_window: 16, noise_rad: 1e-4 }
        );
        let refused = |h: Hello| config.check(&h).err();
        assert_eq!(
            refused(Hello { period_ns: 2_000_000, ..hello() }),
            Some(Refusal::Mismatch { parameter: Parameter::Period, ours: 1e-3 })
        );
        for (bad, parameter) in [
            (Hello { ticks: 0, ..hello() }, Parameter::Duration),
            (Hello { ticks: 10_001, ..hello() }, Parameter::Duration),
            (Hello { timeout_ms: 0, ..hello() }, Parameter::Timeout),
            (Hello { timeout_ms: 1_001, ..hello() }, Parameter::Timeout),
            (
                Hello { velocity: haptic_wire::Velocity::LowPass { cutoff_hz: -1.0 }, ..hello() },
                Parameter::Velocity,
            ),
            (Hello { velocity_limit_rad_s: f64::NAN, ..hello() }, Parameter::VelocityLimit),
            (Hello { velocity_limit_rad_s: 0.0, ..hello() }, Parameter::VelocityLimit),
            (Hello { b: -1.0, ..hello() }, Parameter::Impedance),
            (Hello { n: 0, ..hello() }, Parameter::Ratio),
        ] {
            assert_eq!(refused(bad), Some(Refusal::Invalid { parameter }), "{bad:?}");
        }
    }

    fn link_stop() -> Stop {
        Stop {
            reason: StopReason::Interrupted,
            ticks: 0,
            final_angle_rad: None,
            energy: EnergySample::default(),
            saturated_ticks: 0,
            telemetry_dropped: 0,
        }
    }
}
