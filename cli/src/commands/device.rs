//! `haptic device`: the device side as its own real-time process, standing in for a board:
//! the haptic half, the simulated handle and the link safety of [`DeviceCore`], waiting for
//! a host's hello on UDP or a serial line.

use super::run::Signals;
use super::Failure;
use crate::args::DeviceArgs;
use haptic_driver::link::Refusal;
use haptic_driver::motors_off::MotorsOff;
use haptic_driver::runner::RunError;
use haptic_driver::scheme::SchemeConfig;
use haptic_hal::clock::MonotonicClock;
use haptic_hal::Clock;
use haptic_lab::remote::AnyTransport;
use haptic_lab::scenario::{Resolved, Scenario};
use haptic_lab::visit::{self, Halves, Haptic, ScenarioVisitor, Ve};
use haptic_realtime::wait_until;
use haptic_remote::{DeviceConfig, DeviceCore};
use haptic_transport::{SerialTransport, UdpTransport};
use haptic_wire::{Body, End, Frame, FrameError, Hello, Refuse, Stop, StopReason, Transport};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long the host must have been quiet after a run before the device closes its end of
/// the link.
const LINGER: Duration = Duration::from_millis(250);

/// The longest the device keeps its end of the link open after a run for a host that keeps
/// talking (one that has not read the stop yet: a loaded machine).
const MAX_LINGER: Duration = Duration::from_secs(2);

/// The longest run a device accepts: a day at 1 kHz.
const MAX_TICKS: u64 = 86_400_000;

/// The longest run a scenario may describe, s (its duration's bound).
const MAX_RUN_S: f64 = 1e6;

