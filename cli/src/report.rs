//! The readable summary `haptic run` prints.

use haptic_analysis::scheme_state::SchemeFigures;
use haptic_analysis::summary::Basis;
use haptic_driver::scheme::SchemeKind;
use haptic_lab::run_report::RunReport;
use haptic_lab::space::scenario::SpaceVe;
use haptic_realtime::{Grant, Percentiles, SchedulingReport, TimingStats};
use std::fmt::Write;

/// Formats a summary for people: what was run, the verdict, then the figures.
#[must_use]
pub fn readable(s: &RunReport, downsample: &str, b: f64, damping: f64) -> String {
    let mut out = String::new();
    what_ran(&mut out, s, downsample, b, damping);
    figures(&mut out, s);
    if let Some(t) = &s.timing {
        timing(&mut out, t);
    }
    runner(&mut out, s);
    out
}

/// What was run and the verdict (and the fault that ended it).
fn what_ran(out: &mut String, s: &RunReport, downsample: &str, b: f64, damping: f64) {
    let params = match s.summary.rendered.scheme {
        SchemeKind::Wave => format!("b = {b} N·m·s/rad, downsample = {downsample}"),
        SchemeKind::WaveFilterBank => {
            format!("b = {b} N·m·s/rad, downsample = {downsample}, bands split at f_ve/4")
        }
        SchemeKind::Conventional => format!("damping B = {damping} N·m·s/rad, downsample = {downsample}"),
        SchemeKind::SingleRate => "VE at the haptic rate".to_owned(),
        SchemeKind::Tdpa => {
            format!("passivity controller over damping B = {damping} N·m·s/rad, downsample = {downsample}")
        }
        SchemeKind::ModelMediated => {
            format!("the VE's contact model rendered locally, downsample = {downsample}")
        }
        SchemeKind::Eba | SchemeKind::Pspm => {
            format!("energy bounds over damping B = {damping} N·m·s/rad, downsample = {downsample}")
        }
    };
    let _ = writeln!(
        out,
        "scheme {}: T = {} ms, T_ve = {} ms (n = {}), {params}, VE spring {}, velocity {}, drift compensation {}",
        s.summary.rendered.scheme.name(),
        s.summary.rates.period_s * 1e3,
        s.summary.rates.ve_period_s * 1e3,
        s.summary.rates.n,
        s.summary.rates.ve_integration.name(),
        s.summary.rates.velocity,
        s.summary.rates.drift_compensation
    );
    let _ = writeln!(
        out,
        "verdict            {}{}",
        if s.summary.judgement.stable { "STABLE" } else { "UNSTABLE" },
        if s.summary.judgement.stable {
            String::new()
        } else {
            format!(" ({})", s.summary.judgement.verdict)
        }
    );
    let j = &s.summary.judgement;
    let prescribed: Vec<&str> = j.prescribed.iter().map(|v| v.name()).collect();
    let _ = match (&s.summary.fidelity, prescribed.is_empty()) {
        (Some(f), _) => writeln!(
            out,
            "judged against     the single-rate reference ({}{}){}",
            f.reference_verdict,
            if f.reference_trusted { "" } else { ", active: prescribes nothing" },
            if prescribed.is_empty() {
                String::new()
            } else {
                format!("; {} as the reference too, not held against the controller", prescribed.join(", "))
            }
        ),
        (None, _) => writeln!(
            out,
            "judged against     passivity and boundedness alone (no reference: {}){}",
            no_reference_because(s),
            if j.unjudged.is_empty() {
                String::new()
            } else {
                let unjudged: Vec<&str> = j.unjudged.iter().map(|v| v.name()).collect();
                format!("; {} not judged without one", unjudged.join(", "))
            }
        ),
    };
    if let Some(fault) = &s.summary.end.fault {
        let _ = writeln!(out, "FAULT              {fault} (the figures are of the steps before it)");
    }
    if s.summary.end.interrupted {
        let _ = writeln!(out, "INTERRUPTED        before its end (the figures are of the steps before it)");
    }
}

/// Why a run had no reference.
pub(crate) fn no_reference_because(s: &RunReport) -> &'static str {
    if s.summary.end.fault.is_some() || s.summary.end.interrupted {
        "the run ended early"
    } else if let Some(timing) = &s.timing {
        if timing.from_device {
            "a device across a wire"
        } else {
            "a live run, its environment tunable"
        }
    } else if s.summary.contact.basis == Basis::Estimate {
        "no ground truth"
    } else {
        "none run"
    }
}

