//! The scattering norms of the rate transitions (paper Sec. II, IV and the Appendix), in the
//! paper's model and as implemented.

use haptic_analysis::passivity::scattering::{
    lambda_block, lambda_dense, pole_count, poles, Model, Path, Setup, Sweep, Variables,
};
use haptic_driver::rate::DownsampleRule;
use std::f64::consts::PI;

const T: f64 = 1e-3;

/// Frequencies on (0, π/T] that avoid the exact poles `ωiT = π` of the power blocks.
fn omegas(count: usize) -> impl Iterator<Item = f64> {
    (1..=count).map(move |k| PI / T * (k as f64 - 0.37) / count as f64)
}

#[test]
fn the_appendix_identity_holds_for_wave_variables() {
    for b in [0.1, 0.5, 1.0, 1.5, 3.0, 10.0] {
        for n in [1, 2, 3, 7, 20, 50, 100, 200] {
            for omega in omegas(200) {
                let lambda = lambda_block(Variables::Wave { b }, n, T, omega).expect("bounded everywhere");
                assert!((lambda - 1.0).abs() < 1e-9, "b = {b}, n = {n}, ω = {omega}: {lambda}");
            }
        }
    }
}

#[test]
fn block_and_dense_paths_agree() {
    for n in [1, 2, 5, 16, 64] {
        for omega in omegas(12) {
            for b in [0.1, 1.5, 10.0] {
                let v = Variables::Wave { b };
                let (block, dense) = (lambda_block(v, n, T, omega), lambda_dense(v, n, T, omega));
                let (block, dense) = (block.unwrap(), dense.expect("no pole of H here"));
                assert!(
                    (block - dense).abs() < 1e-9,
                    "wave b = {b}, n = {n}, ω = {omega}: {block} vs {dense}"
                );
            }
            let (block, dense) =
                (lambda_block(Variables::Power, n, T, omega), lambda_dense(Variables::Power, n, T, omega));
            let (block, dense) = (block.unwrap(), dense.unwrap());
            assert!((block - dense).abs() < 1e-9 * block, "power n = {n}, ω = {omega}: {block} vs {dense}");
        }
    }
}

#[test]
fn power_rate_transitions_generate_energy_more_as_n_grows() {
    for omega in omegas(50) {
        let mut previous = 0.0;
        for n in 1..=60 {
            let lambda = lambda_block(Variables::Power, n, T, omega).expect("away from the poles");
            assert!(lambda >= 1.0 - 1e-12, "n = {n}, ω = {omega}: {lambda} < 1");
            assert!(lambda >= previous - 1e-12, "n = {n}, ω = {omega}: {lambda} < {previous}");
            previous = lambda;
        }
        // beyond n = 1 (no rate transition) they are strictly active
        assert!(lambda_block(Variables::Power, 2, T, omega).unwrap() > 1.0 + 1e-6);
    }
}

#[test]
fn poles_are_reported_never_given_a_number() {
    // e^{−jω·1·T} = −1 at ω = π/T: the second block of the power map is singular
    assert_eq!(lambda_block(Variables::Power, 2, T, PI / T), None);
    assert_eq!(lambda_dense(Variables::Power, 2, T, PI / T), None);
    // up to π/T the range holds poles at (2m+1)π/(iT): unbounded, whatever the grid
    for points in [1000, 4000] {
        let sup = Sweep::run(Setup::paper(Variables::Power, 50, T), points, PI / T, Path::Block).supremum();
        assert_eq!(sup.value, None, "{sup:?}");
        assert!((sup.poles[0] - PI / (49.0 * T)).abs() < 1e-9, "the lowest is π/((n−1)T): {sup:?}");
        // i = 1..49, m with (2m+1) <= i: Σ ceil(i/2) = 625
        assert_eq!(sup.pole_count, 625, "{sup:?}");
    }
    // the wave map's S is bounded there (H has a pole, S does not): the block path answers
    assert!((lambda_block(Variables::Wave { b: 1.5 }, 2, T, PI / T).unwrap() - 1.0).abs() < 1e-12);
    assert!(poles(Variables::Wave { b: 1.5 }, 50, T, PI / T, 8).is_empty());
}

#[test]
fn the_pole_list_is_the_lowest_of_the_counted_ones() {
    for n in [2, 3, 7, 12] {
        let omega_max = 7.3 * PI / T;
        let listed = poles(Variables::Power, n, T, omega_max, 10_000);
        // brute force: every (2m+1)π/(iT) below the top, with multiplicity
        let mut all: Vec<f64> = (1..n)
            .flat_map(|i| (0..100).map(move |m| (2 * m + 1) as f64 * PI / (i as f64 * T)))
            .filter(|&w| w <= omega_max * (1.0 + 1e-12))
            .collect();
        assert_eq!(pole_count(Variables::Power, n, T, omega_max), all.len() as u64, "n = {n}");
        all.sort_by(f64::total_cmp);
        all.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
        assert_eq!(listed.len(), all.len(), "n = {n}");
        for (a, b) in listed.iter().zip(&all) {
            assert!((a - b).abs() <= 1e-9 * b, "n = {n}: {a} vs {b}");
        }
        let few = poles(Variables::Power, n, T, omega_max, 3);
        assert_eq!(few.as_slice(), &listed[..3.min(listed.len())], "n = {n}");
    }
}

