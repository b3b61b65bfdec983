//! The wave scheme's rules for lost samples, on the VE half alone: a lost `u_r` is rebuilt
//! from the running sum the next one carries and its update replayed; the answers it would
//! have sent count as emitted (lost on the way), so the haptic side's hold settles its credit
//! against them.

use haptic_driver::scheme::wave::{UpWave, WaveVe};
use haptic_driver::scheme::VeHalf;
use haptic_driver::wave::WaveImpedance;
use haptic_ve::VirtualWall;

const T_VE: f64 = 0.05;

fn ve(wall: VirtualWall) -> WaveVe<VirtualWall> {
    let mut ve = WaveVe::new(WaveImpedance::new(1.5).unwrap(), T_VE, wall);
    ve.start(1.5);
    ve
}

/// `u_r` messages as the haptic half numbers them.
fn messages(samples: &[f64]) -> Vec<UpWave> {
    let mut sum = 0.0;
    samples
        .iter()
        .enumerate()
        .map(|(seq, &u)| {
            sum += u;
            UpWave { u, seq: seq as u64, sum, position_rad: 0.0 }
        })
        .collect()
}

#[test]
fn a_lost_u_is_replayed_and_the_ve_keeps_its_place_in_the_wall() {
    let wall = VirtualWall::new(1.55, 100.0, 0.5).unwrap();
    // pushing in, then holding
    let samples: Vec<f64> = (0..12).map(|k| 0.6 - 0.04 * f64::from(k)).collect();
    let (mut whole, mut lossy) = (ve(wall), ve(wall));
    let mut contact = false;
    for (k, message) in messages(&samples).into_iter().enumerate() {
        let (down, out) = whole.step(message);
        contact |= out.force_nm > 0.0;
        if k == 5 {
            continue; // lost on the way to the lossy VE
        }
        let (lossy_down, lossy_out) = lossy.step(message);
        assert_eq!(lossy_out.replayed, u64::from(k == 6), "update {k}");
        assert!(
            (lossy_out.position_rad - out.position_rad).abs() < 1e-12,
            "update {k}: {lossy_out:?} vs {out:?}"
        );
        assert!((lossy_down.v - down.v).abs() < 1e-12, "update {k}");
        // the replayed update's answer counts as emitted, so both senders' accounts agree
        assert!((lossy_down.emitted_before - down.emitted_before).abs() < 1e-12, "update {k}");
    }
    assert!(contact, "the push reached the wall");
}

#[test]
fn the_work_of_a_replayed_update_is_counted() {
    let wall = VirtualWall::new(1.55, 100.0, 0.5).unwrap();
    let samples: Vec<f64> = (0..8).map(|k| 0.5 - 0.05 * f64::from(k)).collect();
    let (mut whole, mut lossy) = (ve(wall), ve(wall));
    let all = messages(&samples);
    let whole_work: Vec<f64> = all.iter().map(|&m| whole.step(m).1.work_j).collect();
    let lossy_work: Vec<f64> =
        all.iter().enumerate().filter(|&(k, _)| k != 3).map(|(_, &m)| lossy.step(m).1.work_j).collect();
    let expected = [&whole_work[..3], &[whole_work[3] + whole_work[4]], &whole_work[5..]].concat();
    for (k, (a, b)) in lossy_work.iter().zip(&expected).enumerate() {
        assert!((a - b).abs() < 1e-12, "update {k}: {a} vs {b}");
    }
}

/// In free space the VE's position is the sum of what it received, so a gap of any length,
/// rebuilt as the mean of the lost samples, leaves it exactly where it would have been.
#[test]
fn in_free_space_any_gap_is_closed_exactly() {
    let far = VirtualWall::new(100.0, 100.0, 0.5).unwrap();
    let samples: Vec<f64> = (0..30).map(|k| (f64::from(k) * 0.9).sin()).collect();
    let all = messages(&samples);
    for gap in 1..10 {
        let (mut whole, mut lossy) = (ve(far), ve(far));
        let mut last = (0.0, 0.0);
        for (k, &m) in all.iter().enumerate() {
            let (_, out) = whole.step(m);
            if (10..10 + gap).contains(&k) {
                continue;
            }
            let (_, lossy_out) = lossy.step(m);
            last = (out.position_rad, lossy_out.position_rad);
        }
        assert!((last.0 - last.1).abs() < 1e-12, "gap {gap}: {last:?}");
    }
}

/// What the haptic half puts on each `u_r`: its sequence number, the running sum the VE
/// rebuilds lost ones from, and the angle the drift compensation pulls towards.
#[test]
fn the_haptic_half_numbers_sums_and_locates_every_u_it_sends() {
    use haptic_driver::rate::{DownsampleRule, RateRatio};
    use haptic_driver::scheme::wave::{DownWave, WaveHaptic};
    use haptic_driver::scheme::{HapticHalf, Port};

    #[derive(Default)]
    struct Sent(Vec<UpWave>);
    impl Port<UpWave, DownWave> for Sent {
        fn send(&mut self, message: UpWave) {
            self.0.push(message);
        }
        fn recv(&mut self) -> Option<DownWave> {
            None
        }
    }
    let n = 5;
    let mut haptic = WaveHaptic::new(
        WaveImpedance::new(1.5).unwrap(),
        1e-3,
        RateRatio::new(n).unwrap(),
        DownsampleRule::Mean,
    );
    haptic.start(1.0);
    let mut port = Sent::default();
    let angle = |k: u32| 1.0 + 1e-3 * f64::from(k * k);
    for k in 1..=4 * n {
        let _ = haptic.step(angle(k), &mut port);
    }
    assert_eq!(port.0.len(), 4);
    let mut sum = 0.0;
    for (seq, up) in port.0.iter().enumerate() {
        sum += up.u;
        assert_eq!(up.seq, seq as u64);
        assert!((up.sum - sum).abs() < 1e-12, "{up:?}");
        assert!(up.u > 0.0, "moving in: {up:?}");
        // sent with the period's last sample (mean rule): the angle measured then
        assert_eq!(up.position_rad, angle((seq as u32 + 1) * n));
    }
}
