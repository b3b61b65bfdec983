//! Wave variables (paper eqs. 8–10): the transform between power variables (velocity,
//! force) and the wave pair (u, v) at a wave impedance `b`.
//!
//! `u = (b·ẋ + f)/√(2b)`, `v = (b·ẋ − f)/√(2b)`; inversely `ẋ = (u + v)/√(2b)`,
//! `f = b·(u − v)/√(2b)`; and the power identity `ẋ·f = (u² − v²)/2`.
//!
//! Sign convention: `f` is the reaction the environment opposes to the operator's motion
//! (positive while pressing into the wall in +θ), so `ẋ·f` is power flowing from the operator
//! into the environment.

use haptic_hal::OutOfRange;
use libm::sqrt;

/// A wave impedance `b > 0`, N·m·s/rad, with `√(2b)` precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaveImpedance {
    b: f64,
    sqrt_2b: f64,
}

/// A pair of wave samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wave {
    /// The forward wave (operator → environment).
    pub u: f64,
    /// The returning wave (environment → operator).
    pub v: f64,
}

impl WaveImpedance {
    /// A wave impedance, N·m·s/rad.
    ///
    /// ```
    /// use haptic_driver::wave::WaveImpedance;
    /// assert!(WaveImpedance::new(1.5).is_ok());
    /// assert!(WaveImpedance::new(0.0).is_err());
    /// assert!(WaveImpedance::new(f64::NAN).is_err());
    /// ```
    ///
    /// # Errors
    /// [`OutOfRange`] unless `b` is finite and strictly positive.
    pub fn new(b_nms_per_rad: f64) -> Result<Self, OutOfRange> {
        if b_nms_per_rad.is_finite() && b_nms_per_rad > 0.0 {
            Ok(Self { b: b_nms_per_rad, sqrt_2b: sqrt(2.0 * b_nms_per_rad) })
        } else {
            Err(OutOfRange::new("b", b_nms_per_rad, "finite and > 0"))
        }
    }

    /// The impedance `b`, N·m·s/rad.
    #[must_use]
    pub fn b(&self) -> f64 {
        self.b
    }

    /// `√(2b)`.
    #[must_use]
    pub fn sqrt_2b(&self) -> f64 {
        self.sqrt_2b
    }

    /// Transform (8): power variables to waves.
    #[inline]
    #[must_use]
    pub fn encode(&self, velocity: f64, force: f64) -> Wave {
        Wave { u: (self.b * velocity + force) / self.sqrt_2b, v: (self.b * velocity - force) / self.sqrt_2b }
    }

    /// Transform (9): waves to power variables `(velocity, force)`.
    #[inline]
    #[must_use]
    pub fn decode(&self, wave: Wave) -> (f64, f64) {
        ((wave.u + wave.v) / self.sqrt_2b, self.b * (wave.u - wave.v) / self.sqrt_2b)
    }

    /// The haptic side (transform I): given the measured velocity and the held incoming wave
    /// `v_l`, the force to display `f = b·ẋ − √(2b)·v_l` and the outgoing wave
    /// `u_l = √(2b)·ẋ − v_l`.
    #[inline]
    #[must_use]
    pub fn haptic_side(&self, velocity: f64, v_l: f64) -> (f64, f64) {
        (self.b * velocity - self.sqrt_2b * v_l, self.sqrt_2b * velocity - v_l)
    }

    /// The environment side (transform II) once the environment's force is known: the
    /// velocity it sees `ẋ_ve = (√(2b)·u_r − f_ve)/b` and the returning wave
    /// `v_r = u_r − √(2/b)·f_ve`.
    #[inline]
    #[must_use]
    pub fn environment_side(&self, u_r: f64, f_ve: f64) -> (f64, f64) {
        ((self.sqrt_2b * u_r - f_ve) / self.b, u_r - 2.0 * f_ve / self.sqrt_2b)
    }
}

/// Power carried by a wave pair, `(u² − v²)/2` (eq. 10).
#[inline]
#[must_use]
pub fn wave_power(wave: Wave) -> f64 {
    0.5 * (wave.u * wave.u - wave.v * wave.v)
}
