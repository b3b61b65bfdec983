//! The conventional multirate scheme (paper Fig. 1): velocity and position go to the VE
//! through a downsampler, the VE's force comes back through a hold, and a controller damper
//! `B` adds `B·ẋ` every control period to dissipate what the rate transitions generate.
//!
//! A force that arrives takes effect in the same control step (the paper's
//! `f(k_ve, 0) = f_ve(k_ve, 0)`): over an ideal link the VE half runs inside the step. With
//! `n = 1` and `B = 0` this is the single-rate reference: the wall computed from the
//! current sample every period.

use super::{DownMessage, HapticHalf, HapticOutput, Message, Port, UpMessage, VeHalf, VeOutput};
use crate::rate::{DownsampleRule, Downsampler, Hold, RateRatio};
use crate::velocity::{VelocityEstimator, VelocityFilter};
use haptic_ve::{Environment, Integration, PlanarBodies, Step};

/// A sampled handle state sent to the VE.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PowerSample {
    /// Position at the moment of sending, rad.
    pub position_rad: f64,
    /// Velocity through the downsampler (first sample or period mean), rad/s.
    pub velocity_rad_s: f64,
}

impl Message for PowerSample {
    type Wire = UpMessage;
    fn poisoned() -> Self {
        Self { position_rad: f64::NAN, velocity_rad_s: f64::NAN }
    }
    fn to_wire(self) -> UpMessage {
        UpMessage::Power { position_rad: self.position_rad, velocity_rad_s: self.velocity_rad_s }
    }
    fn from_wire(wire: UpMessage) -> Option<Self> {
        match wire {
            UpMessage::Power { position_rad, velocity_rad_s } => Some(Self { position_rad, velocity_rad_s }),
            UpMessage::Wave { .. } => None,
        }
    }
}

/// The VE's force on the link, N·m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceSample(pub f64);

impl From<f64> for ForceSample {
    fn from(value: f64) -> Self {
        Self(value)
    }
}

impl Message for ForceSample {
    type Wire = DownMessage;
    fn poisoned() -> Self {
        Self(f64::NAN)
    }
    fn to_wire(self) -> DownMessage {
        DownMessage::Power { force_nm: self.0 }
    }
    fn from_wire(wire: DownMessage) -> Option<Self> {
        match wire {
            DownMessage::Power { force_nm } => Some(Self(force_nm)),
            DownMessage::Wave { .. } | DownMessage::Model { .. } => None,
        }
    }
}

/// Haptic side of the conventional scheme.
#[derive(Clone, Copy, Debug)]
pub struct PowerHaptic {
    velocity: VelocityEstimator,
    period_s: f64,
    downsampler: Downsampler,
    hold: Hold,
    damping: f64,
}

impl PowerHaptic {
    /// The haptic half at control period `period_s`, ratio `n`, controller damper `damping`.
    #[must_use]
    pub fn new(period_s: f64, n: RateRatio, rule: DownsampleRule, damping_nms_per_rad: f64) -> Self {
        Self {
            velocity: VelocityEstimator::new(VelocityFilter::Backward, period_s),
            period_s,
            downsampler: Downsampler::new(rule, n),
            hold: Hold::new(0.0),
            damping: damping_nms_per_rad,
        }
    }

    /// The same half estimating velocity with `filter` (see [`crate::velocity`]).
    #[must_use]
    pub fn with_velocity(mut self, filter: VelocityFilter) -> Self {
        self.velocity = VelocityEstimator::new(filter, self.period_s);
        self
    }
}

impl HapticHalf for PowerHaptic {
    type Up = PowerSample;
    /// The VE's force.
    type Down = ForceSample;

    fn start(&mut self, position_rad: f64) {
        self.velocity.start(position_rad);
        self.hold.set(0.0);
    }

    #[inline]
    fn step<P: Port<PowerSample, ForceSample>>(&mut self, position_rad: f64, port: &mut P) -> HapticOutput {
        let velocity = self.velocity.update(position_rad);
        if let Some(velocity_rad_s) = self.downsampler.push(velocity) {
            port.send(PowerSample { position_rad, velocity_rad_s });
        }
        if let Some(ForceSample(force)) = port.recv() {
            self.hold.set(force);
        }
        HapticOutput {
            force_nm: self.hold.get() + self.damping * velocity,
            velocity_rad_s: velocity,
            wave: None,
        }
    }
}

/// VE side of the conventional scheme: the environment at the sampled position and velocity
/// (for the wall the paper's `K(θ − θ_w) + D·θ̇`, explicit), or evaluated at the end of the VE
/// step, `θ + θ̇·T_ve` ([`Integration::Implicit`]).
#[derive(Clone, Copy, Debug)]
pub struct PowerVe<E> {
    step: Step,
    environment: E,
    stored_j: f64,
    /// The last sampled position, rad.
    position_rad: f64,
}

impl<E: Environment> PowerVe<E> {
    /// The VE half with VE period `period_s`, its environment explicit.
    #[must_use]
    pub fn new(period_s: f64, environment: E) -> Self {
        Self::with_integration(period_s, environment, Integration::Explicit)
    }

    /// The VE half evaluating its environment as `integration` says.
    #[must_use]
    pub fn with_integration(period_s: f64, environment: E, integration: Integration) -> Self {
        Self { step: Step::new(period_s, integration), environment, stored_j: 0.0, position_rad: 0.0 }
    }

    /// The environment.
    #[must_use]
    pub fn environment(&self) -> &E {
        &self.environment
    }
}

impl<E: Environment> VeHalf for PowerVe<E> {
    type Up = PowerSample;
    type Down = ForceSample;

    fn start(&mut self, position_rad: f64) {
        self.environment.reset(position_rad);
        self.stored_j = self.environment.stored_energy(position_rad);
        self.position_rad = position_rad;
    }

    fn update(&mut self, sample: PowerSample, out: &mut VeOutput) -> ForceSample {
        let force = self.environment.power_step(sample.position_rad, sample.velocity_rad_s, self.step);
        *out = VeOutput {
            position_rad: sample.position_rad,
            velocity_rad_s: sample.velocity_rad_s,
            force_nm: force,
            penetration_rad: self.environment.penetration(sample.position_rad),
            wave: None,
            work_j: sample.velocity_rad_s * force * self.step.duration_s,
            replayed: 0,
            stored_j: self.environment.stored_energy(sample.position_rad),
            stored_before_j: self.stored_j,
            tank_j: None,
            correction_rad: 0.0,
            state: self.environment.state(),
            bodies: PlanarBodies::new(),
            tuned: None,
        };
        self.environment.bodies(&mut out.bodies);
        self.stored_j = out.stored_j;
        self.position_rad = sample.position_rad;
        ForceSample(force)
    }

    fn period_s(&self) -> f64 {
        self.step.duration_s
    }

    fn tunable_environment(&mut self) -> Option<(&mut dyn Environment, f64)> {
        Some((&mut self.environment, self.position_rad))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::{ForceSample, PowerSample};
    use crate::scheme::Port;

    /// A port whose VE half always answers with the same force, N·m: the unit tests of the
    /// schemes on the conventional path.
    pub(crate) struct Answer(pub f64);

    impl Port<PowerSample, ForceSample> for Answer {
        fn send(&mut self, _: PowerSample) {}
        fn recv(&mut self) -> Option<ForceSample> {
            Some(ForceSample(self.0))
        }
    }
}
