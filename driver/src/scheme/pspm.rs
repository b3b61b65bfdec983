//! Passive set-position modulation (Lee & Huang, "Passive set-position modulation framework
//! for interactive robotic systems", IEEE T-RO 26(2), 2010) on the conventional multirate
//! path: the handle is coupled to a set position `y` through a spring `K_c` at the haptic rate,
//! `f_k = K_c·(θ_k − y_k)`, and `y` is moved towards the position the VE asks for only as far
//! as an energy reservoir filled by the device's dissipation allows.
//!
//! * **The desired set position.** The VE here answers a force, held between updates; the
//!   set position that makes the coupling display it at the current angle is
//!   `ȳ_k = θ_k − f̄_k/K_c` (with `f̄_k` the held force plus the conventional damper `B·ẋ_k`).
//!   Where I had to choose: Lee & Huang modulate at each new VE update; here `ȳ` moves with
//!   the angle between updates, so the modulation runs every control period (a free handle
//!   then feels no drag: `f̄ = 0` puts `ȳ` on the handle).
//! * **The modulation** (Lee & Huang Sec. III, eq. (8)–(10)): `y_k = argmin |ȳ_k − y|` subject
//!   to `R_{k−1} + D_k − ΔP_k ≥ 0`, with `ΔP_k = ½K_c·((θ_k − y_k)² − (θ_k − y_{k−1})²)` the
//!   energy the jump of the set position puts into the spring and
//!   `D_k = b·Δθ_k²/T` what the device's damping `b` dissipated over the period (their
//!   dissipation estimate). In one dimension the feasible set is the interval
//!   `|θ_k − y| ≤ √((θ_k − y_{k−1})² + 2(R_{k−1} + D_k)/K_c)`, and `y_k` is `ȳ_k` clamped to it.
//!   Then `R_k = R_{k−1} + D_k − ΔP_k`: the reservoir never goes negative (a jump that releases
//!   spring energy refills it).
//! * **The sampled spring.** Lee & Huang take the coupling spring itself as passive
//!   (continuous, or sampled fast with `b ≥ K_c·T/2`). Sampled, it hands out `½K_c·Δθ_k²` a
//!   period more than it stores (Colgate); with the simulated device's damping far below
//!   `K_c·T/2` for a stiff wall, that alone would make the port active. Where I had to
//!   choose: the reservoir pays it as well, `R_k = R_{k−1} + D_k − ½K_c·Δθ_k² − ΔP_k`, so that
//!   `W_k + Σ D = ½K_c·(θ_k − y_k)² + R_k` exactly, with `W_k = Σ f_{j−1}·Δθ_j` the energy the
//!   port took in through the hold: the port with the device's damping is passive while the
//!   reservoir is not negative. It cannot be made so only when the handle crossed the set
//!   position within one period with less in the reservoir than the crossing generated (the
//!   interval above is then empty): the set position goes onto the handle (no force) and the
//!   reservoir keeps the debt, at most `½K_c·Δθ_k²`, repaid by the damping before any force
//!   returns.
//!
//! The reservoir is the core's [`PassivityObserver`].

use super::conventional::{ForceSample, PowerHaptic, PowerSample};
use super::{HapticHalf, HapticOutput, Port, SchemeState};
use crate::observer::PassivityObserver;
use crate::rate::{DownsampleRule, RateRatio};
use crate::velocity::VelocityFilter;

/// Haptic side of passive set-position modulation (its VE side is the conventional scheme's
/// [`PowerVe`](super::conventional::PowerVe)).
#[derive(Clone, Copy, Debug)]
pub struct PspmHaptic {
    power: PowerHaptic,
    /// `b/T`, N·m/rad.
    damping_per_period: f64,
    stiffness: f64,
    reservoir: PassivityObserver,
    position_rad: f64,
    set_rad: f64,
}

impl PspmHaptic {
    /// The haptic half at control period `period_s`, ratio `n`, the conventional damper
    /// `damping_nms_per_rad` in the VE's force, the device's physical damping
    /// `device_damping_nms_per_rad` and the coupling spring `coupling_nm_per_rad` (> 0).
    #[must_use]
    pub fn new(
        period_s: f64,
        n: RateRatio,
        rule: DownsampleRule,
        damping_nms_per_rad: f64,
        device_damping_nms_per_rad: f64,
        coupling_nm_per_rad: f64,
    ) -> Self {
        Self {
            power: PowerHaptic::new(period_s, n, rule, damping_nms_per_rad),
            damping_per_period: device_damping_nms_per_rad / period_s,
            stiffness: coupling_nm_per_rad,
            reservoir: PassivityObserver::new(),
            position_rad: 0.0,
            set_rad: 0.0,
        }
    }

    /// The same half estimating velocity with `filter`.
    #[must_use]
    pub fn with_velocity(mut self, filter: VelocityFilter) -> Self {
        self.power = self.power.with_velocity(filter);
        self
    }

