//! The scattering norms of the rate transitions (paper Sec. II, IV and the Appendix).

use haptic_driver::analysis::scattering::{lambda_block, lambda_dense, Path, Sweep, Variables};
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
    let sweep = Sweep::run(Variables::Power, 50, T, 1000, PI / T, Path::Block);
    let sup = sweep.supremum();
    assert!(sup.singular > 0 && sup.value.is_finite(), "{sup:?}");
    // the wave map's S is bounded there (H has a pole, S does not): the block path answers
    assert!((lambda_block(Variables::Wave { b: 1.5 }, 2, T, PI / T).unwrap() - 1.0).abs() < 1e-12);
}
