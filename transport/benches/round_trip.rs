//! Round-trip time of one frame (a 120-byte down message) over loopback UDP and a
//! pseudo-terminal: criterion's mean, and the p50 and p99 of 20 000 trips, printed.

use criterion::{criterion_group, criterion_main, Criterion};
use haptic_driver::scheme::{DownMessage, VeOutput};
use haptic_transport::{SerialTransport, UdpTransport};
use haptic_wire::{Body, Down, Session, Transport};
use std::time::{Duration, Instant};

fn body() -> Body {
    Body::Down(Down {
        echo_ns: 1,
        message: DownMessage::Wave { v: 0.5, emitted_before: 2.0 },
        report: VeOutput::default(),
    })
}

/// Sends a frame from `a`, echoes it back from `b`, and waits for it at `a`.
fn trip<A: Transport, B: Transport>(a: &mut A, b: &mut B, sa: &mut Session, sb: &mut Session) -> Duration {
    let started = Instant::now();
    sa.send(a, body());
    let mut echoed = false;
    while !echoed {
        b.poll(|r| echoed |= r.is_ok());
    }
    sb.send(b, body());
    let mut back = false;
    while !back {
        a.poll(|r| back |= r.is_ok());
    }
    started.elapsed()
}

fn percentiles(name: &str, mut f: impl FnMut() -> Duration) {
    let mut trips: Vec<Duration> = (0..20_000).map(|_| f()).collect();
    trips.sort();
    println!("{name}: p50 {:?}, p99 {:?}", trips[trips.len() / 2], trips[trips.len() * 99 / 100]);
}

fn round_trip(c: &mut Criterion) {
    let mut server = UdpTransport::bind("127.0.0.1:0".parse().unwrap()).unwrap();
    let mut client = UdpTransport::connect(server.local_addr().unwrap()).unwrap();
    server.lock(Some(client.local_addr().unwrap()));
    let (mut sa, mut sb) = (Session::new(1), Session::new(1));
    percentiles("udp loopback", || trip(&mut client, &mut server, &mut sa, &mut sb));
    c.bench_function("round trip, udp loopback", |b| {
        b.iter(|| trip(&mut client, &mut server, &mut sa, &mut sb))
    });
    let (mut board, path) = SerialTransport::pty().unwrap();
    let mut host = SerialTransport::open(&path, 921_600).unwrap();
    percentiles("pseudo-terminal", || trip(&mut host, &mut board, &mut sa, &mut sb));
    c.bench_function("round trip, pseudo-terminal", |b| {
        b.iter(|| trip(&mut host, &mut board, &mut sa, &mut sb))
    });
}

criterion_group!(benches, round_trip);
criterion_main!(benches);
