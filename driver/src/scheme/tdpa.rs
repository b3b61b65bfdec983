//! The time-domain passivity approach (Hannaford & Ryu, "Time-domain passivity control of
//! haptic interfaces", IEEE T-RA 18(1), 2002; Ryu, Kwon & Hannaford, IEEE TCST 12(6), 2004)
//! on the conventional multirate path: the VE's force held between updates (see
//! [`conventional`](super::conventional)), a passivity observer of the energy into the
//! haptic side's port every control period, and a passivity controller, a variable damper
//! that dissipates exactly the deficit the observer reports.
//!
//! The form chosen here:
//!
//! * **Series PC.** The haptic port has impedance causality (the handle's velocity in, a force
//!   out), so the controller is a damper in series, on the same velocity, its force added to
//!   the VE's (Hannaford & Ryu Sec. III-B, eq. (10)–(12)): `f_k = f_1,k + α_k·ẋ_k`, with
//!   `f_1,k` the held VE force plus the conventional damper `B·ẋ_k`.
//! * **The energy reference.** The observer (eq. (6)) sums what the port really took in
//!   through the zero-order hold, `f_{k−1}·(θ_k − θ_{k−1})` (the measured angle, the force
//!   that was held over it; the same sum as the device's measured energy ledger), and adds
//!   the coming period's work of the undamped force at the current velocity, `f_1,k·ẋ_k·T`
//!   (the term Hannaford & Ryu's `ΔT·Σ f(k)·v(k)` counts at step k). When that is negative,
//!   `α_k = −W_k/(T·ẋ_k²)` (eq. (12)): the damper's work over the period at that velocity
//!   cancels the deficit. At `ẋ_k = 0` no damper can act; the deficit waits for motion.
//! * **No cap on α** (as in the 2002 paper). Its known artefacts are the force spikes of a
//!   large deficit met at a small velocity (one encoder count per period: `α·ẋ = −W/(T·ẋ)`)
//!   and chatter between damped and undamped periods, both visible in the damping this half
//!   reports ([`TdpaHaptic::damping_nms_per_rad`]) and in the force.
//!
//! The observer is the core's one [`PassivityObserver`], the same type as the energy
//! ledger's and the drift tank's.

use super::conventional::{ForceSample, PowerHaptic, PowerSample};
use super::{HapticHalf, HapticOutput, Port, SchemeState};
use crate::observer::PassivityObserver;
use crate::rate::{DownsampleRule, RateRatio};
use crate::velocity::VelocityFilter;

/// Haptic side of the time-domain passivity approach (its VE side is the conventional
/// scheme's [`PowerVe`](super::conventional::PowerVe)).
#[derive(Clone, Copy, Debug)]
pub struct TdpaHaptic {
    power: PowerHaptic,
    period_s: f64,
    observer: PassivityObserver,
    position_rad: f64,
    force_nm: f64,
    alpha_nms_per_rad: f64,
    observed_j: f64,
    max_damping: f64,
}

impl TdpaHaptic {
    /// The haptic half at control period `period_s`, ratio `n`, conventional damper
    /// `damping_nms_per_rad` under the passivity controller.
    #[must_use]
    pub fn new(period_s: f64, n: RateRatio, rule: DownsampleRule, damping_nms_per_rad: f64) -> Self {
        Self {
            power: PowerHaptic::new(period_s, n, rule, damping_nms_per_rad),
            period_s,
            observer: PassivityObserver::new(),
            position_rad: 0.0,
            force_nm: 0.0,
            alpha_nms_per_rad: 0.0,
            observed_j: 0.0,
            max_damping: f64::INFINITY,
        }
    }

    /// The same half estimating velocity with `filter`.
    #[must_use]
    pub fn with_velocity(mut self, filter: VelocityFilter) -> Self {
        self.power = self.power.with_velocity(filter);
        self
    }

    /// The same half with the controller's damping capped at `max_damping_nms_per_rad`
    /// (infinite: Hannaford & Ryu's uncapped controller).
    #[must_use]
    pub fn with_max_damping(mut self, max_damping_nms_per_rad: f64) -> Self {
        self.max_damping = max_damping_nms_per_rad;
        self
    }

