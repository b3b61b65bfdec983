//! `haptic run`: simulate, record, summarize.

use super::Failure;
use crate::args::{BackendChoice, RunArgs};
use crate::progress::{RunProgress, StepCount, Working};
use crate::report;
use haptic_driver::runner::RunError;
use haptic_lab::remote::{self, AnyTransport};
use haptic_lab::run_report::RunReport;
use haptic_lab::scenario::{Resolved, Scenario};
use haptic_lab::simulate::run_tuned;
use haptic_logger::flat::flatten;
use haptic_logger::messages::level;
use haptic_logger::writer::{AttachedFile, McapSink, RecordSink, RecordingOptions, RunInfo, WriteStats};
use haptic_ve::Environment as _;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

/// Stop flags set by SIGINT and SIGTERM.
pub(crate) struct Signals {
    pub(crate) stop: Arc<AtomicBool>,
    interrupt: Arc<AtomicBool>,
    terminate: Arc<AtomicBool>,
}

impl Signals {
    pub(crate) fn register() -> Result<Self, Failure> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let signals = Self {
            stop: Arc::new(AtomicBool::new(false)),
            interrupt: Arc::new(AtomicBool::new(false)),
            terminate: Arc::new(AtomicBool::new(false)),
        };
        for (signal, flag) in [(SIGINT, &signals.interrupt), (SIGTERM, &signals.terminate)] {
            for target in [flag, &signals.stop] {
                signal_hook::flag::register(signal, Arc::clone(target))
                    .map_err(|e| Failure::Failed(format!("cannot install signal handlers: {e}")))?;
            }
        }
        Ok(signals)
    }

    /// The exit status of the signal that stopped the run, if one did.
    pub(crate) fn exit_code(&self) -> Option<u8> {
        if self.terminate.load(Ordering::Relaxed) {
            Some(143)
        } else if self.interrupt.load(Ordering::Relaxed) {
            Some(130)
        } else {
            None
        }
    }
}

/// What the recording says about the run: every parameter, and the scenario as a file.
/// Now, ns since the Unix epoch (at least 1: a recording's log times are never zero).
pub(crate) fn epoch_ns_now() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(1, |d| d.as_nanos() as u64).max(1)
}

fn run_info(resolved: &Resolved) -> RunInfo {
    let scenario = &resolved.scenario;
    let mut parameters: BTreeMap<String, String> =
        serde_json::to_value(scenario).map(|v| flatten(&v).into_iter().collect()).unwrap_or_default();
    parameters.insert("version".into(), env!("CARGO_PKG_VERSION").into());
    parameters.insert("resolved.initial_angle_rad".into(), resolved.initial_angle_rad.to_string());
    parameters.insert("resolved.substep_ns".into(), resolved.substep_ns.to_string());
    if let Ok(intent) = serde_json::to_value(resolved.intent) {
        parameters.extend(flatten(&intent).into_iter().map(|(k, v)| (format!("resolved.intent.{k}"), v)));
    }
    let toml = toml::to_string(scenario).unwrap_or_default();
    RunInfo {
        start_epoch_ns: epoch_ns_now(),
        scheme: resolved.scheme.kind.name().into(),
        initial_state: resolved.environment.state(),
        initial_bodies: haptic_ve::PlanarBodies::of(&resolved.environment),
        marks_rad: haptic_lab::environment::marks(&resolved.environment),
        parameters,
        attachments: vec![AttachedFile {
            name: haptic_lab::judge::SCENARIO_ATTACHMENT.into(),
            media_type: "application/toml".into(),
            data: toml.into_bytes(),
        }],
    }
}

/// Says the verdict on `/events` and writes the summary as metadata.
fn end_with_verdict<O>(sink: &RecordSink<O>, summary: &RunReport) {
    let text = match (&summary.summary.end.fault, summary.summary.judgement.stable) {
        (Some(_), _) => {
            format!("run faulted; up to the fault it is classified {}", summary.summary.judgement.verdict)
        }
        (None, true) => "classified stable".to_owned(),
        (None, false) => {
            format!("instability detected: run classified unstable ({})", summary.summary.judgement.verdict)
        }
    };
    let level = if summary.summary.judgement.stable && summary.summary.end.fault.is_none() {
        level::INFO
    } else {
        level::WARNING
    };
    sink.log(level, text);
    let values = serde_json::to_value(summary).map(|v| flatten(&v).into_iter().collect()).unwrap_or_default();
    sink.metadata("summary", values);
}

/// Ends the recording at `path` with the verdict and the summary, and finalizes it.
fn close_recording(
    sink: McapSink,
    summary: &RunReport,
    path: &std::path::Path,
) -> Result<WriteStats, Failure> {
    end_with_verdict(&sink, summary);
    sink.finish().map_err(|e| Failure::Failed(super::recording_error(path, &e)))
}