/// The figures: penetration, stiffness, motion, force, energy, the basis of the verdict.
fn figures(out: &mut String, s: &RunReport) {
    let mrad = |x: f64| format!("{:>10.3} mrad", x * 1e3);
    let mj = |x: f64| format!("{:>10.3} mJ", x * 1e3);
    let optional = |x: Option<f64>, scale: f64, unit: &str| {
        x.map_or_else(|| format!("{:>10}", "—"), |x| format!("{:>10.3}{unit}", x * scale))
    };
    let felt =
        s.summary.contact.felt_stiffness_nm_per_rad.map_or_else(|| "—".to_owned(), |k| format!("{k:.1}"));
    let ripple_at =
        s.summary.force.ripple_frequency_hz.map_or_else(String::new, |f| format!(" at {f:.0} Hz"));
    let commanded =
        s.summary.contact.commanded_stiffness_nm_per_rad.map_or_else(|| "—".to_owned(), |k| k.to_string());
    let rows = [
        ("environment", format!("{:>10}", s.summary.rendered.environment)),
        ("stiffness felt / commanded", format!("{felt:>10} / {commanded} N·m/rad")),
        ("steady penetration, handle", mrad(s.summary.contact.steady_penetration_rad)),
        ("steady penetration, VE", optional(s.summary.contact.ve_penetration_rad, 1e3, " mrad")),
        ("max penetration", mrad(s.summary.contact.max_penetration_rad)),
        ("final penetration", mrad(s.summary.contact.final_penetration_rad)),
        ("residual oscillation", mrad(s.summary.motion.residual_oscillation_rad)),
        ("position drift (VE − handle)", mrad(s.summary.drift.position_drift_rad)),
        ("drift rate", format!("{:>10.3} mrad/s", s.summary.drift.drift_rate_rad_s * 1e3)),
        ("steady force", format!("{:>10.3} N·m", s.summary.force.steady_force_nm)),
        (
            "torque ripple SD, peak-peak",
            format!(
                "{:>10.3} N·m, {:.3} N·m{ripple_at}",
                s.summary.force.torque_ripple_sd_nm, s.summary.force.torque_ripple_peak_to_peak_nm
            ),
        ),
        (
            "torque saturated",
            format!(
                "{:>10} steps ({:.2} % of the run, {:.2} % of the last second)",
                s.summary.force.saturated_steps,
                s.summary.force.saturated_fraction * 100.0,
                s.summary.force.window_saturated_fraction * 100.0
            ),
        ),
        ("device energy min, measured", mj(s.summary.energy.device_energy_min_j)),
        ("device energy min, estimate", mj(s.summary.energy.device_energy_estimate_min_j)),
        ("device energy min, true", optional(s.summary.energy.device_energy_true_min_j, 1e3, " mJ")),
        ("device energy final, measured", mj(s.summary.energy.device_energy_final_j)),
        ("device energy final, estimate", mj(s.summary.energy.device_energy_estimate_final_j)),
        ("device energy final, true", optional(s.summary.energy.device_energy_true_final_j, 1e3, " mJ")),
        (
            "steady device power",
            format!(
                "{:>+10.3} mW (last second; negative: handed out)",
                s.summary.energy.steady_device_power_w * 1e3
            ),
        ),
        (
            "passivity",
            format!(
                "{:>10} (generated {:.3} mJ, tolerance {:.3} mJ: one count at the peak force)",
                if s.summary.passivity.passive { "passive" } else { "GENERATED" },
                s.summary.passivity.generated_energy_j * 1e3,
                s.summary.passivity.passivity_tolerance_j * 1e3
            ),
        ),
        ("VE energy, final", mj(s.summary.energy.ve_energy_final_j)),
        ("  stored in the environment", mj(s.summary.energy.ve_stored_final_j)),
        ("  dissipated by it", mj(s.summary.energy.ve_dissipated_j)),
        ("transform energy, final", mj(s.summary.energy.transform_energy_final_j)),
        ("hold energy, final", mj(s.summary.energy.hold_energy_final_j)),
    ];
    for (name, value) in rows {
        let _ = writeln!(out, "{name:<30}{value}");
    }
    let _ = writeln!(
        out,
        "{:<30}{}",
        "verdict judged on",
        if s.summary.contact.basis == Basis::True {
            "the true angle (simulation)"
        } else {
            "the quantization-aware estimate (no ground truth)"
        }
    );
    if let Some(drag) = s.summary.force.free_space_drag_nm {
        let _ = writeln!(out, "{:<30}{:>10.4} N·m", "free-space drag", drag);
    }
    if let Some(f) = &s.summary.scheme_state {
        let _ = writeln!(out, "{:<30}{}", "scheme's own state", scheme_state(f));
    }
    if let Some(f) = &s.summary.fidelity {
        fidelity(out, (s.summary.contact.felt_stiffness_nm_per_rad, s.summary.force.free_space_drag_nm), f);
    }
}

