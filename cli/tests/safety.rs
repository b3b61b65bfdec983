//! The device's safety layer as a user meets it: a VE answer that is finite but absurd ends
//! the run at once with exit 1 and the reason (in process, against a VE across UDP, on
//! `haptic device`), a run that breaches a tightened limit does too, and a limit can be
//! tightened but never loosened.

mod common;
use common::*;

use haptic_wire::{codec, Body, Frame, MAX_ENCODED};
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// A UDP relay that forwards everything between a client and its peer (a VE server, a
/// device) and rewrites every wave answer's `v_r` to `v` (re-encoded, its checksum valid): what a hostile or
/// broken VE sends. Its address, a stop flag, and the count of answers rewritten.
fn rewriting_relay(peer: SocketAddr, v: f64) -> (String, Arc<AtomicBool>, Arc<AtomicU64>) {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_read_timeout(Some(Duration::from_millis(5))).unwrap();
    let address = format!("udp:{}", socket.local_addr().unwrap());
    let (stop, rewritten) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicU64::new(0)));
    let (stopped, count) = (Arc::clone(&stop), Arc::clone(&rewritten));
    std::thread::spawn(move || {
        let mut client = None;
        let mut buffer = [0; 2048];
        while !stopped.load(Ordering::Relaxed) {
            let Ok((len, from)) = socket.recv_from(&mut buffer) else { continue };
            let to = if from == peer {
                let Some(client) = client else { continue };
                client
            } else {
                client = Some(from);
                peer
            };
            // the answers go from the VE to the haptic half, whichever end is which
            let mut datagram = buffer[..len].to_vec();
            if let Ok(mut frame @ Frame { body: Body::Down(_), .. }) = codec::decode(&mut datagram.clone()) {
                if let Body::Down(down) = &mut frame.body {
                    if let haptic_driver::scheme::DownMessage::Wave { v: answer, .. } = &mut down.message {
                        *answer = v;
                        count.fetch_add(1, Ordering::Relaxed);
                    }
                }
                let mut out = [0; MAX_ENCODED];
                let len = codec::encode(&frame, &mut out).unwrap();
                datagram = out[..len].to_vec();
            }
            let _ = socket.send_to(&datagram, to);
        }
    });
    (address, stop, rewritten)
}

/// The `haptic` under test: this build, or `HAPTIC_UNDER_TEST=PATH` (another build, to see
/// what these tests find there).
fn program() -> String {
    std::env::var("HAPTIC_UNDER_TEST").unwrap_or_else(|_| env!("CARGO_BIN_EXE_haptic").into())
}

fn run_json(args: &[&str]) -> (Option<i32>, serde_json::Value, String) {
    let out = std::process::Command::new(program()).args(args).current_dir(scratch()).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let json = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (out.status.code(), json, stderr)
}

/// The run tripped on the wave channel's account within the first VE period that brought an
/// absurd answer: exit 1, the reason said, verdict `tripped`, the motor off, and the device
/// never handed out the energy the answer asked for.
fn assert_tripped_by_the_answer(code: Option<i32>, s: &serde_json::Value, stderr: &str) {
    assert_eq!(code, Some(1), "{stderr}\n{s:#}");
    assert!(stderr.contains("safety trip at control step"), "{stderr}");
    assert!(stderr.contains("wave energy beyond what it was sent"), "{stderr}");
    assert!(stderr.contains("motor disabled"), "{stderr}");
    assert_eq!(s["verdict"], "tripped", "{s:#}");
    assert_eq!(s["motor_enabled_at_end"], false, "{s:#}");
    // the first answer trips the run before its force reaches the motor: no steps beyond the
    // first VE period or two (network jitter), and no energy handed out
    let steps = (s["sim_seconds"].as_f64().unwrap() * 1e3).round() as u64;
    assert!(steps < 200, "tripped at step {steps}");
    assert!(s["device_energy_estimate_min_j"].as_f64().unwrap() > -1e-3, "{s:#}");
}

#[test]
fn an_absurd_but_finite_answer_from_a_ve_across_udp_trips_the_run_at_once() {
    let _one = real_time();
    let ve = Peer::start(&program(), &["serve-ve", "--udp", "127.0.0.1:0", "--once"]);
    let (relay, stop, rewritten) =
        rewriting_relay(ve.address.trim_start_matches("udp:").parse().unwrap(), 1e6);
    let (code, s, stderr) = run_json(&["run", "--ve-at", &relay, "--duration", "3", "--json", "--no-record"]);
    stop.store(true, Ordering::Relaxed);
    assert!(rewritten.load(Ordering::Relaxed) >= 1);
    assert_tripped_by_the_answer(code, &s, &stderr);
    let _ = ve.wait(Duration::from_secs(5));
}