/// Waits for hosts and runs what they ask, until a signal (or, with `--once`, one run).
///
/// # Errors
/// [`Failure::BadInput`] for bad parameters or a link that cannot be opened;
/// [`Failure::Failed`] if the one run of `--once` stopped on a fault.
pub fn device(args: &DeviceArgs) -> Result<(), Failure> {
    let (c, rates) = (&args.common, &args.rates);
    for (given, flag) in [
        (rates.b.is_some(), "--b"),
        (rates.n.is_some(), "--n"),
        (c.downsample.is_some(), "--downsample"),
        (c.velocity.is_some(), "--velocity"),
        (c.damping.is_some(), "--damping"),
        (c.duration.is_some(), "--duration"),
        (c.watchdog.is_some(), "--watchdog"),
        (c.delay_ms.is_some(), "--delay-ms"),
        (c.loss.is_some(), "--loss"),
        (c.drift_compensation.is_some(), "--drift-compensation"),
        (c.ve.given(), "--ve (or an environment's flag)"),
        (c.device_damping.is_some(), "--device-damping"),
        (c.coupling.is_some(), "--coupling"),
        (c.max_pc_damping.is_some(), "--max-pc-damping"),
        (c.local_stiffness.is_some(), "--local-stiffness"),
        (c.local_damping.is_some(), "--local-damping"),
    ] {
        if given {
            return Err(Failure::BadInput(format!(
                "{flag} is the host's: its hello sets it for each run (give it to `haptic run --backend`)"
            )));
        }
    }
    crate::args::check_cpu_flag(args.cpu).map_err(Failure::BadInput)?;
    let max_timeout_ms = args.max_link_timeout_ms;
    if !(1..=60_000).contains(&max_timeout_ms) {
        return Err(Failure::BadInput(format!(
            "max-link-timeout-ms = {max_timeout_ms} is invalid: must be 1 to 60000 ms"
        )));
    }
    let key = match &args.key_file {
        Some(path) => Some(haptic_lab::remote::read_key(path, End::Acceptor).map_err(Failure::BadInput)?),
        None => None,
    };
    let mut scenario = args.scenario().map_err(|e| Failure::BadInput(e.to_string()))?;
    let hosts = hosts_keys_set(&scenario);
    // the run's length is the host's: a fault is judged against each hello's (below), not
    // against the device's own default
    // (a bad period is the period's error, below)
    let last_fault_s = scenario.faults.iter().map(|f| f.at_s).fold(0.0, f64::max);
    let longest_s = (MAX_TICKS as f64 * scenario.period_s).min(MAX_RUN_S);
    if scenario.period_s > 0.0 && last_fault_s >= longest_s {
        return Err(Failure::BadInput(format!(
            "fault time = {last_fault_s} is invalid: must be before the end of the longest run a device accepts, {longest_s} s"
        )));
    }
    if scenario.period_s > 0.0 && last_fault_s >= scenario.duration_s {
        scenario.duration_s = (last_fault_s + scenario.period_s).min(longest_s);
    }
    crate::args::refuse_unused_seed(
        args.common.seed,
        scenario.device.encoder_noise_counts,
        0.0,
        "`encoder_noise_counts` in a --config file's [device] table: the link's losses are the host's",
    )
    .map_err(Failure::BadInput)?;
    if !hosts.is_empty() {
        eprintln!(
            "device: {} in the configuration file {} the host's: each run takes them from the host's hello (give the file to `haptic run --backend` too)",
            hosts.join(", "),
            if hosts.len() == 1 { "is" } else { "are" }
        );
    }
    let resolved = super::resolve(&scenario, args.common.config.as_deref(), || {
        let mut flags = args.clone();
        flags.common.config = None;
        flags.scenario().ok()
    })?;
    let mut transport = match (&args.udp, &args.serial) {
        (Some(address), _) => {
            let udp = UdpTransport::bind(*address)
                .map_err(|e| Failure::BadInput(format!("cannot bind {address}: {e}")))?;
            let bound = udp.local_addr().map_err(|e| Failure::Failed(e.to_string()))?;
            eprintln!("device waiting for a host on udp:{bound}");
            AnyTransport::Udp(udp)
        }
        (None, Some(path)) if path == "pty" => {
            let (pty, path) = SerialTransport::pty()
                .map_err(|e| Failure::BadInput(format!("cannot make a pseudo-terminal: {e}")))?;
            eprintln!("device waiting for a host on serial:{path}");
            AnyTransport::Serial(pty)
        }
        (None, Some(path)) => {
            let port = SerialTransport::open(path, haptic_lab::remote::BAUD)
                .map_err(|e| Failure::BadInput(format!("cannot open serial port {path}: {e}")))?;
            eprintln!("device waiting for a host on serial:{path}");
            AnyTransport::Serial(port)
        }
        (None, None) => return Err(Failure::BadInput("give --udp ADDR or --serial PATH".into())),
    };
    if key.is_some() {
        eprintln!("device frames are keyed (--key-file): only a host with the same key is answered");
    }
    transport.set_key(key);
    let signals = Signals::register()?;
    let config = DeviceConfig { period_ns: resolved.scheme.period_ns, max_ticks: MAX_TICKS, max_timeout_ms };
    while let Some((hello, mut scheme)) = wait_for_hello(&mut transport, &config, &signals.stop) {
        // random: one connection's id tells nothing of the next
        let conn = haptic_lab::remote::connection_id();
        let run_s = hello.ticks as f64 * hello.period_ns as f64 / 1e9;
        for fault in scenario.faults.iter().filter(|f| f.at_s >= run_s) {
            eprintln!(
                "warning: device run {conn}: the fault at {} s will not happen: the host's run lasts {run_s} s",
                fault.at_s
            );
        }
        // the host has the line open (its hello came through it): no one else may open it now
        let exclusive = match &mut transport {
            AnyTransport::Serial(serial) => serial
                .set_exclusive(true)
                .map_err(|e| {
                    eprintln!(
                        "warning: the serial line cannot be made exclusive: {}",
                        super::in_plain_words(&e.to_string())
                    )
                })
                .is_ok(),
            AnyTransport::Udp(_) => false,
        };
        // the VE's integration is the host's business; the haptic half runs the hello's
        scheme.integration = resolved.scheme.integration;
        // the model-mediated half: this device's torque limit, and no model until the VE's
        // first (the hello does not carry the host's environment)
        scheme.force_limit_nm = resolved.scenario.device.torque_limit_nm;
        scheme.model_at_start = false;
        let foreign_before = transport.foreign();
        let visitor =
            RunOnce { transport: &mut transport, hello, conn, resolved: &resolved, stop: &signals.stop };
        let (stop, motor_enabled, frames) = visit::build(&scheme, &resolved, visitor);
        let foreign = frames.foreign + transport.foreign() - foreign_before;
        if let (true, AnyTransport::Serial(serial)) = (exclusive, &mut transport) {
            // open for the next host
            let _ = serial.set_exclusive(false);
        }
        let motor = if motor_enabled { "the motor is STILL ENABLED" } else { "motor disabled" };
        let said = match stop.reason {
            StopReason::Finished => "finished".to_owned(),
            StopReason::Interrupted => "stopped by the host".to_owned(),
            reason => haptic_remote::run_error(reason, hello.timeout_ms)
                .map_or_else(|| format!("{reason:?}"), |e| e.to_string()),
        };
        eprintln!(
            "device run {conn}: {} steps, {said}; {motor}; frames: {} taken, {} invalid, {} foreign, {} stale, {} missing, {} beyond the window, {} unauthenticated",
            stop.ticks,
            frames.received,
            frames.invalid(),
            foreign,
            frames.stale,
            frames.missing,
            frames.window,
            frames.unauthenticated,
        );
        if args.once {
            return match stop.reason {
                StopReason::Finished | StopReason::Interrupted => Ok(()),
                _ => Err(Failure::Failed(format!("device run {conn}: {said}; {motor}"))),
            };
        }
    }
    signals.exit_code().map_or(Ok(()), |code| Err(Failure::Interrupted(code)))
}

