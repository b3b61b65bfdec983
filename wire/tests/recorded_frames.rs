//! Every kind of frame against the bytes it encoded to when this file was written: a change
//! of a type the frames carry (a field moved, a type shared with the controller in place of
//! a mirror, an enum reordered) that changes one byte on the wire fails here. The frames
//! cover every body, every variant of the enums they carry, and `Option`s both ways.
//! `RECORDED_FRAMES=write cargo test -p haptic-wire --test recorded_frames` rewrites the
//! file; do that only with a new protocol version.

use haptic_driver::energy::EnergySample;
use haptic_driver::link::{Bytes, Parameter, Refusal};
use haptic_driver::scheme::{DownMessage, SchemeKind, SchemeState, UpMessage, VeOutput};
use haptic_driver::telemetry::TickSample;
use haptic_driver::wave::Wave;
use haptic_hal::HandleTruth;
use haptic_ve::EnvironmentState;
use haptic_wire::{
    codec, AxesDown, AxesHello, AxesUp, Body, Config, Down, Downsample, Frame, Heartbeat, Hello, Refuse,
    Stop, StopReason, Telemetry, Up, Velocity, Welcome, MAX_ENCODED, VERSION, WIRE_BODIES,
};

const RECORDED: &str = include_str!("recorded_frames.txt");

fn hello(scheme: SchemeKind, downsample: Downsample, velocity: Velocity, position_rad: Option<f64>) -> Body {
    Body::Hello(Hello {
        nonce: 0xdead_beef,
        scheme,
        period_ns: 1_000_000,
        n: 50,
        b: 1.5,
        damping_nms_per_rad: 2.0,
        tuning: haptic_wire::Tuning {
            device_damping_nms_per_rad: 0.25,
            coupling_nm_per_rad: 30.0,
            max_pc_damping_nms_per_rad: 5.0,
            local_stiffness_nm_per_rad: 50.0,
            local_damping_nms_per_rad: 0.125,
        },
        downsample,
        velocity,
        position_rad,
        ticks: 60_000,
        timeout_ms: 500,
        telemetry_every: 1,
        velocity_limit_rad_s: 40.0,
        config_len: 120,
        config_crc: 0x1234_5678,
    })
}

fn report(full: bool) -> VeOutput {
    VeOutput {
        position_rad: 1.5,
        velocity_rad_s: -0.25,
        force_nm: 3.125,
        penetration_rad: 0.0625,
        wave: full.then_some(Wave { u: 0.5, v: -0.75 }),
        work_j: 1e-3,
        replayed: 2,
        stored_j: 0.125,
        stored_before_j: 0.0625,
        tank_j: full.then_some(0.03125),
        correction_rad: -1e-4,
        state: EnvironmentState {
            surface_rad: full.then_some(core::f64::consts::FRAC_PI_2),
            body_rad: full.then_some(1.6),
            body_velocity_rad_s: full.then_some(0.1),
        },
        bodies: haptic_ve::PlanarBodies::new(),
        tuned: None,
    }
}

fn energy(truth: bool) -> EnergySample {
    EnergySample {
        device_j: 0.5,
        estimate_j: 0.4375,
        true_j: truth.then_some(0.46875),
        ve_j: 0.25,
        transform_j: 0.125,
        hold_j: -0.0625,
    }
}

fn telemetry(full: bool, scheme: Option<SchemeState>) -> Body {
    Body::Telemetry(Telemetry {
        sample: TickSample {
            tick: 1234,
            time_ns: 1_234_000_000,
            angle_rad: 1.58,
            velocity_rad_s: 0.01,
            force_nm: -2.5,
            torque_nm: 2.0,
            saturated: full,
            wave: full.then_some(Wave { u: 0.125, v: 0.25 }),
            truth: full.then_some(HandleTruth {
                angle_rad: 1.5800001,
                velocity_rad_s: 0.011,
                hand_torque_nm: 0.5,
                motor_torque_nm: 2.0,
            }),
            energy: energy(full),
            scheme,
        },
        lateness_ns: 12_345,
    })
}

fn stop(reason: StopReason) -> Body {
    Body::Stop(Stop {
        reason,
        ticks: 5000,
        final_angle_rad: Some(1.57),
        energy: energy(true),
        saturated_ticks: 3,
        telemetry_dropped: 1,
    })
}

