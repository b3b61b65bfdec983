//! The energy-bounding algorithm (Kim & Ryu, "Energy bounding algorithm based on passivity
//! theorem for stable haptic interaction control", Haptics Symposium 2004; the journal form:
//! "Robustly stable haptic interaction control using an energy-bounding algorithm", IJRR
//! 29(6), 2010) on the conventional multirate path: the VE's force held between updates is
//! the *target*, and the force displayed each control period is the one nearest to it that
//! two energy bounds allow.
//!
//! Over one period the zero-order hold hands out `g_k = ½·(f_k − f_{k−1})·Δθ_k` more than the
//! piecewise-linear force through the same samples would (`Δθ_k = θ_k − θ_{k−1}`), and the
//! device's physical damping `b` dissipates about `b·Δθ_k²/T` (Kim & Ryu Sec. III, the
//! "consumable energy"). The two conditions:
//!
//! 1. **The bound on the force change** (Kim & Ryu's first condition, in its accumulated
//!    form): the consumable energy `R_k = Σ (b·Δθ_j²/T − g_j)` never goes negative, i.e.
//!    `(f_k − f_{k−1})·Δθ_k ≤ 2·(R_{k−1} + b·Δθ_k²/T)`. The per-period form `|Δf| ≤ 2b·|Δθ|/T`
//!    (Colgate's `b > K·T/2` for a spring) is this with nothing banked.
//! 2. **The bound on the energy out** (their second condition, that the VE behind the hold
//!    hand out no more than it took in). Where I had to choose: on the energy the port really
//!    took in through the hold, `W_k = Σ f_{j−1}·Δθ_j` (measured), with the coming period's
//!    motion predicted as this one's, `W_k + f_k·Δθ_k ≥ 0`: the force may oppose the motion
//!    only as far as what came in pays. (A first version bounded the energy of the
//!    piecewise-linear force instead, `Σ ½·(f_{j−1} + f_j)·Δθ_j ≥ 0`; with that energy
//!    exhausted it forces `f_k = −f_{k−1}`, and on the paper's run the force chattered at
//!    ±2 N·m, 500 Hz.)
//!
//! The first bound keeps `W_k + Σ b·Δθ²/T ≥ E_k` with `E_k` the piecewise-linear force's
//! energy, the second keeps `W` itself from going below zero by more than the prediction
//! misses. When both cannot hold (the force held over the last period already handed out
//! more than the reserves held), the second prevails and `R_k` goes below zero, a debt the
//! damping repays before the force may again grow against the motion. At `Δθ_k = 0` (the
//! encoder saw no motion) the force is held: a force changed without motion is met at the
//! next count with nothing to pay for it (taking the target there made the paper's run a
//! runaway).
//!
//! The device damping `b` is a parameter: the device's own viscous friction (and any
//! electrical damping it has), as identified, never more. Both reserves are the core's
//! [`PassivityObserver`].

use super::conventional::{ForceSample, PowerHaptic, PowerSample};
use super::{HapticHalf, HapticOutput, Port, SchemeState};
use crate::observer::PassivityObserver;
use crate::rate::{DownsampleRule, RateRatio};
use crate::velocity::VelocityFilter;

/// Haptic side of the energy-bounding algorithm (its VE side is the conventional scheme's
/// [`PowerVe`](super::conventional::PowerVe)).
#[derive(Clone, Copy, Debug)]
pub struct EbaHaptic {
    power: PowerHaptic,
    /// `b/T`, N·m/rad.
    damping_per_period: f64,
    consumable: PassivityObserver,
    energy: PassivityObserver,
    position_rad: f64,
    force_nm: f64,
    predicted_j: f64,
}

impl EbaHaptic {
    /// The haptic half at control period `period_s`, ratio `n`, the conventional damper
    /// `damping_nms_per_rad` in its target, and the device's physical damping
    /// `device_damping_nms_per_rad`.
    #[must_use]
    pub fn new(
        period_s: f64,
        n: RateRatio,
        rule: DownsampleRule,
        damping_nms_per_rad: f64,
        device_damping_nms_per_rad: f64,
    ) -> Self {
        Self {
            power: PowerHaptic::new(period_s, n, rule, damping_nms_per_rad),
            damping_per_period: device_damping_nms_per_rad / period_s,
            consumable: PassivityObserver::new(),
            energy: PassivityObserver::new(),
            position_rad: 0.0,
            force_nm: 0.0,
            predicted_j: 0.0,
        }
    }

    /// The same half estimating velocity with `filter`.
    #[must_use]
    pub fn with_velocity(mut self, filter: VelocityFilter) -> Self {
        self.power = self.power.with_velocity(filter);
        self
    }

    /// The consumable energy `R_k`, J: what the device's damping dissipated less what the hold
    /// generated (the first bound; negative only by a debt, see the module notes).
    #[must_use]
    pub fn consumable_j(&self) -> f64 {
        self.consumable.energy_j()
    }

