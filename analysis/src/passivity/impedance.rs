//! The impedance a scheme renders at the handle: the displayed force over the handle's
//! velocity at one frequency, `Z(jω) = F(jω)/V(jω)`, measured on a run in which the hand
//! pushes with a sinusoid.
//!
//! [`ImpedanceProbe`] is a telemetry sink that projects the force and the position onto
//! `e^{−jωt}` over a window of whole periods (their means removed, so the push's offset does
//! not leak into the bin). The force is held over each control period, so its transform is
//! exact for a staircase: `Σ f_k·e^{−jωkT}·(1 − e^{−jωT})/(jω)`; the position is sampled,
//! `T·Σ x_k·e^{−jωkT}`; and `V = jω·X`. The position is the true one when the device knows
//! it (the measured one otherwise). Against it stands the commanded wall, `Z = D + K/(jω)`:
//! a spring has a phase of −90° and `|Z| = K/ω`, so `−ω·Im Z` is the stiffness the hand
//! feels at that frequency and `Re Z` the damping.

use haptic_driver::telemetry::{TelemetrySink, TickSample};
use nalgebra::Complex;

type C = Complex<f64>;

/// Projects a run's displayed force and handle position onto one frequency.
#[derive(Clone, Copy, Debug)]
pub struct ImpedanceProbe {
    omega: f64,
    period_s: f64,
    from_tick: u64,
    until_tick: u64,
    force: C,
    position: C,
    phases: C,
    sums: (f64, f64, u64),
    lowest_rad: f64,
}

/// The impedance measured at one frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impedance {
    /// Frequency, rad/s.
    pub omega: f64,
    /// `Z(jω)`, N·m·s/rad.
    pub z: C,
}

impl Impedance {
    /// `|Z|`, N·m·s/rad.
    #[must_use]
    pub fn magnitude(&self) -> f64 {
        self.z.norm()
    }

    /// The phase of `Z`, degrees.
    #[must_use]
    pub fn phase_deg(&self) -> f64 {
        self.z.arg().to_degrees()
    }

    /// The stiffness felt at this frequency, `−ω·Im Z`, N·m/rad.
    #[must_use]
    pub fn stiffness_nm_per_rad(&self) -> f64 {
        -self.omega * self.z.im
    }

    /// The damping felt at this frequency, `Re Z`, N·m·s/rad.
    #[must_use]
    pub fn damping_nms_per_rad(&self) -> f64 {
        self.z.re
    }

    /// The commanded spring-damper `D + K/(jω)` at `omega`.
    #[must_use]
    pub fn commanded(omega: f64, stiffness_nm_per_rad: f64, damping_nms_per_rad: f64) -> Self {
        Self { omega, z: C::new(damping_nms_per_rad, -stiffness_nm_per_rad / omega) }
    }
}

impl ImpedanceProbe {
    /// A probe at `omega` (rad/s) for a run of period `period_s`, over the last `cycles`
    /// whole periods of the frequency before control step `end_tick`.
    #[must_use]
    pub fn new(omega: f64, period_s: f64, end_tick: u64, cycles: u32) -> Self {
        let window = (f64::from(cycles) * core::f64::consts::TAU / (omega * period_s)).round() as u64;
        Self {
            omega,
            period_s,
            from_tick: end_tick.saturating_sub(window.max(1)),
            until_tick: end_tick,
            force: C::new(0.0, 0.0),
            position: C::new(0.0, 0.0),
            phases: C::new(0.0, 0.0),
            sums: (0.0, 0.0, 0),
            lowest_rad: f64::INFINITY,
        }
    }

    /// The lowest position of the handle over the window, rad (to tell whether it stayed in
    /// contact).
    #[must_use]
    pub fn lowest_position_rad(&self) -> f64 {
        self.lowest_rad
    }

    /// `Z(jω)` over the window, or `None` if the window saw no motion.
    #[must_use]
    pub fn impedance(&self) -> Option<Impedance> {
        let count = self.sums.2 as f64;
        if count == 0.0 {
            return None;
        }
        let (t, w) = (self.period_s, self.omega);
        let j = C::new(0.0, 1.0);
        // means removed: Σ (y − ȳ)·e^{−jωt} = Σ y·e^{−jωt} − ȳ·Σ e^{−jωt}
        let force = self.force - self.phases * (self.sums.0 / count);
        let position = self.position - self.phases * (self.sums.1 / count);
        let held = (C::new(1.0, 0.0) - C::from_polar(1.0, -w * t)) / (j * w);
        let velocity = j * w * position * t;
        (velocity.norm() > 0.0).then(|| Impedance { omega: w, z: force * held / velocity })
    }
}

impl TelemetrySink for ImpedanceProbe {
    fn tick(&mut self, sample: &TickSample) {
        if sample.tick < self.from_tick || sample.tick >= self.until_tick {
            return;
        }
        let force = -sample.torque_nm;
        let position = sample.truth.map_or(sample.angle_rad, |t| t.angle_rad);
        // the phase relative to the window's start keeps the arguments small
        let phase = C::from_polar(1.0, -self.omega * (sample.tick - self.from_tick) as f64 * self.period_s);
        self.force += phase * force;
        self.position += phase * position;
        self.phases += phase;
        self.sums.0 += force;
        self.sums.1 += position;
        self.sums.2 += 1;
        self.lowest_rad = self.lowest_rad.min(position);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_driver::telemetry::TickSample;
    use haptic_hal::HandleTruth;

    /// A spring-damper: the probe gives back its K and D from samples of a sinusoidal motion.
    #[test]
    fn a_sampled_spring_damper_is_measured_as_itself() {
        let (k, d, t) = (100.0, 0.5, 1e-3);
        let omega = core::f64::consts::TAU * 3.0;
        let ticks = 4000;
        let mut probe = ImpedanceProbe::new(omega, t, ticks, 10);
        for tick in 0..ticks {
            // the force held over [kT, (k+1)T) is the spring-damper at the middle of it
            let time = tick as f64 * t;
            let mid = time + 0.5 * t;
            let x = |s: f64| 1.6 + 0.002 * (omega * s).sin();
            let v = 0.002 * omega * (omega * mid).cos();
            let force = k * (x(mid) - 1.6) + d * v + 0.5;
            probe.tick(&TickSample {
                tick,
                torque_nm: -force,
                truth: Some(HandleTruth { angle_rad: x(time), ..HandleTruth::default() }),
                ..TickSample::default()
            });
        }
        let z = probe.impedance().unwrap();
        assert!((z.stiffness_nm_per_rad() - k).abs() < 0.01 * k, "{z:?}");
        assert!((z.damping_nms_per_rad() - d).abs() < 0.05, "{z:?}");
        let commanded = Impedance::commanded(omega, k, d);
        assert!((z.phase_deg() - commanded.phase_deg()).abs() < 1.0, "{z:?} vs {commanded:?}");
    }
}
