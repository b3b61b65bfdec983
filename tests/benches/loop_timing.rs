//! The real-time haptic loop's timing with the VE on a thread of this process against the
//! VE across a loopback UDP link (the wire protocol, a `VeService` on another thread): the
//! paper's scheme, 1 kHz, the simulated handle, 5 s each, run twice in turn. The loop is
//! paced by the clock, so it is judged by its lateness percentiles and deadline misses
//! (printed), not by criterion's timings. `cargo bench -p haptic-tests --bench loop_timing`.

use haptic_driver::link::IdealLink;
use haptic_driver::realtime::{MonotonicClock, RealTimeRunner, TimingStats};
use haptic_driver::remote::{RemoteVe, ServiceEnd, VeService};
use haptic_driver::scheme::{HapticHalf, SchemeConfig, SchemeVisitor, VeHalf};
use haptic_driver::telemetry::Recorder;
use haptic_driver::ve::VirtualWall;
use haptic_sim::SimHandle;
use haptic_transport::UdpTransport;
use haptic_wire::{Body, Frame, Hello, Scheme, Transport};
use std::sync::atomic::AtomicBool;

const TICKS: u64 = 5_000;

struct Run {
    remote: bool,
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
        if !self.remote {
            return runner.run(&mut handle, &clock, &mut haptic, &mut ve, &mut link, &mut sink, &stop).timing;
        }
        let mut server = UdpTransport::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        let address = server.local_addr().unwrap();
        std::thread::scope(|scope| {
            scope.spawn(move || {
                // one connection: the hello, then every frame until the haptic side stops
                let (mut service, mut ve) = (None::<VeService<V>>, Some(ve));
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
                scheme: Scheme::Wave,
                period_ns: 1_000_000,
                n: 50,
                b: 1.5,
                damping_nms_per_rad: 0.0,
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

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo test --benches` asks for the list of benchmarks
    }
    let scheme = SchemeConfig::paper();
    println!("{:<22}{:>10}{:>10}{:>10}{:>8}", "VE", "p50 µs", "p99 µs", "max µs", "misses");
    for round in 0..2 {
        for remote in [false, true] {
            let t = scheme.build(VirtualWall::paper(), Run { remote });
            let name = if remote { "over loopback UDP" } else { "thread, same process" };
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
