//! Energy of the rate transitions on wave variables, in the time domain.
//!
//! A wave sample `s` carried for a time `τ` carries `τ·s²/2`. The downsampler takes one
//! sample per control period T and sends one per VE period `n·T`; the hold does the reverse.

use haptic_driver::rate::{DownsampleRule, Downsampler, Hold, RateRatio};
use proptest::prelude::*;

/// The most the downsampler's cumulative output energy ever exceeded its input, in units of
/// `T/2` (negative: it never did).
fn worst_excess(rule: DownsampleRule, n: u32, input: &[f64]) -> f64 {
    let mut downsampler = Downsampler::new(rule, RateRatio::new(n).unwrap());
    let (mut energy_in, mut energy_out) = (0.0, 0.0);
    let mut worst = f64::NEG_INFINITY;
    for &u in input {
        energy_in += u * u;
        if let Some(u_r) = downsampler.push(u) {
            energy_out += f64::from(n) * u_r * u_r;
        }
        worst = worst.max(energy_out - energy_in);
    }
    worst
}

proptest! {
    #[test]
    fn the_mean_downsampler_never_sends_more_than_it_received(
        n in 1u32..64,
        input in prop::collection::vec(-100.0..100.0_f64, 1..600),
    ) {
        let scale: f64 = input.iter().map(|u| u * u).sum::<f64>().max(1.0);
        prop_assert!(worst_excess(DownsampleRule::Mean, n, &input) <= 1e-12 * scale);
    }

    #[test]
    fn the_hold_upsampler_is_energy_neutral(
        n in 1u32..64,
        slow in prop::collection::vec(-100.0..100.0_f64, 1..50),
    ) {
        let mut hold = Hold::new(0.0);
        let (mut energy_in, mut energy_out) = (0.0, 0.0);
        for &v in &slow {
            hold.set(v);
            energy_in += f64::from(n) * v * v;
            for _ in 0..n {
                energy_out += hold.get() * hold.get();
            }
        }
        prop_assert!((energy_in - energy_out).abs() <= 1e-12 * energy_in.max(1.0));
    }
}

/// Finding: the paper's first-sample downsampler is not passive in the time domain. A pulse
/// at the start of a VE period is sent as if it had lasted the whole period: `n` times the
/// energy that came in.
#[test]
fn the_first_sample_downsampler_can_send_more_than_it_received() {
    let n = 50;
    let mut pulse = vec![0.0; 50];
    pulse[0] = 1.0;
    let excess = worst_excess(DownsampleRule::First, n, &pulse);
    assert!((excess - 49.0).abs() < 1e-12, "sent {excess} T/2 more than received");
    // The same pulse through the mean downsampler sends 1/n of what came in.
    assert!(worst_excess(DownsampleRule::Mean, n, &pulse) < 0.0);
}

#[test]
fn a_zero_rate_ratio_is_refused() {
    assert_eq!(RateRatio::new(0).unwrap_err().name, "n");
}
