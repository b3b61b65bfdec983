//! Energy accounting as the paper measures it (Sec. V), decomposed so the balance closes, and
//! estimated three ways so it stays honest at any run length.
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
//!
//! # The device energy three ways
//! The displacement in `E_dev` can come from three positions:
//!
//! * **measured** ([`EnergySample::device_j`]): the encoder's reading, what hardware sees.
//! * **true** ([`EnergySample::true_j`]): the device's ground truth, when it knows it (the
//!   simulator). The motor holds its torque over the period, so `Σ f_k·Δθ_true` is exactly
//!   the work the operator did on the motor.
//! * **estimate** ([`EnergySample::estimate_j`]): the reading corrected for quantization
//!   ([`EdgeEstimate`]): what a run on hardware is judged by.
//!
//! The measured sum drifts downwards with the run's length (the controller's force reacts to
//! the same quantization error it is summed against); the edge estimate removes most of that.
//! The derivation, and the figures measured against the simulator's truth, are in
//! `docs/energy-estimates.md`.

use crate::observer::PassivityObserver;

/// Device energy below which a run reports that the interface is generating energy
/// ([`RunEvent::Generating`](crate::telemetry::RunEvent::Generating)), J: a millijoule, above
/// the estimate's error over a short run.
pub const GENERATING_J: f64 = -1e-3;

/// The position as an encoder knows it best: the edge last crossed.
///
/// ```
/// use haptic_driver::energy::EdgeEstimate;
/// let q = 0.001;
/// let mut edge = EdgeEstimate::new(q, 10.0 * q);
/// // dithering across the edge at 10 counts: the reading flips 10, 9, 10, 9 …
/// let estimates: Vec<f64> = [10.0, 9.0, 10.0, 9.0].iter().map(|c| edge.update(c * q)).collect();
/// for e in estimates {
///     assert!((e - 10.0 * q).abs() < 1e-12); // the estimate stays on the edge
/// }
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EdgeEstimate {
    resolution_rad: f64,
    reading_rad: f64,
    offset_rad: f64,
}

impl EdgeEstimate {
    /// An estimate for an encoder of resolution `resolution_rad` (one count; 0 when unknown,
    /// and the estimate is then the reading), starting at reading `reading_rad`.
    #[must_use]
    pub fn new(resolution_rad: f64, reading_rad: f64) -> Self {
        Self { resolution_rad, reading_rad, offset_rad: 0.0 }
    }

    /// A new reading; returns the estimate.
    #[inline]
    pub fn update(&mut self, reading_rad: f64) -> f64 {
        if reading_rad > self.reading_rad {
            self.offset_rad = 0.0;
        } else if reading_rad < self.reading_rad {
            self.offset_rad = self.resolution_rad;
        }
        self.reading_rad = reading_rad;
        reading_rad + self.offset_rad
    }
}

/// One estimate of the device energy: the port's passivity observer, and the position its
/// last displacement ended at.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct PortSum {
    observer: PassivityObserver,
    previous_rad: f64,
}

impl PortSum {
    fn at(position_rad: f64) -> Self {
        Self { observer: PassivityObserver::new(), previous_rad: position_rad }
    }

    #[inline]
    fn measure(&mut self, force_nm: f64, position_rad: f64) {
        self.observer.observe(force_nm * (position_rad - self.previous_rad));
        self.previous_rad = position_rad;
    }

    #[inline]
    fn total_j(&self) -> f64 {
        self.observer.energy_j()
    }
}

/// Running energy totals of one run, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyLedger {
    measured: PortSum,
    estimated: PortSum,
    edge: EdgeEstimate,
    /// `None` once a step came without ground truth.
    truth: Option<PortSum>,
    sampled_j: f64,
    ve_j: f64,
    applied_force_nm: f64,
}

/// A snapshot of the ledger.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergySample {
    /// Energy into the device port from the measured angles, `Σ f·Δθ`, J.
    pub device_j: f64,
    /// The same from the quantization-aware estimate of the angle ([`EdgeEstimate`]), J.
    pub estimate_j: f64,
    /// The same from the true angle, J, when the device knows it.
    pub true_j: Option<f64>,
    /// Energy into the VE port, `Σ ẋ_ve·f_ve·T_ve`, J.
    pub ve_j: f64,
    /// Stored or dissipated by controller and rate transitions, `E_s − E_ve`, J.
    pub transform_j: f64,
    /// Generated (negative) or absorbed by the force's zero-order hold, `E_dev − E_s`, J.
    pub hold_j: f64,
}