/// The keys of a configuration file the device does not use, set to other than their
/// defaults: the scheme and its parameters, the run's length and watchdog, the link and the
/// VE come with each host's hello.
fn hosts_keys_set(scenario: &Scenario) -> Vec<&'static str> {
    let d = Scenario::default();
    let s = scenario;
    [
        (s.scheme != d.scheme, "scheme"),
        (s.n != d.n, "n"),
        (s.b != d.b, "b"),
        (s.damping_nms_per_rad != d.damping_nms_per_rad, "damping_nms_per_rad"),
        (s.device_damping_nms_per_rad != d.device_damping_nms_per_rad, "device_damping_nms_per_rad"),
        (s.coupling_nm_per_rad != d.coupling_nm_per_rad, "coupling_nm_per_rad"),
        (s.max_pc_damping_nms_per_rad != d.max_pc_damping_nms_per_rad, "max_pc_damping_nms_per_rad"),
        (s.local_stiffness_nm_per_rad != d.local_stiffness_nm_per_rad, "local_stiffness_nm_per_rad"),
        (s.local_damping_nms_per_rad != d.local_damping_nms_per_rad, "local_damping_nms_per_rad"),
        (s.downsample != d.downsample, "downsample"),
        (s.ve_integration != d.ve_integration, "ve_integration"),
        (s.velocity != d.velocity, "velocity"),
        (s.drift_compensation != d.drift_compensation, "drift_compensation"),
        (s.duration_s != d.duration_s, "duration_s"),
        (s.watchdog_rad_s != d.watchdog_rad_s, "watchdog_rad_s"),
        (s.link != d.link, "[link]"),
        (s.ve != d.ve, "[ve]"),
    ]
    .into_iter()
    .filter_map(|(set, key)| set.then_some(key))
    .collect()
}

/// The next hello the device accepts and the scheme it asks for, refusing the others with
/// the reason. A connection is bound to its peer: a UDP socket takes hellos from anyone
/// while no host is connected, and is locked to the sender of the hello it accepts (a hello
/// of connection 0, answered), and to no one else, until the run is over.
fn wait_for_hello(
    transport: &mut AnyTransport,
    config: &DeviceConfig,
    stop: &AtomicBool,
) -> Option<(Hello, SchemeConfig)> {
    if let AnyTransport::Udp(udp) = transport {
        udp.lock(None);
    }
    while !stop.load(Ordering::Relaxed) {
        // the hellos (of connection 0) in the order they came, and who sent them
        let mut hellos: Vec<(Option<SocketAddr>, Hello)> = Vec::new();
        let mut mismatched = None;
        let mut take = |from: Option<SocketAddr>, result: Result<Frame, FrameError>| match result {
            Ok(Frame { conn: 0, body: Body::Hello(h), .. }) => hellos.push((from, h)),
            Err(error) if haptic_lab::remote::keying_mismatch(error).is_some() => {
                mismatched = Some((from, error))
            }
            _ => {}
        };
        match transport {
            AnyTransport::Udp(udp) => udp.poll_from(|from, result| take(Some(from), result)),
            AnyTransport::Serial(serial) => serial.poll(|result| take(None, result)),
        }
        if let Some((from, error)) = mismatched {
            let text = haptic_lab::remote::keying_mismatch(error).unwrap_or_default();
            eprintln!("refused a hello{}: {text}", from.map(|a| format!(" from {a}")).unwrap_or_default());
            // answered in this side's own keying (at most once a wait), so that the host
            // finds the mismatch too instead of waiting for a welcome
            send_outside(transport, from, Body::Refuse(Refuse { nonce: 0, reason: Refusal::Busy }));
        }
        for (from, hello) in hellos {
            match config.check(&hello) {
                Ok(scheme) => {
                    if let (AnyTransport::Udp(udp), Some(from)) = (&mut *transport, from) {
                        udp.lock(Some(from));
                    }
                    return Some((hello, scheme));
                }
                Err(reason) => {
                    haptic_remote::rate_limited_log::refused_hello(&reason);
                    send_outside(transport, from, Body::Refuse(Refuse { nonce: hello.nonce, reason }));
                }
            }
        }
        transport.wait(50_000_000);
    }
    None
}

