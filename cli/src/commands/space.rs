//! `haptic run --device pantograph|cartesian`: the task-space wave scheme on a multi-axis
//! simulated device, in virtual time (or in real time with `--realtime`; against a VE in
//! another process with `--ve-at`), recorded (`haptic_logger::axes`) and its summary printed.

use super::run::{epoch_ns_now, Signals};
use super::Failure;
use crate::args::{set, ModelArgs, RunArgs, ScenarioArgs};
use crate::progress::Working;
use crate::report;
use haptic_driver::scheme::SchemeKind;
use haptic_lab::remote::{self, AnyTransport};
use haptic_lab::space::file::load_space_scenario;
use haptic_lab::space::remote::{default_timeout_ms, probe, run_remote, VeAt};
use haptic_lab::space::run::{check_start, run_live, Recorders, SpaceError, SpaceReport};
use haptic_lab::space::scenario::{JointStart, SpaceDevice, SpaceScenario, SpaceVe};
use haptic_live::{LiveOutput, LiveParameters};
use haptic_logger::axes::{AxesRecording, LIVE_CHANNELS};
use haptic_logger::flat::flatten;
use haptic_logger::messages::level;
use haptic_logger::writer::{AttachedFile, WriteStats};
use std::collections::BTreeMap;
use std::sync::atomic::AtomicU64;
use std::sync::Arc;

/// Runs `base` (the default scenario of a device, or a scenario file's) with the flags of
/// `args` over it.
///
/// # Errors
/// [`Failure::BadInput`] for a flag the multi-axis runs do not take or a parameter out of
/// range; [`Failure::Failed`] if the run stopped.
pub fn run_space(args: &RunArgs, base: SpaceScenario) -> Result<(), Failure> {
    let scenario = scenario(args, base)?;
    // before anything starts: a refusal leaves no recording, and a busy VE is waited for with
    // the motors off (a signal meanwhile ends the process at once: nothing has started)
    let ve_at = ve_at(args, &scenario)?;
    // a run that stopped is recorded up to the stop, and the file finished, before saying so;
    // a signal ends a real-time run as a run of the steps it made (a virtual-time run, over in
    // moments, keeps the signals' default actions)
    let signals = scenario.realtime.then(Signals::register).transpose()?;
    let epoch_ns = epoch_ns_now();
    // the live view first: a taken address must not leave an empty recording behind
    let mut live = live_view(args, &scenario, signals.as_ref(), epoch_ns)?;
    let mut recording = if args.no_record {
        None
    } else {
        let mut parameters = flattened(&scenario);
        parameters.insert("version".into(), env!("CARGO_PKG_VERSION").into());
        if let Some(peer) = &args.ve_at {
            parameters.insert("link.ve_at".into(), peer.to_string());
        }
        let attached = AttachedFile {
            name: haptic_lab::judge::SCENARIO_ATTACHMENT.into(),
            media_type: "application/toml".into(),
            data: haptic_lab::space::file::to_toml(&scenario).into_bytes(),
        };
        let recording = AxesRecording::create(
            args.out(),
            args.encoding(),
            (epoch_ns, scenario.period_ns()),
            parameters,
            &[attached],
        );
        Some(recording.map_err(|e| Failure::BadInput(super::recording_error(args.out(), &e)))?)
    };
    let never = std::sync::atomic::AtomicBool::new(false);
    let stop = signals.as_ref().map_or(&never, |s| &*s.stop);
    // a long run in virtual time shows its progress (a real-time one takes its own time)
    let steps = Arc::new(AtomicU64::new(0));
    let counted = !scenario.realtime;
    let progress = counted.then(|| Working::counting("the run", scenario.ticks(), Arc::clone(&steps)));
    let recorders =
        Recorders { file: recording.as_mut(), live: live.as_mut(), steps: counted.then_some(&*steps) };
    let result = match ve_at {
        Some(ve) => run_remote(&scenario, ve, recorders, stop),
        None => run_live(&scenario, recorders, stop),
    };
    drop(progress);
    let live_closed = live.map(|mut live| {
        let (level, said) = match &result {
            Ok(report) => {
                (level::INFO, format!("run ended after {} steps: verdict {}", report.ticks, report.verdict))
            }
            Err(e) => (level::ERROR, e.to_string()),
        };
        // a failed run's end at the time it was noticed
        let ended_ns = result
            .as_ref()
            .map_or_else(|_| epoch_ns_now().saturating_sub(epoch_ns), |r| r.ticks * scenario.period_ns());
        live.output().log(ended_ns, level, said);
        live.finish(BTreeMap::new())
    });
    // a run that stopped is summarized too: its figures up to the fault, and the fault
    let measured = match &result {
        Ok(report) => Some(report),
        Err(SpaceError::Run { report, .. }) => report.as_deref(),
        Err(_) => None,
    };
    let fault = result.as_ref().err().filter(|_| measured.is_some()).map(ToString::to_string);
    let mut summary = measured.map_or_else(BTreeMap::new, flattened);
    if let Some(fault) = &fault {
        summary.insert("fault".into(), fault.clone());
    }
    let stats = recording
        .map(|recording| recording.finish(summary))
        .transpose()
        .map_err(|e| Failure::Failed(super::recording_error(args.out(), &e)))?;
    let live_stats = live_closed.transpose().map_err(|e| Failure::Failed(e.to_string()))?;
    if let Some(report) = measured {
        print_summary(args, (report, fault.as_deref()), stats.as_ref(), live_stats.as_ref())?;
    }
    let report = result.map_err(|e| match e {
        SpaceError::Run { .. } | SpaceError::Link(_) => Failure::Failed(e.to_string()),
        _ => Failure::BadInput(e.to_string()),
    })?;
    let interrupted = signals.and_then(|s| s.exit_code());
    if !args.json {
        if interrupted.is_some() {
            println!("interrupted by a signal after {} of {} steps", report.ticks, scenario.ticks());
        } else if report.ticks < scenario.ticks() {
            println!("stopped from the live view after {} of {} steps", report.ticks, scenario.ticks());
        }
    }
    interrupted.map_or(Ok(()), |code| Err(Failure::Interrupted(code)))
}

