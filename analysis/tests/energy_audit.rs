//! Time-domain energy audits of the rate-transition blocks: the findings of
//! `docs/paper-notes.md` §5–6, as assertions.

use haptic_analysis::passivity::energy_audit::{audit, min_absorbed, Block};
use haptic_driver::rate::{DownsampleRule, RateRatio};

fn n(k: u32) -> RateRatio {
    RateRatio::new(k).unwrap()
}

#[test]
fn the_mean_wave_block_never_goes_below_zero() {
    for ratio in [1, 2, 10, 50] {
        let finding = audit(Block::Wave, DownsampleRule::Mean, n(ratio), 300, 7);
        assert!(finding.min_absorbed >= -1e-12, "n = {ratio}: {finding:?}");
    }
}

#[test]
fn the_papers_first_sample_wave_block_does() {
    let finding = audit(Block::Wave, DownsampleRule::First, n(50), 100, 7);
    assert!(finding.min_absorbed < -1.0, "{finding:?}");
    // a unit pulse at a period's first step is sent on as if it had lasted n steps
    let mut pulse = vec![0.0; 50];
    pulse[0] = 1.0;
    let once = min_absorbed(Block::Wave, DownsampleRule::First, n(50), &pulse, &[0.0]);
    assert!((once + 24.5).abs() < 1e-12, "absorbed (1 − 50)/2 = −24.5, got {once}");
}

#[test]
fn power_variable_blocks_generate_energy_with_either_rule() {
    for rule in [DownsampleRule::First, DownsampleRule::Mean] {
        let finding = audit(Block::Power, rule, n(50), 300, 7);
        assert!(finding.min_absorbed < -1.0, "{rule:?}: {finding:?}");
    }
}

#[test]
fn audits_are_reproducible_from_their_seed() {
    let a = audit(Block::Power, DownsampleRule::Mean, n(20), 50, 3);
    assert_eq!(a, audit(Block::Power, DownsampleRule::Mean, n(20), 50, 3));
    assert_ne!(a.min_absorbed, audit(Block::Power, DownsampleRule::Mean, n(20), 50, 4).min_absorbed);
}

#[test]
fn a_counted_audit_calls_back_once_an_input_and_finds_what_the_plain_one_does() {
    use haptic_analysis::passivity::energy_audit::{audit_counted, inputs_of};
    let mut calls = 0;
    let counted = audit_counted(Block::Wave, DownsampleRule::First, n(10), 40, 3, || calls += 1);
    assert_eq!((calls, counted.inputs), (inputs_of(40), inputs_of(40)));
    assert_eq!(counted, audit(Block::Wave, DownsampleRule::First, n(10), 40, 3));
}
