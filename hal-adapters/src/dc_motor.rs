//! A brushed DC motor on a PWM H-bridge, commanded in torque.
//!
//! Torque becomes a signed duty cycle through the motor model: the current the torque needs,
//! `i = τ/k_t` (torque constant at the handle, transmission included), the voltage that drives
//! it at stall, `v = i·R`, as a fraction of the supply, `d = v/V` (a voltage-mode drive; the
//! back-EMF is left to the controller, as in most haptic devices). The torque limit is what
//! both the current limit and the supply allow, `k_t·min(i_max, V/R)`; a command beyond it is
//! saturated, and a NaN is refused, before any pin is touched.
//!
//! Two wirings: [`PwmDir`] (one PWM for magnitude, one pin for direction, e.g. DRV8876 in
//! PH/EN mode) and [`TwoPwm`] (one PWM per half-bridge, e.g. TB6612FNG or a DRV8833 IN1/IN2).
//! Both share an enable pin that powers the stage.
//!
//! ```
//! use embedded_hal_mock::eh1::digital::{Mock as Pin, State::{High, Low}, Transaction as P};
//! use embedded_hal_mock::eh1::pwm::{Mock as Pwm, Transaction as D};
//! use haptic_hal::{Motor, NewtonMeters};
//! use haptic_hal_adapters::dc_motor::{DcMotor, MotorModel, PwmDir};
//!
//! let model = MotorModel { torque_constant_nm_per_a: 0.25, resistance_ohm: 2.0, supply_v: 12.0, current_limit_a: 4.0 };
//! // enable: coast (duty 0); then magnitude to zero, direction, magnitude
//! let mut pwm = Pwm::new(&[D::max_duty_cycle(1000), D::set_duty_cycle(0), D::set_duty_cycle(0), D::set_duty_cycle(250)]);
//! let mut dir = Pin::new(&[P::set(High)]);
//! let mut enable = Pin::new(&[P::set(High)]);
//! let mut motor = DcMotor::new(PwmDir::new(pwm.clone(), dir.clone()), enable.clone(), model).unwrap();
//! motor.enable().unwrap();
//! motor.set_torque(NewtonMeters(0.375)).unwrap(); // 1.5 A · 2 Ω = 3 V = 25 % of 12 V
//! pwm.done();
//! dir.done();
//! enable.done();
//! ```

use embedded_hal::digital::{self, OutputPin};
use embedded_hal::pwm::{self, SetDutyCycle};
use haptic_hal::motor::{self, ErrorKind, Motor};
use haptic_hal::range::{positive, OutOfRange};
use haptic_hal::units::NewtonMeters;

/// The electrical and mechanical constants of the motor, at the handle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorModel {
    /// Torque per ampere at the handle (motor constant × transmission ratio), N·m/A.
    pub torque_constant_nm_per_a: f64,
    /// Winding resistance, Ω.
    pub resistance_ohm: f64,
    /// Supply voltage of the bridge, V.
    pub supply_v: f64,
    /// Largest current allowed, A.
    pub current_limit_a: f64,
}

impl MotorModel {
    /// Checks that every constant is finite and positive.
    ///
    /// # Errors
    /// The first constant out of range.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        positive("motor.torque_constant_nm_per_a", self.torque_constant_nm_per_a)?;
        positive("motor.resistance_ohm", self.resistance_ohm)?;
        positive("motor.supply_v", self.supply_v)?;
        positive("motor.current_limit_a", self.current_limit_a).map(drop)
    }

    /// `k_t·min(i_max, V/R)`.
    #[must_use]
    pub fn torque_limit(&self) -> NewtonMeters {
        NewtonMeters(
            self.torque_constant_nm_per_a * self.current_limit_a.min(self.supply_v / self.resistance_ohm),
        )
    }

    /// The signed duty fraction (−1 to 1) for a torque within the limit.
    #[must_use]
    pub fn duty_fraction(&self, torque: NewtonMeters) -> f64 {
        (torque.0 / self.torque_constant_nm_per_a * self.resistance_ohm / self.supply_v).clamp(-1.0, 1.0)
    }
}

/// Which way the bridge drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Positive torque (+θ).
    Forward,
    /// Negative torque.
    Reverse,
}

/// An H-bridge's inputs.
pub trait Bridge {
    /// What its pins return on failure.
    type Error: core::fmt::Debug;
    /// The PWM's full-scale duty.
    fn max_duty(&self) -> u16;
    /// Drives `direction` at `duty` (0 to [`max_duty`](Bridge::max_duty)).
    ///
    /// # Errors
    /// A pin error.
    fn drive(&mut self, direction: Direction, duty: u16) -> Result<(), Self::Error>;
    /// Shorts the motor's terminals (dynamic braking), where the wiring can.
    ///
    /// # Errors
    /// A pin error.
    fn brake(&mut self) -> Result<(), Self::Error>;
    /// No drive: the motor's terminals float (or, for PWM + DIR drivers, the driver's own
    /// zero-duty state).
    ///
    /// # Errors
    /// A pin error.
    fn coast(&mut self) -> Result<(), Self::Error>;
}