/// Prints what `report` says (as JSON with `--json`), with the fault that stopped the run if
/// one did, and what the recording and the live view wrote.
fn print_summary(
    args: &RunArgs,
    (report, fault): (&SpaceReport, Option<&str>),
    stats: Option<&WriteStats>,
    live: Option<&WriteStats>,
) -> Result<(), Failure> {
    if args.json {
        let mut json = serde_json::to_value(report).map_err(|e| Failure::Failed(e.to_string()))?;
        if let (Some(fault), Some(object)) = (fault, json.as_object_mut()) {
            object.insert("fault".into(), fault.into());
        }
        // as a one-axis run's summary says them
        let mut io = serde_json::Map::new();
        if let Some(stats) = stats {
            io.insert("recording_dropped".into(), stats.dropped.into());
        }
        if let Some(live) = live {
            io.insert("live_dropped".into(), live.dropped.into());
        }
        if let (false, Some(object)) = (io.is_empty(), json.as_object_mut()) {
            object.insert("io".into(), io.into());
        }
        let json = serde_json::to_string_pretty(&json).map_err(|e| Failure::Failed(e.to_string()))?;
        println!("{json}");
    } else {
        print!("{}", report::space(report));
        if fault.is_some() {
            println!("judged on the {} steps the run made before it stopped", report.ticks);
        }
        if let Some(stats) = stats {
            let total: u64 = stats.messages.values().sum();
            let dropped = match stats.dropped {
                0 => String::new(),
                n => format!("; {n} records dropped: the writer fell behind"),
            };
            println!("recorded {} ({total} messages{dropped})", stats.path.display());
        }
    }
    Ok(())
}

/// The VE `--ve-at` names, probed with the scenario (`None` without `--ve-at`).
fn ve_at(args: &RunArgs, scenario: &SpaceScenario) -> Result<Option<VeAt>, Failure> {
    let Some(peer) = &args.ve_at else {
        let wire_only =
            [("--key-file", args.key_file.is_some()), ("--link-timeout-ms", args.link_timeout_ms.is_some())];
        if let Some((flag, _)) = wire_only.iter().find(|(_, given)| *given) {
            return Err(Failure::BadInput(format!("{flag} applies to a wire: give it with --ve-at")));
        }
        return Ok(None);
    };
    if let Some(ms) = args.link_timeout_ms.filter(|ms| !(1..=60_000).contains(ms)) {
        return Err(Failure::BadInput(format!("link-timeout-ms = {ms} is invalid: must be 1 to 60000 ms")));
    }
    let key = match &args.key_file {
        Some(path) => Some(remote::read_key(path, haptic_wire::End::Opener).map_err(Failure::BadInput)?),
        None => None,
    };
    let transport = AnyTransport::open_keyed(peer, key).map_err(Failure::BadInput)?;
    let timeout_ms = args.link_timeout_ms.unwrap_or_else(|| default_timeout_ms(scenario));
    match probe(scenario, transport, timeout_ms) {
        Ok(ve) => Ok(Some(ve)),
        Err(SpaceError::Link(fault)) => Err(Failure::Failed(format!("the VE at {peer}: {fault}"))),
        Err(e) => Err(Failure::BadInput(e.to_string())),
    }
}