    /// The energy reservoir, J (negative only by the debt of a crossing, see the module notes).
    #[must_use]
    pub fn reservoir_j(&self) -> f64 {
        self.reservoir.energy_j()
    }

    /// The set position after the last step, rad.
    #[must_use]
    pub fn set_position_rad(&self) -> f64 {
        self.set_rad
    }
}

impl HapticHalf for PspmHaptic {
    type Up = PowerSample;
    type Down = ForceSample;

    fn start(&mut self, position_rad: f64) {
        self.power.start(position_rad);
        self.reservoir.reset();
        self.position_rad = position_rad;
        self.set_rad = position_rad;
    }

    #[inline]
    fn step<P: Port<PowerSample, ForceSample>>(&mut self, position_rad: f64, port: &mut P) -> HapticOutput {
        let mut output = self.power.step(position_rad, port);
        let d = position_rad - self.position_rad;
        self.position_rad = position_rad;
        let k = self.stiffness;
        self.reservoir.observe(self.damping_per_period * d * d - 0.5 * k * d * d);
        let desired = position_rad - output.force_nm / k;
        let before = position_rad - self.set_rad;
        let room = before * before + 2.0 * self.reservoir.energy_j() / k;
        let wanted = position_rad - desired;
        self.set_rad = if wanted * wanted <= room {
            desired // within reach: no root to take
        } else if room >= 0.0 {
            let reach = libm::sqrt(room);
            desired.clamp(position_rad - reach, position_rad + reach)
        } else {
            position_rad
        };
        let after = position_rad - self.set_rad;
        self.reservoir.observe(-0.5 * k * (after * after - before * before));
        output.force_nm = k * after;
        output
    }

    #[inline]
    fn state(&self) -> Option<SchemeState> {
        Some(SchemeState::Pspm { reservoir_j: self.reservoir.energy_j(), set_position_rad: self.set_rad })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::scheme::conventional::tests::Answer;

    fn pspm(b: f64) -> PspmHaptic {
        let mut pspm =
            PspmHaptic::new(1e-3, RateRatio::new(1).unwrap(), DownsampleRule::First, 0.0, b, 1000.0);
        pspm.start(0.0);
        pspm
    }

    /// The debt a crossing may leave: `½K_c·Δθ²` of the period's motion, J.
    fn crossing_j(step_rad: f64) -> f64 {
        0.5 * 1000.0 * step_rad * step_rad * (1.0 + 1e-9)
    }

    #[test]
    fn the_reservoir_stays_out_of_debt_but_for_a_crossing_and_limits_an_active_force() {
        let mut p = pspm(0.002);
        // a VE pushing at 2 N·m whatever the handle does: from rest the reservoir holds
        // nothing, so the set position stays and no force appears
        assert_eq!(p.step(0.0, &mut Answer(2.0)).force_nm, 0.0);
        let mut forces = [0.0; 300];
        for (k, f) in forces.iter_mut().enumerate() {
            let theta = -1e-4 * (k as f64 + 1.0); // retreating: the push would hand energy out
            *f = p.step(theta, &mut Answer(2.0)).force_nm;
            assert!(p.reservoir_j() >= -crossing_j(1e-4), "{k}: {}", p.reservoir_j());
        }
        assert!(
            forces.iter().all(|f| f.abs() < 0.01),
            "the reservoir holds only the damping's dissipation: {forces:?}"
        );
        // without the reservoir's limit (a huge device damping) the force is the VE's at once
        let mut rich = pspm(1e6);
        assert!((rich.step(-1e-4, &mut Answer(2.0)).force_nm - 2.0).abs() < 1e-9);
    }

    #[test]
    fn the_energy_is_accounted_and_pressing_against_the_force_banks_what_releasing_it_returns() {
        // a device damped beyond K_c·T/2 = 0.5: the sampled spring costs the reservoir nothing
        let mut p = pspm(0.6);
        let (mut work, mut dissipated) = (0.0, 0.0);
        let mut last = (0.0, 0.0);
        let mut peak: f64 = 0.0;
        for k in 1..=400 {
            let theta = if k <= 200 { 1e-4 * f64::from(k) } else { 2e-2 - 1e-4 * f64::from(k - 200) };
            let out = p.step(theta, &mut Answer(1.0));
            let d = theta - last.0;
            work += last.1 * d;
            dissipated += 0.6 * d * d / 1e-3;
            last = (theta, out.force_nm);
            peak = peak.max(out.force_nm);
            let spring = 0.5 * 1000.0 * (theta - p.set_position_rad()).powi(2);
            assert!(p.reservoir_j() >= -1e-15, "{k}: {}", p.reservoir_j());
            assert!(
                (work + dissipated - spring - p.reservoir_j()).abs() < 1e-12,
                "{k}: the energy is accounted"
            );
        }
        assert!((peak - 1.0).abs() < 1e-9, "the VE's force is displayed once the reservoir allows: {peak}");
    }
}
