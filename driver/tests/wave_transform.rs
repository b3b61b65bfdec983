//! Property tests of the wave transform (paper eqs. 8–10).

use haptic_driver::wave::{wave_power, Wave, WaveImpedance};
use proptest::prelude::*;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * scale.max(1.0)
}

proptest! {
    #[test]
    fn decode_inverts_encode(b in 1e-3..1e3_f64, velocity in -1e3..1e3_f64, force in -1e3..1e3_f64) {
        let z = WaveImpedance::new(b).unwrap();
        let (v2, f2) = z.decode(z.encode(velocity, force));
        let scale = velocity.abs() * b.max(1.0) + force.abs() / b.min(1.0);
        prop_assert!(close(v2, velocity, scale), "{} vs {}", v2, velocity);
        prop_assert!(close(f2, force, scale), "{} vs {}", f2, force);
    }

    #[test]
    fn power_identity_holds(b in 1e-3..1e3_f64, velocity in -1e3..1e3_f64, force in -1e3..1e3_f64) {
        let z = WaveImpedance::new(b).unwrap();
        let power = wave_power(z.encode(velocity, force));
        let scale = (b * velocity * velocity + force * force / b) * 0.5;
        prop_assert!(close(power, velocity * force, scale), "{} vs {}", power, velocity * force);
    }

    #[test]
    fn haptic_side_is_transform_one(b in 1e-3..1e3_f64, velocity in -1e2..1e2_f64, v_l in -1e2..1e2_f64) {
        let z = WaveImpedance::new(b).unwrap();
        let (force, u_l) = z.haptic_side(velocity, v_l);
        let wave = z.encode(velocity, force);
        let scale = (b * velocity).abs() + v_l.abs() * z.sqrt_2b() + 1.0;
        prop_assert!(close(wave.u, u_l, scale) && close(wave.v, v_l, scale), "{:?} vs {} {}", wave, u_l, v_l);
    }

    #[test]
    fn environment_side_is_transform_two(b in 1e-3..1e3_f64, u_r in -1e2..1e2_f64, force in -1e2..1e2_f64) {
        let z = WaveImpedance::new(b).unwrap();
        let (velocity, v_r) = z.environment_side(u_r, force);
        let wave = z.encode(velocity, force);
        let scale = u_r.abs() + force.abs() / z.sqrt_2b() + 1.0;
        prop_assert!(close(wave.u, u_r, scale) && close(wave.v, v_r, scale), "{:?} vs {} {}", wave, u_r, v_r);
        let power = wave_power(Wave { u: u_r, v: v_r });
        prop_assert!(close(power, velocity * force, scale * scale), "{} vs {}", power, velocity * force);
    }
}

#[test]
fn invalid_impedances_are_refused() {
    for b in [0.0, -1.5, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let error = WaveImpedance::new(b).unwrap_err();
        assert_eq!(error.name, "b");
    }
}
