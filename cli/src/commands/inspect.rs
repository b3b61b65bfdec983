//! `haptic inspect FILE [--json]`.

use super::{open, Failure};
use crate::args::InspectArgs;
use crate::progress::Working;
use haptic_lab::judge::judge;
use haptic_logger::replay::ended_in_fault;
use std::fmt::Write;

/// Prints what a recording holds, its energy audit, and the run judged again from its
/// telemetry.
///
/// # Errors
/// [`Failure::BadInput`] if the file is not a valid recording.
pub fn inspect(args: &InspectArgs) -> Result<(), Failure> {
    let working = Working::start(&format!("reading and judging {}", args.file.display()));
    let recording = open(&args.file)?;
    if haptic_lab::space::judge::is_multi_axis(&recording) {
        let judged = haptic_lab::space::judge::judge(&recording);
        working.done();
        return inspect_multi_axis(args, &recording, judged);
    }
    let report = recording.inspect();
    let judged = judge(&recording);
    working.done();
    let reported_verdict = report.metadata.get("summary").and_then(|m| m.get("verdict")).cloned();
    if args.json {
        let mut value = serde_json::to_value(&report).map_err(|e| Failure::Failed(e.to_string()))?;
        value["steps_per_record"] = serde_json::json!(haptic_lab::judge::steps_per_record(&recording));
        match &judged {
            Ok(summary) => {
                value["judged"] =
                    serde_json::to_value(summary).map_err(|e| Failure::Failed(e.to_string()))?;
                value["judged_agrees"] = serde_json::json!(reported_verdict
                    .as_deref()
                    .map(|v| v == summary.summary.judgement.verdict.name()));
            }
            Err(why) => value["judged"] = serde_json::json!({ "error": why }),
        }
        println!("{}", serde_json::to_string_pretty(&value).map_err(|e| Failure::Failed(e.to_string()))?);
        return Ok(());
    }
    let mut out = contents(&report);
    out.push_str(&audit(&report.energy_audit, haptic_lab::judge::steps_per_record(&recording)));
    match &judged {
        Ok(s) => {
            let felt = s
                .summary
                .contact
                .felt_stiffness_nm_per_rad
                .map_or_else(|| "—".to_owned(), |k| format!("{k:.1}"));
            let until = if ended_in_fault(&recording) {
                " (up to the fault)"
            } else if s.summary.end.interrupted {
                " (up to its interruption)"
            } else {
                ""
            };
            let _ = writeln!(out, "judged from the recording{until}: {}", s.summary.judgement.verdict);
            let commanded = s
                .summary
                .contact
                .commanded_stiffness_nm_per_rad
                .map_or_else(|| "—".to_owned(), |k| k.to_string());
            let _ = writeln!(
                out,
                "  felt stiffness {felt} of {commanded} N·m/rad; torque ripple SD {:.3} N·m; {:.2} % saturated",
                s.summary.force.torque_ripple_sd_nm,
                s.summary.force.saturated_fraction * 100.0
            );
            let energy_min = s.summary.passivity_energy_min_j();
            let _ = writeln!(
                out,
                "  device energy min {:.3} mJ ({} basis); {} (generated {:.3} mJ, tolerance {:.3} mJ)",
                energy_min * 1e3,
                s.summary.contact.basis,
                if s.summary.passivity.passive { "passive" } else { "GENERATED" },
                s.summary.passivity.generated_energy_j * 1e3,
                s.summary.passivity.passivity_tolerance_j * 1e3
            );
            if let Some(f) = &s.summary.scheme_state {
                let _ = writeln!(out, "  the scheme's own state: {}", crate::report::scheme_state(f));
            }
            let _ = match &s.summary.fidelity {
                Some(f) => writeln!(
                    out,
                    "  against the single-rate reference ({}): hand force error {:.4} N·m RMS, position {:.3} mrad RMS",
                    f.reference_verdict,
                    f.hand_force_error_rms_nm,
                    f.position_error_rms_rad * 1e3
                ),
                None => writeln!(
                    out,
                    "  no reference ({}): judged on passivity and boundedness alone",
                    crate::report::no_reference_because(s)
                ),
            };
            if let Some(verdict) = &reported_verdict {
                let agrees =
                    if *verdict == s.summary.judgement.verdict.name() { "agrees" } else { "DISAGREES" };
                let _ = writeln!(out, "  the run itself said: {verdict} ({agrees})");
            }
        }
        Err(why) => {
            let _ = writeln!(out, "not judged: {why}");
        }
    }
    print!("{out}");
    Ok(())
}

