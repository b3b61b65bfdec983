//! What a 60-s multi-axis run costs, as `haptic run --device pantograph|cartesian
//! --duration 60` makes it (the task-space wave loop, the simulated linkage's RK4 at 0.1 ms,
//! the hand's force and depth measured every step). Criterion's throughput is in control
//! steps: steps per second / 1 000 is the real-time factor at T = 1 ms.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use haptic_lab::space::run::run;
use haptic_lab::space::scenario::{SpaceDevice, SpaceScenario};

fn space_60s(c: &mut Criterion) {
    let mut group = c.benchmark_group("space_60s");
    group.sample_size(10);
    group.throughput(Throughput::Elements(60_000));
    for device in SpaceDevice::ALL {
        let scenario = SpaceScenario { device, duration_s: 60.0, ..SpaceScenario::default() };
        group.bench_function(device.name(), |b| b.iter(|| run(black_box(&scenario)).expect("run")));
    }
    group.finish();
}

criterion_group!(benches, space_60s);
criterion_main!(benches);
