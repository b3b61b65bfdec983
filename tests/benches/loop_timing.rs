//! The real-time haptic loop's timing with the VE on a thread of this process, against the
//! VE across a loopback UDP link (the wire protocol, a `VeService` on another thread), and
//! against the VE on a thread with the live view on (the recording's channels served to a
//! Foxglove WebSocket client that subscribes to every one and reads them): the paper's
//! scheme, 1 kHz, the simulated handle, 5 s each, run twice in turn. The loop is paced by the
//! clock, so it is judged by its lateness percentiles and deadline misses (printed), not by
//! criterion's timings. `cargo bench -p haptic-tests --bench loop_timing`.

use haptic_driver::link::IdealLink;
use haptic_driver::scheme::SchemeKind;
use haptic_driver::scheme::{HapticHalf, SchemeConfig, SchemeVisitor, VeHalf};
use haptic_driver::telemetry::Recorder;
use haptic_hal::clock::MonotonicClock;
use haptic_live::{LiveOutput, LiveParameters};
use haptic_logger::writer::{RecordSink, RecordingOptions, RunInfo};
use haptic_realtime::{RealTimeRunner, TimingStats};
use haptic_remote::{OneAxis, RemoteVe, ServiceEnd, VeService};
use haptic_sim::SimHandle;
use haptic_transport::UdpTransport;
use haptic_ve::Environment as _;
use haptic_ve::VirtualWall;
use haptic_wire::{Body, Frame, Hello, Transport};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

const TICKS: u64 = 5_000;

/// Where the VE is, and who watches.
#[derive(Clone, Copy, PartialEq)]
enum Setup {
    /// On a thread of this process.
    Thread,
    /// Across loopback UDP.
    Udp,
    /// On a thread, with the live view on and one client reading everything.
    Live,
}

struct Run {
    setup: Setup,
}

impl SchemeVisitor for Run {
    type Output = TimingStats;

    fn visit<H, V>(self, mut haptic: H, mut ve: V) -> TimingStats
    where
        H: HapticHalf + Send,
        H::Up: Send,
        H::Down: Send,
        V: VeHalf<Up = H::Up, Down = H::Down> + Send,
    {
        let clock = MonotonicClock::at_first_step();
        let mut handle = SimHandle::builder().initial_angle_rad(1.4).build(&clock);
        let runner = RealTimeRunner::new(1_000_000, TICKS);
        let mut sink = Recorder::with_capacity(TICKS as usize, 200);
        let stop = AtomicBool::new(false);
        let mut link = IdealLink::default();
        match self.setup {
            Setup::Thread => {
                return runner
                    .run(&mut handle, &clock, &mut haptic, &mut ve, &mut link, &mut sink, &stop)
                    .timing
            }
            Setup::Live => {
                let (mut live, client) = live_view();
                let timing = runner
                    .run(
                        &mut handle,
                        &clock,
                        &mut haptic,
                        &mut ve,
                        &mut link,
                        &mut (&mut sink, &mut live),
                        &stop,
                    )
                    .timing;
                live.finish().unwrap();
                let received = client.join().unwrap();
                assert!(received > 500, "the client read {received} messages");
                return timing;
            }
            Setup::Udp => {}
        }
        let mut server = UdpTransport::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        let address = server.local_addr().unwrap();
        std::thread::scope(|scope| {
            scope.spawn(move || {
                // one connection: the hello, then every frame until the haptic side stops
                let (mut service, mut ve) = (None::<VeService<OneAxis<V>>>, Some(ve));
                loop {
                    let mut frames = Vec::new();
                    server.poll_from(|from, r| frames.extend(r.ok().map(|f: Frame| (from, f))));
                    for (from, frame) in frames {
                        if let Some(s) = &mut service {
                            if s.handle(&mut server, frame) == Some(ServiceEnd::Stopped) {
                                return;
                            }
                        } else if let Body::Hello(hello @ Hello { position_rad: Some(_), .. }) = frame.body {
                            server.lock(Some(from));
                            service = ve.take().map(|ve| VeService::accept(ve, &hello, 7, &mut server));
                        }
                    }
                    server.wait(5_000_000);
                }
            });
            let transport = UdpTransport::connect(address).unwrap();
            let hello = Hello {
                nonce: 1,
                scheme: SchemeKind::Wave,
                period_ns: 1_000_000,
                n: 50,
                b: 1.5,
                damping_nms_per_rad: 0.0,
                tuning: haptic_wire::Tuning::DEFAULT,
                downsample: haptic_wire::Downsample::Mean,
                velocity: haptic_wire::Velocity::Backward,
                position_rad: None,
                ticks: 0,
                timeout_ms: 500,
                telemetry_every: 0,
                velocity_limit_rad_s: f64::INFINITY,
                config_len: 0,
                config_crc: 0,
            };
            let connect = |start: f64| {
                RemoteVe::connect(
                    transport,
                    Hello { position_rad: Some(start), ..hello },
                    b"",
                    std::time::Duration::from_secs(2),
                )
            };
            runner.run_remote(&mut handle, &clock, &mut haptic, connect, &mut link, &mut sink, &stop).timing
        })
    }
}

