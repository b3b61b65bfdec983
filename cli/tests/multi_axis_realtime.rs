//! `haptic run --device pantograph|cartesian --realtime`, as a user runs it: short runs with
//! generous bounds (a loaded 2-core machine must not make them flaky), against the same run
//! in virtual time.

mod common;
use common::*;
use std::time::Duration;

/// A real-time run of the pantograph against the default wall renders it as the same run
/// in virtual time does: the VE's answers come back from its thread a step later than in
/// virtual time (about 1.4 % softer at b = 10, n = 50, as the closed form with that step
/// says); and its recording, judged again from its steps, gives the run's own figures.
#[test]
fn a_real_time_multi_axis_run_renders_as_in_virtual_time() {
    let _one = real_time();
    let path = scratch().join("multi-axis-realtime.mcap");
    let virtual_time = json(&["run", "--device", "pantograph", "--duration", "3", "--no-record", "--json"]);
    let run = || {
        json(&[
            "run",
            "--device",
            "pantograph",
            "--duration",
            "3",
            "--realtime",
            "--out",
            path.to_str().unwrap(),
            "--json",
        ])
    };
    let felt = |v: &serde_json::Value| v["felt_stiffness_n_per_m"].as_f64().unwrap();
    let rendered = |r: &serde_json::Value| -> Result<(), String> {
        let ratio = felt(r) / felt(&virtual_time);
        if r["verdict"] != "stable" {
            Err(format!("verdict {}", r["verdict"]))
        } else if !(0.95..1.0).contains(&ratio) {
            Err(format!("felt {} against {} in virtual time", felt(r), felt(&virtual_time)))
        } else if r["min_true_energy_j"].as_f64().unwrap() < -1e-9 {
            Err("not passive".into())
        } else {
            Ok(())
        }
    };
    let (r, ()) = judged_on_time(|| (run(), ()), rendered);
    assert_eq!((r["ticks"].as_u64(), r["timing"]["steps"].as_u64()), (Some(3000), Some(3000)), "{r}");
    assert_eq!(r["scenario"]["realtime"], true);
    assert!(
        r["timing"]["ve_latency"]["p50_us"].as_f64().unwrap() > 0.0,
        "the VE answered from its thread: {r}"
    );
    assert!(virtual_time.get("timing").is_none(), "virtual time reports no timing: {virtual_time}");
    // recorded from a writer thread's queue, every step of it
    assert!(r["timing"]["max_sink_queue"].as_u64().unwrap() >= 1, "through the queue: {r}");
    assert_eq!(r["io"]["recording_dropped"], 0, "{r}");
    let recording = haptic_logger::read::Recording::open(&path).unwrap();
    assert_eq!(recording.topic("/axes/joints").count(), 3000, "every step recorded");
    let inspected = json(&["inspect", path.to_str().unwrap(), "--json"]);
    assert_eq!(inspected["judged"]["verdict"], "stable", "{inspected}");
    assert_eq!(inspected["judged_differs"], serde_json::json!([]), "{inspected}");
}

/// A signal ends a real-time run as a run of the steps it made: the summary printed and
/// saying so, the recording finished, the signal's exit status.
#[test]
fn a_signal_ends_a_real_time_multi_axis_run_with_its_recording_finished() {
    let _one = real_time();
    let path = scratch().join("multi-axis-interrupted.mcap");
    let _ = std::fs::remove_file(&path);
    let mut child = spawn_haptic(&[
        "run",
        "--device",
        "pantograph",
        "--duration",
        "30",
        "--realtime",
        "--out",
        path.to_str().unwrap(),
    ]);
    std::thread::sleep(Duration::from_millis(1500));
    signal_pid(child.id(), "INT");
    let (status, _) = exited_within(&mut child, Duration::from_secs(10)).expect("it ends on the signal");
    assert_eq!(status.code(), Some(130));
    let mut stdout = String::new();
    std::io::Read::read_to_string(child.stdout.as_mut().unwrap(), &mut stdout).unwrap();
    assert!(stdout.contains("verdict") && stdout.contains("interrupted by a signal after"), "{stdout}");
    let recording = haptic_logger::read::Recording::open(&path).unwrap();
    let steps = recording.topic("/axes/joints").count();
    assert!((500..30_000).contains(&steps), "{steps} steps recorded");
}

#[test]
fn real_time_flags_need_a_real_time_run() {
    assert_bad_input(
        &["run", "--device", "pantograph", "--no-record", "--ve-cost-ms", "5"],
        "0 unless the run is in real time",
    );
    assert_bad_input(
        &["run", "--device", "pantograph", "--no-record", "--live", "127.0.0.1:0"],
        "--live needs --realtime",
    );
}
