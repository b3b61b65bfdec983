//! The worked examples of `docs/wire-protocol.md` against the codec: every byte the document
//! shows (the postcard payload, its CRC-32, the COBS datagram) is what this crate encodes for
//! the frame the example describes, and the datagram decodes back to it. A change of the
//! protocol that does not update the document fails here; then
//! `WIRE_EXAMPLES=print cargo test -p haptic-wire --test worked_examples -- --nocapture`
//! prints the blocks to paste into it.

use haptic_driver::link::Bytes;
use haptic_driver::scheme::{DownMessage, SchemeKind, UpMessage, VeOutput};
use haptic_driver::wave::Wave;
use haptic_ve::EnvironmentState;
use haptic_wire::{codec, config, Body, Config, Down, Frame, Hello, Up};
use haptic_wire::{Downsample, Velocity, Welcome, VERSION};

const DOCUMENT: &str = include_str!("../../docs/wire-protocol.md");

/// The paper's wall, as a haptic side's configuration says it.
const CONFIGURATION: &str = "ve_integration = \"implicit\"\ndrift_compensation = \"off\"\n\n[wall]\nsurface_rad = 1.5707963267948966\nstiffness_nm_per_rad = 100.0\ndamping_nms_per_rad = 0.5\n\n[ve]\nkind = \"wall\"\n";

/// The conversation the document walks through: a configuration chunk and a hello from the
/// haptic side, the VE's welcome, an up message and its answer.
fn examples() -> Vec<(&'static str, Frame)> {
    let text = CONFIGURATION.as_bytes();
    let chunk = config::chunks(text, 7).unwrap().next().unwrap();
    let hello = Hello {
        nonce: 7,
        scheme: SchemeKind::Wave,
        period_ns: 1_000_000,
        n: 50,
        b: 1.5,
        damping_nms_per_rad: 0.0,
        tuning: haptic_wire::Tuning::DEFAULT,
        downsample: Downsample::Mean,
        velocity: Velocity::Backward,
        position_rad: Some(1.375),
        ticks: 0,
        timeout_ms: 500,
        telemetry_every: 0,
        velocity_limit_rad_s: f64::INFINITY,
        config_len: text.len() as u16,
        config_crc: config::checksum(text),
    };
    let welcome = Welcome { nonce: 7, position_rad: 1.375, counts_per_rev: 0, torque_limit_nm: 0.0 };
    let up = Up {
        tick: 49,
        sent_ns: 49_000_000,
        message: UpMessage::Wave { u: 0.25, seq: 0, sum: 0.25, position_rad: 1.5 },
    };
    let report = VeOutput {
        position_rad: 1.5,
        velocity_rad_s: 0.125,
        force_nm: 0.0,
        penetration_rad: 0.0,
        wave: Some(Wave { u: 0.25, v: 0.25 }),
        work_j: 0.0,
        replayed: 0,
        stored_j: 0.0,
        stored_before_j: 0.0,
        tank_j: None,
        correction_rad: 0.0,
        state: EnvironmentState { surface_rad: Some(1.5), ..EnvironmentState::default() },
        bodies: haptic_ve::PlanarBodies::new(),
        tuned: None,
    };
    let down =
        Down { echo_ns: 49_000_000, message: DownMessage::Wave { v: 0.25, emitted_before: 0.0 }, report };
    let frame = |conn, seq, body| Frame { version: VERSION, conn, seq, body };
    vec![
        ("config", frame(0, 0, Body::Config(Config { bytes: Bytes::new(text).unwrap(), ..chunk }))),
        ("hello", frame(0, 1, Body::Hello(hello))),
        ("welcome", frame(4660, 0, Body::Welcome(welcome))),
        ("up", frame(4660, 0, Body::Up(up))),
        ("down", frame(4660, 1, Body::Down(down))),
    ]
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect::<Vec<_>>().join(" ")
}

/// What the document must show for `name`: its three lines, the bytes wrapped at 24.
fn block(name: &str, frame: &Frame) -> String {
    let mut payload = [0; 512];
    let payload = postcard::to_slice(frame, &mut payload).unwrap().to_vec();
    let crc = crc32fast::hash(&payload).to_le_bytes();
    let mut datagram = [0; haptic_wire::MAX_ENCODED];
    let len = codec::encode(frame, &mut datagram).unwrap();
    let wrap = |label: &str, bytes: &[u8]| {
        let lines: Vec<String> = bytes.chunks(24).map(hex).collect();
        format!("{label:<9}{}", lines.join(&format!("\n{:9}", "")))
    };
    format!(
        "example {name}\n{}\n{}\n{}",
        wrap("payload", &payload),
        wrap("crc32", &crc),
        wrap("datagram", &datagram[..len])
    )
}

#[test]
fn the_documents_worked_examples_are_what_the_codec_encodes() {
    if std::env::var("WIRE_EXAMPLES").is_ok_and(|v| v == "print") {
        for (name, frame) in examples() {
            println!("```text\n{}\n```\n", block(name, &frame));
        }
    }
    for (name, frame) in examples() {
        let expected = block(name, &frame);
        assert!(
            DOCUMENT.contains(&expected),
            "docs/wire-protocol.md does not hold the bytes of example {name}; they are:\n\n{expected}\n"
        );
        // and those bytes decode to the frame
        let mut datagram = [0; haptic_wire::MAX_ENCODED];
        let len = codec::encode(&frame, &mut datagram).unwrap();
        assert_eq!(codec::decode(&mut datagram[..len]), Ok(frame), "example {name}");
    }
}

#[test]
fn the_documents_configuration_example_is_the_one_sent() {
    assert!(DOCUMENT.contains(&format!("```toml\n{CONFIGURATION}```")), "the configuration text");
}