impl EnergySample {
    /// The best device energy known: the true one when known, else the estimate. This is
    /// what passivity is judged by.
    #[must_use]
    pub fn passivity_j(&self) -> f64 {
        self.true_j.unwrap_or(self.estimate_j)
    }
}

/// The lowest values of the device energy over a run, J, from zero at its start: gathered
/// from the samples by whoever needs them (the run summary), not in the control step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyMinima {
    /// Of the measured sum.
    pub device_j: f64,
    /// Of the estimate.
    pub estimate_j: f64,
    /// Of the true sum, while every sample knew it.
    pub true_j: Option<f64>,
}

impl Default for EnergyMinima {
    /// At the start of a run: zero, the truth known until a sample says otherwise.
    fn default() -> Self {
        Self { device_j: 0.0, estimate_j: 0.0, true_j: Some(0.0) }
    }
}

/// The lower of two energies, NaN winning: a sum that became NaN must not be hidden.
fn lower(a: f64, b: f64) -> f64 {
    if b < a || b.is_nan() {
        b
    } else {
        a
    }
}

impl EnergyMinima {
    /// Takes in one sample.
    #[inline]
    pub fn observe(&mut self, sample: &EnergySample) {
        self.device_j = lower(self.device_j, sample.device_j);
        self.estimate_j = lower(self.estimate_j, sample.estimate_j);
        self.true_j = self.true_j.zip(sample.true_j).map(|(m, t)| lower(m, t));
    }

    /// The lowest best-known device energy (see [`EnergySample::passivity_j`]).
    #[must_use]
    pub fn passivity_j(&self) -> f64 {
        self.true_j.unwrap_or(self.estimate_j)
    }
}

impl EnergyLedger {
    /// A ledger at rest at the first measured position, for an encoder of resolution
    /// `resolution_rad` (0 if unknown), with the true position if the device knows it.
    ///
    /// The measured and estimated sums pair each force with the displacement between the
    /// measurements around it; the true one with the true displacement between the instants
    /// the force changed ([`true_position`](Self::true_position)): the same in virtual time,
    /// and exactly the motor's work when a real-time step's command comes late.
    #[must_use]
    pub fn new(position_rad: f64, resolution_rad: f64, true_position_rad: Option<f64>) -> Self {
        let edge = EdgeEstimate::new(resolution_rad, position_rad);
        Self {
            measured: PortSum::at(position_rad),
            estimated: PortSum::at(position_rad),
            edge,
            truth: true_position_rad.map(PortSum::at),
            ..Self::default()
        }
    }

    /// A new position was measured: credits the force held since the last one.
    #[inline]
    pub fn measure(&mut self, position_rad: f64) {
        let force = self.applied_force_nm;
        self.measured.measure(force, position_rad);
        self.estimated.measure(force, self.edge.update(position_rad));
    }

    /// The true position (`None`: unknown) at the instant the applied force is about to
    /// change, or at the end: credits the force held since the last one. Call it before
    /// [`apply`](Self::apply).
    #[inline]
    pub fn true_position(&mut self, true_position_rad: Option<f64>) {
        let force = self.applied_force_nm;
        match (self.truth.as_mut(), true_position_rad) {
            (Some(sum), Some(x)) => sum.measure(force, x),
            _ => self.truth = None,
        }
    }

    /// The controller decided force `force_nm` at velocity estimate `velocity_rad_s`, and the
    /// motor applies `applied_force_nm` (after saturation) until the next measurement.
    #[inline]
    pub fn apply(&mut self, force_nm: f64, applied_force_nm: f64, velocity_rad_s: f64, period_s: f64) {
        self.sampled_j += force_nm * velocity_rad_s * period_s;
        self.applied_force_nm = applied_force_nm;
    }

