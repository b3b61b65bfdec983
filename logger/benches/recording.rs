//! Recording throughput, in messages per second, in each encoding: a run's telemetry as the
//! runner hands it to the recorder (a step every millisecond with its waves, truth and
//! energies, a VE update every 50 steps), through the sink's queue to its writer thread, into
//! the default channels (`/handle`, `/wave`, `/energy` per step, `/ve`, `/tf` and `/scene` at
//! 60 Hz, `/events`) of a zstd-chunked, indexed MCAP file in memory, with the default options.
//!
//! Target (issue 26): at least 3 000 000 messages/s in the encoding the README recommends for
//! speed (protobuf).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use haptic_driver::energy::EnergySample;
use haptic_driver::scheme::VeOutput;
use haptic_driver::telemetry::{RunEnd, TelemetrySink, TickSample, VeSample};
use haptic_driver::wave::Wave;
use haptic_hal::HandleTruth;
use haptic_logger::writer::{ChannelWriter, Encoding, RecordSink, RecordingOptions, RunInfo};
use std::collections::BTreeMap;
use std::io::Cursor;

/// Steps per iteration (20 simulated seconds).
const STEPS: u64 = 20_000;
const START_NS: u64 = 1_700_000_000_000_000_000;

fn tick(k: u64) -> TickSample {
    let x = 1.57 + 1e-3 * (k as f64 * 0.01).sin();
    TickSample {
        tick: k,
        time_ns: k * 1_000_000,
        angle_rad: x,
        velocity_rad_s: 0.157 * (k as f64 * 0.013).cos(),
        force_nm: 0.4712 - 1e-4 * k as f64,
        torque_nm: -0.4712 + 1e-4 * k as f64,
        saturated: false,
        wave: Some(Wave { u: 0.25 * (k as f64 * 0.007).sin(), v: -0.3 * (k as f64 * 0.011).cos() }),
        truth: Some(HandleTruth {
            angle_rad: x + 3.1e-5,
            velocity_rad_s: 0.01 * (k as f64 * 0.02).cos(),
            hand_torque_nm: 0.5,
            motor_torque_nm: -0.4712,
        }),
        energy: EnergySample {
            device_j: 1e-6 * k as f64,
            estimate_j: 1.1e-6 * k as f64,
            true_j: Some(0.9e-6 * k as f64),
            ve_j: 1e-6 * k as f64 + 1e-9,
            transform_j: -2e-9 * k as f64,
            hold_j: 3e-9 * (k as f64).sqrt(),
        },
        scheme: None,
    }
}

fn info() -> RunInfo {
    RunInfo {
        start_epoch_ns: START_NS,
        scheme: "wave".into(),
        initial_state: haptic_ve::Environment::state(&haptic_ve::VirtualWall::paper()),
        initial_bodies: haptic_ve::PlanarBodies::new(),
        marks_rad: Vec::new(),
        parameters: BTreeMap::new(),
        attachments: Vec::new(),
    }
}

/// Records `STEPS` steps; returns the messages written.
fn record(options: RecordingOptions) -> u64 {
    let out = ChannelWriter::new(Cursor::new(Vec::with_capacity(32 << 20)), START_NS, &options, |_| Ok(()))
        .expect("header");
    let mut sink = RecordSink::spawn(out, "memory".into(), info(), options).expect("writer thread");
    for k in 0..STEPS {
        if k % 50 == 0 {
            let ve = VeOutput {
                position_rad: 1.57,
                velocity_rad_s: 0.01,
                force_nm: 0.3,
                penetration_rad: 1e-3,
                wave: Some(Wave { u: 0.5, v: 0.25 }),
                stored_j: 1e-4,
                stored_before_j: 1.1e-4,
                ..VeOutput::default()
            };
            sink.ve(&VeSample { tick: k, time_ns: k * 1_000_000, ve });
        }
        sink.tick(&tick(k));
    }
    let last = tick(STEPS - 1);
    sink.end(&RunEnd {
        ticks: STEPS,
        time_ns: STEPS * 1_000_000,
        final_angle_rad: Some(last.angle_rad),
        energy: last.energy,
        interrupted: false,
        error: None,
    });
    sink.finish().expect("finish").messages.values().sum()
}

fn recording(c: &mut Criterion) {
    let mut group = c.benchmark_group("recording");
    group.sample_size(10);
    for encoding in Encoding::ALL {
        let options = RecordingOptions { encoding, ..RecordingOptions::default() };
        group.throughput(Throughput::Elements(record(options)));
        group.bench_with_input(BenchmarkId::new("default_channels", encoding), &options, |b, &o| {
            b.iter(|| record(o))
        });
        let here = RecordingOptions { compression_threads: 0, ..options };
        group.bench_with_input(
            BenchmarkId::new("compressed_on_the_writer_thread", encoding),
            &here,
            |b, &o| b.iter(|| record(o)),
        );
    }
    group.finish();
}

criterion_group!(benches, recording);
criterion_main!(benches);
