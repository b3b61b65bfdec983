//! What the adapters' other tests leave open: each error's text and source, the counter's
//! resolution, a motor limit set by the supply, the direct-drive bridge's brake, rounding of
//! the duty cycle, the saturation count from zero, and the index pin of an encoder without one.

use embedded_hal::digital::InputPin;
use embedded_hal_mock::eh1::digital::{Mock as Pin, State::High, Transaction as P};
use embedded_hal_mock::eh1::pwm::{Mock as Pwm, Transaction as D};
use embedded_hal_mock::eh1::MockError;
use haptic_hal::{Encoder, Motor, NewtonMeters};
use haptic_hal_adapters::counter::{CounterEncoder, CounterError, QuadratureCounter};
use haptic_hal_adapters::dc_motor::{BridgeError, DcMotor, DcMotorError, MotorModel, PwmDir};
use haptic_hal_adapters::quadrature::NoIndex;
use std::error::Error as _;

#[derive(Debug)]
struct Cause;
impl core::fmt::Display for Cause {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("the cause")
    }
}
impl std::error::Error for Cause {}

#[test]
fn every_error_says_what_failed_and_keeps_its_cause() {
    let counter = CounterError(Cause);
    assert_eq!(counter.to_string(), "quadrature counter read failed");
    assert_eq!(counter.source().unwrap().to_string(), "the cause");
    let first: BridgeError<Cause, Cause> = BridgeError::First(Cause);
    let second: BridgeError<Cause, Cause> = BridgeError::Second(Cause);
    assert_eq!(first.to_string(), "bridge PWM (forward) pin failed");
    assert_eq!(second.to_string(), "bridge direction (reverse PWM) pin failed");
    assert!(first.source().is_some() && second.source().is_some());
    type Motor = DcMotorError<Cause, Cause>;
    assert_eq!(Motor::Bridge(Cause).to_string(), "motor bridge pin failed; motor disabled");
    assert_eq!(Motor::Enable(Cause).to_string(), "motor enable pin failed");
    assert_eq!(Motor::InvalidCommand.to_string(), "torque command is NaN");
    assert_eq!(Motor::Disabled.to_string(), "torque commanded while the motor is disabled");
    assert_eq!(Motor::Enable(Cause).source().unwrap().to_string(), "the cause");
    assert!(Motor::Bridge(Cause).source().is_some() && Motor::Disabled.source().is_none());
}

struct Fixed;
impl QuadratureCounter for Fixed {
    type Error = core::convert::Infallible;
    fn count(&mut self) -> Result<u32, Self::Error> {
        Ok(7)
    }
    fn width_bits(&self) -> u32 {
        16
    }
}

#[test]
fn the_counter_encoder_reports_its_resolution() {
    let encoder = CounterEncoder::new(Fixed, 4_000).unwrap();
    assert_eq!(encoder.counts_per_rev(), 4_000);
}

/// 0.5 N·m/A, 2 Ω, 2 V, 4 A: the supply allows only 1 A, so the limit is 0.5 N·m; a torque
/// is `2·τ` of full duty, and a PWM of 8 steps makes it `16·τ` steps.
const SUPPLY_BOUND: MotorModel =
    MotorModel { torque_constant_nm_per_a: 0.5, resistance_ohm: 2.0, supply_v: 2.0, current_limit_a: 4.0 };

#[test]
fn the_supply_bounds_the_torque_and_duty_rounds_half_up() {
    assert_eq!(SUPPLY_BOUND.torque_limit(), NewtonMeters(0.5));
    let mut pwm = Pwm::new(&[
        D::max_duty_cycle(8),
        D::set_duty_cycle(0), // enable: coast
        D::set_duty_cycle(0),
        D::set_duty_cycle(3), // 5/32 N·m: 2.5 steps, up to 3
        D::set_duty_cycle(0),
        D::set_duty_cycle(2), // 0.14 N·m: 2.24 steps, down to 2
        D::set_duty_cycle(0), // brake: the magnitude to zero
    ]);
    let mut dir = Pin::new(&[P::set(High), P::set(High)]);
    let mut enable = Pin::new(&[P::set(High)]);
    let mut motor =
        DcMotor::new(PwmDir::new(pwm.clone(), dir.clone()), enable.clone(), SUPPLY_BOUND).unwrap();
    motor.enable().unwrap();
    assert_eq!(motor.saturated_commands(), 0);
    motor.set_torque(NewtonMeters(5.0 / 32.0)).unwrap();
    motor.set_torque(NewtonMeters(0.14)).unwrap();
    assert_eq!(motor.saturated_commands(), 0, "neither was beyond the limit");
    motor.brake().unwrap();
    pwm.done();
    dir.done();
    enable.done();
}

#[test]
fn a_failing_brake_is_reported() {
    let mut pwm = Pwm::new(&[
        D::max_duty_cycle(8),
        D::set_duty_cycle(0).with_error(MockError::Io(std::io::ErrorKind::Other)),
    ]);
    let mut dir = Pin::new(&[]);
    let mut enable = Pin::new(&[]);
    let mut motor =
        DcMotor::new(PwmDir::new(pwm.clone(), dir.clone()), enable.clone(), SUPPLY_BOUND).unwrap();
    assert!(matches!(motor.brake(), Err(DcMotorError::Bridge(BridgeError::First(_)))));
    pwm.done();
    dir.done();
    enable.done();
}

#[test]
fn an_encoder_without_an_index_never_sees_one() {
    let mut index = NoIndex;
    assert_eq!((index.is_high(), index.is_low()), (Ok(false), Ok(true)));
}