/// Up to the slow Nyquist frequency π/T_ve the power map has no pole: its supremum is a
/// number, it converges as the grid grows, and it grows with n (Fig. 2's trend).
#[test]
fn below_the_slow_nyquist_frequency_the_supremum_converges_and_grows_with_n() {
    let sup = |n: usize, points: usize| {
        let setup = Setup::paper(Variables::Power, n, T);
        Sweep::run(setup, points, PI / (n as f64 * T), Path::Block).supremum()
    };
    let mut previous = 1.0;
    for (n, expected) in [(2, 5.83), (5, 0.0), (10, 161.0), (50, 4052.0)] {
        let (coarse, fine) = (sup(n, 200), sup(n, 20_000));
        let (coarse, fine) = (coarse.value.unwrap(), fine.value.unwrap());
        assert!((coarse - fine).abs() <= 1e-9 * fine, "n = {n}: {coarse} vs {fine}");
        if expected > 0.0 {
            assert!((fine - expected).abs() < 0.01 * expected, "n = {n}: {fine}");
        }
        assert!(fine > 2.0 * previous, "n = {n}: {fine} after {previous}");
        previous = fine;
    }
}

/// An interior maximum is found between grid points, so the value does not depend on them:
/// the implemented mean rule on power variables peaks at the slow Nyquist frequency π/T_ve.
#[test]
fn the_refinement_finds_an_interior_maximum_between_grid_points() {
    let n = 5;
    let setup = Setup {
        variables: Variables::Power,
        model: Model::Implemented(DownsampleRule::Mean),
        n,
        period_s: T,
    };
    let nyquist = PI / (n as f64 * T);
    let peak = setup.lambda(nyquist, Path::Block).unwrap();
    for points in [7, 37, 1000] {
        let sup = Sweep::run(setup, points, 1.54 * nyquist, Path::Block).supremum();
        let value = sup.value.unwrap();
        assert!((value - peak).abs() <= 1e-9 * peak, "{points} points: {value} vs {peak}");
        assert!((sup.omega - nyquist).abs() < 1e-3 * nyquist, "{points} points: at {}", sup.omega);
    }
}

#[test]
fn as_implemented_the_mean_rule_on_waves_is_passive_and_the_first_sample_gains_n() {
    for n in [1, 2, 5, 50, 64] {
        for omega in omegas(20) {
            for b in [0.5, 1.5] {
                let lambda = |rule, path| {
                    let setup = Setup {
                        variables: Variables::Wave { b },
                        model: Model::Implemented(rule),
                        n,
                        period_s: T,
                    };
                    setup.lambda(omega, path).unwrap()
                };
                let (mean, first) =
                    (lambda(DownsampleRule::Mean, Path::Block), lambda(DownsampleRule::First, Path::Block));
                assert!((mean - 1.0).abs() < 1e-12, "n = {n}: {mean}");
                assert!((first - n as f64).abs() < 1e-9 * n as f64, "n = {n}: {first}");
                for (rule, block) in [(DownsampleRule::Mean, mean), (DownsampleRule::First, first)] {
                    let dense = lambda(rule, Path::Dense);
                    assert!((dense - block).abs() < 1e-9 * block, "n = {n} {rule:?}: {dense} vs {block}");
                }
            }
        }
    }
}

#[test]
fn as_implemented_both_rules_on_power_variables_are_active_and_the_paths_agree() {
    for n in [2, 5, 16, 50] {
        for omega in omegas(15) {
            for rule in [DownsampleRule::Mean, DownsampleRule::First] {
                let setup =
                    Setup { variables: Variables::Power, model: Model::Implemented(rule), n, period_s: T };
                let (block, dense) =
                    (setup.lambda(omega, Path::Block).unwrap(), setup.lambda(omega, Path::Dense).unwrap());
                assert!(block > 1.0 + 1e-6, "n = {n} {rule:?} ω = {omega}: {block}");
                assert!(
                    (block - dense).abs() < 1e-8 * block,
                    "n = {n} {rule:?} ω = {omega}: {block} vs {dense}"
                );
            }
        }
        let setup = Setup {
            variables: Variables::Power,
            model: Model::Implemented(DownsampleRule::First),
            n,
            period_s: T,
        };
        assert_eq!(setup.pole_count(PI / T), 0);
    }
}
