//! The passivity observer (Hannaford & Ryu, "Time-domain passivity control of haptic
//! interfaces", IEEE T-RA 18(1), 2002): the energy that has flowed into a port, summed
//! sample by sample. A one-port that never hands out more than it took in is passive; the
//! observer going below zero (or below what the port stored at the start) says it is not.
//!
//! One type serves every ledger that needs it: the device port's sums of the
//! [`EnergyLedger`](crate::energy::EnergyLedger) (the safety layer trips on the estimated
//! one, [`crate::safety`]), and the drift tank of the wave VE
//! ([`DriftTank`](crate::drift::DriftTank)), whose level is the VE port's observer less
//! what its corrections spent, capped so that a long run cannot bank energy for a burst.
//!
//! ```
//! use haptic_driver::observer::PassivityObserver;
//! let mut port = PassivityObserver::new();
//! port.observe(0.5 * 0.01); // 0.5 N·m held over 10 mrad: 5 mJ in
//! port.observe(-0.5 * 0.004); // pushed back 4 mrad: 2 mJ out
//! assert!((port.energy_j() - 0.003).abs() < 1e-15);
//! let mut tank = PassivityObserver::with_capacity(0.002);
//! tank.observe(0.005);
//! assert_eq!(tank.energy_j(), 0.002); // the excess is dissipated
//! ```

/// Energy into a port, J: `Σ` of the work observed, at most a capacity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassivityObserver {
    energy_j: f64,
    capacity_j: f64,
}

impl Default for PassivityObserver {
    fn default() -> Self {
        Self::new()
    }
}

impl PassivityObserver {
    /// An observer at zero, without a cap.
    #[must_use]
    pub const fn new() -> Self {
        Self::with_capacity(f64::INFINITY)
    }

    /// An observer at zero that holds at most `capacity_j` (what goes beyond is dissipated).
    #[must_use]
    pub const fn with_capacity(capacity_j: f64) -> Self {
        Self { energy_j: 0.0, capacity_j }
    }

    /// Adds `work_j` of energy into the port (negative: out of it).
    #[inline]
    pub fn observe(&mut self, work_j: f64) {
        self.energy_j = (self.energy_j + work_j).min(self.capacity_j);
    }

    /// The energy observed so far, J.
    #[inline]
    #[must_use]
    pub fn energy_j(&self) -> f64 {
        self.energy_j
    }

    /// Back to zero (a new run).
    pub fn reset(&mut self) {
        self.energy_j = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_uncapped_observer_is_the_plain_sum_and_a_cap_dissipates_the_excess() {
        let works = [0.25, -0.5, 1e-3, 0.125];
        let mut plain = PassivityObserver::default();
        let mut sum = 0.0;
        for w in works {
            plain.observe(w);
            sum += w;
            assert_eq!(plain.energy_j().to_bits(), sum.to_bits(), "the same rounding as a sum");
        }
        let mut capped = PassivityObserver::with_capacity(0.1);
        capped.observe(0.25);
        assert_eq!(capped.energy_j(), 0.1);
        capped.observe(-0.5);
        assert!((capped.energy_j() + 0.4).abs() < 1e-15, "below zero is kept: the port is active");
        capped.reset();
        assert_eq!(capped.energy_j(), 0.0);
    }
}
