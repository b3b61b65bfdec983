//! Judging a recording: the scenario it carries, and its telemetry replayed through the same
//! summary sink and classification as a live run, so a recorded run (simulated or from
//! hardware) gets the verdict and the figures it would have got live. A recording with
//! ground truth (made on the simulator) is judged against its scenario's single-rate
//! reference, run again in virtual time; one from hardware has none and says so
//! (`reference: none`).

use crate::reference::{AgainstReference, Feed};
use crate::run_report::RunReport;
use crate::scenario::Scenario;
use crate::simulate::{summarize_against, summary_sink};
use haptic_logger::read::Recording;
use haptic_logger::replay::replay;

/// The name of the attachment that holds a recording's scenario.
pub const SCENARIO_ATTACHMENT: &str = "scenario.toml";

/// Every how many control steps the recording holds one: more than 1 for a device that
/// streamed decimated telemetry (`run --backend … --telemetry-every K`), whose steps in
/// between are not in the file.
#[must_use]
pub fn steps_per_record(recording: &Recording) -> u32 {
    recording
        .metadata()
        .get("run")
        .and_then(|run| run.get("link.telemetry_every_steps"))
        .and_then(|k| k.parse().ok())
        .unwrap_or(1)
}

/// The summary of a recorded run, recomputed from its telemetry.
///
/// # Errors
/// A one-line message when the recording carries no scenario, or one that is not valid.
pub fn judge(recording: &Recording) -> Result<RunReport, String> {
    if recording.topic(haptic_logger::axes::JOINTS.topic).next().is_some() {
        return Err("a multi-axis recording: judged by haptic_lab::space::judge".into());
    }
    let every = steps_per_record(recording);
    if every > 1 {
        return Err(format!(
            "the recording holds one control step in {every} (decimated telemetry): it cannot be judged again step by step"
        ));
    }
    let text = recording
        .attachment(SCENARIO_ATTACHMENT)
        .ok_or_else(|| format!("the recording has no {SCENARIO_ATTACHMENT} to judge it by"))?;
    let text = std::str::from_utf8(text).map_err(|_| format!("{SCENARIO_ATTACHMENT} is not UTF-8"))?;
    let scenario: Scenario = toml::from_str(text)
        .map_err(|e| format!("{SCENARIO_ATTACHMENT}: {}", e.message().replace('\n', " ")))?;
    let resolved = scenario.resolve().map_err(|e| format!("{SCENARIO_ATTACHMENT}: {e}"))?;
    let estimated = recording
        .topic(haptic_logger::channels::ENERGY.topic)
        .next()
        .is_some_and(|m| m.value.get("device_estimate_j").is_some());
    if !estimated {
        return Err(
            "recorded before the estimated device energy was: cannot be judged as a run is now".into()
        );
    }
    // the sink of the live run was made for the planned steps, whatever the run then did
    let mut sink = summary_sink(&resolved);
    // a recording from a device with ground truth (the simulator, in virtual or real time)
    // is judged against the reference of its scenario, in virtual time; one from hardware on
    // its own figures
    let simulated = recording
        .topic(haptic_logger::channels::HANDLE.topic)
        .next()
        .is_some_and(|m| m.value.get("true_angle_rad").and_then(|v| v.as_f64()).is_some());
    let mut feed = if simulated && resolved.scenario.faults.is_empty() {
        let virtual_time = Scenario { realtime: false, ..scenario.clone() }.resolve().ok();
        virtual_time.as_ref().and_then(Feed::stream)
    } else {
        None
    };
    replay(recording, &mut AgainstReference { summary: &mut sink, feed: feed.as_mut() });
    let reference = feed.and_then(Feed::finish);
    Ok(summarize_against(&mut sink, &scenario, reference.as_ref()))
}