/// The live view `--live` asks for: the recording's channels and `/events` served to
/// Foxglove, the per-step ones at `--live-rate`, from a writer thread of their own.
fn live_view(
    args: &RunArgs,
    scenario: &SpaceScenario,
    signals: Option<&Signals>,
    epoch_ns: u64,
) -> Result<Option<AxesRecording<LiveOutput>>, Failure> {
    let Some(address) = args.live else { return Ok(None) };
    let Some(signals) = signals.filter(|_| scenario.realtime) else {
        return Err(Failure::BadInput(
            "--live needs --realtime (a virtual-time run is over in milliseconds)".into(),
        ));
    };
    let rate_hz = args.live_rate_hz();
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(Failure::BadInput(format!("live-rate = {rate_hz} is invalid: must be > 0 Hz")));
    }
    let parameters = Arc::new(LiveParameters::new(std::iter::empty()));
    let stop = Arc::clone(&signals.stop);
    let out = LiveOutput::serve_channels(address, epoch_ns, (stop, parameters), &LIVE_CHANNELS)
        .map_err(|e| Failure::BadInput(e.to_string()))?
        .with_configuration(&flattened(scenario));
    let path = std::path::PathBuf::from(format!("ws://{}", out.address()));
    let every = (1.0 / scenario.period_s / rate_hz).round().clamp(1.0, u32::MAX.into()) as u64;
    let mut live = AxesRecording::on(out, path, scenario.period_ns()).every(every);
    live.output().log(0, level::INFO, "run started");
    Ok(Some(live))
}

/// Every field of `value` by its path (`energy.device_j`), for a recording's metadata.
fn flattened(value: &impl serde::Serialize) -> BTreeMap<String, String> {
    serde_json::to_value(value).map(|v| flatten(&v).into_iter().collect()).unwrap_or_default()
}

/// The scenario the flags describe, or the first flag that does not apply.
fn scenario(args: &RunArgs, base: SpaceScenario) -> Result<SpaceScenario, Failure> {
    let device = args.device.unwrap_or(base.device);
    let run_only =
        [("--backend", args.backend.is_some()), ("--telemetry-every", args.telemetry_every.is_some())];
    let mut s = with_flags(SpaceScenario { device, ..base }, (&args.model, &args.common), &run_only)?;
    set(&mut s.space, args.space);
    set(&mut s.b_ns_per_m, args.rates.b);
    set(&mut s.n, args.rates.n);
    set(&mut s.period_s, args.rates.period);
    // on the table, the friction of its contacts
    let friction = if s.ve == SpaceVe::Boxes { &mut s.box_friction } else { &mut s.friction };
    set(friction, args.surface_friction);
    set(&mut s.slide_m, args.slide_m);
    if let Some(start) = &args.start_rad {
        s.start_rad = Some(JointStart::new(start).map_err(|e| Failure::BadInput(e.to_string()))?);
    }
    s.realtime |= args.realtime || args.ve_at.is_some();
    args.check_realtime_applies(s.realtime).map_err(Failure::BadInput)?;
    set(&mut s.ve_cost_ms, args.ve_cost_ms);
    set(&mut s.rt_priority, args.rt_priority);
    set(&mut s.cpu, args.cpu);
    s.config::<2>().map_err(|e| Failure::BadInput(e.to_string()))?;
    // here, before a VE across the wire is asked to place its environment there
    check_start(&s).map_err(|e| Failure::BadInput(e.to_string()))?;
    Ok(s)
}

