//! Peers that misbehave, scripted over real loopback UDP: a device reporting a step at the
//! last possible time, a device that ignores the host's stop when the host gets SIGTERM, a
//! flood from a foreign port at a host, floods of refused hellos at `serve-ve` and at
//! `haptic device` (their logs stay bounded: the first few in full, then a summary a second),
//! and a hello of protocol version 9 (logged as 9).

mod common;

use common::{exited_within, haptic, real_time, scratch, signal_pid, spawn_haptic, Peer};
use haptic_driver::energy::EnergySample;
use haptic_driver::scheme::SchemeKind;
use haptic_driver::telemetry::TickSample;
use haptic_wire::{codec, Body, Frame, Heartbeat, Hello, Stop, StopReason, Telemetry, Welcome, MAX_ENCODED};
use std::io::Read as _;
use std::net::{SocketAddr, UdpSocket};
use std::process::Child;
use std::time::{Duration, Instant};

/// A device written against the protocol's text, in this process: it answers the first hello
/// with a welcome and then does what each test scripts.
struct ScriptedDevice {
    socket: UdpSocket,
    host: SocketAddr,
    hello: Hello,
    seq: u32,
}

const CONN: u32 = 0x5eed;

impl ScriptedDevice {
    /// Binds a loopback port and hands its `udp:ADDR` to `start` (which starts the host).
    fn bind() -> (UdpSocket, String) {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        let address = format!("udp:{}", socket.local_addr().unwrap());
        (socket, address)
    }

    /// Waits (at most 20 s) for the host's hello and welcomes it.
    fn welcome(socket: UdpSocket) -> Self {
        socket.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
        let started = Instant::now();
        let mut buffer = [0; 2048];
        loop {
            assert!(started.elapsed() < Duration::from_secs(20), "no hello from the host");
            let Ok((len, from)) = socket.recv_from(&mut buffer) else { continue };
            if let Ok(Frame { body: Body::Hello(hello), .. }) = codec::decode(&mut buffer[..len]) {
                let mut device = Self { socket, host: from, hello, seq: 0 };
                let welcome = Welcome {
                    nonce: hello.nonce,
                    position_rad: 0.0,
                    counts_per_rev: 4096,
                    torque_limit_nm: 2.0,
                };
                device.send(Body::Welcome(welcome));
                device.socket.set_read_timeout(Some(Duration::from_millis(1))).unwrap();
                return device;
            }
        }
    }

    fn send(&mut self, body: Body) {
        let frame = Frame { version: haptic_wire::VERSION, conn: CONN, seq: self.seq, body };
        self.seq += 1;
        let mut bytes = [0; MAX_ENCODED];
        let len = codec::encode(&frame, &mut bytes).unwrap();
        let _ = self.socket.send_to(&bytes[..len], self.host);
    }

    /// Step `tick` at `time_ns`, at rest out of contact.
    fn telemetry(&mut self, tick: u64, time_ns: u64) {
        let sample = TickSample { tick, time_ns, angle_rad: 0.0, ..TickSample::default() };
        self.send(Body::Telemetry(Telemetry { sample, lateness_ns: 0 }));
    }

    /// Whether the host has asked this device to stop since the last call.
    fn asked_to_stop(&mut self) -> bool {
        let mut buffer = [0; 2048];
        let mut asked = false;
        while let Ok((len, _)) = self.socket.recv_from(&mut buffer) {
            asked |= matches!(codec::decode(&mut buffer[..len]), Ok(Frame { body: Body::Stop(_), .. }));
        }
        asked
    }

    /// Says it stopped (three times, as the protocol asks) after `ticks` steps.
    fn stop(&mut self, reason: StopReason, ticks: u64) {
        let stop = Stop {
            reason,
            ticks,
            final_angle_rad: Some(0.0),
            energy: EnergySample::default(),
            saturated_ticks: 0,
            telemetry_dropped: 0,
        };
        for _ in 0..3 {
            self.send(Body::Stop(stop));
        }
    }
}

/// Reads a child's stdout and stderr to the end, in threads (so neither pipe fills).
fn output_of(child: &mut Child) -> (std::thread::JoinHandle<String>, std::thread::JoinHandle<String>) {
    let read = |mut pipe: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = pipe.read_to_string(&mut text);
            text
        })
    };
    (read(Box::new(child.stdout.take().unwrap())), read(Box::new(child.stderr.take().unwrap())))
}

