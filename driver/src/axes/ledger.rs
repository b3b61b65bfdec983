//! Energy accounts of an `N`-joint device: one [`EnergyLedger`] per joint, in joint space,
//! and their totals.
//!
//! The device port is the joints': the energy into it is `Σₖ τ_{k−1}ᵀ·(q_k − q_{k−1})`, the
//! sum over joints of each joint's own account (its reaction torque held over its measured
//! displacement), so each joint's ledger is the one-axis ledger unchanged and the total is
//! their sum. The sampled power `Σ fᵀ·ẋ·T` is taken per joint too, with the joint's reaction
//! `Jᵀ·f` and velocity `q̇`: since `(Jᵀf)ᵀq̇ = fᵀ(Jq̇)` the sum equals the task-space power
//! the transform saw, so `transform_j` (the controller and rate transitions) and `hold_j` (the
//! torque's zero-order hold, and whatever the Jacobian's change within a step adds) keep
//! their one-axis meaning. The VE's energy is the environment port's, in task space.

use crate::energy::{EnergyLedger, EnergySample};

/// The ledgers of `N` joints and the environment's energy.
#[derive(Clone, Copy, Debug)]
pub struct Ledger<const N: usize> {
    joints: [EnergyLedger; N],
    ve_j: f64,
}

impl<const N: usize> Ledger<N> {
    /// At rest at the first measured angles, each joint's encoder of resolution
    /// `resolution_rad[i]`, with the true angles if the device knows them.
    #[must_use]
    pub fn new(angles_rad: &[f64; N], resolution_rad: &[f64; N], true_angles_rad: Option<&[f64; N]>) -> Self {
        Self {
            joints: core::array::from_fn(|i| {
                EnergyLedger::new(angles_rad[i], resolution_rad[i], true_angles_rad.map(|t| t[i]))
            }),
            ve_j: 0.0,
        }
    }

    /// New angles were measured: credits the torques held since the last ones.
    #[inline]
    pub fn measure(&mut self, angles_rad: &[f64; N]) {
        for (ledger, angle) in self.joints.iter_mut().zip(angles_rad) {
            ledger.measure(*angle);
        }
    }

    /// The true angles (`None`: unknown) as the torques are about to change.
    #[inline]
    pub fn true_angles(&mut self, true_angles_rad: Option<&[f64; N]>) {
        for (i, ledger) in self.joints.iter_mut().enumerate() {
            ledger.true_position(true_angles_rad.map(|t| t[i]));
        }
    }

    /// The controller decided reaction torques `reaction_nm` (`Jᵀ·f`) at joint velocities
    /// `velocity_rad_s`; the motors apply the reactions `applied_nm` (after saturation).
    #[inline]
    pub fn apply(
        &mut self,
        reaction_nm: &[f64; N],
        applied_nm: &[f64; N],
        velocity_rad_s: &[f64; N],
        period_s: f64,
    ) {
        for (i, ledger) in self.joints.iter_mut().enumerate() {
            ledger.apply(reaction_nm[i], applied_nm[i], velocity_rad_s[i], period_s);
        }
    }

    /// Adds the environment port's energy `ẋ_veᵀ·f_ve·T_ve`, J.
    #[inline]
    pub fn add_ve(&mut self, energy_j: f64) {
        self.ve_j += energy_j;
    }

    /// Joint `i`'s account (its `ve_j` is zero: the environment is the whole port's).
    #[must_use]
    pub fn joint(&self, i: usize) -> EnergySample {
        self.joints[i].sample()
    }

    /// The device's totals.
    #[must_use]
    pub fn sample(&self) -> EnergySample {
        let mut total = EnergySample { true_j: Some(0.0), ..EnergySample::default() };
        let mut sampled_j = 0.0;
        for ledger in &self.joints {
            let joint = ledger.sample();
            total.device_j += joint.device_j;
            total.estimate_j += joint.estimate_j;
            total.true_j = total.true_j.zip(joint.true_j).map(|(a, b)| a + b);
            sampled_j += ledger.sampled_j();
        }
        total.ve_j = self.ve_j;
        total.transform_j = sampled_j - self.ve_j;
        total.hold_j = total.device_j - sampled_j;
        total
    }
}