/// Every kind of frame, named.
fn frames() -> Vec<(String, Frame)> {
    let mut bodies: Vec<(&str, Body)> = vec![
        (
            "hello-wave-mean-backward",
            hello(SchemeKind::Wave, Downsample::Mean, Velocity::Backward, Some(1.375)),
        ),
        (
            "hello-conventional-first-lowpass",
            hello(SchemeKind::Conventional, Downsample::First, Velocity::LowPass { cutoff_hz: 80.0 }, None),
        ),
        (
            "hello-single-rate-foaw",
            hello(
                SchemeKind::SingleRate,
                Downsample::Mean,
                Velocity::AdaptiveWindow { max_window: 16, noise_rad: 1.5e-4 },
                Some(0.0),
            ),
        ),
        (
            "hello-wave-filter-bank-mean-backward",
            hello(SchemeKind::WaveFilterBank, Downsample::Mean, Velocity::Backward, Some(1.5)),
        ),
        (
            "hello-tdpa-antialiasing-backward",
            hello(SchemeKind::Tdpa, Downsample::Lowpass, Velocity::Backward, Some(1.5)),
        ),
        (
            "welcome",
            Body::Welcome(Welcome {
                nonce: 7,
                position_rad: 1.375,
                counts_per_rev: 40_000,
                torque_limit_nm: 2.0,
            }),
        ),
        ("refuse-version", Body::Refuse(Refuse { nonce: 7, reason: Refusal::Version { ours: 2 } })),
        ("refuse-busy", Body::Refuse(Refuse { nonce: 7, reason: Refusal::Busy })),
        (
            "refuse-mismatch",
            Body::Refuse(Refuse {
                nonce: 7,
                reason: Refusal::Mismatch { parameter: Parameter::Ratio, ours: 20.0 },
            }),
        ),
        (
            "refuse-invalid",
            Body::Refuse(Refuse { nonce: 7, reason: Refusal::Invalid { parameter: Parameter::Velocity } }),
        ),
        (
            "refuse-config",
            Body::Refuse(Refuse {
                nonce: 7,
                reason: Refusal::Config { reason: Bytes::truncated("unknown field `kind` at line 3") },
            }),
        ),
        (
            "up-wave",
            Body::Up(Up {
                tick: 49,
                sent_ns: 49_000_000,
                message: UpMessage::Wave { u: 0.25, seq: 0, sum: 0.25, position_rad: 1.5 },
            }),
        ),
        (
            "up-power",
            Body::Up(Up {
                tick: 99,
                sent_ns: 99_000_000,
                message: UpMessage::Power { position_rad: 1.52, velocity_rad_s: -0.5 },
            }),
        ),
        (
            "down-wave-full",
            Body::Down(Down {
                echo_ns: 49_000_000,
                message: DownMessage::Wave { v: 0.25, emitted_before: 0.125 },
                report: report(true),
            }),
        ),
        (
            "down-power-bare",
            Body::Down(Down {
                echo_ns: 99_000_000,
                message: DownMessage::Power { force_nm: 4.5 },
                report: report(false),
            }),
        ),
        ("heartbeat", Body::Heartbeat(Heartbeat { sent_ns: 5_000_000, echo_ns: 4_000_000 })),
        (
            "telemetry-full-tdpa",
            telemetry(true, Some(SchemeState::Tdpa { observer_j: 0.125, damping_nms_per_rad: 2.5 })),
        ),
        ("telemetry-eba", telemetry(false, Some(SchemeState::Eba { consumable_j: 0.5, predicted_j: 0.25 }))),
        (
            "telemetry-pspm",
            telemetry(false, Some(SchemeState::Pspm { reservoir_j: 0.0625, set_position_rad: 1.5 })),
        ),
        (
            "telemetry-filter-bank",
            telemetry(false, Some(SchemeState::FilterBank { local_stored_j: 0.25, engaged: true })),
        ),
        ("telemetry-bare", telemetry(false, None)),
        ("stop-finished", stop(StopReason::Finished)),
        ("stop-interrupted", stop(StopReason::Interrupted)),
        ("stop-link-timeout", stop(StopReason::LinkTimeout { tick: 17 })),
        ("stop-encoder", stop(StopReason::Encoder { tick: 18, kind: 1 })),
        ("stop-motor", stop(StopReason::Motor { tick: 19, kind: 2 })),
        ("stop-non-finite-force", stop(StopReason::NonFiniteForce { tick: 20 })),
        ("stop-non-finite-ve", stop(StopReason::NonFiniteVe { tick: 21 })),
        ("stop-watchdog", stop(StopReason::Watchdog { tick: 22, velocity_rad_s: 41.5 })),
        ("stop-leaving", stop(StopReason::Leaving)),
    ];
    let text = b"[ve]\nkind = \"wall\"\n";
    let chunk = haptic_wire::config::chunks(text, 7).unwrap().next().unwrap();
    bodies.push(("config", Body::Config(Config { ..chunk })));
    let axes_hello = |start| AxesHello {
        nonce: 0xfeed_f00d,
        axes: 2,
        period_ns: 1_000_000,
        n: 50,
        b: 10.0,
        start,
        timeout_ms: 500,
        config_len: 590,
        config_crc: 0x0bad_cafe,
    };
    bodies.push(("axes-hello", Body::AxesHello(axes_hello(Some([0.0, 0.096, 0.0])))));
    bodies.push(("axes-hello-probe", Body::AxesHello(axes_hello(None))));
    bodies.push((
        "axes-up",
        Body::AxesUp(AxesUp {
            tick: 350,
            sent_ns: 350_000_000,
            u: [0.5, -0.25, 0.0],
            seq: 7,
            sum: [3.5, -1.75, 0.0],
            sent_at: [0.001, 0.1, 0.0],
        }),
    ));
    let mut boxes = [[0.0_f32; 5]; WIRE_BODIES];
    boxes[0] = [0.02, 0.12, 0.5, 0.0025, 0.0025];
    boxes[1] = [0.02, 0.125, -0.25, 0.0025, 0.0025];
    bodies.push((
        "axes-down",
        Body::AxesDown(AxesDown {
            echo_ns: 350_000_000,
            v: [-0.5, 0.75, 0.0],
            emitted_before: 12.5,
            work_j: -1e-3,
            finite: true,
            body_count: 2,
            bodies: boxes,
        }),
    ));
    bodies.push((
        "refuse-mismatch-axes",
        Body::Refuse(Refuse {
            nonce: 9,
            reason: Refusal::Mismatch { parameter: Parameter::Axes, ours: 1.0 },
        }),
    ));
    bodies.push((
        "refuse-invalid-local-damping",
        Body::Refuse(Refuse { nonce: 10, reason: Refusal::Invalid { parameter: Parameter::LocalDamping } }),
    ));
    bodies
        .into_iter()
        .enumerate()
        .map(|(k, (name, body))| {
            (name.to_owned(), Frame { version: VERSION, conn: 0x1234, seq: k as u32, body })
        })
        .collect()
}