/// The live view's sink: the recording's messages to Foxglove clients.
type LiveSink = RecordSink<haptic_live::LiveOutput>;

/// The live view `--live` asks for: the recording's channels served to Foxglove, the per-step
/// ones at `--live-rate`, on a queue of its own that drops rather than waits; and the
/// environment's parameters a client may tune.
fn live_view(
    args: &RunArgs,
    resolved: &Resolved,
    signals: &Signals,
) -> Result<Option<(LiveSink, Arc<haptic_live::LiveParameters>)>, Failure> {
    let Some(address) = args.live else { return Ok(None) };
    if !resolved.scenario.realtime {
        return Err(Failure::BadInput(
            "--live needs --realtime (a virtual-time run is over in milliseconds)".into(),
        ));
    }
    let rate_hz = args.live_rate_hz();
    let steps_per_s = 1.0 / resolved.scheme.period_s();
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(Failure::BadInput(format!("live-rate = {rate_hz} is invalid: must be > 0 Hz")));
    }
    let info = run_info(resolved);
    let environment = &resolved.environment;
    let parameters = Arc::new(haptic_live::LiveParameters::new(
        environment
            .parameter_names()
            .iter()
            .filter_map(|&name| environment.parameter(name).map(|value| (name.to_owned(), value))),
    ));
    let out = haptic_live::LiveOutput::serve(
        address,
        info.start_epoch_ns,
        Arc::clone(&signals.stop),
        Arc::clone(&parameters),
    )
    .map_err(|e| Failure::BadInput(e.to_string()))?
    .with_configuration(&info.parameters);
    let options = RecordingOptions {
        drop_when_full: true,
        queue_capacity: 4096,
        step_decimation: (steps_per_s / rate_hz).round().clamp(1.0, f64::from(u32::MAX)) as u32,
        ..RecordingOptions::default()
    };
    let path = std::path::PathBuf::from(format!("ws://{}", out.address()));
    let sink = RecordSink::spawn(out, path, info, options).map_err(|e| Failure::Failed(e.to_string()))?;
    Ok(Some((sink, parameters)))
}

/// Where the other half of a run is.
enum Wire {
    /// Both halves here.
    None,
    /// The VE at the other end of the transport.
    VeAt(AnyTransport),
    /// The device at the other end of the transport.
    Device(AnyTransport),
}

/// The transport `--ve-at` or a wire `--backend` asks for, opened, or why it cannot be.
fn wire(args: &RunArgs, resolved: &Resolved) -> Result<Wire, Failure> {
    let remote_device = match &args.backend {
        Some(BackendChoice::Remote(peer)) => Some(peer),
        _ => None,
    };
    if args.ve_at.is_none() && remote_device.is_none() {
        if args.key_file.is_some() {
            return Err(Failure::BadInput(
                "--key-file keys a wire: give it with --backend udp:|serial: or --ve-at".into(),
            ));
        }
        return Ok(Wire::None);
    }
    let link = &resolved.scenario.link;
    if link.delay_ms != 0.0 || link.loss != 0.0 {
        return Err(Failure::BadInput(
            "--delay-ms and --loss simulate a link within one process; a wire has its own delay and loss"
                .into(),
        ));
    }
    if args.ve_at.is_some() && resolved.scenario.ve_cost_ms != 0.0 {
        return Err(Failure::BadInput(
            "--ve-cost-ms (`ve_cost_ms` in a file) simulates the VE's computing time in this process; across --ve-at the VE's cost is its own"
                .into(),
        ));
    }
    if args.telemetry_every == Some(0) {
        return Err(Failure::BadInput("telemetry-every = 0 is invalid: must be at least 1 step".into()));
    }
    if let Some(ms) = args.link_timeout_ms.filter(|ms| !(1..=60_000).contains(ms)) {
        return Err(Failure::BadInput(format!("link-timeout-ms = {ms} is invalid: must be 1 to 60000 ms")));
    }
    let key = match &args.key_file {
        Some(path) => Some(remote::read_key(path, haptic_wire::End::Opener).map_err(Failure::BadInput)?),
        None => None,
    };
    let open = |peer| AnyTransport::open_keyed(peer, key.clone()).map_err(Failure::BadInput);
    match (&args.ve_at, remote_device) {
        (Some(_), Some(_)) => Err(Failure::BadInput(
            "--ve-at and a wire --backend: only one half of a run can be elsewhere".into(),
        )),
        (Some(peer), None) => {
            // before anything starts: a refusal leaves no recording, and a busy VE is waited
            // for with the motor still off
            let mut transport = open(peer)?;
            let timeout_ms = args.link_timeout_ms.unwrap_or_else(|| remote::default_timeout_ms(resolved));
            haptic_remote::probe(
                &mut transport,
                remote::hello(resolved, None, 0, timeout_ms, 0),
                haptic_lab::ve_config::VeConfig::of(resolved).to_text().as_bytes(),
                remote::HELLO_WAIT,
            )
            .map_err(|fault| Failure::Failed(format!("the VE at {peer}: {fault}")))?;
            Ok(Wire::VeAt(transport))
        }
        (None, Some(peer)) => {
            if !resolved.scenario.faults.iter().all(|f| f.kind == haptic_lab::scenario::FaultKind::NanVe) {
                return Err(Failure::BadInput(
                    "encoder and motor faults are the device's: give them to `haptic device`".into(),
                ));
            }
            Ok(Wire::Device(open(peer)?))
        }
        (None, None) => Ok(Wire::None),
    }
}

