//! How many frames per second the decoder takes: datagrams one by one, and a byte stream.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use haptic_driver::scheme::{DownMessage, VeOutput};
use haptic_driver::telemetry::TickSample;
use haptic_ve::EnvironmentState;
use haptic_wire::{codec, Body, Down, Frame, StreamDecoder, Telemetry, MAX_ENCODED, VERSION};

fn frames() -> [Frame; 2] {
    let down = Down {
        echo_ns: 1_234_567,
        message: DownMessage::Wave { v: -0.8, emitted_before: 12.5 },
        report: VeOutput {
            state: EnvironmentState { surface_rad: Some(1.57), ..EnvironmentState::default() },
            ..VeOutput::default()
        },
    };
    let sample = TickSample { tick: 4_321, time_ns: 4_321_000_000, angle_rad: 1.5, ..TickSample::default() };
    let telemetry = Telemetry { sample, lateness_ns: 0 };
    let frame = |body| Frame { version: VERSION, conn: 77, seq: 1_000, body };
    [frame(Body::Down(down)), frame(Body::Telemetry(telemetry))]
}

fn decoder(c: &mut Criterion) {
    let mut group = c.benchmark_group("decode");
    group.throughput(Throughput::Elements(1));
    for (name, frame) in ["down", "telemetry"].into_iter().zip(frames()) {
        let mut encoded = [0; MAX_ENCODED];
        let len = codec::encode(&frame, &mut encoded).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut copy = encoded;
                black_box(codec::decode(&mut copy[..len]).ok());
            });
        });
    }
    let mut stream = Vec::new();
    for frame in frames().iter().cycle().take(1_000) {
        let mut encoded = [0; MAX_ENCODED];
        let len = codec::encode(frame, &mut encoded).unwrap();
        stream.extend_from_slice(&encoded[..len]);
    }
    group.throughput(Throughput::Elements(1_000));
    group.bench_function("stream of 1000", |b| {
        let mut decoder = StreamDecoder::new();
        b.iter(|| {
            let mut n = 0;
            decoder.feed(black_box(&stream), |r| n += u32::from(r.is_ok()));
            assert_eq!(n, 1_000);
        });
    });
    group.finish();
}

criterion_group!(benches, decoder);
criterion_main!(benches);