/// The live view on a free loopback port, and a client that subscribes to every channel and
/// reads until the server closes (it returns how many messages it read).
fn live_view() -> (RecordSink<LiveOutput>, std::thread::JoinHandle<u64>) {
    let parameters = Arc::new(LiveParameters::new([]));
    let out =
        LiveOutput::serve("127.0.0.1:0".parse().unwrap(), 1, Arc::new(AtomicBool::new(false)), parameters)
            .unwrap();
    let port = out.address().port();
    let info = RunInfo {
        start_epoch_ns: 1,
        scheme: "wave".into(),
        initial_state: VirtualWall::paper().state(),
        initial_bodies: haptic_ve::PlanarBodies::new(),
        marks_rad: Vec::new(),
        parameters: std::collections::BTreeMap::new(),
        attachments: Vec::new(),
    };
    let options = RecordingOptions {
        drop_when_full: true,
        queue_capacity: 4096,
        step_decimation: 10,
        ..RecordingOptions::default()
    };
    let sink = RecordSink::spawn(out, "ws://bench".into(), info, options).unwrap();
    let client = std::thread::spawn(move || {
        use tungstenite::client::IntoClientRequest;
        let mut request = format!("ws://127.0.0.1:{port}").into_client_request().unwrap();
        request.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        let stream = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
        let (mut socket, _) = tungstenite::client(request, stream).unwrap();
        let mut received = 0;
        while let Ok(message) = socket.read() {
            if let tungstenite::Message::Text(text) = message {
                let value: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
                if value["op"] == "advertise" {
                    let subscriptions: Vec<_> = value["channels"]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .enumerate()
                        .map(|(i, c)| serde_json::json!({ "id": i, "channelId": c["id"] }))
                        .collect();
                    let subscribe = serde_json::json!({ "op": "subscribe", "subscriptions": subscriptions });
                    socket.send(tungstenite::Message::Text(subscribe.to_string().into())).unwrap();
                }
            } else {
                received += 1;
            }
        }
        received
    });
    (sink, client)
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo test --benches` asks for the list of benchmarks
    }
    let scheme = SchemeConfig::paper();
    println!("{:<22}{:>10}{:>10}{:>10}{:>8}", "VE", "p50 µs", "p99 µs", "max µs", "misses");
    for round in 0..2 {
        for setup in [Setup::Thread, Setup::Udp, Setup::Live] {
            let t = scheme.build(VirtualWall::paper(), Run { setup });
            let name = match setup {
                Setup::Thread => "thread, same process",
                Setup::Udp => "over loopback UDP",
                Setup::Live => "thread, live view on",
            };
            println!(
                "{:<22}{:>10.1}{:>10.1}{:>10.1}{:>8}  (round {})",
                name,
                t.lateness.p50_us,
                t.lateness.p99_us,
                t.lateness.max_us,
                t.deadline_misses,
                round + 1
            );
        }
    }
}
