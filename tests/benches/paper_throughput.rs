//! Throughput of the paper's experiment in the virtual-time runner: one thread, no logging.
//!
//! Criterion reports control steps per second; divided by 1 000 (steps per simulated second
//! at T = 1 ms) that is the real-time factor. Target: at least 20 000× for the wave scheme.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use haptic_driver::rate::DownsampleRule;
use haptic_driver::scheme::SchemeKind;
use haptic_driver::telemetry::NullSink;
use haptic_lab::simulate::{run_into, run_summarized};
use haptic_logger::writer::{Encoding, McapSink, RecordingOptions, RunInfo};
use haptic_tests::paper_with;
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

/// `examples/best-wall.toml`: low-passed velocity and drift compensation.
fn best_wall() -> haptic_lab::scenario::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/best-wall.toml");
    haptic_lab::scenario_file::load_scenario(&path).expect("the example loads")
}

fn paper_experiment(c: &mut Criterion) {
    let mut group = c.benchmark_group("paper_experiment_5s");
    let cases = [
        ("wave_mean", paper_with(SchemeKind::Wave, |s| s.downsample = DownsampleRule::Mean)),
        ("wave_first", paper_with(SchemeKind::Wave, |s| s.downsample = DownsampleRule::First)),
        ("conventional_b2", paper_with(SchemeKind::Conventional, |s| s.damping_nms_per_rad = 2.0)),
        ("single_rate", paper_with(SchemeKind::SingleRate, |_| {})),
        ("wave_best_wall", best_wall()),
    ];
    for (name, scenario) in cases {
        let resolved = scenario.resolve().expect("valid scenario");
        let ticks = (scenario.duration_s / scenario.period_s).round() as u64;
        group.throughput(Throughput::Elements(ticks));
        group.bench_function(name, |b| b.iter(|| run_into(black_box(&resolved), NullSink).expect("run")));
    }
    group.finish();
}

/// A 60-s paper run as `haptic run --no-record` does it: the runner and the summary sink that
/// gathers every figure the verdict needs (energy estimates, ripple, felt stiffness), next to
/// the runner alone; the difference is what the figures cost.
fn summarized(c: &mut Criterion) {
    let scenario = paper_with(SchemeKind::Wave, |s| s.duration_s = 60.0);
    let resolved = scenario.resolve().expect("valid scenario");
    let mut group = c.benchmark_group("paper_experiment_60s");
    group.sample_size(30);
    group.throughput(Throughput::Elements((scenario.duration_s / scenario.period_s).round() as u64));
    group.bench_function("wave_mean_runner_only", |b| {
        b.iter(|| run_into(black_box(&resolved), NullSink).expect("run"));
    });
    group.bench_function("wave_mean_summarized", |b| {
        b.iter(|| run_summarized(black_box(&resolved), NullSink, &AtomicBool::new(false)).expect("run"));
    });
    group.finish();
}

/// The paper's experiment recorded with the default options (`/handle`, `/wave`, `/energy` at
/// 1 kHz, `/tf` and `/scene` at 60 Hz), file finalized: 5 s in JSON (target: at least 250×
/// real time), and 60 s in each encoding, in messages per second (issue 26's target: at least
/// 3 000 000 in protobuf, the encoding the README recommends for speed).
fn recorded(c: &mut Criterion) {
    let path = std::env::temp_dir().join(format!("haptic-bench-{}.mcap", std::process::id()));
    let record = |resolved: &haptic_lab::scenario::Resolved, options: RecordingOptions| {
        let info = RunInfo {
            start_epoch_ns: 1_700_000_000_000_000_000,
            scheme: "wave".into(),
            initial_state: haptic_ve::Environment::state(&resolved.environment),
            initial_bodies: haptic_ve::PlanarBodies::of(&resolved.environment),
            marks_rad: haptic_lab::environment::marks(&resolved.environment),
            parameters: BTreeMap::new(),
            attachments: Vec::new(),
        };
        let mut sink = McapSink::create(&path, info, options).expect("create");
        run_into(resolved, &mut sink).expect("run");
        sink.finish().expect("finish").messages.values().sum::<u64>()
    };
    let scenario = paper_with(SchemeKind::Wave, |_| {});
    let resolved = scenario.resolve().expect("valid scenario");
    let mut group = c.benchmark_group("paper_experiment_5s_recorded");
    group.sample_size(20);
    group.throughput(Throughput::Elements((scenario.duration_s / scenario.period_s).round() as u64));
    group.bench_function("wave_mean_mcap", |b| b.iter(|| record(&resolved, RecordingOptions::default())));
    group.finish();
    if let Ok(meta) = std::fs::metadata(&path) {
        println!("recording size: {} bytes for {} simulated s", meta.len(), scenario.duration_s);
    }
    let resolved = paper_with(SchemeKind::Wave, |s| s.duration_s = 60.0).resolve().expect("valid scenario");
    let mut group = c.benchmark_group("paper_experiment_60s_recorded");
    group.sample_size(10);
    for encoding in Encoding::ALL {
        let options = RecordingOptions { encoding, ..RecordingOptions::default() };
        group.throughput(Throughput::Elements(record(&resolved, options)));
        group.bench_function(BenchmarkId::new("messages", encoding), |b| {
            b.iter(|| record(&resolved, options))
        });
    }
    group.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, paper_experiment, summarized, recorded);
criterion_main!(benches);
