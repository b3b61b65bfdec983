//! The halves in separate processes over real transports (loopback UDP and pseudo-terminals
//! only, each test bounded in time): a VE served by `haptic serve-ve` or by the Python
//! example, a device run by `haptic device`, peers killed mid-run, hellos refused.

mod common;

use common::{
    a_vanished_peer_ends_the_run, assert_one_error, haptic, judged_on_time, real_time, scratch, summary, Peer,
};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Stable, passive (the true device energy never below −1 mJ), felt stiffness near the
/// in-process run's 36–38 N·m/rad.
fn stable_and_passive(summary: &serde_json::Value) -> Result<(), String> {
    if summary["verdict"] != "stable" {
        return Err(format!("verdict {}", summary["verdict"]));
    }
    let minimum = summary["device_energy_true_min_j"].as_f64().unwrap();
    if minimum <= -1e-3 {
        return Err(format!("device energy minimum {minimum} J"));
    }
    match summary["felt_stiffness_nm_per_rad"].as_f64() {
        Some(felt) if (25.0..50.0).contains(&felt) => Ok(()),
        felt => Err(format!("felt stiffness {felt:?}")),
    }
}

/// [`stable_and_passive`], and the recording's audit matching the run.
fn assert_stable_and_passive(summary: &serde_json::Value, recording: &std::path::Path) {
    if let Err(why) = stable_and_passive(summary) {
        panic!("{why}: {summary:#}");
    }
    let inspected = haptic(&["inspect", recording.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&inspected.stdout);
    assert!(inspected.status.success() && text.contains("matches the run's report"), "{text}");
    assert!(text.contains("judged from the recording: stable"), "{text}");
}

/// A recorded real-time run of `seconds` against the VE `ve` gives (its address, and the
/// peer if it is one), the haptic loop at its default real-time priority, checked stable and
/// passive (a run that was not and missed deadlines is tried again, against a fresh `ve()`);
/// its summary and its VE.
fn stable_run_against<T>(
    mut ve: impl FnMut() -> (String, T),
    name: &str,
    seconds: u32,
) -> (serde_json::Value, T) {
    let out = scratch().join(format!("{name}.mcap"));
    let attempt = || {
        let (address, peer) = ve();
        let run = haptic(&[
            "run",
            "--ve-at",
            &address,
            "--duration",
            &seconds.to_string(),
            "--json",
            "--out",
            out.to_str().unwrap(),
        ]);
        (summary(&run), peer)
    };
    let (s, peer) = judged_on_time(attempt, stable_and_passive);
    assert_stable_and_passive(&s, &out);
    (s, peer)
}

/// A `haptic serve-ve` for one connection over loopback UDP: its address, and it.
fn serve_ve_once() -> (String, Peer) {
    let ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0", "--once"]);
    (ve.address.clone(), ve)
}

#[test]
fn a_five_second_run_against_serve_ve_over_udp_is_stable_and_passive() {
    let _one = real_time();
    let (s, ve) = stable_run_against(serve_ve_once, "wire-serve-ve", 5);
    let link = &s["timing"]["link"];
    // 100 up messages, each answered (heartbeats besides, as timing goes)
    assert!(link["sent"].as_u64().unwrap() >= 100 && link["received"].as_u64().unwrap() >= 100, "{link}");
    assert_eq!((link["lost"].as_u64(), link["invalid"].as_u64()), (Some(0), Some(0)));
    assert!(link["round_trip"]["p50_us"].as_f64().unwrap() > 0.0);
    let (status, said) = ve.wait(Duration::from_secs(5));
    assert_eq!(status, Some(0), "{said}");
    assert!(said.contains("100 VE updates; the haptic side stopped"), "{said}");
}

#[test]
fn the_python_ve_renders_the_wall_as_well() {
    let _one = real_time();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/python_ve.py");
    let python_ve = || {
        let ve = Peer::start("python3", &[script, "--udp", "127.0.0.1:0", "--once"]);
        (ve.address.clone(), ve)
    };
    let (_, ve) = stable_run_against(python_ve, "wire-python", 5);
    let (status, said) = ve.wait(Duration::from_secs(5));
    assert_eq!(status, Some(0), "{said}");
}

/// A device run over `how` ("udp" or "serial"), recorded, inspected, stable.
fn device_run(how: &str) {
    let _one = real_time();
    let link = if how == "udp" { ["--udp", "127.0.0.1:0"] } else { ["--serial", "pty"] };
    let out = scratch().join(format!("wire-device-{how}.mcap"));
    let attempt = || {
        let device = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["device", link[0], link[1], "--once"]);
        let run = haptic(&[
            "run",
            "--backend",
            &device.address,
            "--duration",
            "4",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ]);
        (summary(&run), device)
    };
    let (s, device) = judged_on_time(attempt, stable_and_passive);
    assert_stable_and_passive(&s, &out);
    assert!((s["sim_seconds"].as_f64().unwrap() - 4.0).abs() < 1e-9, "every step recorded: {s:#}");
    assert_eq!(s["motor_enabled_at_end"], false);
    let figure = scratch().join(format!("wire-device-{how}.png"));
    let plotted = haptic(&["plot", "--output", figure.to_str().unwrap(), out.to_str().unwrap()]);
    assert!(plotted.status.success() && figure.exists(), "{}", String::from_utf8_lossy(&plotted.stderr));
    // every step's telemetry arrived, the first ones (sent right behind the welcome) too
    let timing = &s["timing"];
    assert_eq!(
        (timing["steps"].as_u64(), timing["from_device"].as_bool()),
        (Some(4000), Some(true)),
        "{timing}"
    );
    assert_eq!(
        (timing["link"]["lost"].as_u64(), timing["link"]["invalid"].as_u64()),
        (Some(0), Some(0)),
        "{timing}"
    );
    let (status, said) = device.wait(Duration::from_secs(5));
    assert_eq!(status, Some(0), "{said}");
    assert!(said.contains("4000 steps, finished; motor disabled"), "{said}");
}

