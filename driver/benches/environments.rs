//! One VE update of each environment of the library, through the wave port (the wave VE's
//! update: closed form or the generic solver) and through the power port (the conventional
//! VE's update). Target: far below the VE period (50 ms in the paper's experiment); the
//! single-rate scheme runs the power update every control period (1 ms).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use haptic_driver::scheme::conventional::{PowerSample, PowerVe};
use haptic_driver::scheme::wave::{UpWave, WaveVe};
use haptic_driver::scheme::VeHalf;
use haptic_driver::wave::WaveImpedance;
use haptic_ve::{Block, BlockParams, Detents, FrictionField, Integration, Library, Spring, VirtualWall};

fn environments() -> [Library; 5] {
    [
        VirtualWall::paper().into(),
        Detents::new(12, 0.1, 0.0, 0.0).expect("valid").into(),
        Block::new(BlockParams::default()).expect("valid").into(),
        FrictionField::new(0.2, 0.1).expect("valid").into(),
        Spring::new(1.6, 5.0, 0.05).expect("valid").into(),
    ]
}

fn ve_update(c: &mut Criterion) {
    let b = WaveImpedance::new(1.5).expect("valid");
    let start = core::f64::consts::FRAC_PI_2 + 0.005;
    let mut group = c.benchmark_group("ve_update");
    for environment in environments() {
        let name = haptic_ve::Environment::name(&environment);
        let mut wave = WaveVe::new(b, 0.05, environment);
        wave.start(start);
        let (mut seq, mut sum) = (0, 0.0);
        group.bench_function(format!("wave/{name}"), |bench| {
            bench.iter(|| {
                // alternating pushes, so the block and the detents keep moving
                let u = if seq % 2 == 0 { black_box(0.4) } else { black_box(0.2) };
                sum += u;
                seq += 1;
                black_box(wave.step(UpWave { u, seq, sum, position_rad: start }))
            });
        });
        let mut power = PowerVe::with_integration(0.05, environment, Integration::Implicit);
        power.start(start);
        let mut k = 0_u32;
        group.bench_function(format!("power/{name}"), |bench| {
            bench.iter(|| {
                k = k.wrapping_add(1);
                let position_rad = start + 0.001 * f64::from(k % 7);
                black_box(power.step(PowerSample { position_rad, velocity_rad_s: black_box(0.1) }))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, ve_update);
criterion_main!(benches);
