//! Every runner starts as the virtual-time run does: the simulated hand pushes from the first
//! control step, not from the moment the device was built, however long the VE thread, the
//! hello or the live view took to set up. Each runner's first 100 ms is held against the
//! virtual-time recording of the same scenario.
//!
//! In real time the VE's answer is taken one control step after the virtual-time runner
//! takes it (it is computed while the loop goes on), so from the first VE update on the
//! torques differ by what one more period of hold does; the angles stay within a count or two.
//!
//! A start is judged on a run whose loop kept time: a step that began a period or more after
//! its deadline (the machine stalled the loop: seen on a loaded two-core machine, several ms
//! now and then) reads an angle that far along, its backward-difference velocity several times
//! the true one, and the damping term saturates the motor, as it would on any device. Such a
//! run is reported and tried again, up to [`ATTEMPTS`] times; the checks themselves are not
//! loosened.
//!
//! One judged start in a few hundred has failed on a loaded CI machine without a deadline
//! miss in its `/timing` (the handle at 2.3 rad/s and the motor saturated at step 63, the VE's
//! first answer long in; not reproduced here in about 200 runs with three and six busy processes).
//! A failed start is printed with its steps (angle, velocity, truth, torque, wave, lateness,
//! when the VE's answers were taken) so the next one can be explained, and another run is
//! judged; two failed starts fail the test. A start that always fails (the defect this test
//! was written for) fails it every time; one that fails a fraction p of the runs, with
//! probability p².

mod common;

use common::{haptic, real_time, scratch, Peer};
use haptic_logger::read::Recording;
use std::time::Duration;