/// A pin of a bridge failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BridgeError<E1, E2> {
    /// The first pin (the PWM, or the forward PWM).
    First(E1),
    /// The second pin (the direction pin, or the reverse PWM).
    Second(E2),
}

impl<E1, E2> core::fmt::Display for BridgeError<E1, E2> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::First(_) => "bridge PWM (forward) pin failed",
            Self::Second(_) => "bridge direction (reverse PWM) pin failed",
        })
    }
}

impl<E1: core::error::Error + 'static, E2: core::error::Error + 'static> core::error::Error
    for BridgeError<E1, E2>
{
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::First(e) => Some(e),
            Self::Second(e) => Some(e),
        }
    }
}

/// One PWM for the magnitude and a direction pin (high: forward).
#[derive(Debug)]
pub struct PwmDir<P, D> {
    pwm: P,
    dir: D,
    max_duty: u16,
}

impl<P: SetDutyCycle, D: OutputPin> PwmDir<P, D> {
    /// The wiring; reads the PWM's full-scale duty once.
    pub fn new(pwm: P, dir: D) -> Self {
        let max_duty = pwm.max_duty_cycle();
        Self { pwm, dir, max_duty }
    }

    /// Gives the pins back.
    pub fn release(self) -> (P, D) {
        (self.pwm, self.dir)
    }
}

impl<P: SetDutyCycle, D: OutputPin> Bridge for PwmDir<P, D> {
    type Error = BridgeError<<P as pwm::ErrorType>::Error, <D as digital::ErrorType>::Error>;
    fn max_duty(&self) -> u16 {
        self.max_duty
    }
    fn drive(&mut self, direction: Direction, duty: u16) -> Result<(), Self::Error> {
        if duty == 0 {
            return self.pwm.set_duty_cycle(0).map_err(BridgeError::First);
        }
        // magnitude to zero first, so the direction never flips under load
        self.pwm.set_duty_cycle(0).map_err(BridgeError::First)?;
        match direction {
            Direction::Forward => self.dir.set_high(),
            Direction::Reverse => self.dir.set_low(),
        }
        .map_err(BridgeError::Second)?;
        self.pwm.set_duty_cycle(duty).map_err(BridgeError::First)
    }
    fn brake(&mut self) -> Result<(), Self::Error> {
        self.pwm.set_duty_cycle(0).map_err(BridgeError::First)
    }
    fn coast(&mut self) -> Result<(), Self::Error> {
        self.pwm.set_duty_cycle(0).map_err(BridgeError::First)
    }
}

/// One PWM per half-bridge: forward drives the first, reverse the second.
#[derive(Debug)]
pub struct TwoPwm<P1, P2> {
    forward: P1,
    reverse: P2,
    max_duty: u16,
}

impl<P1: SetDutyCycle, P2: SetDutyCycle> TwoPwm<P1, P2> {
    /// The wiring; reads the full-scale duty once (the PWMs must share it).
    pub fn new(forward: P1, reverse: P2) -> Self {
        let max_duty = forward.max_duty_cycle();
        Self { forward, reverse, max_duty }
    }

    /// Gives the pins back.
    pub fn release(self) -> (P1, P2) {
        (self.forward, self.reverse)
    }
}

impl<P1: SetDutyCycle, P2: SetDutyCycle> Bridge for TwoPwm<P1, P2> {
    type Error = BridgeError<<P1 as pwm::ErrorType>::Error, <P2 as pwm::ErrorType>::Error>;
    fn max_duty(&self) -> u16 {
        self.max_duty
    }
    fn drive(&mut self, direction: Direction, duty: u16) -> Result<(), Self::Error> {
        // the idle side first, so both sides never drive at once
        match direction {
            Direction::Forward => {
                self.reverse.set_duty_cycle(0).map_err(BridgeError::Second)?;
                self.forward.set_duty_cycle(duty).map_err(BridgeError::First)
            }
            Direction::Reverse => {
                self.forward.set_duty_cycle(0).map_err(BridgeError::First)?;
                self.reverse.set_duty_cycle(duty).map_err(BridgeError::Second)
            }
        }
    }
    fn brake(&mut self) -> Result<(), Self::Error> {
        self.forward.set_duty_cycle(self.max_duty).map_err(BridgeError::First)?;
        self.reverse.set_duty_cycle(self.max_duty).map_err(BridgeError::Second)
    }
    fn coast(&mut self) -> Result<(), Self::Error> {
        self.forward.set_duty_cycle(0).map_err(BridgeError::First)?;
        self.reverse.set_duty_cycle(0).map_err(BridgeError::Second)
    }
}

