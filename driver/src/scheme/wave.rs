//! The multirate wave transform (paper Fig. 4): the haptic side encodes `u_l` every T, the
//! downsampler sends one `u_r` per VE period, the VE side answers with `v_r`, and the haptic
//! side holds it as `v_l` until the next one.
//!
//! The returning wave is held at most one VE period ([`WaveHold`]): a late or stalled VE
//! leaves zero, not a stale `v` delivering energy nobody paid for.
//!
//! Timing: a returning `v_r` takes effect from the control step after it arrives, because
//! the step that emitted `u_l` had already used the old `v_l` (the wave identity
//! `ẋ·f = (u_l² − v_l²)/2` holds step by step). That one-step latency is a delay on a wave
//! variable, which is passive.

use super::{BackwardDifference, HapticHalf, HapticOutput, Message, Port, VeHalf, VeOutput};
use crate::rate::{DownsampleRule, Downsampler, RateRatio, WaveHold};
use crate::ve::{Environment, VirtualWall};
use crate::wave::{Wave, WaveImpedance};

/// One wave sample on the link (`u_r` up, `v_r` down).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WaveSample(pub f64);

impl From<f64> for WaveSample {
    fn from(value: f64) -> Self {
        Self(value)
    }
}

impl Message for WaveSample {
    /// A lost wave sample is replaced by zero, which carries no energy (Secchi et al.): a
    /// lossy wave channel stays passive.
    fn on_loss() -> Option<Self> {
        Some(Self(0.0))
    }
    fn poisoned() -> Self {
        Self(f64::NAN)
    }
}

/// Haptic side of the wave scheme: transform I, downsampler on `u`, hold on `v`.
#[derive(Clone, Copy, Debug)]
pub struct WaveHaptic {
    b: WaveImpedance,
    velocity: BackwardDifference,
    downsampler: Downsampler,
    hold: WaveHold,
    n: RateRatio,
}

impl WaveHaptic {
    /// The haptic half at impedance `b`, control period `period_s`, ratio `n`.
    #[must_use]
    pub fn new(b: WaveImpedance, period_s: f64, n: RateRatio, rule: DownsampleRule) -> Self {
        Self {
            b,
            velocity: BackwardDifference::new(period_s),
            downsampler: Downsampler::new(rule, n),
            hold: WaveHold::new(n),
            n,
        }
    }
}

impl HapticHalf for WaveHaptic {
    /// `u_r`, one per VE period.
    type Up = WaveSample;
    /// `v_r`, one per VE period.
    type Down = WaveSample;

    fn start(&mut self, position_rad: f64) {
        self.velocity.start(position_rad);
        self.hold = WaveHold::new(self.n);
    }

    #[inline]
    fn step<P: Port<WaveSample, WaveSample>>(&mut self, position_rad: f64, port: &mut P) -> HapticOutput {
        let velocity = self.velocity.update(position_rad);
        let v_l = self.hold.take();
        let (force_nm, u_l) = self.b.haptic_side(velocity, v_l);
        if let Some(u_r) = self.downsampler.push(u_l) {
            port.send(WaveSample(u_r));
        }
        if let Some(WaveSample(v_r)) = port.recv() {
            self.hold.set(v_r);
        }
        HapticOutput { force_nm, velocity_rad_s: velocity, wave: Some(Wave { u: u_l, v: v_l }) }
    }
}

/// VE side of the wave scheme: transform II around the wall, with the VE's own position.
///
/// The algebraic loop (the wall's force depends on the velocity the wave implies, and that
/// velocity on the force) is solved exactly by [`Environment::wave_response`], with the
/// spring evaluated at the end of the VE step (implicit, hence passive). The VE position
/// then advances by `ẋ_ve·T_ve`.
#[derive(Clone, Copy, Debug)]
pub struct WaveVe {
    b: WaveImpedance,
    period_s: f64,
    wall: VirtualWall,
    position_rad: f64,
}

impl WaveVe {
    /// The VE half at impedance `b` and VE period `period_s`.
    #[must_use]
    pub fn new(b: WaveImpedance, period_s: f64, wall: VirtualWall) -> Self {
        Self { b, period_s, wall, position_rad: 0.0 }
    }
}

impl VeHalf for WaveVe {
    type Up = WaveSample;
    type Down = WaveSample;

    fn start(&mut self, position_rad: f64) {
        self.position_rad = position_rad;
    }

    fn step(&mut self, WaveSample(u_r): WaveSample) -> (WaveSample, VeOutput) {
        let w = self.b.sqrt_2b() * u_r;
        let (velocity, force) = self.wall.wave_response(self.position_rad, w, self.b.b(), self.period_s);
        let (_, v_r) = self.b.environment_side(u_r, force);
        self.position_rad += velocity * self.period_s;
        let output = VeOutput {
            position_rad: self.position_rad,
            velocity_rad_s: velocity,
            force_nm: force,
            penetration_rad: self.wall.penetration(self.position_rad),
            wave: Some(Wave { u: u_r, v: v_r }),
        };
        (WaveSample(v_r), output)
    }

    fn period_s(&self) -> f64 {
        self.period_s
    }
}
