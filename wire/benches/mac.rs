//! What a key costs per frame: keyed encoding and decoding against unkeyed, for a
//! heartbeat (the shortest frame) and a full telemetry frame (the longest a device streams,
//! at 1 kHz).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use haptic_driver::energy::EnergySample;
use haptic_driver::telemetry::TickSample;
use haptic_wire::codec::{decode_with, encode_with};
use haptic_wire::{Body, End, Frame, Heartbeat, Key, Telemetry, KEY_LEN, MAX_ENCODED, VERSION};

fn frames() -> [(&'static str, Frame); 2] {
    let sample = TickSample {
        wave: Some(haptic_driver::wave::Wave::default()),
        truth: Some(haptic_hal::HandleTruth::default()),
        energy: EnergySample { true_j: Some(0.5), ..EnergySample::default() },
        tick: 123_456,
        time_ns: 123_456_000_000,
        ..TickSample::default()
    };
    [
        (
            "heartbeat",
            Frame {
                version: VERSION,
                conn: 0x9E37_79B9,
                seq: 70_000,
                body: Body::Heartbeat(Heartbeat { sent_ns: 1_000_000_000, echo_ns: 999_000_000 }),
            },
        ),
        (
            "telemetry",
            Frame {
                version: VERSION,
                conn: 0x9E37_79B9,
                seq: 70_000,
                body: Body::Telemetry(Telemetry { sample, lateness_ns: 12_000 }),
            },
        ),
    ]
}

fn mac(c: &mut Criterion) {
    let opener = Key::new(&[0x42; KEY_LEN], End::Opener);
    let acceptor = Key::new(&[0x42; KEY_LEN], End::Acceptor);
    for (name, frame) in frames() {
        // the MAC alone, over the bytes it covers in this frame
        let mut out = [0; MAX_ENCODED];
        let len = encode_with(&frame, None, &mut out).unwrap();
        // (the datagram less its delimiter, COBS code byte and CRC, plus the mark and the end)
        let covered = vec![0x33_u8; len - 2 - 4 + 2];
        c.bench_function(&format!("mac {name} ({} bytes)", covered.len()), |b| {
            b.iter(|| opener.tag(black_box(&covered)))
        });
        for (keyed, key) in [("unkeyed", None), ("keyed", Some(&opener))] {
            let mut out = [0; MAX_ENCODED];
            c.bench_function(&format!("encode {name} {keyed}"), |b| {
                b.iter(|| encode_with(black_box(&frame), key, &mut out).ok())
            });
            let len = encode_with(&frame, key, &mut out).unwrap();
            let receiver = key.map(|_| &acceptor);
            assert_eq!(decode_with(&mut { out }[..len], receiver), Ok(frame));
            c.bench_function(&format!("decode {name} {keyed}"), |b| {
                b.iter(|| {
                    let mut copy = out;
                    decode_with(black_box(&mut copy[..len]), receiver).ok()
                })
            });
        }
    }
}

criterion_group!(benches, mac);
criterion_main!(benches);