/// What the recording says about a device's link: the telemetry's rate and what was lost.
fn link_metadata(outcome: &haptic_remote::HostOutcome, every: u32) -> BTreeMap<String, String> {
    let link = &outcome.link;
    let mut values = BTreeMap::new();
    let mut put = |k: &str, v: String| values.insert(k.to_owned(), v);
    put("telemetry_every_steps", every.to_string());
    put("telemetry_received", outcome.telemetry.to_string());
    put("telemetry_dropped_by_device", outcome.stop.map_or(0, |s| s.telemetry_dropped).to_string());
    put("frames_received", link.received.to_string());
    put("frames_lost", link.lost.to_string());
    put("frames_reordered", link.reordered.to_string());
    put("frames_invalid", link.invalid.to_string());
    put("frames_foreign", link.foreign.to_string());
    values
}

/// Runs the scenario the arguments describe.
///
/// # Errors
/// [`Failure`] with the exit status to use.
pub fn run(args: &RunArgs) -> Result<(), Failure> {
    // a multi-axis scenario file, or a multi-axis device on the command line
    let multi_axis = super::space::base(args.common.config.as_deref(), args.device)?;
    args.check_parts_apply(multi_axis.is_some()).map_err(Failure::BadInput)?;
    if let Some(base) = multi_axis {
        return super::space::run_space(args, base);
    }
    let multi_axis_only = [
        ("--space", args.space.is_some()),
        ("--surface-friction", args.surface_friction.is_some()),
        ("--slide", args.slide_m.is_some()),
        ("--start-rad", args.start_rad.is_some()),
    ];
    if let Some((flag, _)) = multi_axis_only.iter().find(|(_, given)| *given) {
        return Err(Failure::BadInput(format!(
            "{flag} applies to the multi-axis devices (add --device pantograph or --device cartesian)"
        )));
    }
    let scenario = args.scenario().map_err(|e| Failure::BadInput(e.to_string()))?;
    let resolved = super::resolve(&scenario, args.common.config.as_deref(), || {
        let mut flags = args.clone();
        flags.common.config = None;
        flags.scenario().ok()
    })?;
    let wire = wire(args, &resolved)?;
    let timeout_ms = args.link_timeout_ms.unwrap_or_else(|| remote::default_timeout_ms(&resolved));
    let telemetry_every = telemetry_every(args, &resolved);
    let signals = Signals::register()?;
    // the live view first: a taken address must not leave an empty recording behind
    let (mut live, tuning) = match live_view(args, &resolved, &signals)? {
        Some((sink, parameters)) => (Some(sink), Some(parameters as haptic_lab::simulate::Tuner)),
        None => (None, None),
    };
    let mut recording = if args.no_record {
        None
    } else {
        Some(recording(args, &resolved, &wire, timeout_ms, telemetry_every)?)
    };
    let sinks = (&mut recording, &mut live);
    let mut device_outcome = None;
    let steps = haptic_lab::simulate::runner(&resolved).ticks();
    // off virtual time, the steps are counted for a bar drawn by a thread of its own (a
    // device's telemetry: one step in `telemetry_every`)
    let counted = Arc::new(AtomicU64::new(0));
    let off_virtual_time = resolved.scenario.realtime || !matches!(wire, Wire::None);
    let shown =
        if matches!(wire, Wire::Device(_)) { steps / u64::from(telemetry_every.max(1)) } else { steps };
    let bar = off_virtual_time.then(|| Working::counting("the run", shown, Arc::clone(&counted)));
    let count = StepCount(counted);
    let result = match wire {
        Wire::None if off_virtual_time => {
            run_tuned(&resolved, (sinks, count), &signals.stop, tuning).map(|(_, summary)| summary)
        }
        Wire::None => {
            let progress = RunProgress::on_stderr(steps, false);
            run_tuned(&resolved, (sinks, progress), &signals.stop, tuning).map(|(_, summary)| summary)
        }
        Wire::VeAt(transport) => {
            remote::run_against_remote_ve(&resolved, transport, timeout_ms, (sinks, count), &signals.stop)
        }
        Wire::Device(transport) => remote::run_on_remote_device(
            &resolved,
            transport,
            timeout_ms,
            telemetry_every,
            (sinks, count),
            &signals.stop,
        )
        .map(|(summary, outcome)| {
            device_outcome = outcome;
            summary
        }),
    };
    drop(bar);
    // a faulted run is summarized too: its figures up to the fault, and the fault
    let (mut summary, fault) = match result {
        Ok(summary) => (summary, None),
        Err(faulted) => (faulted.summary, Some(faulted.error)),
    };
    if let (Some(sink), Some(outcome)) = (&recording, &device_outcome) {
        sink.metadata("link", link_metadata(outcome, telemetry_every));
    }
    let live_dropped = match live {
        Some(live) => {
            end_with_verdict(&live, &summary);
            Some(live.finish().map_err(|e| Failure::Failed(e.to_string()))?.dropped)
        }
        None => None,
    };
    let stats = recording.map(|sink| close_recording(sink, &summary, args.out())).transpose()?;
    summary.io.recording_dropped = stats.as_ref().map_or(0, |s| s.dropped);
    summary.io.live_dropped = live_dropped;
    print_report(args, &scenario, &summary, stats.as_ref())?;
    exit_status(&summary, fault, &signals)
}

