//! A 40 × 40 stability map over (b, n) of 5-second runs of the paper's experiment, on every
//! core. Target: under 30 s on 2 cores.

use criterion::{criterion_group, criterion_main, Criterion};
use haptic_lab::axis;
use haptic_lab::scenario::Scenario;
use haptic_lab::sweep::{stability_map, Parallelism};

fn map(c: &mut Criterion) {
    let base = Scenario::default();
    let b = axis::parse("b", "0.1:4:40").expect("axis");
    let n = axis::parse_integers("n", "5:200:40").expect("axis");
    let period = axis::parse("period", "0.001").expect("axis");
    let mut group = c.benchmark_group("stability_map_40x40_5s");
    group.sample_size(10);
    group.bench_function("all_cores", |bench| {
        bench.iter(|| stability_map(&base, &period, &n, &b, Parallelism::default()).expect("valid grid"))
    });
    group.finish();
}

criterion_group!(benches, map);
criterion_main!(benches);
