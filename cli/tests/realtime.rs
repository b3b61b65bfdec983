//! `haptic run --realtime`: short runs with generous bounds (a loaded 2-core machine must not
//! make them flaky); exact bounds are checked in virtual time.

mod common;
use common::*;

/// How many times a real-time run is tried for one whose verdict is not the machine's.
const ATTEMPTS: usize = 6;

/// A two-second real-time run is stable. A run that missed deadlines may not be: a step read
/// several ms late has a velocity several times the true one, and b·ẋ saturates the motor
/// for a few steps, as on any device (22 steps, 1.1 % of the run, was seen on a loaded
/// machine against 5 in virtual time). Such a run is reported and tried again; an unstable
/// run that kept every deadline fails at once.
#[test]
fn a_two_second_realtime_run_keeps_time_and_stays_stable() {
    let _one = real_time();
    let path = scratch().join("realtime.mcap");
    let run = || json(&["run", "--realtime", "--duration", "2", "--out", path.to_str().unwrap(), "--json"]);
    let mut v = run();
    for attempt in 1..ATTEMPTS {
        let missed = v["timing"]["deadline_misses"].as_u64().unwrap();
        if v["stable"] == true && missed < 200 {
            break;
        }
        let late = v["timing"]["lateness"]["max_us"].as_f64().unwrap() >= 300.0;
        assert!(missed > 0 || late, "unstable though every step started on time: {v}");
        eprintln!("run {attempt}: {} after {missed} deadline misses: run again", v["verdict"]);
        v = run();
    }
    assert_eq!(v["stable"], true, "{v}");
    let timing = &v["timing"];
    assert_eq!(timing["steps"], 2000, "{v}");
    for key in ["p50_us", "p99_us", "p999_us", "max_us"] {
        assert!(timing["lateness"][key].as_f64().is_some_and(|x| x >= 0.0), "{key}: {v}");
    }
    assert!(timing["deadline_misses"].as_u64().unwrap() < 200, "more than 10 % missed: {v}");
    assert!(v["sim_seconds"].as_f64().unwrap() == 2.0);
    let recording = haptic_logger::read::Recording::open(&path).unwrap();
    assert_eq!(recording.topic("/timing").count(), 2000);
    assert!(recording.energy_audit().matches);
}

#[test]
fn a_stalled_ve_never_stalls_the_haptic_loop() {
    let _one = real_time();
    // each VE update takes 80 ms, longer than its 50 ms period
    let v = json(&["run", "--realtime", "--duration", "2", "--ve-cost-ms", "80", "--no-record", "--json"]);
    let timing = &v["timing"];
    assert_eq!(timing["steps"], 2000, "{v}");
    assert!(timing["ve_stalls"].as_u64().unwrap() > 5, "{v}");
    // a loop that waited for the VE would miss most steps (80 ms of every 50)
    assert!(timing["deadline_misses"].as_u64().unwrap() < 1000, "{v}");
    assert!(
        v["device_energy_min_j"].as_f64().unwrap() >= -1e-9,
        "the hold's credit hands out no energy: {v}"
    );
}