/// One control step in how many the device sends its telemetry for (1 but for a device
/// over a serial line too slow to carry every step).
fn telemetry_every(args: &RunArgs, resolved: &Resolved) -> u32 {
    match &args.backend {
        Some(BackendChoice::Remote(peer)) => {
            let every = args.telemetry_every.unwrap_or_else(|| remote::telemetry_every(peer, resolved));
            if every > 1 && args.telemetry_every.is_none() {
                eprintln!(
                    "telemetry: one step in {every} ({peer} at {} bit/s cannot carry every step)",
                    remote::BAUD
                );
            }
            every
        }
        _ => 1,
    }
}

/// The recording at `--out`, with the run's parameters and where its halves ran.
fn recording(
    args: &RunArgs,
    resolved: &Resolved,
    wire: &Wire,
    timeout_ms: u32,
    telemetry_every: u32,
) -> Result<McapSink, Failure> {
    // in real time the control loop must never wait for the writer: drop and count instead
    let options = RecordingOptions {
        drop_when_full: resolved.scenario.realtime,
        encoding: args.encoding(),
        ..RecordingOptions::default()
    };
    let mut info = run_info(resolved);
    if let Some(peer) = &args.ve_at {
        info.parameters.insert("link.ve_at".into(), peer.to_string());
    }
    if let Some(BackendChoice::Remote(peer)) = &args.backend {
        info.parameters.insert("link.device_at".into(), peer.to_string());
        info.parameters.insert("link.telemetry_every_steps".into(), telemetry_every.to_string());
    }
    if !matches!(wire, Wire::None) {
        info.parameters.insert("link.timeout_ms".into(), timeout_ms.to_string());
    }
    McapSink::create(args.out(), info, options)
        .map_err(|e| Failure::BadInput(super::recording_error(args.out(), &e)))
}

/// The report on stdout (JSON or readable), after the scheduling's refusals on stderr.
fn print_report(
    args: &RunArgs,
    scenario: &Scenario,
    summary: &RunReport,
    stats: Option<&WriteStats>,
) -> Result<(), Failure> {
    for refused in summary.timing.iter().flat_map(|t| t.scheduling.refusals()) {
        eprintln!("warning: {} (the loop ran without it)", super::in_plain_words(&refused));
    }
    if args.json {
        let json = serde_json::to_string_pretty(summary).map_err(|e| Failure::Failed(e.to_string()))?;
        println!("{json}");
    } else {
        let downsample = scenario.downsample.name();
        print!("{}", report::readable(summary, downsample, scenario.b, scenario.damping_nms_per_rad));
        if let Some(stats) = stats {
            let total: u64 = stats.messages.values().sum();
            println!("recorded {} ({total} messages)", stats.path.display());
        }
    }
    Ok(())
}

/// Exit status: the fault that ended the run, an interruption, or success.
fn exit_status(summary: &RunReport, fault: Option<RunError>, signals: &Signals) -> Result<(), Failure> {
    if let Some(error) = fault {
        let motor = match summary.summary.end.motor_enabled_at_end {
            Some(true) => "the motor is STILL ENABLED",
            Some(false) => "motor disabled",
            None => "motor disable requested",
        };
        return Err(Failure::Failed(format!("run failed: {error}; {motor}")));
    }
    match signals.exit_code() {
        Some(code) if summary.summary.end.interrupted => Err(Failure::Interrupted(code)),
        _ => Ok(()),
    }
}
