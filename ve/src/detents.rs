//! Detents: a periodic potential, as haptic knobs render clicks.

use super::{Environment, Step};
use haptic_hal::range::{finite, non_negative, positive, OutOfRange};

/// `N` detents per revolution: the potential `U(θ) = (τ/N)·(1 − cos N(θ − φ))`, whose force
/// `U'(θ) = τ·sin N(θ − φ)` pulls the handle into the nearest notch (peak torque `τ` half way
/// between notches), plus a damper `D·θ̇`.
///
/// The potential is not convex, so evaluating its force at the end of the step is not passive
/// (over a concave stretch it generates). With [`Integration::Implicit`] the force is instead
/// the **discrete gradient** `(U(θ') − U(θ))/(θ' − θ)`, so the work over a step is exactly the
/// change of `U` (energy-conserving, Gonzalez's method) and the damper only dissipates. It is
/// computed without cancellation as `τ·sin N(θ̄ − φ)·sinc(N·Δθ/2)` at the mid-point `θ̄`. With
/// [`Integration::Explicit`] it is `U'(θ)` at the sample. The wave loop is solved by the
/// generic solver; it has one root while `b > τ·N²·T_ve/2` (the discrete gradient's steepest
/// fall with velocity), which the defaults meet by far (0.02 vs 1.5 N·m·s/rad).
///
/// [`Integration::Implicit`]: super::Integration::Implicit
/// [`Integration::Explicit`]: super::Integration::Explicit
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detents {
    count: u32,
    peak_nm: f64,
    phase_rad: f64,
    damping: f64,
}

/// The most detents drawn in the scene (denser ones are not drawn).
const MAX_MARKS: u32 = 72;

impl Detents {
    /// `count` detents per revolution with peak torque `peak_nm`, the first notch at
    /// `phase_rad`, and damping `D` (N·m·s/rad).
    ///
    /// # Errors
    /// [`OutOfRange`] for a count of zero or above 10 000, or a negative or non-finite torque,
    /// phase or damping.
    pub fn new(count: u32, peak_nm: f64, phase_rad: f64, damping: f64) -> Result<Self, OutOfRange> {
        if !(1..=10_000).contains(&count) {
            return Err(OutOfRange::new("detents", f64::from(count), "from 1 to 10000 per revolution"));
        }
        Ok(Self {
            count,
            peak_nm: positive("detent-torque", peak_nm)?,
            phase_rad: finite("detent-phase", phase_rad)?,
            damping: non_negative("damping", damping)?,
        })
    }

    fn angle(&self, position_rad: f64) -> f64 {
        f64::from(self.count) * (position_rad - self.phase_rad)
    }
}

impl Environment for Detents {
    fn name(&self) -> &'static str {
        "detents"
    }

    fn force(&self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64 {
        let spring = if step.is_implicit() {
            let delta = velocity_rad_s * step.lookahead_s;
            let half = 0.5 * f64::from(self.count) * delta;
            let sinc = if half.abs() < 1e-8 { 1.0 - half * half / 6.0 } else { libm::sin(half) / half };
            self.peak_nm * libm::sin(self.angle(position_rad + 0.5 * delta)) * sinc
        } else {
            self.peak_nm * libm::sin(self.angle(position_rad))
        };
        spring + self.damping * velocity_rad_s
    }

    fn stored_energy(&self, position_rad: f64) -> f64 {
        self.peak_nm / f64::from(self.count) * (1.0 - libm::cos(self.angle(position_rad)))
    }

    fn marks(&self, mark: &mut dyn FnMut(f64)) {
        if self.count <= MAX_MARKS {
            for k in 0..self.count {
                mark(self.phase_rad + core::f64::consts::TAU * f64::from(k) / f64::from(self.count));
            }
        }
    }
}