fn encoded(frame: &Frame) -> String {
    let mut out = [0_u8; MAX_ENCODED];
    let len = codec::encode(frame, &mut out).unwrap();
    out[..len].iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn every_kind_of_frame_encodes_to_the_bytes_recorded() {
    let now: String = frames().iter().map(|(name, frame)| format!("{name} {}\n", encoded(frame))).collect();
    if std::env::var("RECORDED_FRAMES").as_deref() == Ok("write") {
        std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/recorded_frames.txt"), &now).unwrap();
        return;
    }
    for (line_now, line_recorded) in now.lines().zip(RECORDED.lines()) {
        assert_eq!(line_now, line_recorded, "a frame's bytes changed");
    }
    assert_eq!(
        now.lines().count(),
        RECORDED.lines().count(),
        "the frames recorded and those encoded differ in number"
    );
}

#[test]
fn the_recorded_frames_decode_to_the_frames() {
    for ((name, frame), line) in frames().iter().zip(RECORDED.lines()) {
        let hex = line.split_once(' ').unwrap().1;
        let mut bytes: Vec<u8> =
            (0..hex.len()).step_by(2).map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap()).collect();
        let decoded = codec::decode(&mut bytes).unwrap_or_else(|e| panic!("{name}: {e:?}"));
        assert_eq!(&decoded, frame, "{name}");
    }
}

#[test]
fn a_reports_planar_bodies_and_tuning_do_not_cross_the_wire() {
    let mut with = report(true);
    assert!(with.bodies.push(haptic_ve::PlanarBody { x_m: 0.25, ..haptic_ve::PlanarBody::default() }));
    let outcome = haptic_driver::tuning::TuningOutcome::Applied;
    with.tuned = Some(haptic_driver::scheme::Tuned { name: "stiffness", value: 2.0, outcome });
    let down = |report| Frame {
        version: VERSION,
        conn: 1,
        seq: 2,
        body: Body::Down(Down { echo_ns: 3, message: DownMessage::Power { force_nm: 4.5 }, report }),
    };
    assert_eq!(encoded(&down(with)), encoded(&down(report(true))), "the same bytes");
    let mut bytes = [0_u8; MAX_ENCODED];
    let len = codec::encode(&down(with), &mut bytes).unwrap();
    assert_eq!(codec::decode(&mut bytes[..len]), Ok(down(report(true))), "none on arrival");
}
