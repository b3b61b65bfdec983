//! The rapier VE's update against the VE period: how many boxes fit in a 50-ms update.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use haptic_ve::{Environment, Integration, Step};
use haptic_ve_rapier::{Boxes, BoxesParams};
use std::hint::black_box;

fn boxes_step(c: &mut Criterion) {
    let step = Step::new(0.05, Integration::Implicit);
    let mut group = c.benchmark_group("rapier_ve_update");
    for boxes in [3_u32, 30, 100, 300, 1000] {
        let mut world = Boxes::new(BoxesParams { boxes, ..BoxesParams::default() }).unwrap();
        world.reset(core::f64::consts::FRAC_PI_2 - 0.05);
        group.bench_with_input(BenchmarkId::from_parameter(boxes), &boxes, |b, _| {
            b.iter(|| black_box(world.wave_step(0.0, black_box(0.8), 1.5, step)));
        });
    }
    group.finish();
}

criterion_group!(benches, boxes_step);
criterion_main!(benches);