/// `base` with the flags every multi-axis command shares set over it (the environment, the
/// wall's flags, the downsampling, the velocity estimator, the drift compensation, the
/// duration), or the first flag of `model`, `common` or `refused` (the command's own) that
/// does not apply.
///
/// # Errors
/// [`Failure::BadInput`] naming it.
pub(crate) fn with_flags(
    base: SpaceScenario,
    (model, common): (&ModelArgs, &ScenarioArgs),
    refused: &[(&str, bool)],
) -> Result<SpaceScenario, Failure> {
    let (device, c) = (base.device, common);
    let not_wave = model.scheme.filter(|&scheme| scheme != SchemeKind::Wave);
    let shared = [
        ("--scheme (other than wave)", not_wave.is_some()),
        ("--scenario", c.scenario.is_some()),
        ("--inject-fault", !c.inject_fault.is_empty()),
        ("--watchdog", c.watchdog.is_some()),
        ("--damping", c.damping.is_some()),
        ("--device-damping", c.device_damping.is_some()),
        ("--coupling", c.coupling.is_some()),
        ("--local-stiffness", c.local_stiffness.is_some()),
        ("--local-damping", c.local_damping.is_some()),
        ("--max-pc-damping", c.max_pc_damping.is_some()),
    ];
    if let Some((flag, _)) = shared.iter().chain(refused).find(|(_, given)| *given) {
        return Err(Failure::BadInput(format!(
            "{flag} does not apply to --device {device}: multi-axis runs are the wave scheme on the simulated device"
        )));
    }
    let mut s = base;
    if let Some(name) = &c.ve.ve {
        s.ve = name.parse().map_err(|_| {
            Failure::BadInput(format!(
                "--ve {name} is a 1-DOF environment: --device {device} takes wall, sphere, fixture or boxes"
            ))
        })?;
    }
    // --boxes is the table's too
    let boxes = c.ve.boxes.filter(|_| s.ve == SpaceVe::Boxes);
    // (`environment_flag` names --boxes last: any other flag given is found first)
    let one_axis = c.ve.environment_flag().filter(|&flag| !(flag == "boxes" && boxes.is_some()));
    if let Some(flag) = one_axis {
        return Err(Failure::BadInput(format!(
            "--{flag} is a flag of a 1-DOF environment, and the device is {device}"
        )));
    }
    set(&mut s.boxes, boxes);
    let springy = [
        ("--stiffness", model.wall.stiffness.is_some()),
        ("--wall-damping", model.wall.wall_damping.is_some()),
    ];
    if let Some((flag, _)) = springy.iter().find(|(_, given)| s.ve == SpaceVe::Boxes && *given) {
        return Err(Failure::BadInput(format!(
            "{flag} applies to the wall, sphere and fixture: the boxes' contacts are the engine's (rigid)"
        )));
    }
    set(&mut s.stiffness_n_per_m, model.wall.stiffness);
    set(&mut s.damping_ns_per_m, model.wall.wall_damping);
    set(&mut s.integration, model.wall.ve_integration);
    set(&mut s.downsample, c.downsample);
    set(&mut s.velocity, c.velocity);
    set(&mut s.drift, c.drift_compensation);
    set(&mut s.duration_s, c.duration);
    set(&mut s.delay_ms, c.delay_ms);
    set(&mut s.loss, c.loss);
    set(&mut s.seed, c.seed);
    // the multi-axis devices' encoders are noiseless: the link's losses are all it seeds
    crate::args::refuse_unused_seed(c.seed, 0.0, s.loss, "--loss").map_err(Failure::BadInput)?;
    Ok(s)
}

/// The multi-axis scenario a command's `--config` and `--device` describe: the file's, if it
/// names a multi-axis device (`--device` then overrides it), or the device's defaults;
/// `None` for a one-axis command.
///
/// # Errors
/// [`Failure::BadInput`] for a file that cannot be read, or `--device` with a one-axis file.
pub(crate) fn base(
    config: Option<&std::path::Path>,
    device: Option<SpaceDevice>,
) -> Result<Option<SpaceScenario>, Failure> {
    let file = match config {
        Some(path) => load_space_scenario(path).map_err(|e| Failure::BadInput(e.to_string()))?,
        None => None,
    };
    match (file, device, config) {
        (Some(base), device, _) => Ok(Some(SpaceScenario { device: device.unwrap_or(base.device), ..base })),
        (None, Some(device), None) => Ok(Some(SpaceScenario { device, ..SpaceScenario::default() })),
        (None, Some(device), Some(_)) => Err(Failure::BadInput(format!(
            "--device {device} with a one-axis --config: give the device in the file ([device] kind = \"{device}\") or leave --config out"
        ))),
        (None, None, _) => Ok(None),
    }
}