#[test]
fn a_realtime_fault_exits_1_with_the_motor_disabled_and_its_timing_reported() {
    let _one = real_time();
    let out = haptic(&[
        "run",
        "--realtime",
        "--duration",
        "2",
        "--inject-fault",
        "motor@0.5",
        "--no-record",
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("motor driver fault") && stderr.contains("motor disabled"), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // the steps before the fault, timed
    assert_eq!(v["timing"]["steps"], 500, "{v}");
    assert!(v["timing"]["lateness"]["p99_us"].as_f64().is_some(), "{v}");
}

/// What the haptic thread asked the OS for is reported; what it could not have is a warning,
/// and the run goes on. (A CPU that does not exist is refused whatever the privileges: as a
/// flag before the run, from a configuration file by the system, with a warning.)
#[test]
fn real_time_scheduling_is_reported_and_a_refusal_is_only_a_warning() {
    let _one = real_time();
    let flag = haptic(&["run", "--realtime", "--duration", "0.5", "--cpu", "100000", "--no-record"]);
    let said = String::from_utf8_lossy(&flag.stderr);
    assert_eq!(flag.status.code(), Some(2), "{said}");
    assert!(said.starts_with("error: --cpu 100000: this process may run on CPUs "), "{said}");
    let config = temp_file("cpu-100000.toml", "cpu = 100000\n");
    let out = haptic(&[
        "run",
        "--config",
        config.to_str().unwrap(),
        "--realtime",
        "--duration",
        "0.5",
        "--no-record",
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.starts_with(
            "warning: CPU pinning: the CPU asked for is not one this process may run on (its CPUs: "
        ) && stderr.trim_end().lines().count() == 1,
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let scheduling = &v["timing"]["scheduling"];
    assert!(scheduling["cpu"]["refused"]["errno"].as_i64().is_some(), "{v}");
    // the priority and the memory lock are granted or refused, never forgotten
    for key in ["fifo_priority", "memory_lock"] {
        assert!(
            scheduling[key].get("granted").is_some() || scheduling[key].get("refused").is_some(),
            "{key}: {v}"
        );
    }
    let plain = json(&[
        "run",
        "--realtime",
        "--duration",
        "0.5",
        "--rt-priority",
        "0",
        "--cpu",
        "none",
        "--no-record",
        "--json",
    ]);
    for key in ["fifo_priority", "cpu", "memory_lock"] {
        assert_eq!(plain["timing"]["scheduling"][key], "not_asked", "{key}: {plain}");
    }
}

/// A stop ends a real-time run promptly whatever the VE thread is doing: here it is inside a
/// 10-s emulated update when the run ends by itself, and when SIGTERM arrives.
#[test]
fn a_stop_ends_the_run_while_the_ve_is_busy() {
    let _one = real_time();
    let started = std::time::Instant::now();
    let out = haptic(&[
        "run",
        "--realtime",
        "--duration",
        "0.5",
        "--ve-cost-ms",
        "10000",
        "--no-record",
        "--rt-priority",
        "0",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(started.elapsed().as_secs_f64() < 5.0, "waited for the VE: {:?}", started.elapsed());

    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args([
            "run",
            "--realtime",
            "--duration",
            "60",
            "--ve-cost-ms",
            "10000",
            "--no-record",
            "--rt-priority",
            "0",
        ])
        .current_dir(scratch())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let signalled = std::time::Instant::now();
    let kill = std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143), "{status:?}");
    assert!(signalled.elapsed().as_secs_f64() < 3.0, "SIGTERM took {:?}", signalled.elapsed());
}

/// After a fault or the watchdog, in real time, the handle's motor is off: the summary says
/// what the handle itself reports, not a fixed text.
#[test]
fn a_fault_or_the_watchdog_in_real_time_leaves_the_motor_disabled() {
    let _one = real_time();
    for (extra, says) in [
        (&["--inject-fault", "motor@0.3"][..], "motor driver fault"),
        (&["--inject-fault", "encoder@0.3"], "encoder not responding"),
        (&["--inject-fault", "nan-ve@0.3"], "the VE answered a non-finite value"),
        (&["--watchdog", "2"], "velocity watchdog"),
    ] {
        let mut args =
            vec!["run", "--realtime", "--duration", "1", "--rt-priority", "0", "--no-record", "--json"];
        args.extend_from_slice(extra);
        let out = haptic(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{extra:?}: {stderr}");
        let summary: serde_json::Value =
            serde_json::from_slice(&out.stdout).expect("the summary up to the fault");
        assert!(summary["fault"].as_str().is_some_and(|f| f.contains(says)), "{extra:?}: {summary}");
        assert_eq!(summary["motor_enabled_at_end"], false, "{extra:?}: {summary}");
    }
}