    /// Adds VE energy `Σ ẋ_ve·f_ve·T_ve` accounted elsewhere, J.
    #[inline]
    pub fn add_ve(&mut self, energy_j: f64) {
        self.ve_j += energy_j;
    }

    /// The current totals.
    #[must_use]
    pub fn sample(&self) -> EnergySample {
        let device_j = self.measured.total_j();
        EnergySample {
            device_j,
            estimate_j: self.estimated.total_j(),
            true_j: self.truth.map(|t| t.total_j()),
            ve_j: self.ve_j,
            transform_j: self.sampled_j - self.ve_j,
            hold_j: device_j - self.sampled_j,
        }
    }

    /// The device energy from the quantization-aware estimate of the angle, J: what the
    /// port's passivity observer on hardware reads.
    #[inline]
    #[must_use]
    pub fn estimate_j(&self) -> f64 {
        self.estimated.total_j()
    }

    /// The sampled power integral `Σ f_k·ẋ_k·T`, J.
    #[must_use]
    pub fn sampled_j(&self) -> f64 {
        self.sampled_j
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ledger_by_hand_closes_device_ve_transform_and_hold() {
        // start at 0.0 rad (q = 0.1 rad), truth 0.01 rad ahead
        let mut ledger = EnergyLedger::new(0.0, 0.1, Some(0.01));
        // step 0: force 2 N·m decided at a velocity estimate 0.5 rad/s, 1.5 applied
        ledger.true_position(Some(0.01));
        ledger.apply(2.0, 1.5, 0.5, 0.01);
        ledger.add_ve(0.004);
        // step 1: measured 0.2 rad, true 0.21: the applied 1.5 N·m did 1.5·0.2 = 0.3 J
        ledger.measure(0.2);
        ledger.true_position(Some(0.21));
        ledger.apply(-1.0, -1.0, 3.0, 0.01);
        ledger.add_ve(-0.001);
        // step 2: measured 0.1 rad (down one count: the estimate is the edge, 0.2): −1·(−0.1)
        ledger.measure(0.1);
        ledger.true_position(Some(0.15));
        let e = ledger.sample();
        assert!((e.device_j - (0.3 + 0.1)).abs() < 1e-15, "{e:?}");
        assert!((e.estimate_j - (0.3 + 0.0)).abs() < 1e-15, "{e:?}");
        assert!((e.true_j.unwrap() - (1.5 * 0.2 + 0.06)).abs() < 1e-15, "{e:?}");
        let sampled = 2.0 * 0.5 * 0.01 - 3.0 * 0.01; // f·ẋ·T of both steps
        assert!((ledger.sampled_j() - sampled).abs() < 1e-15);
        assert!((e.ve_j - 0.003).abs() < 1e-15, "{e:?}");
        assert!((e.transform_j - (sampled - 0.003)).abs() < 1e-15, "{e:?}");
        assert!((e.hold_j - (0.4 - sampled)).abs() < 1e-15, "{e:?}");
        assert_eq!(e.passivity_j(), e.true_j.unwrap(), "the truth when known");
        // a step without ground truth: unknown from then on, the estimate judges
        ledger.true_position(None);
        let e = ledger.sample();
        assert_eq!((e.true_j, e.passivity_j()), (None, e.estimate_j));
    }

    #[test]
    fn the_lowest_energy_keeps_a_nan_and_the_minimum() {
        assert_eq!(lower(1.0, 2.0), 1.0);
        assert_eq!(lower(2.0, 1.0), 1.0);
        assert_eq!(lower(-0.0, 0.0).to_bits(), (-0.0_f64).to_bits(), "the first of two equal");
        assert!(lower(1.0, f64::NAN).is_nan());
        let mut minima = EnergyMinima::default();
        minima.observe(&EnergySample {
            device_j: -1.0,
            estimate_j: -2.0,
            true_j: Some(-0.5),
            ..EnergySample::default()
        });
        minima.observe(&EnergySample {
            device_j: 1.0,
            estimate_j: -3.0,
            true_j: None,
            ..EnergySample::default()
        });
        assert_eq!((minima.device_j, minima.estimate_j, minima.true_j), (-1.0, -3.0, None));
        assert_eq!(minima.passivity_j(), -3.0);
    }

    #[test]
    fn the_edge_estimate_is_the_reading_in_monotone_motion_and_the_edge_when_dithering() {
        let q = 0.5;
        let mut edge = EdgeEstimate::new(q, 0.0);
        // rising through three counts: the reading
        for c in [0.0, 1.0, 1.0, 2.0, 3.0] {
            assert_eq!(edge.update(c * q), c * q);
        }
        // falling: the upper edge of the new cell, which is the edge just crossed
        assert_eq!(edge.update(2.0 * q), 3.0 * q);
        assert_eq!(edge.update(1.0 * q), 2.0 * q);
        // the same reading again: still the edge crossed last
        assert_eq!(edge.update(1.0 * q), 2.0 * q);
        // a bounce back up across the same edge: on the edge again
        assert_eq!(edge.update(2.0 * q), 2.0 * q);
        assert_eq!(edge.update(2.0 * q), 2.0 * q, "and stays there");
        // unknown resolution: the reading
        let mut plain = EdgeEstimate::new(0.0, 0.0);
        assert_eq!(plain.update(-3.0), -3.0);
    }

    #[test]
    fn a_force_dithering_with_the_reading_costs_nothing_on_the_edge_estimate() {
        // The reading flips between two counts and the force follows the count change, as a
        // backward-difference damper makes it: the measured sum falls every flip, the edge
        // estimate sees no displacement.
        let (q, b_over_t) = (1e-3, 1.0e3);
        let mut ledger = EnergyLedger::new(0.0, q, None);
        let mut previous = 0.0;
        for k in 0..100 {
            let reading = if k % 2 == 0 { q } else { 0.0 };
            ledger.measure(reading);
            let force = b_over_t * (reading - previous);
            previous = reading;
            ledger.apply(force, force, 0.0, 1e-3);
        }
        let e = ledger.sample();
        assert!(e.device_j < -0.04, "{e:?}");
        assert!(e.estimate_j.abs() < 1e-12, "{e:?}");
        assert_eq!(e.true_j, None);
        assert_eq!(e.passivity_j(), e.estimate_j);
    }

    #[test]
    fn the_first_displacement_counts_from_the_start() {
        let mut ledger = EnergyLedger::new(1.0, 0.0, Some(1.0));
        ledger.apply(2.0, 2.0, 0.0, 1e-3);
        ledger.measure(1.25);
        ledger.true_position(Some(1.5));
        let e = ledger.sample();
        assert_eq!((e.device_j, e.estimate_j, e.true_j), (0.5, 0.5, Some(1.0)));
    }

    #[test]
    fn truth_is_kept_only_while_every_step_has_it() {
        let mut ledger = EnergyLedger::new(0.0, 1e-3, Some(0.0));
        let mut minima = EnergyMinima::default();
        ledger.apply(2.0, 2.0, 0.0, 1e-3);
        ledger.true_position(Some(0.25));
        minima.observe(&ledger.sample());
        assert_eq!(ledger.sample().true_j, Some(0.5));
        assert_eq!(minima.true_j, Some(0.0));
        ledger.apply(-2.0, -2.0, 0.0, 1e-3);
        ledger.true_position(Some(0.75));
        minima.observe(&ledger.sample());
        assert_eq!(minima.true_j, Some(-0.5));
        assert_eq!(minima.passivity_j(), -0.5);
        ledger.true_position(None);
        minima.observe(&ledger.sample());
        assert_eq!((ledger.sample().true_j, minima.true_j), (None, None));
        ledger.true_position(Some(1.0));
        assert_eq!(ledger.sample().true_j, None, "once unknown, unknown");
        assert_eq!(minima.passivity_j(), minima.estimate_j);
    }

    #[test]
    fn a_sum_gone_nan_is_the_minimum() {
        let mut minima = EnergyMinima::default();
        minima.observe(&EnergySample { device_j: f64::NAN, estimate_j: -1.0, ..EnergySample::default() });
        minima.observe(&EnergySample { device_j: -2.0, estimate_j: -0.5, ..EnergySample::default() });
        assert!(minima.device_j.is_nan());
        assert_eq!(minima.estimate_j, -1.0);
    }
}