    /// The passivity observer's energy after the last step's controller, J: the port's
    /// measured energy plus the coming period's predicted work. Never negative after a step
    /// that could act (`ẋ ≠ 0`).
    #[must_use]
    pub fn observed_j(&self) -> f64 {
        self.observed_j
    }

    /// The energy the port has taken in through the hold, measured, J.
    #[must_use]
    pub fn measured_j(&self) -> f64 {
        self.observer.energy_j()
    }

    /// The passivity controller's damping in the last step, N·m·s/rad (0: not acting).
    #[must_use]
    pub fn damping_nms_per_rad(&self) -> f64 {
        self.alpha_nms_per_rad
    }
}

impl HapticHalf for TdpaHaptic {
    type Up = PowerSample;
    type Down = ForceSample;

    fn start(&mut self, position_rad: f64) {
        self.power.start(position_rad);
        self.observer.reset();
        self.position_rad = position_rad;
        self.force_nm = 0.0;
        self.alpha_nms_per_rad = 0.0;
        self.observed_j = 0.0;
    }

    #[inline]
    fn step<P: Port<PowerSample, ForceSample>>(&mut self, position_rad: f64, port: &mut P) -> HapticOutput {
        self.observer.observe(self.force_nm * (position_rad - self.position_rad));
        self.position_rad = position_rad;
        let mut output = self.power.step(position_rad, port);
        let v = output.velocity_rad_s;
        let observed = self.observer.energy_j() + output.force_nm * v * self.period_s;
        self.alpha_nms_per_rad = if observed < 0.0 && v != 0.0 {
            (-observed / (self.period_s * v * v)).min(self.max_damping)
        } else {
            0.0
        };
        output.force_nm += self.alpha_nms_per_rad * v;
        self.observed_j = self.observer.energy_j() + output.force_nm * v * self.period_s;
        self.force_nm = output.force_nm;
        output
    }

    #[inline]
    fn state(&self) -> Option<SchemeState> {
        Some(SchemeState::Tdpa { observer_j: self.observed_j, damping_nms_per_rad: self.alpha_nms_per_rad })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A VE that answers every sample with a force pushing the handle out of a wall it is
    /// leaving: an active environment the controller must tame.
    struct Pushing(f64);

    impl Port<PowerSample, ForceSample> for Pushing {
        fn send(&mut self, _: PowerSample) {}
        fn recv(&mut self) -> Option<ForceSample> {
            Some(ForceSample(self.0))
        }
    }

    #[test]
    fn the_observer_is_the_sum_of_the_held_force_times_the_motion_and_the_controller_zeroes_a_deficit() {
        let n = RateRatio::new(1).unwrap();
        let mut tdpa = TdpaHaptic::new(1e-3, n, DownsampleRule::First, 0.0);
        tdpa.start(0.0);
        // the handle retreats (θ falls) against a positive force: the port hands energy out
        let mut sum = 0.0;
        let mut last = (0.0, 0.0);
        let mut acted = 0;
        for k in 1..200 {
            let theta = -1e-4 * f64::from(k);
            let out = tdpa.step(theta, &mut Pushing(2.0));
            sum += last.1 * (theta - last.0);
            last = (theta, out.force_nm);
            assert!(
                (tdpa.measured_j() - sum).abs() <= 1e-15 * (1.0 + sum.abs()),
                "{k}: {} vs {sum}",
                tdpa.measured_j()
            );
            assert!(
                tdpa.observed_j() >= -1e-15,
                "{k}: the controller leaves no deficit: {}",
                tdpa.observed_j()
            );
            acted += usize::from(tdpa.damping_nms_per_rad() > 0.0);
        }
        assert!(acted > 100, "the controller acted ({acted} steps)");
        assert!(last.1 < 2.0, "its damper opposes the retreat: {}", last.1);
    }

    #[test]
    fn a_passive_port_is_left_alone() {
        let n = RateRatio::new(1).unwrap();
        let mut tdpa = TdpaHaptic::new(1e-3, n, DownsampleRule::First, 0.0);
        tdpa.start(0.0);
        for k in 1..100 {
            // pressing into the force: energy flows in
            let out = tdpa.step(1e-4 * f64::from(k), &mut Pushing(2.0));
            assert_eq!(out.force_nm, 2.0);
            assert_eq!(tdpa.damping_nms_per_rad(), 0.0);
        }
    }
}