/// What a scheme's own state did, in one line (the run's summary and `haptic inspect`).
#[must_use]
pub fn scheme_state(f: &SchemeFigures) -> String {
    match *f {
        SchemeFigures::Tdpa {
            observer_min_j,
            controller_acting_fraction,
            controller_damping_max_nms_per_rad,
        } => format!(
            "observer min {:.3} mJ; controller damped {:.1} % of steps, at most {:.3} N·m·s/rad",
            observer_min_j * 1e3,
            controller_acting_fraction * 100.0,
            controller_damping_max_nms_per_rad
        ),
        SchemeFigures::Eba { consumable_min_j, predicted_min_j } => format!(
            "consumable energy min {:.3} mJ; predicted port energy min {:.3} mJ",
            consumable_min_j * 1e3,
            predicted_min_j * 1e3
        ),
        SchemeFigures::Pspm { reservoir_min_j, reservoir_max_j, coupling_deflection_max_rad } => format!(
            "reservoir {:.3} to {:.3} mJ; coupling spring deflected at most {:.3} mrad",
            reservoir_min_j * 1e3,
            reservoir_max_j * 1e3,
            coupling_deflection_max_rad * 1e3
        ),
        SchemeFigures::ModelMediated {
            reservoir_min_j,
            reservoir_max_j,
            shortfall_max_rad,
            short_fraction,
        } => {
            format!(
                "reservoir {:.3} to {:.3} mJ; surface short of the model's at most {:.3} mrad, {:.1} % of steps",
                reservoir_min_j * 1e3,
                reservoir_max_j * 1e3,
                shortfall_max_rad * 1e3,
                short_fraction * 100.0
            )
        }
        SchemeFigures::WaveFilterBank { local_stored_max_j, local_engaged_fraction } => format!(
            "local model engaged {:.1} % of steps, stored at most {:.3} mJ",
            local_engaged_fraction * 100.0,
            local_stored_max_j * 1e3
        ),
    }
}

/// How far the run is from its single-rate reference.
fn fidelity(
    out: &mut String,
    (felt_nm_per_rad, drag_nm): (Option<f64>, Option<f64>),
    f: &haptic_analysis::fidelity::Fidelity,
) {
    let pair = |run: Option<f64>, reference: Option<f64>, ratio: Option<f64>| {
        let show = |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |x| format!("{x:.3}"));
        format!("{:>10} / {} (ratio {})", show(run), show(reference), show(ratio))
    };
    let rows = [
        (
            "vs reference: hand force",
            format!(
                "{:>10.4} N·m RMS, {:.4} N·m peak",
                f.hand_force_error_rms_nm, f.hand_force_error_peak_nm
            ),
        ),
        (
            "vs reference: position",
            format!(
                "{:>10.3} mrad RMS, {:.3} mrad peak",
                f.position_error_rms_rad * 1e3,
                f.position_error_peak_rad * 1e3
            ),
        ),
        (
            "felt stiffness / reference",
            pair(felt_nm_per_rad, f.reference_felt_stiffness_nm_per_rad, f.felt_stiffness_ratio),
        ),
        (
            "free-space drag / reference",
            pair(drag_nm, f.reference_free_space_drag_nm, f.free_space_drag_ratio),
        ),
        (
            "device energy / reference",
            format!(
                "{:>+10.3} mJ beyond the reference's {:.3} mJ (its min {:.3} mJ)",
                f.device_energy_error_j * 1e3,
                f.reference_device_energy_final_j * 1e3,
                f.reference_device_energy_min_j * 1e3
            ),
        ),
    ];
    for (name, value) in rows {
        let _ = writeln!(out, "{name:<30}{value}");
    }
}

