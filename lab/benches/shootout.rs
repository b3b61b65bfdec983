//! The shoot-out's wall time: the whole default grid (every scheme, K × n × delay × loss, 54
//! conditions, two runs each: 756 runs) at the default 5 s a run, and the published table's
//! 60 s a run (`haptic sweep shootout --duration 60`). The target (issue 24): the whole table
//! in under a minute on 2 cores; the process took 4.7 s on this 2-core VM.

use criterion::{criterion_group, criterion_main, Criterion};
use haptic_lab::scenario::Scenario;
use haptic_lab::shootout::{shootout, Grid};
use haptic_lab::sweep::Parallelism;

fn whole_table(c: &mut Criterion) {
    let base = Scenario { damping_nms_per_rad: 2.0, ..Scenario::default() };
    let grid = Grid::default();
    let mut group = c.benchmark_group("shootout");
    group.sample_size(10);
    group.bench_function("default_grid_5s", |b| {
        b.iter(|| shootout(&base, &grid, Parallelism::default()).expect("valid grid"));
    });
    let table = Scenario { duration_s: 60.0, ..base };
    group.bench_function("published_table_60s", |b| {
        b.iter(|| shootout(&table, &grid, Parallelism::default()).expect("valid grid"));
    });
    group.finish();
}

criterion_group!(benches, whole_table);
criterion_main!(benches);