/// A motor driver failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DcMotorError<BE, EE> {
    /// A bridge pin failed (the motor was then disabled, as far as the pins allowed).
    Bridge(BE),
    /// The enable pin failed.
    Enable(EE),
    /// The torque was NaN; no pin was touched.
    InvalidCommand,
    /// A torque was commanded while disabled; no pin was touched.
    Disabled,
}

impl<BE, EE> core::fmt::Display for DcMotorError<BE, EE> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Bridge(_) => "motor bridge pin failed; motor disabled",
            Self::Enable(_) => "motor enable pin failed",
            Self::InvalidCommand => "torque command is NaN",
            Self::Disabled => "torque commanded while the motor is disabled",
        })
    }
}

impl<BE: core::error::Error + 'static, EE: core::error::Error + 'static> core::error::Error
    for DcMotorError<BE, EE>
{
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Bridge(e) => Some(e),
            Self::Enable(e) => Some(e),
            _ => None,
        }
    }
}

impl<BE: core::fmt::Debug, EE: core::fmt::Debug> motor::Error for DcMotorError<BE, EE> {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Bridge(_) | Self::Enable(_) => ErrorKind::Io,
            Self::InvalidCommand => ErrorKind::InvalidCommand,
            Self::Disabled => ErrorKind::Disabled,
        }
    }
}

/// A torque-commanded DC motor on an H-bridge with an enable pin.
#[derive(Debug)]
pub struct DcMotor<B, E> {
    bridge: B,
    enable: E,
    model: MotorModel,
    enabled: bool,
    saturated: u32,
}

type DriverError<B, E> = DcMotorError<<B as Bridge>::Error, <E as digital::ErrorType>::Error>;

impl<B: Bridge, E: OutputPin> DcMotor<B, E> {
    /// A disabled motor.
    ///
    /// # Errors
    /// [`OutOfRange`] for an invalid motor model.
    pub fn new(bridge: B, enable: E, model: MotorModel) -> Result<Self, OutOfRange> {
        model.validate()?;
        Ok(Self { bridge, enable, model, enabled: false, saturated: 0 })
    }

    /// Torque commands clamped at the limit so far.
    #[must_use]
    pub fn saturated_commands(&self) -> u32 {
        self.saturated
    }

    /// Brakes the motor (shorted terminals, where the wiring can), staying enabled.
    ///
    /// # Errors
    /// A bridge pin error.
    pub fn brake(&mut self) -> Result<(), DriverError<B, E>> {
        self.bridge.brake().map_err(DcMotorError::Bridge)
    }

    /// Lets the motor coast (no drive), staying enabled.
    ///
    /// # Errors
    /// A bridge pin error.
    pub fn coast(&mut self) -> Result<(), DriverError<B, E>> {
        self.bridge.coast().map_err(DcMotorError::Bridge)
    }

    /// Gives the bridge and the enable pin back.
    pub fn release(self) -> (B, E) {
        (self.bridge, self.enable)
    }
}

impl<B: Bridge, E: OutputPin> motor::ErrorType for DcMotor<B, E> {
    type Error = DriverError<B, E>;
}

impl<B: Bridge, E: OutputPin> Motor for DcMotor<B, E> {
    fn set_torque(&mut self, torque: NewtonMeters) -> Result<(), Self::Error> {
        if torque.0.is_nan() {
            return Err(DcMotorError::InvalidCommand);
        }
        if !self.enabled {
            return Err(DcMotorError::Disabled);
        }
        let limited = torque.saturate(self.model.torque_limit());
        self.saturated += u32::from(limited != torque);
        let fraction = self.model.duty_fraction(limited);
        let duty = round_positive(fraction.abs() * f64::from(self.bridge.max_duty())) as u16;
        let direction = if fraction < 0.0 { Direction::Reverse } else { Direction::Forward };
        if let Err(e) = self.bridge.drive(direction, duty) {
            let _ = self.disable();
            return Err(DcMotorError::Bridge(e));
        }
        Ok(())
    }

    fn torque_limit(&self) -> NewtonMeters {
        self.model.torque_limit()
    }

    fn enable(&mut self) -> Result<(), Self::Error> {
        self.bridge.coast().map_err(DcMotorError::Bridge)?;
        self.enable.set_high().map_err(DcMotorError::Enable)?;
        self.enabled = true;
        Ok(())
    }

    fn disable(&mut self) -> Result<(), Self::Error> {
        self.enabled = false;
        let coasted = self.bridge.coast().map_err(DcMotorError::Bridge);
        self.enable.set_low().map_err(DcMotorError::Enable)?;
        coasted
    }
}

/// Rounds a non-negative value half up, without `std` (`f64::round` needs it).
fn round_positive(x: f64) -> f64 {
    let t = x as i64 as f64;
    if x - t >= 0.5 {
        t + 1.0
    } else {
        t
    }
}