/// How a real-time run kept time, and its link's figures.
fn timing(out: &mut String, t: &TimingStats) {
    let _ = writeln!(
        out,
        "{:<30}p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
        "step lateness", t.lateness.p50_us, t.lateness.p99_us, t.lateness.p999_us, t.lateness.max_us
    );
    if t.from_device {
        let _ = writeln!(
            out,
            "{:<30}{} misses of {} steps (the device's telemetry)",
            "deadlines", t.deadline_misses, t.steps
        );
    } else {
        let _ = writeln!(
            out,
            "{:<30}p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
            "period error",
            t.period_error.p50_us,
            t.period_error.p99_us,
            t.period_error.p999_us,
            t.period_error.max_us
        );
        let _ = writeln!(
            out,
            "{:<30}{} misses of {} steps; VE latency p50 {:.0} µs, {} stalls; recorder queue max {}",
            "deadlines", t.deadline_misses, t.steps, t.ve_latency.p50_us, t.ve_stalls, t.max_sink_queue
        );
        let _ = writeln!(out, "{:<30}{}", "scheduling", scheduling(&t.scheduling));
    }
    if let Some(l) = &t.link {
        let _ = writeln!(
            out,
            "{:<30}{}; longest silence {:.0} ms; frames {} sent, {} received, {} lost, {} reordered, {} late, {} invalid, {} foreign",
            "link",
            if l.round_trip == Percentiles::default() {
                "round trip not measured".to_owned()
            } else {
                format!("round trip p50 {:.0} µs, p99 {:.0} µs", l.round_trip.p50_us, l.round_trip.p99_us)
            },
            l.longest_silence_ms,
            l.sent,
            l.received,
            l.lost,
            l.reordered,
            l.late,
            l.invalid,
            l.foreign
        );
    }
}

/// What the link and the recorder lost, and how fast the run went.
fn runner(out: &mut String, s: &RunReport) {
    if s.io.recording_dropped > 0 {
        let _ = writeln!(out, "{:<30}{:>10} records", "recording dropped", s.io.recording_dropped);
    }
    if s.io.lost_up + s.io.lost_down > 0 {
        let _ = writeln!(out, "{:<30}{} up, {} down", "link lost", s.io.lost_up, s.io.lost_down);
    }
    let _ = writeln!(
        out,
        "simulated {:.3} s in {:.1} ms ({:.0}× real time)",
        s.sim_seconds,
        s.wall_seconds * 1e3,
        s.sim_seconds / s.wall_seconds.max(1e-9)
    );
}

/// The real-time service the haptic thread got, in words (refusals are warnings, on stderr).
fn scheduling(report: &SchedulingReport) -> String {
    let mut granted = Vec::new();
    if let Grant::Granted(priority) = report.fifo_priority {
        granted.push(format!("SCHED_FIFO {priority}"));
    }
    if let Grant::Granted(cpu) = report.cpu {
        granted.push(format!("pinned to CPU {cpu}"));
    }
    if let Grant::Granted(()) = report.memory_lock {
        granted.push("memory locked".to_owned());
    }
    if granted.is_empty() {
        granted.push("default scheduler".to_owned());
    }
    granted.join(", ")
}

