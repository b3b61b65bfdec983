//! The cost of one task-space control step on a pantograph's geometry: the two joints'
//! velocity estimates, the five-bar's forward kinematics and Jacobian, transform I at a full
//! 2×2 impedance, the vector downsampler and hold, and `Jᵀ·f`; the VE half (a half-plane
//! wall, transform II) runs once every `n = 50` steps, inside the measured step, as in a run.
//!
//! The same per joint (transform I on `q̇`, the VE meeting the wall through the Jacobian at
//! its own joint angles), and for the 3-DOF Cartesian device against a spatial wall.
//!
//! Target: under 100 ns per step.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use haptic_driver::axes::{
    AxesConfig, AxesHaptic, AxesVe, DownAxes, Impedance, JointHaptic, JointVe, Matrix, TaskHaptic, TaskVe,
    Vector,
};
use haptic_hal::kinematics::{Cartesian, FiveBar};
use haptic_ve::space::HalfSpace;

fn pantograph_step(c: &mut Criterion) {
    let linkage = FiveBar::haply_like();
    let config = AxesConfig {
        impedance: Impedance::new(Matrix::<2>::new(10.0, 2.0, 2.0, 8.0)).unwrap(),
        ..AxesConfig::paper(10.0).unwrap()
    };
    let wall = HalfSpace::new(Vector::<2>::new(0.0, 0.11), Vector::<2>::new(0.0, -1.0), 1000.0, 0.0).unwrap();
    sweep(
        c,
        "pantograph task-space wave step (n = 50)",
        TaskHaptic::new(linkage, &config),
        TaskVe::new(wall, &config),
    );
    // per joint, at a joint impedance of the task one's order at home (N·m·s/rad)
    let joint =
        AxesConfig { impedance: Impedance::new(Matrix::<2>::new(0.05, 0.01, 0.01, 0.04)).unwrap(), ..config };
    let halves = (JointHaptic::new(linkage, &joint), JointVe::new(linkage, wall, &joint));
    sweep(c, "pantograph joint-space wave step (n = 50)", halves.0, halves.1);
}

/// `haptic` and `ve` stepped along a slow sweep of the pantograph's joints from home.
fn sweep(c: &mut Criterion, name: &str, mut haptic: impl AxesHaptic<2, 2>, mut ve: impl AxesVe<2>) {
    let linkage = FiveBar::haply_like();
    let mut q = linkage.home();
    ve.start(haptic.start(&q).unwrap());
    let mut emitted = 0.0;
    c.bench_function(name, |b| {
        b.iter(|| {
            // a slow sweep of both joints, one encoder count per step
            q[0] += 1.5e-4;
            q[1] -= 1.5e-4;
            if q[0] > 2.7 {
                q = linkage.home();
            }
            black_box(haptic.step(black_box(&q), |u_r, at| answer(&mut ve, &mut emitted, u_r, at)))
        });
    });
}

/// The 3-DOF Cartesian device's step against a spatial wall, at a full 3×3 `B`.
fn cartesian_step(c: &mut Criterion) {
    let device = Cartesian::new([0.01; 3]);
    let config = AxesConfig {
        impedance: Impedance::new(Matrix::<3>::new(10.0, 2.0, 1.0, 2.0, 8.0, 0.5, 1.0, 0.5, 9.0)).unwrap(),
        ..AxesConfig::paper(10.0).unwrap()
    };
    let normal = -Vector::<3>::new(1.0, 1.0, 1.0).normalize();
    let wall = HalfSpace::new(-normal * 0.015, normal, 1000.0, 0.0).unwrap();
    let mut haptic = TaskHaptic::new(device, &config);
    let mut ve = TaskVe::new(wall, &config);
    let mut q = [0.0; 3];
    ve.start(haptic.start(&q).unwrap());
    let mut emitted = 0.0;
    c.bench_function("3-DOF Cartesian task-space wave step (n = 50)", |b| {
        b.iter(|| {
            for angle in &mut q {
                *angle += 1.5e-4;
            }
            if q[0] > 3.0 {
                q = [0.0; 3];
            }
            black_box(haptic.step(black_box(&q), |u_r, at| answer(&mut ve, &mut emitted, u_r, at)))
        });
    });
}

/// The five-bar's share: its pose, the tip and the Jacobian.
fn five_bar(c: &mut Criterion) {
    use haptic_hal::kinematics::Kinematics;
    let linkage = FiveBar::haply_like();
    let mut q = linkage.home();
    c.bench_function("five-bar forward kinematics and Jacobian", |b| {
        b.iter(|| {
            q[0] += 1.5e-4;
            if q[0] > 2.7 {
                q = linkage.home();
            }
            black_box(linkage.forward_and_jacobian(black_box(&q)))
        });
    });
}

criterion_group!(benches, pantograph_step, cartesian_step, five_bar);
criterion_main!(benches);

/// The VE's answer to `u_r`, if one is due, with its account, as over an ideal link.
fn answer<const T: usize, V: AxesVe<T>>(
    ve: &mut V,
    emitted: &mut f64,
    u_r: Option<Vector<T>>,
    at: &Vector<T>,
) -> Option<DownAxes<T>> {
    let v = ve.step(&u_r?, at).v_r;
    let down = DownAxes { v, emitted_before: *emitted };
    *emitted += v.norm_squared();
    Some(down)
}