#[test]
fn a_device_over_udp_is_recorded_inspected_and_stable() {
    device_run("udp");
}

#[test]
fn a_device_over_a_pseudo_terminal_is_recorded_inspected_and_stable() {
    device_run("serial");
}

#[test]
fn a_device_runs_the_scheme_parameters_the_hosts_hello_carries() {
    let _one = real_time();
    // one file at both ends; pspm's coupling spring: the device's own default (1000 N·m/rad)
    // runs the handle 28.8 rad through the wall in 2 s, the file's 30 N·m/rad holds it at 0.16
    let config = scratch().join("wire-pspm.toml");
    std::fs::write(&config, "scheme = \"pspm\"\ncoupling_nm_per_rad = 30.0\nduration_s = 2.0\n").unwrap();
    let run = ["run", "--config", config.to_str().unwrap(), "--no-record", "--json"];
    let penetration = |s: &serde_json::Value| s["max_penetration_rad"].as_f64().unwrap();
    let here = penetration(&summary(&haptic(&run)));
    let device = Peer::start(
        env!("CARGO_BIN_EXE_haptic"),
        &["device", "--udp", "127.0.0.1:0", "--once", "--config", config.to_str().unwrap()],
    );
    let warned = device.said.lock().unwrap().clone();
    assert!(
        warned.contains(
            "device: scheme, coupling_nm_per_rad, duration_s in the configuration file are the host's"
        ),
        "{warned}"
    );
    let there = summary(&haptic(&[&run[..], &["--backend", &device.address]].concat()));
    assert_eq!(there["timing"]["from_device"], true, "{there:#}");
    assert!((0.1..0.3).contains(&here), "{here} rad here");
    let there = penetration(&there);
    // the device's default coupling would go 28.8 rad deep: within half of the virtual-time
    // run tells the two apart by 100×, and holds on a loaded machine, where the device's
    // real-time run has gone 0.17–0.19 rad deep against 0.159 here (20 % was too tight)
    assert!((there - here).abs() < 0.5 * here, "{there} rad on the device, {here} rad here");
}