    /// The energy the port took in through the hold, measured, `W_k = Σ f_{j−1}·Δθ_j`, J.
    #[must_use]
    pub fn energy_j(&self) -> f64 {
        self.energy.energy_j()
    }

    /// The second bound's prediction after the last step that moved, `W_k + f_k·Δθ_k`, J:
    /// never negative.
    #[must_use]
    pub fn predicted_j(&self) -> f64 {
        self.predicted_j
    }
}

impl HapticHalf for EbaHaptic {
    type Up = PowerSample;
    type Down = ForceSample;

    fn start(&mut self, position_rad: f64) {
        self.power.start(position_rad);
        self.consumable.reset();
        self.energy.reset();
        self.position_rad = position_rad;
        self.force_nm = 0.0;
        self.predicted_j = 0.0;
    }

    #[inline]
    fn step<P: Port<PowerSample, ForceSample>>(&mut self, position_rad: f64, port: &mut P) -> HapticOutput {
        let mut output = self.power.step(position_rad, port);
        let d = position_rad - self.position_rad;
        self.position_rad = position_rad;
        let last = self.force_nm;
        // the port's energy through the hold, measured: the last force over this period's motion
        self.energy.observe(last * d);
        let force = if d == 0.0 {
            last
        } else {
            let dissipated = self.damping_per_period * d * d;
            // condition 1: (f − last)·d ≤ 2(R + dissipated); condition 2: W + f·d ≥ 0
            let per_d = 1.0 / d;
            let change = 2.0 * (self.consumable.energy_j() + dissipated) * per_d;
            let out = -self.energy.energy_j() * per_d;
            let force = if d > 0.0 {
                output.force_nm.min(last + change).max(out)
            } else {
                output.force_nm.max(last + change).min(out)
            };
            self.consumable.observe(dissipated - 0.5 * (force - last) * d);
            self.predicted_j = self.energy.energy_j() + force * d;
            force
        };
        self.force_nm = force;
        output.force_nm = force;
        output
    }

    #[inline]
    fn state(&self) -> Option<SchemeState> {
        Some(SchemeState::Eba { consumable_j: self.consumable.energy_j(), predicted_j: self.predicted_j })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::scheme::conventional::tests::Answer;

    #[test]
    fn the_force_changes_no_faster_than_the_device_damping_allows() {
        let (t, b) = (1e-3, 0.05);
        let mut eba = EbaHaptic::new(t, RateRatio::new(1).unwrap(), DownsampleRule::First, 0.0, b);
        eba.start(0.0);
        let step_rad = 1e-4;
        // a wall's step of 5 N·m asked at once, while the handle moves in steadily
        let mut last = 0.0;
        for k in 1..=100 {
            let out = eba.step(step_rad * f64::from(k), &mut Answer(5.0));
            // from rest nothing is banked: each period's change is bounded by 2b·Δθ/T
            assert!(out.force_nm - last <= 2.0 * b * step_rad / t * (1.0 + 1e-12));
            assert!(eba.consumable_j() >= -1e-18, "{k}: {}", eba.consumable_j());
            last = out.force_nm;
        }
        assert!(last > 0.9 && last < 5.0, "rising, at most 2b·Δθ/T = 10 mN·m a period: {last}");
        // broken bound (b → ∞) follows the target at once
        let mut free = EbaHaptic::new(t, RateRatio::new(1).unwrap(), DownsampleRule::First, 0.0, 1e9);
        free.start(0.0);
        assert_eq!(free.step(step_rad, &mut Answer(5.0)).force_nm, 5.0);
    }

    #[test]
    fn the_energy_handed_back_is_bounded_by_what_went_in() {
        let mut eba = EbaHaptic::new(1e-3, RateRatio::new(1).unwrap(), DownsampleRule::First, 0.0, 0.5);
        eba.start(0.0);
        // pressing 10 mrad into a wall of 100 N·m/rad, then a VE that keeps pushing out at 5 N·m
        // while the handle retreats: it may return what went in, no more
        for k in 1..=10 {
            let theta = 1e-3 * f64::from(k);
            eba.step(theta, &mut Answer(100.0 * theta));
        }
        let stored = eba.energy_j();
        assert!(stored > 0.0);
        let mut work = 0.0;
        let mut previous = (1e-2, eba.force_nm);
        for k in 1..=40 {
            let theta = 1e-2 - 1e-3 * f64::from(k);
            let out = eba.step(theta, &mut Answer(5.0));
            work += previous.1 * (theta - previous.0);
            previous = (theta, out.force_nm);
            assert!(eba.energy_j() >= -1e-15, "{k}: {}", eba.energy_j());
        }
        assert!(work >= -stored - 0.5 * 40.0 * 1e-6 / 1e-3 - 1e-12, "{work} vs {stored}");
    }
}