#[test]
fn a_spoofed_answer_of_v_50_trips_a_device_before_it_drives_the_handle() {
    let _one = real_time();
    let device = Peer::start(&program(), &["device", "--udp", "127.0.0.1:0", "--once"]);
    let (relay, stop, _) = rewriting_relay(device.address.trim_start_matches("udp:").parse().unwrap(), 50.0);
    // the relay sits between host and device: it rewrites what the device receives
    let (code, s, stderr) =
        run_json(&["run", "--backend", &relay, "--duration", "3", "--json", "--no-record"]);
    stop.store(true, Ordering::Relaxed);
    let (status, said) = device.wait(Duration::from_secs(5));
    assert_eq!(status, Some(1), "the device's own run failed: {said}");
    assert!(said.contains("safety trip") && said.contains("motor disabled"), "{said}");
    assert_eq!(code, Some(1), "{stderr}\n{s:#}");
    assert!(stderr.contains("safety trip"), "the host says why the device stopped: {stderr}");
}

#[test]
fn a_tightened_limit_trips_a_run_that_breaches_it_and_a_looser_one_is_refused() {
    let tight = temp_file("safety-tight.toml", "[safety]\nvelocity_rad_s = 5.0\n");
    let (code, s, stderr) = run_json(&[
        "run",
        "--config",
        tight.to_str().unwrap(),
        "--scheme",
        "conventional",
        "--json",
        "--no-record",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert_eq!(s["verdict"], "tripped", "{s:#}");
    assert!(stderr.contains("beyond the device's limit of 5 rad/s; motor disabled"), "{stderr}");
    // the same run with the device's own limits is the golden baseline: oscillating, whole
    let (code, s, _) = run_json(&["run", "--scheme", "conventional", "--json", "--no-record"]);
    assert_eq!((code, s["verdict"].as_str()), (Some(0), Some("oscillating")));
    for (table, name) in [
        ("velocity_rad_s = 500.0", "safety.velocity_rad_s"),
        ("energy_budget_j = 1e6", "safety.energy_budget_j"),
        ("channel_budget_j = -1.0", "safety.channel_budget_j"),
        ("sustain_s = 1.0", "safety.sustain_s"),
    ] {
        let loose = temp_file("safety-loose.toml", &format!("[safety]\n{table}\n"));
        assert_bad_input(&["run", "--config", loose.to_str().unwrap(), "--no-record"], name);
    }
}

/// A host running `seconds` of the paper's experiment on the device at `address`.
fn spawn_host(address: &str, seconds: &str) -> std::process::Child {
    std::process::Command::new(program())
        .args(["run", "--backend", address, "--duration", seconds, "--json", "--no-record"])
        .current_dir(scratch())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// The steps a device said its run took (`device run N: S steps, …`).
fn device_steps(said: &str) -> u64 {
    let line = said.lines().find(|l| l.starts_with("device run ")).unwrap_or_else(|| panic!("{said}"));
    let (_, rest) = line.split_once(": ").unwrap();
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn a_device_stopped_for_longer_than_its_link_timeout_stops_its_motor_when_it_resumes() {
    let _one = real_time();
    let device = Peer::start(&program(), &["device", "--udp", "127.0.0.1:0", "--once"]);
    let mut host = spawn_host(&device.address, "8");
    std::thread::sleep(Duration::from_millis(1500));
    // the device's process stalls for twice its 500-ms link timeout, while the host's
    // heartbeats and answers queue up in its socket
    signal_pid(device.child.id(), "STOP");
    std::thread::sleep(Duration::from_millis(1000));
    signal_pid(device.child.id(), "CONT");
    let (status, said) = device.wait(Duration::from_secs(5));
    let _ = host.kill();
    let _ = host.wait();
    assert_eq!(status, Some(1), "{said}");
    assert!(said.contains("heard nothing valid from the host for 500 ms"), "{said}");
    assert!(said.contains("motor disabled"), "{said}");
    // no step ran after the stall: the steps are those of the 1.5 s before it (the device
    // started its clock after the handshake), not the ~1 000 it would have caught up on
    let steps = device_steps(&said);
    assert!(steps <= 1_600, "{steps} steps: the device caught up after the stall\n{said}");
}

#[test]
fn a_host_asking_for_a_link_timeout_beyond_the_devices_maximum_is_refused_with_the_reason() {
    let _one = real_time();
    let device = Peer::start(&program(), &["device", "--udp", "127.0.0.1:0", "--once"]);
    let (code, _, stderr) = run_json(&[
        "run",
        "--backend",
        &device.address,
        "--link-timeout-ms",
        "60000",
        "--json",
        "--no-record",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("timeout"), "the refusal names the timeout: {stderr}");
    let mut device = device;
    let _ = device.child.kill();
    let said = device.said.lock().unwrap().clone();
    assert!(said.contains("refused a hello"), "{said}");
}

#[test]
fn a_device_stopped_for_less_than_its_link_timeout_rides_it_out() {
    let _one = real_time();
    let device = Peer::start(&program(), &["device", "--udp", "127.0.0.1:0", "--once"]);
    let host = spawn_host(&device.address, "3");
    std::thread::sleep(Duration::from_millis(1000));
    // a loaded machine's stall: 150 ms, under the 500-ms timeout on both ends
    signal_pid(device.child.id(), "STOP");
    std::thread::sleep(Duration::from_millis(150));
    signal_pid(device.child.id(), "CONT");
    let out = host.wait_with_output().unwrap();
    let (status, said) = device.wait(Duration::from_secs(5));
    assert_eq!(status, Some(0), "{said}");
    assert!(said.contains("3000 steps, finished; motor disabled"), "{said}");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}
