//! Energy accounting as the paper measures it (Sec. V), decomposed so the balance closes.
//!
//! * Device port: `E_dev = Σ f_k·(θ_{k+1} − θ_k)`, the force held over `[kT, (k+1)T)` times
//!   the displacement over it (eq. 12). `E_dev ≥ 0` throughout means the device never gave
//!   the operator more energy than it took.
//! * VE port: `E_ve = Σ ẋ_ve·f_ve·T_ve`.
//! * Sampled power: `E_s = Σ f_k·ẋ_k·T` with the controller's own backward-difference
//!   velocity. For the wave scheme this is `Σ T·(u_l² − v_l²)/2` by the power identity.
//!
//! Then `E_dev = E_ve + E_transform + E_hold` with
//! `E_transform = E_s − E_ve` (what the controller and the rate transitions stored or
//! dissipated) and `E_hold = E_dev − E_s = Σ (f_{k−1} − f_k)·(θ_k − θ_{k−1})` (what the
//! zero-order hold of the force, and torque saturation, generated or absorbed).

/// Running energy totals of one run, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyLedger {
    device_j: f64,
    device_min_j: f64,
    sampled_j: f64,
    ve_j: f64,
    previous_position_rad: f64,
    applied_force_nm: f64,
}

/// A snapshot of the ledger.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergySample {
    /// Energy into the device port, `Σ f·Δθ`, J.
    pub device_j: f64,
    /// Energy into the VE port, `Σ ẋ_ve·f_ve·T_ve`, J.
    pub ve_j: f64,
    /// Stored or dissipated by controller and rate transitions, `E_s − E_ve`, J.
    pub transform_j: f64,
    /// Generated (negative) or absorbed by the force's zero-order hold, `E_dev − E_s`, J.
    pub hold_j: f64,
}

impl EnergyLedger {
    /// A ledger at rest at the first measured position.
    #[must_use]
    pub fn new(position_rad: f64) -> Self {
        Self { previous_position_rad: position_rad, ..Self::default() }
    }

    /// A new position was measured: credits the force held since the last one.
    #[inline]
    pub fn measure(&mut self, position_rad: f64) {
        self.device_j += self.applied_force_nm * (position_rad - self.previous_position_rad);
        self.device_min_j = self.device_min_j.min(self.device_j);
        self.previous_position_rad = position_rad;
    }

    /// The controller decided force `force_nm` at velocity estimate `velocity_rad_s`, and the
    /// motor applies `applied_force_nm` (after saturation) until the next measurement.
    #[inline]
    pub fn apply(&mut self, force_nm: f64, applied_force_nm: f64, velocity_rad_s: f64, period_s: f64) {
        self.sampled_j += force_nm * velocity_rad_s * period_s;
        self.applied_force_nm = applied_force_nm;
    }

    /// The VE updated with velocity `velocity_rad_s` and force `force_nm` for `period_s`.
    #[inline]
    pub fn ve_update(&mut self, velocity_rad_s: f64, force_nm: f64, period_s: f64) {
        self.ve_j += velocity_rad_s * force_nm * period_s;
    }

    /// Adds VE energy `Σ ẋ_ve·f_ve·T_ve` accounted elsewhere, J.
    #[inline]
    pub fn add_ve(&mut self, energy_j: f64) {
        self.ve_j += energy_j;
    }

    /// The current totals.
    #[must_use]
    pub fn sample(&self) -> EnergySample {
        EnergySample {
            device_j: self.device_j,
            ve_j: self.ve_j,
            transform_j: self.sampled_j - self.ve_j,
            hold_j: self.device_j - self.sampled_j,
        }
    }

    /// The lowest device energy seen so far (zero at the start), J.
    #[must_use]
    pub fn device_min_j(&self) -> f64 {
        self.device_min_j
    }

    /// The sampled power integral `Σ f_k·ẋ_k·T`, J.
    #[must_use]
    pub fn sampled_j(&self) -> f64 {
        self.sampled_j
    }
}
