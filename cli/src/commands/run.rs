//! `haptic run`: simulate, record, summarize.

use super::Failure;
use crate::args::RunArgs;
use crate::report;
use crate::scenario::Resolved;
use crate::simulate::run_summarized;
use haptic_driver::summary::RunSummary;
use haptic_driver::ve::Environment as _;
use haptic_logger::flat::flatten;
use haptic_logger::messages::level;
use haptic_logger::writer::{AttachedFile, McapSink, RecordingOptions, RunInfo, WriteStats};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

/// Stop flags set by SIGINT and SIGTERM.
struct Signals {
    stop: Arc<AtomicBool>,
    interrupt: Arc<AtomicBool>,
    terminate: Arc<AtomicBool>,
}

impl Signals {
    fn register() -> Result<Self, Failure> {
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
    fn exit_code(&self) -> Option<u8> {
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
        start_epoch_ns: SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64)
            .max(1),
        scheme: resolved.scheme.kind.name().into(),
        initial_state: resolved.environment.state(),
        marks_rad: crate::environment::marks(&resolved.environment),
        parameters,
        attachments: vec![AttachedFile {
            name: crate::judge::SCENARIO_ATTACHMENT.into(),
            media_type: "application/toml".into(),
            data: toml.into_bytes(),
        }],
    }
}

/// Ends the recording with the verdict and the summary, and finalizes it.
fn close_recording(sink: McapSink, summary: Option<&RunSummary>) -> Result<WriteStats, Failure> {
    if let Some(summary) = summary {
        let text = if summary.stable {
            "classified stable".to_owned()
        } else {
            format!("instability detected: run classified unstable ({})", summary.verdict)
        };
        sink.log(if summary.stable { level::INFO } else { level::WARNING }, text);
        let values =
            serde_json::to_value(summary).map(|v| flatten(&v).into_iter().collect()).unwrap_or_default();
        sink.metadata("summary", values);
    }
    sink.finish().map_err(|e| Failure::Failed(e.to_string()))
}

/// Runs the scenario the arguments describe.
///
/// # Errors
/// [`Failure`] with the exit status to use.
pub fn run(args: &RunArgs) -> Result<(), Failure> {
    let scenario = args.scenario().map_err(|e| Failure::BadInput(e.to_string()))?;
    let resolved = scenario.resolve().map_err(|e| Failure::BadInput(e.to_string()))?;
    let signals = Signals::register()?;
    let sink = if args.no_record {
        None
    } else {
        // in real time the control loop must never wait for the writer: drop and count instead
        let options =
            RecordingOptions { drop_when_full: resolved.scenario.realtime, ..RecordingOptions::default() };
        let sink = McapSink::create(&args.out, run_info(&resolved), options)
            .map_err(|e| Failure::BadInput(e.to_string()))?;
        Some(sink)
    };
    let mut recording = sink;
    let result = run_summarized(&resolved, &mut recording, &signals.stop);
    let stats = match (recording, &result) {
        (Some(sink), Ok((_, summary))) => Some(close_recording(sink, Some(summary))?),
        (Some(sink), Err(_)) => Some(close_recording(sink, None)?),
        (None, _) => None,
    };
    let (_, mut summary) = result.map_err(|e| Failure::Failed(format!("run failed: {e}; motor disabled")))?;
    summary.recording_dropped = stats.as_ref().map_or(0, |s| s.dropped);
    for refused in summary.timing.iter().flat_map(|t| t.scheduling.refusals()) {
        eprintln!("warning: {refused} (the loop ran without it)");
    }
    if args.json {
        let json = serde_json::to_string_pretty(&summary).map_err(|e| Failure::Failed(e.to_string()))?;
        println!("{json}");
    } else {
        let downsample = scenario.downsample.name();
        print!("{}", report::readable(&summary, downsample, scenario.b, scenario.damping_nms_per_rad));
        if let Some(stats) = &stats {
            let total: u64 = stats.messages.values().sum();
            println!("recorded {} ({total} messages)", stats.path.display());
        }
    }
    match signals.exit_code() {
        Some(code) if summary.interrupted => Err(Failure::Interrupted(code)),
        _ => Ok(()),
    }
}