/// Formats a multi-axis run's summary for people: what was run, the verdict, then what the
/// hand felt along the direction it pushed.
#[must_use]
pub fn space(r: &haptic_lab::space::run::SpaceReport) -> String {
    let s = &r.scenario;
    let mut out = String::new();
    let mut environment = if s.ve == SpaceVe::Boxes {
        format!("{} boxes of {} kg, contact friction {}", s.boxes, s.box_mass_kg, s.box_friction)
    } else {
        format!("K = {} N/m, D = {} N·s/m", s.stiffness_n_per_m, s.damping_ns_per_m)
    };
    if s.delay_ms > 0.0 || s.loss > 0.0 {
        let _ = write!(environment, "; link {} ms each way, loss {} (seed {})", s.delay_ms, s.loss, s.seed);
    }
    let _ = writeln!(
        out,
        "{} ({} axes), {}: wave scheme in {} space, T = {} ms, T_ve = {} ms (n = {}), b = {} N·s/m, downsample = {}, velocity {}, drift compensation {}, VE {}; {environment}; {} s",
        s.device,
        r.axes,
        s.ve,
        s.space,
        s.period_s * 1e3,
        s.period_s * 1e3 * f64::from(s.n),
        s.n,
        s.b_ns_per_m,
        s.downsample,
        s.velocity,
        s.drift,
        s.integration,
        r.ticks as f64 * s.period_s,
    );
    if r.timing.as_ref().is_some_and(|t| t.link.is_some()) {
        let _ = writeln!(
            out,
            "in real time (the loop at deadlines, the VE in another process across the wire, the recorder on a thread of its own)"
        );
    } else if s.realtime && r.timing.is_some() {
        let _ = writeln!(
            out,
            "in real time (the loop at deadlines, the VE and the recorder on threads of their own)"
        );
    } else if s.realtime {
        // judged from a recording, which says where its VE was in its metadata (`link.ve_at`)
        let _ = writeln!(out, "in real time (the loop at deadlines)");
    }
    let _ = writeln!(out, "verdict {}", r.verdict);
    let ended_s = r.ticks as f64 * s.period_s;
    if ended_s <= r.settled_from_s {
        // (a run that stopped, or was stopped, early)
        let _ = writeln!(
            out,
            "settled part    not measured: the run ended at {ended_s} s, before it (from {} s); no felt stiffness, force or ripple",
            r.settled_from_s
        );
        let _ = writeln!(
            out,
            "depth           at most {:.2} mm (the hand's reference ends {:.1} mm beyond)",
            r.max_depth_m * 1e3,
            r.reach_m * 1e3
        );
    } else {
        settled(&mut out, r);
    }
    if let Some(slide) = &r.slide {
        let felt = slide.felt_friction.map_or_else(String::new, |mu| format!(", felt friction {mu:.3}"));
        let _ = writeln!(
            out,
            "sliding         drag {:.3} N (SD {:.3} N) against {:.3} N into the surface{felt} (friction {}), at {:.1} mm/s, touching {:.0} % of {:.2}–{:.2} s",
            slide.drag_n,
            slide.drag_sd_n,
            slide.normal_n,
            s.friction,
            slide.speed_m_s * 1e3,
            slide.touching * 100.0,
            slide.from_s,
            slide.to_s
        );
    }
    let e = &r.energy;
    let _ = writeln!(
        out,
        "energy          into the device {:.3} mJ on the true angles (lowest {:.3} mJ; passive: never below 0), estimated {:.3} mJ; rate transitions {:.3} mJ, hold {:.3} mJ",
        e.true_j.unwrap_or(f64::NAN) * 1e3,
        r.min_true_energy_j * 1e3,
        e.estimate_j * 1e3,
        e.transform_j * 1e3,
        e.hold_j * 1e3
    );
    let _ = writeln!(
        out,
        "device          {} saturated steps, {} stopped sub-steps, manipulability at least {:.3e}",
        r.saturated_ticks, r.stops, r.min_manipulability
    );
    if let Some(t) = &r.timing {
        timing(&mut out, t);
    }
    out
}

/// The lines of a multi-axis run's settled part: the felt stiffness, the hand's force, the
/// ripple, the depth.
fn settled(out: &mut String, r: &haptic_lab::space::run::SpaceReport) {
    let s = &r.scenario;
    if s.drift.0 == haptic_driver::drift::DriftCompensation::Off {
        let surface = if s.ve == SpaceVe::Boxes { "a rigid contact behind" } else { "K in series with" };
        let _ = writeln!(
            out,
            "felt stiffness  {:.1} N/m along the push (closed form {:.1} N/m: {surface} the wave's drift at the rest pose)",
            r.felt_stiffness_n_per_m, r.closed_form_n_per_m
        );
    } else {
        let _ = writeln!(
            out,
            "felt stiffness  {:.1} N/m along the push (K = {} N/m, drift compensation {}; the closed form without it {:.1} N/m)",
            r.felt_stiffness_n_per_m, s.stiffness_n_per_m, s.drift, r.closed_form_n_per_m
        );
    }
    let _ = writeln!(
        out,
        "hand's force    {:.3} N along, {:.4} N across (settled, from {} s)",
        r.push_n, r.sideways_n, r.settled_from_s
    );
    let _ = writeln!(
        out,
        "ripple          {:.4} N standard deviation of the rendered force vector, {:.4} N peak to peak along the push (settled)",
        r.force_ripple_sd_n, r.force_ripple_peak_to_peak_n
    );
    let _ = writeln!(
        out,
        "depth           at most {:.2} mm (the hand's reference ends {:.1} mm beyond), settled spread {:.4} mm",
        r.max_depth_m * 1e3,
        r.reach_m * 1e3,
        r.settled_spread_m * 1e3
    );
}
