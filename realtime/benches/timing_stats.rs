//! The real-time loop's timing statistics: the cost of counting one duration into the
//! constant-memory histogram (three per step: lateness, period error, VE latency) and of its
//! percentiles at the end of a run.
//!
//! Measured on the project's 2-core VM (with a fuzzer and cargo-mutants beside it): 9.7 ns
//! per duration counted, 11 µs for the percentiles.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use haptic_realtime::Durations;

fn timing_stats(c: &mut Criterion) {
    let mut durations = Durations::new();
    let mut k = 0_u64;
    c.bench_function("durations_record", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            // lateness of tens of µs with an occasional millisecond
            durations.record(black_box(
                20_000 + (k * 7_919) % 60_000 + if k.is_multiple_of(997) { 1_000_000 } else { 0 },
            ));
        });
    });
    c.bench_function("durations_percentiles", |b| b.iter(|| black_box(&durations).percentiles()));
}

criterion_group!(benches, timing_stats);
criterion_main!(benches);