/// Sends `body` outside any connection (to `to`, on UDP), keyed if the transport is.
fn send_outside(transport: &mut AnyTransport, to: Option<SocketAddr>, body: Body) {
    if let Some((out, len)) = haptic_lab::remote::unconnected(body, transport.key()) {
        match (transport, to) {
            (AnyTransport::Udp(udp), Some(to)) => {
                udp.send_to(to, &out[..len]);
            }
            (transport, _) => {
                transport.send(&out[..len]);
            }
        }
    }
}

/// One run for the host that said `hello`.
struct RunOnce<'a> {
    transport: &'a mut AnyTransport,
    hello: Hello,
    conn: u32,
    resolved: &'a Resolved,
    stop: &'a AtomicBool,
}

impl ScenarioVisitor for RunOnce<'_> {
    /// The stop the device sent, whether the motor was still enabled after it, and what the
    /// connection took and dropped.
    type Output = (Stop, bool, haptic_wire::Counters);

    fn visit<H: Haptic, V: Ve<H>>(self, halves: Halves<H, V>) -> Self::Output {
        // the handle's time, its hand's intent included, starts with the first step
        let clock = MonotonicClock::at_first_step();
        let mut handle = halves.builder.build(&clock);
        // a panic in the loop unwinds with the motor off
        let mut guard = MotorsOff::motor(&mut handle);
        let handle = guard.device();
        let mut core =
            DeviceCore::new(halves.haptic, self.hello, self.conn).with_safety(self.resolved.safety);
        let transport = self.transport;
        let period_ns = self.hello.period_ns;
        // the last stretch before each deadline is spun, as in the real-time runner
        let spin = Duration::from_micros(200).min(Duration::from_nanos(period_ns / 2));
        let scheduling = haptic_lab::simulate::scheduling(self.resolved);
        let result = (|| -> Result<(), RunError> {
            // the control loop's real-time service, as the in-process runner's
            let elevated = haptic_realtime::Elevated::new(scheduling);
            for refusal in elevated.report().refusals() {
                eprintln!("warning: {}", super::in_plain_words(&refusal));
            }
            clock.start();
            core.begin(&mut *handle, transport, clock.now_ns())?;
            let origin_ns = clock.now_ns();
            for tick in 0.. {
                if self.stop.load(Ordering::Relaxed) {
                    return Ok(());
                }
                let deadline = clock.instant(origin_ns + tick * period_ns);
                wait_until(deadline, spin);
                let late = u64::try_from(Instant::now().saturating_duration_since(deadline).as_nanos())
                    .unwrap_or(u64::MAX);
                if !core.step(&mut *handle, transport, clock.now_ns(), late)? {
                    return Ok(());
                }
            }
            Ok(())
        })();
        let stop = core.end(&mut *handle, transport, result);
        // keeps the line up while the stop drains (a pseudo-terminal closed at once loses it):
        // until the host has been quiet for LINGER (it read the stop), at most MAX_LINGER
        let (ended, mut heard_at, conn) = (Instant::now(), Instant::now(), self.conn);
        while heard_at.elapsed() < LINGER && ended.elapsed() < MAX_LINGER {
            transport.poll(|frame| {
                if matches!(frame, Ok(Frame { conn: c, .. }) if c == conn) {
                    heard_at = Instant::now();
                }
            });
            transport.wait(10_000_000);
        }
        let enabled = handle.is_enabled();
        guard.disarm();
        (stop, enabled, core.counters())
    }
}
