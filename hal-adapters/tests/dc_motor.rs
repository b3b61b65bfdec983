//! The DC motor driver, duty cycle by duty cycle and pin by pin.

use embedded_hal_mock::eh1::digital::{Mock as Pin, State::High, State::Low, Transaction as P};
use embedded_hal_mock::eh1::pwm::{Mock as Pwm, Transaction as D};
use embedded_hal_mock::eh1::MockError;
use haptic_hal::motor::{Error as _, ErrorKind};
use haptic_hal::{Motor, NewtonMeters};
use haptic_hal_adapters::dc_motor::{DcMotor, DcMotorError, MotorModel, PwmDir, TwoPwm};

/// 0.25 N·m/A, 2 Ω, 12 V, 4 A: the limit is 0.25 × min(4, 6) = 1 N·m; 1 N·m is 4 A, 8 V, 2/3 duty.
const MODEL: MotorModel =
    MotorModel { torque_constant_nm_per_a: 0.25, resistance_ohm: 2.0, supply_v: 12.0, current_limit_a: 4.0 };

#[test]
fn pwm_dir_forward_reverse_and_zero() {
    let mut pwm = Pwm::new(&[
        D::max_duty_cycle(1200),
        D::set_duty_cycle(0),   // enable: coast
        D::set_duty_cycle(0),   // forward: magnitude to zero before the direction
        D::set_duty_cycle(300), // 0.375 N·m = 1.5 A = 3 V = 25 %
        D::set_duty_cycle(0),
        D::set_duty_cycle(150), // −0.1875 N·m: 12.5 % reverse
        D::set_duty_cycle(0),   // zero torque: magnitude only
        D::set_duty_cycle(0),   // disable: coast
    ]);
    let mut dir = Pin::new(&[P::set(High), P::set(Low)]);
    let mut enable = Pin::new(&[P::set(High), P::set(Low)]);
    let mut motor = DcMotor::new(PwmDir::new(pwm.clone(), dir.clone()), enable.clone(), MODEL).unwrap();
    motor.enable().unwrap();
    motor.set_torque(NewtonMeters(0.375)).unwrap();
    motor.set_torque(NewtonMeters(-0.1875)).unwrap();
    motor.set_torque(NewtonMeters(0.0)).unwrap();
    motor.disable().unwrap();
    pwm.done();
    dir.done();
    enable.done();
}

#[test]
fn saturation_happens_before_any_pin_is_touched() {
    let mut pwm = Pwm::new(&[
        D::max_duty_cycle(1200),
        D::set_duty_cycle(0),
        D::set_duty_cycle(0),
        D::set_duty_cycle(800),
    ]);
    let mut dir = Pin::new(&[P::set(Low)]);
    let mut enable = Pin::new(&[P::set(High)]);
    let mut motor = DcMotor::new(PwmDir::new(pwm.clone(), dir.clone()), enable.clone(), MODEL).unwrap();
    assert_eq!(motor.torque_limit(), NewtonMeters(1.0));
    motor.enable().unwrap();
    motor.set_torque(NewtonMeters(-50.0)).unwrap(); // clamped to −1 N·m: 8 V of 12 = 800/1200
    assert_eq!(motor.saturated_commands(), 1);
    pwm.done();
    dir.done();
    enable.done();
}

#[test]
fn nan_and_disabled_commands_touch_no_pin() {
    let mut pwm = Pwm::new(&[D::max_duty_cycle(1200)]);
    let mut dir = Pin::new(&[]);
    let mut enable = Pin::new(&[]);
    let mut motor = DcMotor::new(PwmDir::new(pwm.clone(), dir.clone()), enable.clone(), MODEL).unwrap();
    let disabled = motor.set_torque(NewtonMeters(0.1)).unwrap_err();
    assert_eq!(disabled.kind(), ErrorKind::Disabled);
    assert_eq!(disabled, DcMotorError::Disabled);
    let nan = motor.set_torque(NewtonMeters(f64::NAN)).unwrap_err();
    assert_eq!(nan.kind(), ErrorKind::InvalidCommand);
    assert_eq!(nan, DcMotorError::InvalidCommand);
    pwm.done();
    dir.done();
    enable.done();
}

#[test]
fn two_pwm_drives_one_side_at_a_time_and_brakes_and_coasts() {
    let mut forward = Pwm::new(&[
        D::max_duty_cycle(1000),
        D::set_duty_cycle(0),    // enable: coast
        D::set_duty_cycle(250),  // forward 0.375 N·m
        D::set_duty_cycle(0),    // reverse: forward side off first
        D::set_duty_cycle(1000), // brake
        D::set_duty_cycle(0),    // coast
    ]);
    let mut reverse = Pwm::new(&[
        D::set_duty_cycle(0),
        D::set_duty_cycle(0),
        D::set_duty_cycle(500), // reverse 0.75 N·m = 3 A = 6 V = 50 %
        D::set_duty_cycle(1000),
        D::set_duty_cycle(0),
    ]);
    let mut enable = Pin::new(&[P::set(High)]);
    let mut motor =
        DcMotor::new(TwoPwm::new(forward.clone(), reverse.clone()), enable.clone(), MODEL).unwrap();
    motor.enable().unwrap();
    motor.set_torque(NewtonMeters(0.375)).unwrap();
    motor.set_torque(NewtonMeters(-0.75)).unwrap();
    motor.brake().unwrap();
    motor.coast().unwrap();
    forward.done();
    reverse.done();
    enable.done();
}

#[test]
fn a_pin_error_disables_the_motor_and_reports_io() {
    let error = MockError::Io(std::io::ErrorKind::BrokenPipe);
    let mut pwm = Pwm::new(&[
        D::max_duty_cycle(1200),
        D::set_duty_cycle(0),
        D::set_duty_cycle(0),
        D::set_duty_cycle(300).with_error(error.clone()),
        D::set_duty_cycle(0), // disabled after the failure: coast
    ]);
    let mut dir = Pin::new(&[P::set(High)]);
    let mut enable = Pin::new(&[P::set(High), P::set(Low)]);
    let mut motor = DcMotor::new(PwmDir::new(pwm.clone(), dir.clone()), enable.clone(), MODEL).unwrap();
    motor.enable().unwrap();
    let failure = motor.set_torque(NewtonMeters(0.375)).unwrap_err();
    assert_eq!(failure.kind(), ErrorKind::Io);
    assert!(std::error::Error::source(&failure).is_some());
    assert_eq!(motor.set_torque(NewtonMeters(0.1)).unwrap_err(), DcMotorError::Disabled);
    pwm.done();
    dir.done();
    enable.done();
}

#[test]
fn an_invalid_motor_model_is_refused() {
    let mut pwm = Pwm::new(&[D::max_duty_cycle(100)]);
    let (mut dir, mut enable) = (Pin::new(&[]), Pin::new(&[]));
    let bad = MotorModel { resistance_ohm: 0.0, ..MODEL };
    let error = DcMotor::new(PwmDir::new(pwm.clone(), dir.clone()), enable.clone(), bad).unwrap_err();
    assert_eq!(error.name, "motor.resistance_ohm");
    pwm.done();
    dir.done();
    enable.done();
}