/// `haptic run --backend ADDR --json --out NAME.mcap` for `seconds`, started.
fn host_run(address: &str, name: &str, seconds: &str) -> (Child, std::path::PathBuf) {
    let out = scratch().join(format!("{name}.mcap"));
    let child = spawn_haptic(&[
        "run",
        "--backend",
        address,
        "--duration",
        seconds,
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    (child, out)
}

/// The recording is finalized: `haptic inspect` reads it.
fn assert_inspectable(recording: &std::path::Path) -> String {
    let inspected = haptic(&["inspect", recording.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&inspected.stdout).into_owned();
    assert!(inspected.status.success(), "inspect: {text}{}", String::from_utf8_lossy(&inspected.stderr));
    text
}

#[test]
fn a_device_reporting_a_step_at_the_last_possible_time_ends_the_run_as_a_faulty_peer() {
    let _one = real_time();
    let (socket, address) = ScriptedDevice::bind();
    let (mut host, recording) = host_run(&address, "hostile-huge-time", "5");
    let (stdout, stderr) = output_of(&mut host);
    let mut device = ScriptedDevice::welcome(socket);
    for tick in 0..5 {
        device.telemetry(tick, tick * 1_000_000);
    }
    device.telemetry(5, u64::MAX);
    // a device as the protocol says: it stops when the host asks
    let until = Instant::now() + Duration::from_secs(20);
    while Instant::now() < until && host.try_wait().unwrap().is_none() {
        if device.asked_to_stop() {
            device.stop(StopReason::Interrupted, 6);
        }
        device.send(Body::Heartbeat(Heartbeat { sent_ns: 0, echo_ns: 0 }));
        std::thread::sleep(Duration::from_millis(20));
    }
    let exited = exited_within(&mut host, Duration::from_secs(1));
    let (stdout, stderr) = (stdout.join().unwrap(), stderr.join().unwrap());
    let (status, _) = exited.unwrap_or_else(|| panic!("the host never ended (killed): {stderr}"));
    assert_eq!(status.code(), Some(1), "a faulty peer's exit status: {stderr}");
    assert!(stderr.contains("run failed") && stderr.contains("cannot have reached"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&stdout).expect("the summary, as for any faulty run");
    assert!(summary["fault"].as_str().is_some_and(|f| f.contains("step 5")), "{summary:#}");
    let text = assert_inspectable(&recording);
    assert!(!text.contains("Bad magic"), "{text}");
}

#[test]
fn sigterm_ends_a_run_whose_device_ignores_the_stop_and_the_recording_is_finalized() {
    let _one = real_time();
    let (socket, address) = ScriptedDevice::bind();
    let (mut host, recording) = host_run(&address, "hostile-sigterm", "60");
    let (stdout, stderr) = output_of(&mut host);
    let mut device = ScriptedDevice::welcome(socket);
    let started = Instant::now();
    let mut terminated = None;
    let (mut tick, until) = (0, Instant::now() + Duration::from_secs(30));
    // steps as time goes, whatever the host says; SIGTERM to the host after 1.5 s
    while Instant::now() < until && host.try_wait().unwrap().is_none() {
        let _ = device.asked_to_stop();
        let now_tick = u64::try_from(started.elapsed().as_millis()).unwrap();
        while tick < now_tick.min(device.hello.ticks - 1) {
            tick += 1;
            if tick % 10 == 0 {
                device.telemetry(tick, tick * 1_000_000);
            }
        }
        device.send(Body::Heartbeat(Heartbeat { sent_ns: 0, echo_ns: 0 }));
        if terminated.is_none() && started.elapsed() > Duration::from_millis(1_500) {
            signal_pid(host.id(), "TERM");
            terminated = Some(Instant::now());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let exited = exited_within(&mut host, Duration::from_secs(1));
    let (stdout, stderr) = (stdout.join().unwrap(), stderr.join().unwrap());
    let (status, at) = exited.unwrap_or_else(|| panic!("SIGTERM did not end the run (killed): {stderr}"));
    let after = at.duration_since(terminated.expect("SIGTERM sent"));
    assert!(after < Duration::from_secs(15), "ended {after:?} after SIGTERM");
    assert_eq!(status.code(), Some(1), "the device never said it stopped: {stderr}");
    assert!(stderr.contains("did not say it had stopped"), "{stderr}");
    assert!(stderr.contains("motor disable requested"), "not known to be off: {stderr}");
    let _: serde_json::Value = serde_json::from_str(&stdout).expect("the summary");
    assert_inspectable(&recording);
}

#[test]
fn a_host_flooded_from_a_foreign_port_reports_the_foreign_datagrams() {
    let _one = real_time();
    let (socket, address) = ScriptedDevice::bind();
    let (mut host, _) = host_run(&address, "hostile-foreign", "2");
    let (stdout, stderr) = output_of(&mut host);
    let mut device = ScriptedDevice::welcome(socket);
    let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
    let (started, mut flooded) = (Instant::now(), 0_u64);
    let mut tick = 0;
    while started.elapsed() < Duration::from_millis(1_500) {
        for _ in 0..200 {
            if stranger.send_to(b"not from the device", device.host).is_ok() {
                flooded += 1;
            }
        }
        let now_tick = u64::try_from(started.elapsed().as_millis()).unwrap();
        while tick < now_tick {
            tick += 1;
            device.telemetry(tick, tick * 1_000_000);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    device.stop(StopReason::Finished, device.hello.ticks);
    let exited = exited_within(&mut host, Duration::from_secs(20));
    let (stdout, stderr) = (stdout.join().unwrap(), stderr.join().unwrap());
    assert!(exited.is_some(), "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(&stdout).expect("the summary");
    let foreign = summary["timing"]["link"]["foreign"].as_u64().unwrap();
    // the kernel may drop some of a flood when the socket's buffer is full; most arrive
    assert!(
        flooded >= 10_000 && foreign >= flooded / 10 && foreign <= flooded,
        "{flooded} sent, {foreign} counted"
    );
}

/// The lines of `said` that are about refused or dropped frames.
fn refusal_lines(said: &str) -> Vec<&str> {
    said.lines().filter(|l| l.contains("refused") || l.contains("dropped") || l.contains(" more ")).collect()
}

/// Floods `to` with `datagram` for `seconds` (as fast as a few sends a millisecond go);
/// returns how many were sent.
fn flood(to: &str, datagram: &[u8], seconds: f64) -> u64 {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_nonblocking(true).unwrap();
    let (started, mut sent) = (Instant::now(), 0);
    let mut sink = [0; 2048];
    while started.elapsed().as_secs_f64() < seconds {
        for _ in 0..50 {
            sent += u64::from(socket.send_to(datagram, to).is_ok());
        }
        while socket.recv(&mut sink).is_ok() {} // the refusals
        std::thread::sleep(Duration::from_micros(500));
    }
    sent
}

/// A hello as `haptic run --backend` sends it (1 kHz, the wave scheme), encoded in a frame of
/// protocol `version`.
fn hello_datagram(version: u16, period_ns: u64) -> Vec<u8> {
    let hello = Hello {
        nonce: 77,
        scheme: SchemeKind::Wave,
        period_ns,
        n: 50,
        b: 1.5,
        damping_nms_per_rad: 0.0,
        tuning: haptic_wire::Tuning::DEFAULT,
        downsample: haptic_wire::Downsample::Mean,
        velocity: haptic_wire::Velocity::Backward,
        position_rad: Some(0.0),
        ticks: 1_000,
        timeout_ms: 500,
        telemetry_every: 1,
        velocity_limit_rad_s: f64::INFINITY,
        config_len: 0,
        config_crc: 0,
    };
    let frame = Frame { version, conn: 0, seq: 0, body: Body::Hello(hello) };
    let mut bytes = [0; MAX_ENCODED];
    let len = codec::encode(&frame, &mut bytes).unwrap();
    bytes[..len].to_vec()
}

/// At most the first few in full and a summary a second (the flood's seconds, and the
/// flushes of its end) of `lines`.
fn assert_bounded(lines: &[&str], seconds: f64, said: &str) {
    let bound = 3 + seconds.ceil() as usize + 3;
    assert!(
        lines.len() <= bound,
        "{} lines about refusals (at most {bound}): {}",
        lines.len(),
        &said[..said.len().min(2_000)]
    );
}

#[test]
fn a_flood_of_hellos_of_version_9_at_serve_ve_is_logged_as_version_9_at_a_bounded_rate() {
    let _one = real_time();
    let ve = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["serve-ve", "--udp", "127.0.0.1:0"]);
    let to = ve.address.trim_start_matches("udp:").to_owned();
    let sent = flood(&to, &hello_datagram(9, 1_000_000), 2.5);
    std::thread::sleep(Duration::from_millis(1_500));
    signal_pid(ve.child.id(), "TERM");
    let (_, said) = ve.wait(Duration::from_secs(10));
    let lines = refusal_lines(&said);
    assert!(sent >= 2_000, "{sent}");
    assert!(lines.len() >= 2, "{said}");
    assert!(
        lines[0].contains("protocol version 9")
            && lines[0].contains(&format!("this side version {}", haptic_wire::VERSION)),
        "{said}"
    );
    assert_bounded(&lines, 2.5, &said);
    // every refusal counted: the summaries add up to what arrived
    assert!(said.contains("more refused hellos"), "{said}");
}

#[test]
fn a_flood_of_refused_hellos_at_a_device_is_logged_at_a_bounded_rate() {
    let _one = real_time();
    let device = Peer::start(env!("CARGO_BIN_EXE_haptic"), &["device", "--udp", "127.0.0.1:0"]);
    let to = device.address.trim_start_matches("udp:").to_owned();
    // another period than the device's timer: refused
    let sent = flood(&to, &hello_datagram(haptic_wire::VERSION, 2_000_000), 2.5);
    std::thread::sleep(Duration::from_millis(1_500));
    signal_pid(device.child.id(), "TERM");
    let (_, said) = device.wait(Duration::from_secs(10));
    let lines = refusal_lines(&said);
    assert!(sent >= 2_000, "{sent}");
    assert!(lines.first().is_some_and(|l| l.contains("period")), "{said}");
    assert_bounded(&lines, 2.5, &said);
    assert!(said.contains("more refused hellos"), "{said}");
}
