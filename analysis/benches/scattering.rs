//! Block-path scattering sweep: n = 1000 over 10 000 frequencies. Target: under 1 s.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use haptic_analysis::passivity::scattering::{Path, Setup, Sweep, Variables};

fn scattering(c: &mut Criterion) {
    let mut group = c.benchmark_group("scattering_block_n1000_10000_frequencies");
    group.sample_size(10);
    for (name, variables) in [("wave", Variables::Wave { b: 1.5 }), ("power", Variables::Power)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let setup = Setup::paper(black_box(variables), 1000, 1e-3);
                Sweep::run(setup, 10_000, std::f64::consts::PI / 1e-3, Path::Block).supremum()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, scattering);
criterion_main!(benches);