/// The paper's push, recorded for 0.3 s by `haptic run` with `extra` flags.
fn recorded(name: &str, extra: &[&str]) -> Recording {
    let out = scratch().join(format!("first-steps-{name}.mcap"));
    let mut args = vec!["run", "--duration", "0.3", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let run = haptic(&args);
    assert!(run.status.success(), "{name}: {}", String::from_utf8_lossy(&run.stderr));
    Recording::open(&out).unwrap()
}

/// `(angle, velocity estimate, true angle, true velocity, saturated)` of the first 100 steps.
fn first_steps(recording: &Recording) -> Vec<(f64, f64, f64, f64, bool)> {
    let number = |v: &serde_json::Value, key: &str| v[key].as_f64().unwrap();
    recording
        .topic("/handle")
        .take(100)
        .map(|m| {
            let v = &m.value;
            (
                number(v, "angle_rad"),
                number(v, "velocity_rad_s"),
                number(v, "true_angle_rad"),
                number(v, "true_velocity_rad_s"),
                v["saturated"].as_bool().unwrap(),
            )
        })
        .collect()
}

/// How many runs of a runner are tried for one that kept time in its first 100 steps.
const ATTEMPTS: usize = 6;

/// The first 100 steps that began a period (1 ms) or more after their deadline, with their
/// lateness in µs, from the recording's `/timing` (every real-time runner writes it: the
/// in-process loop its own, the host the device's reports).
fn deadline_misses(recording: &Recording) -> Vec<(usize, f64)> {
    let lateness: Vec<f64> =
        recording.topic("/timing").take(100).map(|m| m.value["lateness_us"].as_f64().unwrap()).collect();
    assert_eq!(lateness.len(), 100, "a real-time recording without its /timing");
    lateness.into_iter().enumerate().filter(|&(_, late_us)| late_us >= 1000.0).collect()
}

/// Runs `attempt` until a run keeps time in its first 100 steps (at most [`ATTEMPTS`]
/// times), and judges that run's start against virtual time; a start that differs is
/// printed with its trace and another run judged, and a second one that differs fails.
fn judged_start(name: &str, mut attempt: impl FnMut(usize) -> Recording) {
    let mut differed = Vec::new();
    for k in 0..ATTEMPTS {
        let recording = attempt(k);
        let missed = deadline_misses(&recording);
        if !missed.is_empty() {
            eprintln!(
                "{name}, run {k}: the loop missed deadlines (step, lateness µs) {missed:?}: not judged"
            );
            continue;
        }
        match start_against_virtual_time(name, &recording) {
            Ok(()) => return,
            Err(why) => {
                eprintln!("{name}, run {k}: {why}\n{}", trace(&recording));
                differed.push(why);
                assert!(differed.len() < 2, "{name}: two starts differed from virtual time: {differed:?}");
            }
        }
    }
    panic!("{name}: no run of {ATTEMPTS} kept time and started as in virtual time: {differed:?}");
}

/// The first 100 steps of a run, one line each: angle, velocity estimate, true angle and
/// velocity, torque, the wave returned (`v_l`), the step's lateness; and the ticks at which
/// the VE's answers were taken.
fn trace(recording: &Recording) -> String {
    let values = |topic: &str, keys: &[&str]| -> Vec<Vec<f64>> {
        recording
            .topic(topic)
            .take(100)
            .map(|m| keys.iter().map(|key| m.value[*key].as_f64().unwrap_or(f64::NAN)).collect())
            .collect()
    };
    let handle = values(
        "/handle",
        &["angle_rad", "velocity_rad_s", "true_angle_rad", "true_velocity_rad_s", "torque_nm"],
    );
    let wave = values("/wave", &["v_l"]);
    let late = values("/timing", &["lateness_us"]);
    let answers: Vec<f64> = values("/ve", &["tick"]).into_iter().flatten().take(3).collect();
    let mut lines =
        format!("VE answers taken at ticks {answers:?}\nstep angle v̂ angle* v* torque v_l late_us");
    for (k, h) in handle.iter().enumerate() {
        let v_l = wave.get(k).map_or(f64::NAN, |w| w[0]);
        let late_us = late.get(k).map_or(f64::NAN, |l| l[0]);
        lines.push_str(&format!(
            "\n{k} {:.6} {:.3} {:.6} {:.3} {:.3} {v_l:.3} {late_us:.0}",
            h[0], h[1], h[2], h[3], h[4]
        ));
    }
    lines
}

/// The first 100 ms of `name` against virtual time: the handle still where the scenario puts
/// it at the first step (its truth is taken after the step's torque command, so a late first
/// step has moved it by a few µrad; before the fix it had moved 0.08–0.2 rad at 3.7–9 rad/s),
/// the measured angle within 15 mrad of the reference at every step (the handle moves ~0.06
/// rad in that time), the first velocity estimates within 2 rad/s, nothing saturated.
///
/// # Errors
/// The first check that failed.
fn start_against_virtual_time(name: &str, runner: &Recording) -> Result<(), String> {
    let reference = first_steps(&recorded(&format!("virtual-{name}"), &[]));
    let steps = first_steps(runner);
    assert_eq!(steps.len(), 100, "{name}");
    let (_, _, angle, velocity, _) = steps[0];
    if (angle - reference[0].2).abs() >= 1e-3 || velocity.abs() >= 1.0 {
        return Err(format!(
            "the handle moved before the first step: {:?} against {:?}",
            steps[0], reference[0]
        ));
    }
    for (k, (step, reference)) in steps.iter().zip(&reference).enumerate() {
        if (step.0 - reference.0).abs() >= 15e-3 || (k < 10 && (step.1 - reference.1).abs() >= 2.0) {
            return Err(format!("step {k}: {step:?} against {reference:?}"));
        }
        if step.4 {
            return Err(format!("step {k} saturated: {step:?}"));
        }
    }
    Ok(())
}

#[test]
fn a_real_time_run_starts_as_in_virtual_time() {
    let _one = real_time();
    judged_start("real time", |k| recorded(&format!("realtime-{k}"), &["--realtime"]));
}

#[test]
fn a_live_run_starts_as_in_virtual_time() {
    let _one = real_time();
    judged_start("live", |k| recorded(&format!("live-{k}"), &["--realtime", "--live", "127.0.0.1:0"]));
}

#[test]
fn a_run_against_a_ve_over_udp_starts_as_in_virtual_time() {
    let _one = real_time();
    judged_start("VE over UDP", |k| {
        let ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0", "--once"]);
        let address = ve.address.clone();
        let recording = recorded(&format!("ve-udp-{k}"), &["--ve-at", &address]);
        let (status, said) = ve.wait(Duration::from_secs(5));
        assert_eq!(status, Some(0), "{said}");
        recording
    });
}

/// A device run by `haptic device` over `link` (`--udp ADDR` or `--serial pty`).
fn device_starts_as_in_virtual_time(name: &str, link: [&str; 2]) {
    let _one = real_time();
    judged_start(name, |k| {
        let device = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["device", link[0], link[1], "--once"]);
        let address = device.address.clone();
        let recording = recorded(&format!("{name}-{k}"), &["--backend", &address]);
        let (status, said) = device.wait(Duration::from_secs(5));
        assert_eq!(status, Some(0), "{said}");
        recording
    });
}

#[test]
fn a_device_over_udp_starts_as_in_virtual_time() {
    device_starts_as_in_virtual_time("device-udp", ["--udp", "127.0.0.1:0"]);
}

#[test]
fn a_device_over_a_pseudo_terminal_starts_as_in_virtual_time() {
    device_starts_as_in_virtual_time("device-pty", ["--serial", "pty"]);
}
