//! Throughput of the paper's experiment in the virtual-time runner: one thread, no logging.
//!
//! Criterion reports control steps per second; divided by 1 000 (steps per simulated second
//! at T = 1 ms) that is the real-time factor. Target: at least 20 000× for the wave scheme.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use haptic_cli::simulate::run_into;
use haptic_driver::rate::DownsampleRule;
use haptic_driver::scheme::SchemeKind;
use haptic_driver::telemetry::NullSink;
use haptic_tests::paper_with;

fn paper_experiment(c: &mut Criterion) {
    let mut group = c.benchmark_group("paper_experiment_5s");
    let cases = [
        (
            "wave_mean",
            paper_with(SchemeKind::Wave, |s| s.downsample = DownsampleRule::Mean),
        ),
        (
            "wave_first",
            paper_with(SchemeKind::Wave, |s| s.downsample = DownsampleRule::First),
        ),
        (
            "conventional_b2",
            paper_with(SchemeKind::Conventional, |s| s.damping_nms_per_rad = 2.0),
        ),
        ("single_rate", paper_with(SchemeKind::SingleRate, |_| {})),
    ];
    for (name, scenario) in cases {
        let resolved = scenario.resolve().expect("valid scenario");
        let ticks = (scenario.duration_s / scenario.period_s).round() as u64;
        group.throughput(Throughput::Elements(ticks));
        group.bench_function(name, |b| {
            b.iter(|| run_into(black_box(&resolved), NullSink).expect("run"))
        });
    }
    group.finish();
}

criterion_group!(benches, paper_experiment);
criterion_main!(benches);
