//! Multi-axis runs with their VE in another process (`haptic serve-ve` over loopback UDP,
//! each test bounded in time): rendered as in one process, the VE's vanishing ending the run
//! with the motors off, a one-axis VE refusing the hello, the flags that cannot work refused.

mod common;

use common::{
    a_vanished_peer_ends_the_run, assert_one_error, exited_within, haptic, judged_on_time, real_time,
    scratch, signal_pid, spawn_haptic, summary, Peer,
};
use std::time::Duration;

/// A recorded 5-s run of `flags` against the VE at `address`, rendered as in one process
/// (tried again if it was not and missed deadlines); its summary, the recording's audit
/// checked.
fn run_against(address: &str, name: &str, flags: &[&str]) -> serde_json::Value {
    let out = scratch().join(format!("{name}.mcap"));
    let mut args =
        vec!["run", "--ve-at", address, "--duration", "5", "--json", "--out", out.to_str().unwrap()];
    args.extend_from_slice(flags);
    let (s, ()) = judged_on_time(|| (summary(&haptic(&args)), ()), rendered_as_in_one_process);
    let inspected = haptic(&["inspect", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&inspected.stdout);
    assert!(inspected.status.success() && text.contains("matches the run's report"), "{text}");
    s
}

/// Stable, passive on the true angles, the felt stiffness the in-process real-time run's (the
/// wall in series with the wave's drift over `n·T` and the step the answer waits for; within
/// 5 % as `multi_axis_realtime.rs` holds it: missed deadlines on a loaded machine soften it),
/// every VE period answered, each answer taken by the step after it was sent.
fn rendered_as_in_one_process(s: &serde_json::Value) -> Result<(), String> {
    let check = |holds: bool, what: &str| if holds { Ok(()) } else { Err(what.to_owned()) };
    check(s["verdict"] == "stable", "not stable")?;
    check(s["min_true_energy_j"].as_f64().unwrap() >= -1e-3, "generated energy")?;
    let (felt, closed) =
        (s["felt_stiffness_n_per_m"].as_f64().unwrap(), s["closed_form_n_per_m"].as_f64().unwrap());
    check((felt / closed - 1.0).abs() < 0.05, &format!("felt {felt} N/m, closed form {closed} N/m"))?;
    check(s["max_depth_m"].as_f64().unwrap() > 1e-3, "not in contact")?;
    let link = &s["timing"]["link"];
    check(link["received"].as_u64().unwrap() >= 100, "fewer than 100 answers")?;
    check(link["lost"].as_u64() == Some(0) && link["invalid"].as_u64() == Some(0), "frames lost or invalid")?;
    // the answer is taken in the step after it was sent: one control period's round trip (a
    // step more would be 2 ms)
    let round_trip_us = link["round_trip"]["p50_us"].as_f64().unwrap();
    check((900.0..1_500.0).contains(&round_trip_us), &format!("round trip p50 {round_trip_us} µs"))
}

#[test]
fn a_pantograph_and_a_cartesian_device_render_their_environments_across_the_wire_as_in_one_process() {
    let _one = real_time();
    let ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0"]);
    let s = run_against(&ve.address, "axes-pantograph", &["--device", "pantograph"]);
    assert_eq!(s["axes"], 2);
    // per joint on the 3-DOF device, a sphere: the joint-space VE built from the same file
    let s = run_against(
        &ve.address,
        "axes-cartesian",
        &["--device", "cartesian", "--ve", "sphere", "--space", "joint"],
    );
    assert_eq!(s["axes"], 3);
    let mut ve = ve;
    ve.child.kill().unwrap();
    let (_, said) = ve.wait(Duration::from_secs(5));
    for line in [
        "the wall VE of the pantograph (2 axes, wave scheme in task space",
        "the sphere VE of the cartesian (3 axes, wave scheme in joint space",
    ] {
        assert!(said.contains(line), "{said}");
    }
    // (two runs, and any run again after missed deadlines)
    assert!(said.matches("100 VE updates; the haptic side stopped").count() >= 2, "{said}");
}

#[test]
fn a_run_whose_multi_axis_ve_vanishes_stops_with_the_motors_off_and_its_recording_stays_valid() {
    let _one = real_time();
    let mut ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0"]);
    let address = ve.address.clone();
    let run =
        ["run", "--device", "pantograph", "--ve-at", &address, "--duration", "30", "--rt-priority", "0"];
    let says =
        ["the VE across the wire: link lost: no valid frame from the peer for 500 ms", "motors disabled"];
    let out = scratch().join("axes-ve-killed.mcap");
    let printed = a_vanished_peer_ends_the_run(&run, &mut ve, &out, &says);
    // the steps before the fault are summarized, as a one-axis run's are: printed, and in the
    // recording with the fault and the link's figures; judged on its energy and depth alone
    // (`unsettled`: it stopped before its settled part), or `through` if the hand pushed the
    // end effector through the wall in the link's 500 ms of silence before the run stopped
    assert!(printed.contains("settled part    not measured") && printed.contains("link "), "{printed}");
    assert!(printed.contains("steps the run made before it stopped"), "{printed}");
    let inspected = haptic(&["inspect", out.to_str().unwrap(), "--json"]);
    let inspected: serde_json::Value = serde_json::from_slice(&inspected.stdout).unwrap();
    let summary = &inspected["metadata"]["summary"];
    assert!(summary["fault"].as_str().unwrap().contains("link lost"), "{summary}");
    let ticks: u64 = summary["ticks"].as_str().unwrap().parse().unwrap();
    assert!((1000..30_000).contains(&ticks), "{summary}");
    assert!(summary["timing.link.received"].as_str().unwrap().parse::<u64>().unwrap() >= 10, "{summary}");
    let verdict = summary["verdict"].as_str().unwrap();
    assert!(["unsettled", "through"].contains(&verdict), "{summary}");
    assert_eq!(inspected["judged"]["verdict"], verdict, "{inspected}");
    assert_eq!(inspected["judged_differs"], serde_json::json!([]), "{inspected}");
    let text = String::from_utf8_lossy(&haptic(&["inspect", out.to_str().unwrap()]).stdout).into_owned();
    assert!(text.contains("the VE ran in another process, across the wire at udp:"), "{text}");
    assert!(text.contains("judged from the recording (up to the fault)"), "{text}");
}

#[test]
fn a_one_axis_ve_refuses_a_multi_axis_hello_before_the_motors_start() {
    let _one = real_time();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/python_ve.py");
    let ve = Peer::start("python3", &[script, "--udp", "127.0.0.1:0"]);
    let out = scratch().join("axes-refused.mcap");
    let _ = std::fs::remove_file(&out);
    let run = haptic(&[
        "run",
        "--device",
        "pantograph",
        "--ve-at",
        &ve.address,
        "--duration",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert_one_error(&stderr, "one error");
    assert!(stderr.contains("the peer runs axes = 1 axes"), "{stderr}");
    assert!(!out.exists(), "a refused run leaves no recording");
}

#[test]
fn multi_axis_wire_flags_that_cannot_work_are_refused_before_anything_starts() {
    for (args, says) in [
        (
            &["run", "--device", "pantograph", "--ve-at", "udp:127.0.0.1:9", "--delay-ms", "5"][..],
            "a wire: it has its own delay and loss",
        ),
        (&["run", "--device", "cartesian", "--ve-at", "udp:127.0.0.1:9", "--loss", "0.1"][..], "loss = 0.1"),
        (
            &["run", "--device", "pantograph", "--ve-at", "udp:127.0.0.1:9", "--ve-cost-ms", "5"][..],
            "0 across a wire: the VE's cost is its own",
        ),
        (&["run", "--device", "pantograph", "--key-file", "k"][..], "--key-file applies to a wire"),
        (
            &["run", "--device", "pantograph", "--link-timeout-ms", "100"][..],
            "--link-timeout-ms applies to a wire",
        ),
        (
            &["run", "--device", "pantograph", "--ve-at", "udp:127.0.0.1:9", "--link-timeout-ms", "0"][..],
            "link-timeout-ms = 0",
        ),
        (
            &["run", "--device", "pantograph", "--ve-at", "tcp:1.2.3.4:5"][..],
            "is not udp:IP:PORT or serial:PATH",
        ),
    ] {
        let out = haptic(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_one_error(&stderr, "one error");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

/// A signal while the run waits for a VE that does not answer ends it at once, one axis or
/// several: nothing has started (no recording, the motors never enabled), so nothing waits
/// for the hello's 3 s.
#[test]
fn a_signal_while_a_silent_ve_is_asked_ends_the_run_at_once() {
    let silent = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let address = format!("udp:{}", silent.local_addr().unwrap());
    for device in [&[][..], &["--device", "pantograph"]] {
        let out = scratch().join("axes-asked-silent.mcap");
        let mut args = vec!["run", "--ve-at", &address, "--duration", "5", "--out", out.to_str().unwrap()];
        args.extend_from_slice(device);
        let mut run = spawn_haptic(&args);
        std::thread::sleep(Duration::from_millis(500));
        signal_pid(run.id(), "TERM");
        let ended = exited_within(&mut run, Duration::from_secs(2));
        assert!(
            ended.is_some_and(|(status, _)| !status.success()),
            "{device:?}: still asking after the signal"
        );
        assert!(!out.exists(), "{device:?}: no recording");
    }
}
