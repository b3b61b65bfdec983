//! `haptic inspect FILE [--json]`.

use super::{open, Failure};
use crate::args::InspectArgs;
use std::fmt::Write;

/// Prints what a recording holds and its energy audit.
///
/// # Errors
/// [`Failure::BadInput`] if the file is not a valid recording.
pub fn inspect(args: &InspectArgs) -> Result<(), Failure> {
    let report = open(&args.file)?.inspect();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Failed(e.to_string()))?);
        return Ok(());
    }
    let mut out = String::new();
    let _ =
        writeln!(out, "{}: {} messages over {:.3} s", report.path, report.message_count, report.duration_s);
    for c in &report.channels {
        let _ = writeln!(
            out,
            "  {:<10} {:>9} msgs  {} ({}/{})",
            c.topic, c.messages, c.schema, c.message_encoding, c.schema_encoding
        );
    }
    for (name, values) in &report.metadata {
        let _ = writeln!(out, "metadata {name}: {} entries", values.len());
    }
    for a in &report.attachments {
        let _ = writeln!(out, "attachment {} ({}, {} bytes)", a.name, a.media_type, a.bytes);
    }
    let audit = &report.energy_audit;
    let reported = |x: Option<f64>| {
        x.map_or_else(|| "not reported".to_owned(), |x| format!("{:.6} mJ reported", x * 1e3))
    };
    let _ = writeln!(out, "energy audit (recomputed from /handle):");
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
    let _ = writeln!(
        out,
        "  {}",
        if audit.matches { "matches the run's report" } else { "DOES NOT match the run's report" }
    );
    print!("{out}");
    Ok(())
}
