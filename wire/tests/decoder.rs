//! The decoder against random and mutated bytes: it never panics, never allocates, and
//! takes a valid frame after any garbage.

use haptic_driver::energy::EnergySample;
use haptic_driver::link::{Bytes, Refusal, REASON_LEN};
use haptic_driver::scheme::{DownMessage, SchemeKind, VeOutput};
use haptic_driver::telemetry::TickSample;
use haptic_driver::wave::Wave;
use haptic_hal::HandleTruth;
use haptic_ve::EnvironmentState;
use haptic_wire::*;
use proptest::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts this thread's allocations.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// The largest frames of the protocol: every option present.
fn largest() -> [Frame; 5] {
    let energy = EnergySample { true_j: Some(1.0), ..EnergySample::default() };
    let pair = Some(Wave { u: f64::MAX, v: f64::MIN });
    let telemetry = Telemetry {
        sample: TickSample {
            tick: u64::MAX,
            time_ns: u64::MAX,
            wave: pair,
            truth: Some(HandleTruth::default()),
            energy,
            ..TickSample::default()
        },
        lateness_ns: u64::MAX,
    };
    let report = VeOutput {
        wave: pair,
        replayed: u64::MAX,
        tank_j: Some(1.0),
        state: EnvironmentState {
            surface_rad: Some(1.0),
            body_rad: Some(1.0),
            body_velocity_rad_s: Some(1.0),
        },
        ..VeOutput::default()
    };
    let down = Down { echo_ns: u64::MAX, message: DownMessage::Wave { v: 1.0, emitted_before: 2.0 }, report };
    let hello = Hello {
        nonce: u32::MAX,
        scheme: SchemeKind::SingleRate,
        period_ns: u64::MAX,
        n: u32::MAX,
        b: 1.0,
        damping_nms_per_rad: 1.0,
        tuning: haptic_wire::Tuning::DEFAULT,
        downsample: haptic_wire::Downsample::First,
        velocity: haptic_wire::Velocity::AdaptiveWindow { max_window: u32::MAX, noise_rad: 1.0 },
        position_rad: Some(1.0),
        ticks: u64::MAX,
        timeout_ms: u32::MAX,
        telemetry_every: u32::MAX,
        velocity_limit_rad_s: f64::INFINITY,
        config_len: u16::MAX,
        config_crc: u32::MAX,
    };
    let chunk = Config {
        nonce: u32::MAX,
        offset: u16::MAX,
        total: u16::MAX,
        bytes: Bytes::new(&[0xFF; CONFIG_CHUNK]).unwrap(),
    };
    let reason = Refusal::Config { reason: Bytes::new(&[0xFF; REASON_LEN]).unwrap() };
    let frame = |body| Frame { version: VERSION, conn: u32::MAX, seq: u32::MAX, body };
    [
        frame(Body::Telemetry(telemetry)),
        frame(Body::Down(down)),
        frame(Body::Hello(hello)),
        frame(Body::Config(chunk)),
        frame(Body::Refuse(Refuse { nonce: u32::MAX, reason })),
    ]
}

fn encoded(frame: &Frame) -> Vec<u8> {
    let mut out = [0; MAX_ENCODED];
    let len = codec::encode(frame, &mut out).expect("every frame of the protocol fits");
    out[..len].to_vec()
}

#[test]
fn the_largest_frames_fit_and_round_trip() {
    for frame in largest() {
        let mut bytes = encoded(&frame);
        assert!(bytes.len() <= MAX_ENCODED);
        assert_eq!(codec::decode(&mut bytes), Ok(frame));
    }
}

#[test]
fn the_largest_frames_fit_keyed_and_a_keyed_decode_allocates_nothing() {
    let (opener, acceptor) = (Key::new(&[7; KEY_LEN], End::Opener), Key::new(&[7; KEY_LEN], End::Acceptor));
    for frame in largest() {
        let mut out = [0; MAX_ENCODED];
        let len = codec::encode_with(&frame, Some(&opener), &mut out).expect("every frame fits keyed");
        let before = allocations();
        let decoded = codec::decode_with(&mut out[..len], Some(&acceptor));
        assert_eq!(allocations(), before);
        assert_eq!(decoded, Ok(frame));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2_000))]

    #[test]
    fn random_bytes_never_panic_or_allocate(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut copy = bytes.clone();
        let mut decoder = StreamDecoder::new();
        let before = allocations();
        let _ = codec::decode(&mut copy);
        let mut results = 0_u32;
        decoder.feed(&bytes, |_| results += 1);
        prop_assert_eq!(allocations(), before);
        prop_assert!(results as usize <= bytes.len());
    }

    #[test]
    fn a_mutated_frame_is_refused_or_decodes_and_the_next_frame_still_arrives(
        which in 0_usize..5,
        flips in proptest::collection::vec((any::<prop::sample::Index>(), 1_u8..=255), 1..4),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let frame = largest()[which];
        let mut bytes = encoded(&frame);
        let body = bytes.len() - 1;
        for (at, mask) in flips {
            bytes[at.index(body)] ^= mask;
        }
        if truncate {
            bytes.truncate(cut.index(body));
            bytes.push(0);
        }
        // decodes to something, or is refused; a decoded mutation must re-encode (valid)
        if let Ok(decoded) = codec::decode(&mut bytes.clone()) {
            let _ = encoded(&decoded);
        }
        let mut stream = bytes;
        stream.extend(encoded(&frame));
        let mut decoder = StreamDecoder::new();
        let before = allocations();
        let mut last = None;
        decoder.feed(&stream, |r| last = Some(r));
        prop_assert_eq!(allocations(), before);
        prop_assert_eq!(last, Some(Ok(frame)));
    }
}