#[test]
fn decimated_telemetry_is_said_in_the_recording_and_not_audited_as_if_it_were_every_step() {
    let _one = real_time();
    let device = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["device", "--udp", "127.0.0.1:0", "--once"]);
    let out = scratch().join("wire-decimated.mcap");
    let run = haptic(&[
        "run",
        "--backend",
        &device.address,
        "--duration",
        "3",
        "--telemetry-every",
        "10",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let s = summary(&run);
    assert_eq!(s["verdict"], "stable", "{s:#}");
    assert_eq!(s["timing"]["steps"].as_u64(), Some(300), "one step in 10");
    let inspected = haptic(&["inspect", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&inspected.stdout);
    assert!(text.contains("not comparable: /handle holds one control step in 10"), "{text}");
    assert!(text.contains("not judged: the recording holds one control step in 10"), "{text}");
    let json = haptic(&["inspect", "--json", out.to_str().unwrap()]);
    let value: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(value["steps_per_record"], 10);
    assert_eq!(value["metadata"]["link"]["telemetry_every_steps"], "10", "{:#}", value["metadata"]);
    let (status, said) = device.wait(Duration::from_secs(5));
    assert_eq!(status, Some(0), "{said}");
}

#[test]
fn a_device_that_faults_ends_the_hosts_run_with_its_timing_reported() {
    let _one = real_time();
    let device = Peer::start(
        env!("CARGO_BIN_EXE_haptic"),
        &["device", "--udp", "127.0.0.1:0", "--once", "--inject-fault", "motor@0.5"],
    );
    let run = haptic(&["run", "--backend", &device.address, "--duration", "2", "--no-record", "--json"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("motor driver fault"), "{stderr}");
    let s: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let timing = &s["timing"];
    assert_eq!(timing["from_device"], true, "{s:#}");
    assert!((490..=500).contains(&timing["steps"].as_u64().unwrap()), "the steps before the fault: {timing}");
    assert!(timing["link"]["received"].as_u64().unwrap() >= 490, "{timing}");
    let (status, said) = device.wait(Duration::from_secs(5));
    assert_eq!(status, Some(1), "{said}");
}

/// The run's length is the host's: a fault after the device's own 5-s default is taken, and
/// one after the host's run ends is said not to happen (the run finishes).
#[test]
fn a_devices_fault_is_judged_against_the_hosts_run_length() {
    let _one = real_time();
    let device = Peer::start(
        env!("CARGO_BIN_EXE_haptic"),
        &["device", "--udp", "127.0.0.1:0", "--once", "--inject-fault", "motor@9"],
    );
    let run = haptic(&["run", "--backend", &device.address, "--duration", "1", "--no-record"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let (status, said) = device.wait(Duration::from_secs(5));
    assert_eq!(status, Some(0), "{said}");
    assert!(said.contains("the fault at 9 s will not happen: the host's run lasts 1 s"), "{said}");
}

#[test]
fn a_device_whose_host_vanishes_drops_torque_within_its_timeout() {
    let _one = real_time();
    let device = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["device", "--udp", "127.0.0.1:0", "--once"]);
    let out = scratch().join("wire-host-killed.mcap");
    let mut host = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(["run", "--backend", &device.address, "--duration", "30", "--link-timeout-ms", "150", "--out"])
        .arg(&out)
        .current_dir(scratch())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    host.kill().unwrap();
    let killed = Instant::now();
    let _ = host.wait();
    let (status, said) = device.wait(Duration::from_secs(5));
    let took = killed.elapsed();
    assert_eq!(status, Some(1), "{said}");
    assert!(
        said.contains("heard nothing valid from the host for 150 ms") && said.contains("motor disabled"),
        "{said}"
    );
    // the timeout, the 250-ms linger and process exit; far less than the 30-s run
    assert!(took < Duration::from_secs(2), "the device stopped {took:?} after the host vanished");
}

#[test]
fn a_run_whose_ve_vanishes_stops_safely_and_its_recording_stays_valid() {
    let _one = real_time();
    let mut ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0"]);
    let address = ve.address.clone();
    let run = ["run", "--ve-at", &address, "--duration", "30", "--rt-priority", "0"];
    let says = ["link lost: no valid frame from the peer", "motor disabled"];
    a_vanished_peer_ends_the_run(&run, &mut ve, &scratch().join("wire-ve-killed.mcap"), &says);
}

/// `haptic run --ve-at ADDR` with `flags`, one second: its exit status and stderr, and whether
/// it left a recording.
fn refused_run(address: &str, flags: &[&str]) -> (Option<i32>, String, bool) {
    let out = scratch().join("wire-refused.mcap");
    let _ = std::fs::remove_file(&out);
    let mut args = vec!["run", "--ve-at", address, "--duration", "1", "--rt-priority", "0", "--out"];
    args.push(out.to_str().unwrap());
    args.extend_from_slice(flags);
    let run = haptic(&args);
    (run.status.code(), String::from_utf8_lossy(&run.stderr).into_owned(), out.exists())
}

#[test]
fn a_ve_refuses_what_it_cannot_render_naming_the_key_before_the_motor_starts() {
    let _one = real_time();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/python_ve.py");
    let ve = Peer::start("python3", &[script, "--udp", "127.0.0.1:0"]);
    for (flags, says) in [
        (&["--ve", "detents"][..], "ve.kind = 'detents': this VE renders wall only"),
        (&["--drift-compensation", "tank"][..], "drift_compensation = 'tank:0.15:0.02'"),
        (&["--ve-integration", "explicit"][..], "ve_integration = 'explicit'"),
        (&["--inject-fault", "nan-ve@0.5"][..], "faults: this VE injects none"),
        (&["--scheme", "conventional"][..], "refused: the peer runs the wave scheme"),
    ] {
        let (status, stderr, recorded) = refused_run(&ve.address, flags);
        assert_eq!(status, Some(1), "{flags:?}: {stderr}");
        assert_one_error(&stderr, "one error");
        assert!(stderr.contains(says), "{flags:?}: {stderr}");
        assert!(!recorded, "{flags:?}: a refused run leaves no recording");
    }
}

/// What a run asks for is what the VE renders: a stiffer wall is felt stiffer, and the run's
/// summary says what was rendered.
#[test]
fn serve_ve_renders_the_configuration_the_haptic_side_sends() {
    let _one = real_time();
    let ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0", "--once"]);
    let run = haptic(&[
        "run",
        "--ve-at",
        &ve.address,
        "--stiffness",
        "1000",
        "--duration",
        "3",
        "--no-record",
        "--json",
    ]);
    let s = summary(&run);
    assert_eq!(s["commanded_stiffness_nm_per_rad"], 1000.0);
    // K = 1000 at b = 1.5 feels ~55 N·m/rad; the K = 100 the VE served before felt ~37
    let felt = s["felt_stiffness_nm_per_rad"].as_f64().unwrap();
    assert!(felt > 45.0, "felt {felt} N·m/rad of 1000: {s:#}");
    let (status, said) = ve.wait(Duration::from_secs(5));
    assert_eq!(status, Some(0), "{said}");
    assert!(said.contains("the wall VE (wave scheme, T = 0.001 s, n = 50, b = 1.5)"), "{said}");
}

#[test]
fn a_hello_of_another_version_or_with_a_configuration_the_ve_cannot_read_is_refused() {
    let _one = real_time();
    let ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0"]);
    use haptic_driver::link::Refusal;
    use haptic_driver::scheme::SchemeKind;
    use haptic_wire::{codec, config, Body, Frame, Hello, MAX_ENCODED};
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let text = b"ve_integration = \"implicit\"\ncolor = \"red\"\n";
    let hello = Hello {
        nonce: 9,
        scheme: SchemeKind::Wave,
        period_ns: 1_000_000,
        n: 50,
        b: 1.5,
        damping_nms_per_rad: 0.0,
        tuning: haptic_wire::Tuning::DEFAULT,
        downsample: haptic_wire::Downsample::Mean,
        velocity: haptic_wire::Velocity::Backward,
        position_rad: Some(0.0),
        ticks: 0,
        timeout_ms: 200,
        telemetry_every: 0,
        velocity_limit_rad_s: f64::INFINITY,
        config_len: text.len() as u16,
        config_crc: config::checksum(text),
    };
    let to = ve.address.trim_start_matches("udp:").to_owned();
    let send = |frame: Frame| {
        let mut bytes = [0; MAX_ENCODED];
        let len = codec::encode(&frame, &mut bytes).unwrap();
        socket.send_to(&bytes[..len], &to).unwrap();
    };
    let answer = || {
        let mut reply = [0; 2048];
        let (got, _) = socket.recv_from(&mut reply).expect("a refusal");
        codec::decode(&mut reply[..got]).unwrap().body
    };
    // a hello of a later version: the refusal names this side's
    send(Frame { version: haptic_wire::VERSION + 1, conn: 0, seq: 0, body: Body::Hello(hello) });
    let reply = answer();
    assert!(
        matches!(reply, Body::Refuse(r) if r.reason == Refusal::Version { ours: haptic_wire::VERSION }),
        "{reply:?}"
    );
    // a configuration with a key no VE knows, in its chunk ahead of the hello
    let version = haptic_wire::VERSION;
    for chunk in config::chunks(text, 9).unwrap() {
        send(Frame { version, conn: 0, seq: 0, body: Body::Config(chunk) });
    }
    send(Frame { version, conn: 0, seq: 1, body: Body::Hello(hello) });
    match answer() {
        Body::Refuse(r) => match r.reason {
            Refusal::Config { reason } => assert!(reason.as_str().contains("color"), "{reason:?}"),
            other => panic!("{other:?}"),
        },
        other => panic!("{other:?}"),
    }
}

#[test]
fn wire_flags_that_cannot_work_are_refused_before_anything_starts() {
    for (args, says) in [
        (&["run", "--ve-at", "tcp:1.2.3.4:5"][..], "is not udp:IP:PORT or serial:PATH"),
        (&["run", "--ve-at", "udp:127.0.0.1:9", "--delay-ms", "5"][..], "a wire has its own delay and loss"),
        (&["run", "--backend", "serial:/nonexistent/tty"][..], "cannot open serial port /nonexistent/tty"),
        (&["run", "--backend", "udp:127.0.0.1:9", "--telemetry-every", "0"][..], "telemetry-every = 0"),
        (&["run", "--backend", "udp:127.0.0.1:9", "--ve-at", "udp:127.0.0.1:9"][..], "only one half"),
        (&["device", "--serial", "/nonexistent/tty", "--once"][..], "cannot open serial port"),
        (&["run", "--ve-at", "udp:127.0.0.1:9", "--link-timeout-ms", "0"][..], "link-timeout-ms = 0"),
        (&["run", "--ve-at", "udp:127.0.0.1:9", "--link-timeout-ms", "60001"][..], "link-timeout-ms = 60001"),
        (&["serve-ve", "--udp", "127.0.0.1:0", "--link-timeout-ms", "0"][..], "link-timeout-ms = 0"),
        // what the VE renders is the haptic side's to say
        (&["serve-ve", "--udp", "127.0.0.1:0", "--stiffness", "5"][..], "'--stiffness'"),
        (&["device", "--udp", "127.0.0.1:0", "--max-link-timeout-ms", "0"][..], "max-link-timeout-ms = 0"),
        (&["device", "--udp", "127.0.0.1:0", "--velocity", "foaw"][..], "--velocity is the host's"),
        (&["device", "--udp", "127.0.0.1:0", "--downsample", "first"][..], "--downsample is the host's"),
    ] {
        let out = haptic(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_one_error(&stderr, "one error");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

/// A UDP relay between a haptic side and its VE that, for every answer of the VE, also
/// sends the haptic side a copy of it (a duplicate), the previous answer again (late and
/// reordered), and 50 datagrams of garbage (a flood); returns its address and, when
/// stopped, the counts of duplicates/replays and of garbage sent.
fn hostile_relay(
    ve: std::net::SocketAddr,
) -> (String, Arc<std::sync::atomic::AtomicBool>, std::thread::JoinHandle<(u64, u64)>) {
    use std::sync::atomic::{AtomicBool, Ordering};
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_read_timeout(Some(Duration::from_millis(5))).unwrap();
    let address = format!("udp:{}", socket.local_addr().unwrap());
    let stop = Arc::new(AtomicBool::new(false));
    let stopped = Arc::clone(&stop);
    let relay = std::thread::spawn(move || {
        let (mut haptic_side, mut previous): (Option<std::net::SocketAddr>, Option<Vec<u8>>) = (None, None);
        let (mut repeated, mut garbage, mut seed) = (0_u64, 0_u64, 0x2545_f491_u32);
        let mut buffer = [0; 2048];
        while !stopped.load(Ordering::Relaxed) {
            let Ok((len, from)) = socket.recv_from(&mut buffer) else { continue };
            let datagram = buffer[..len].to_vec();
            if from != ve {
                haptic_side = Some(from);
                let _ = socket.send_to(&datagram, ve);
                continue;
            }
            let Some(to) = haptic_side else { continue };
            let answer = matches!(
                haptic_wire::codec::decode(&mut datagram.clone()),
                Ok(haptic_wire::Frame { body: haptic_wire::Body::Down(_), .. })
            );
            if !answer {
                let _ = socket.send_to(&datagram, to);
                continue;
            }
            for copy in [Some(&datagram), Some(&datagram), previous.as_ref()].into_iter().flatten() {
                let _ = socket.send_to(copy, to);
            }
            repeated += 1 + u64::from(previous.is_some());
            for _ in 0..50 {
                let junk: Vec<u8> = (0..40)
                    .map(|_| {
                        seed ^= seed << 13;
                        seed ^= seed >> 17;
                        seed ^= seed << 5;
                        (seed & 0xff) as u8
                    })
                    .collect();
                let _ = socket.send_to(&junk, to);
                garbage += 1;
            }
            previous = Some(datagram);
        }
        (repeated, garbage)
    });
    (address, stop, relay)
}

#[test]
fn duplicated_replayed_and_flooded_garbage_frames_are_dropped_and_counted_and_the_run_stays_stable() {
    let _one = real_time();
    // three processes on two cores: a run that missed deadlines can be unstable or hand out
    // energy (a torque held through a stall of several ms: the hold term), which is the
    // machine's; such a run is reported and tried again, one that kept time is judged at once
    let out = scratch().join("wire-hostile.mcap");
    let attempt = || {
        let ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0", "--once"]);
        let (relay, stop, counts) = hostile_relay(ve.address.trim_start_matches("udp:").parse().unwrap());
        let run =
            haptic(&["run", "--ve-at", &relay, "--duration", "5", "--json", "--out", out.to_str().unwrap()]);
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        let (repeated, garbage) = counts.join().unwrap();
        (summary(&run), (ve, repeated, garbage))
    };
    let (s, (ve, repeated, garbage)) = judged_on_time(attempt, stable_and_passive);
    assert_stable_and_passive(&s, &out);
    let link = &s["timing"]["link"];
    let count = |k: &str| link[k].as_u64().unwrap();
    // loopback loses nothing; each garbage datagram is one invalid frame (a random 40 bytes
    // with a valid CRC-32 is a one-in-four-billion event)
    // (the batch after the last answer may arrive after the run's last poll)
    assert!((garbage - 50..=garbage).contains(&count("invalid")), "{garbage} sent: {link}");
    assert!(garbage >= 5_000, "50 per answer: {garbage}");
    // every copy and replay dropped as stale (those of the last answer perhaps not taken)
    assert!((repeated - 2..=repeated).contains(&count("reordered")), "{repeated} sent: {link}");
    assert_eq!(count("lost"), 0, "{link}");
    let (status, said) = ve.wait(Duration::from_secs(5));
    assert_eq!(status, Some(0), "{said}");
}

/// Sends `signal` (`STOP`, `CONT`, `KILL`) to `child`.
fn signal(child: &Child, signal: &str) {
    let status = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status().unwrap();
    assert!(status.success());
}

/// A recorded run against a fresh `serve-ve` whose process is stopped (SIGSTOP) 1.5 s into the
/// run for `pause`, then continued: the run's exit status, stderr, summary (if it printed
/// one), its recording, and the time from the pause to the run's exit.
fn run_with_the_ve_paused(
    name: &str,
    pause: Duration,
) -> (Option<i32>, String, serde_json::Value, std::path::PathBuf, Duration) {
    let mut ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0"]);
    let out = scratch().join(format!("{name}.mcap"));
    let run = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(["run", "--ve-at", &ve.address, "--duration", "4", "--json", "--out"])
        .arg(&out)
        .current_dir(scratch())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut run = run;
    std::thread::sleep(Duration::from_millis(1500));
    signal(&ve.child, "STOP");
    let paused = Instant::now();
    let mut took = None;
    while paused.elapsed() < pause {
        if took.is_none() && run.try_wait().unwrap().is_some() {
            took = Some(paused.elapsed());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    signal(&ve.child, "CONT");
    let result = run.wait_with_output().unwrap();
    let took = took.unwrap_or_else(|| paused.elapsed());
    let _ = ve.child.kill();
    let summary = serde_json::from_slice(&result.stdout).unwrap_or_default();
    (result.status.code(), String::from_utf8_lossy(&result.stderr).into_owned(), summary, out, took)
}

/// A VE that pauses for 150 ms costs a few held periods: the run goes on, stable.
#[test]
fn a_ve_paused_for_150_ms_costs_the_run_nothing_but_held_periods() {
    let _one = real_time();
    let (status, stderr, s, _, _) = run_with_the_ve_paused("wire-paused-150ms", Duration::from_millis(150));
    assert_eq!(status, Some(0), "{stderr}");
    assert_eq!(s["verdict"], "stable", "{s:#}");
    let silence = s["timing"]["link"]["longest_silence_ms"].as_f64().unwrap();
    assert!((150.0..500.0).contains(&silence), "the pause was seen: {silence} ms");
    assert!(s["device_energy_true_min_j"].as_f64().unwrap() > -1e-3, "{s:#}");
}

/// A VE that pauses for 2 s ends the run within the default timeout (500 ms) and a period:
/// exit 1, the motor off, the link's figures in the summary, the recording finalized.
#[test]
fn a_ve_paused_for_2_s_ends_the_run_within_its_timeout() {
    let _one = real_time();
    let (status, stderr, s, out, took) = run_with_the_ve_paused("wire-paused-2s", Duration::from_secs(2));
    assert_eq!(status, Some(1), "{stderr}");
    assert!(
        stderr.contains("no valid frame from the peer for 500 ms") && stderr.contains("motor disabled"),
        "{stderr}"
    );
    // the last answer came within a VE period before the pause; the run's exit follows
    assert!(
        took >= Duration::from_millis(400) && took < Duration::from_millis(1500),
        "{took:?} after the pause"
    );
    assert_eq!(s["motor_enabled_at_end"], false, "{s:#}");
    let link = &s["timing"]["link"];
    assert!(link["longest_silence_ms"].as_f64().unwrap() >= 500.0, "{link}");
    assert!(s["fault"].as_str().unwrap().contains("link lost"), "{s:#}");
    let inspected = haptic(&["inspect", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&inspected.stdout);
    assert!(inspected.status.success() && text.contains("matches the run's report"), "{text}");
}

#[test]
fn a_haptic_side_that_restarts_gets_a_new_connection_once_the_old_one_times_out() {
    let _one = real_time();
    let ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0"]);
    let mut first = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(["run", "--ve-at", &ve.address, "--duration", "30", "--rt-priority", "0", "--no-record"])
        .current_dir(scratch())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    first.kill().unwrap();
    let _ = first.wait();
    // at once: the VE is still in the old connection (busy) until its 500-ms timeout
    stable_run_against(|| (ve.address.clone(), ()), "wire-restarted", 3);
    let mut ve = ve;
    let _ = ve.child.kill();
    let said = ve.said.lock().unwrap().clone();
    let connections: Vec<&str> =
        said.lines().filter(|l| l.starts_with("connection ") && l.contains("VE updates")).collect();
    // (a run tried again after missed deadlines is one more connection, ended the same way)
    assert!(connections.len() >= 2, "{said}");
    assert!(connections[0].contains("fell silent (timeout)"), "{said}");
    assert!(connections[1..].iter().all(|c| c.contains("the haptic side stopped")), "{said}");
    let id = |line: &str| line.split_whitespace().nth(1).unwrap().to_owned();
    assert_ne!(id(connections[0]), id(connections[1]), "a new connection id");
}

#[test]
fn a_ve_that_restarts_ignores_the_old_connections_frames_and_the_run_stops() {
    let _one = real_time();
    let mut ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0"]);
    let address = ve.address.clone();
    let run = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(["run", "--ve-at", &address, "--duration", "30", "--rt-priority", "0", "--no-record"])
        .current_dir(scratch())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    ve.child.kill().unwrap();
    let _ = ve.child.wait();
    let port = address.trim_start_matches("udp:");
    let mut restarted = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", port]);
    let result = run.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("link lost"), "{stderr}");
    std::thread::sleep(Duration::from_millis(200));
    let _ = restarted.child.kill();
    let said = restarted.said.lock().unwrap().clone();
    assert!(!said.contains("connection "), "the old connection's frames were not served: {said}");
}
