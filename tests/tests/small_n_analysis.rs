//! Why the plain multirate wave loop loses stability at small `n` (docs/multi-axis.md, "A
//! limit at small n"): its map over one VE period, built from the controller's own parts.
//!
//! A mass `m` under the wave scheme's haptic side (backward-difference velocity, transform I,
//! mean downsampling, hold) with a free VE (`v_r = u_r`), the force held over each 1-ms step
//! and the mass integrated exactly. At the start of a VE period the downsampler's sum is zero,
//! so the state is `(Δx/T, ẋ, v)` and the period map is a 3 × 3 matrix; its eigenvalues decide.
//! The only parameter is `a = b·T/m`.

use haptic_driver::axes::Matrix;
use haptic_driver::rate::{DownsampleRule, Downsampler, Hold, RateRatio};
use haptic_driver::velocity::{VelocityEstimator, VelocityFilter};
use haptic_driver::wave::WaveImpedance;

const T: f64 = 1e-3;
const MASS_KG: f64 = 0.14;

/// `steps` control steps from the state `(Δx/T, ẋ, v)` at a period's start; the state after.
fn run(a: f64, n: u32, state: [f64; 3], steps: u32) -> [f64; 3] {
    let wave = WaveImpedance::new(a * MASS_KG / T).unwrap();
    let [displacement_rate, mut velocity, v] = state;
    let mut estimator = VelocityEstimator::new(VelocityFilter::Backward, T);
    let mut x = 0.0;
    estimator.start(x - displacement_rate * T);
    let mut down = Downsampler::new(DownsampleRule::Mean, RateRatio::new(n).unwrap());
    let mut hold = Hold::new(v);
    let mut last_rate = displacement_rate;
    for _ in 0..steps {
        let estimate = estimator.update(x);
        let (force, u) = wave.haptic_side(estimate, hold.get());
        if let Some(u_r) = down.push(u) {
            hold.set(u_r); // the free VE reflects u: v_r = u_r
        }
        let acceleration = -force / MASS_KG;
        let moved = velocity * T + 0.5 * acceleration * T * T;
        x += moved;
        velocity += acceleration * T;
        last_rate = moved / T;
    }
    [last_rate, velocity, hold.get()]
}

/// The period map, column by column.
fn period_map(a: f64, n: u32) -> Matrix<3> {
    let mut map = Matrix::<3>::zeros();
    for c in 0..3 {
        let mut unit = [0.0; 3];
        unit[c] = 1.0;
        let image = run(a, n, unit, n);
        for r in 0..3 {
            map[(r, c)] = image[r];
        }
    }
    map
}

fn spectral_radius(a: f64, n: u32) -> f64 {
    period_map(a, n).schur().complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max)
}

fn unstable(a: f64, n: u32) -> bool {
    spectral_radius(a, n) > 1.0 + 1e-9
}

#[test]
fn the_period_map_is_the_loop() {
    // k periods of the map are k·n steps of the loop (it is linear, and the sum restarts)
    for (a, n) in [(0.05, 5), (0.5, 3), (0.01, 20)] {
        let map = period_map(a, n);
        let start = [0.3, -0.2, 0.7];
        let stepped = run(a, n, start, 7 * n);
        let mapped = map.pow(7) * haptic_driver::axes::Vector::<3>::from(start);
        for i in 0..3 {
            assert!((stepped[i] - mapped[i]).abs() < 1e-9 * (1.0 + mapped[i].abs()), "a = {a}, n = {n}");
        }
    }
}

#[test]
fn n_2_has_no_stable_b_and_n_1_is_marginal() {
    for a in [0.001, 0.01, 0.1, 0.5, 1.0, 1.5] {
        assert!(unstable(a, 2), "n = 2, a = {a}: {}", spectral_radius(a, 2));
        let one = spectral_radius(a, 1);
        assert!((one - 1.0).abs() < 1e-9, "n = 1, a = {a}: {one}");
    }
}

#[test]
fn the_lower_edge_of_the_stable_band_is_12_over_n_n_plus_1() {
    for n in [3u32, 4, 10, 20, 60] {
        let rule = 12.0 / f64::from(n * (n + 1));
        // inside the band just above the edge, outside just below
        assert!(!unstable(1.05 * rule, n), "n = {n}: a = {} should hold", 1.05 * rule);
        assert!(unstable(0.95 * rule, n), "n = {n}: a = {} should not", 0.95 * rule);
    }
    // the slow mode's growth at small a: about 1 + 2a(n − 1)/n per period
    for n in [5u32, 10] {
        let a = 1e-4;
        let growth = (spectral_radius(a, n) - 1.0) / a;
        let expected = 2.0 * f64::from(n - 1) / f64::from(n);
        assert!((growth / expected - 1.0).abs() < 0.01, "n = {n}: {growth} vs {expected}");
    }
}

#[test]
fn the_devices_of_the_repository_sit_where_their_runs_do() {
    // the pantograph (~0.14 kg) at 1 kHz: b = 10 N·s/m is a = 0.071
    let pantograph = |b: f64| b * T / MASS_KG;
    assert!(unstable(pantograph(10.0), 5) && unstable(pantograph(10.0), 10));
    assert!(!unstable(pantograph(10.0), 20) && !unstable(pantograph(10.0), 50));
    assert!(!unstable(pantograph(100.0), 5) && !unstable(pantograph(30.0), 10));
    // the one-axis handle at the paper's b = 1.5 N·m·s/rad on 1.5e-3 kg·m²: a = 1
    assert!(unstable(1.0, 2) && !unstable(1.0, 4) && !unstable(1.0, 50));
}