/// [`inspect`] of a multi-axis recording, `judged` again from its steps.
fn inspect_multi_axis(
    args: &InspectArgs,
    recording: &haptic_logger::read::Recording,
    judged: Result<haptic_lab::space::run::SpaceReport, String>,
) -> Result<(), Failure> {
    let report = recording.inspect();
    let empty = std::collections::BTreeMap::new();
    let summary = report.metadata.get("summary").unwrap_or(&empty);
    let differences = |r| haptic_lab::space::judge::differences(r, summary);
    if args.json {
        let mut value = serde_json::to_value(&report).map_err(|e| Failure::Failed(e.to_string()))?;
        value["steps_per_record"] = serde_json::json!(1);
        match &judged {
            Ok(r) => {
                value["judged"] = serde_json::to_value(r).map_err(|e| Failure::Failed(e.to_string()))?;
                value["judged_agrees"] = serde_json::json!(summary.get("verdict").map(|v| v == r.verdict));
                let differ: Vec<String> = differences(r).into_iter().map(|d| d.0).collect();
                value["judged_differs"] = serde_json::json!(differ);
            }
            Err(why) => value["judged"] = serde_json::json!({ "error": why }),
        }
        println!("{}", serde_json::to_string_pretty(&value).map_err(|e| Failure::Failed(e.to_string()))?);
        return Ok(());
    }
    let mut out = contents(&report);
    out.push_str(&audit(&report.energy_audit, 1));
    match &judged {
        Ok(r) => {
            let differ = differences(r);
            match summary.get("fault") {
                Some(fault) => {
                    let _ = writeln!(out, "the run stopped: {fault}");
                    let _ = writeln!(out, "judged from the recording (up to the fault):");
                }
                None => {
                    let _ = writeln!(out, "judged from the recording:");
                }
            }
            for line in crate::report::space(r).lines() {
                let _ = writeln!(out, "  {line}");
            }
            if let Some(verdict) = summary.get("verdict") {
                let agrees = if *verdict == r.verdict { "agrees" } else { "DISAGREES" };
                let _ = writeln!(out, "  the run itself said: {verdict} ({agrees})");
            }
            if summary.is_empty() {
                let _ = writeln!(out, "  the recording holds no summary of the run to compare with");
            } else if differ.is_empty() {
                let _ = writeln!(out, "  every figure the steps hold is the run's own");
            } else {
                for (key, figure, said) in &differ {
                    let _ = writeln!(out, "  DIFFERS from the run's: {key} = {figure} (the run said {said})");
                }
            }
        }
        Err(why) => {
            let _ = writeln!(out, "not judged: {why}");
        }
    }
    print!("{out}");
    Ok(())
}

/// What `report` says the recording holds: its messages, channels, metadata and attachments.
fn contents(report: &haptic_logger::read::Inspection) -> String {
    let mut out = String::new();
    let _ =
        writeln!(out, "{}: {} messages over {:.3} s", report.path, report.message_count, report.duration_s);
    for c in &report.channels {
        let _ = writeln!(
            out,
            "  {:<13} {:>9} msgs  {} ({}/{})",
            c.topic, c.messages, c.schema, c.message_encoding, c.schema_encoding
        );
    }
    for (name, values) in &report.metadata {
        let _ = writeln!(out, "metadata {name}: {} entries", values.len());
    }
    let run = report.metadata.get("run");
    for (key, half) in [("link.ve_at", "the VE"), ("link.device_at", "the device")] {
        if let Some(peer) = run.and_then(|r| r.get(key)) {
            let _ = writeln!(out, "{half} ran in another process, across the wire at {peer}");
        }
    }
    for a in &report.attachments {
        let _ = writeln!(out, "attachment {} ({}, {} bytes)", a.name, a.media_type, a.bytes);
    }
    out
}

/// The energy audit's lines, for a recording that holds one control step in `every`.
fn audit(audit: &haptic_logger::read::EnergyAudit, every: u32) -> String {
    let mut out = String::new();
    let reported = |x: Option<f64>| {
        x.map_or_else(|| "not reported".to_owned(), |x| format!("{:.6} mJ reported", x * 1e3))
    };
    let _ = writeln!(out, "energy audit (recomputed from {}):", audit.from_topic);
    let _ = writeln!(
        out,
        "  device energy min    {:.6} mJ   ({})",
        audit.device_energy_min_j * 1e3,
        reported(audit.reported_min_j)
    );
    let _ = writeln!(
        out,
        "  device energy final  {:.6} mJ   ({})",
        audit.device_energy_final_j * 1e3,
        reported(audit.reported_final_j)
    );
    let verdict = match (every, audit.matches) {
        (1, true) => "matches the run's report".to_owned(),
        (1, false) => "DOES NOT match the run's report".to_owned(),
        // Σ f·Δθ over every k-th step is not the device's energy: the device's own account is
        _ => format!(
            "not comparable: {} holds one control step in {every}; the device's own account is the report",
            audit.from_topic
        ),
    };
    let _ = writeln!(out, "  {verdict}");
    out
}
