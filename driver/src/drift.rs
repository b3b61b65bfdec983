//! Passive drift compensation for the wave scheme: the VE pulls its position towards the
//! handle's, paying for every joule the pull adds with energy the VE has already dissipated.
//!
//! # Why the wall feels soft without it
//! Wave variables carry power, not position: the VE integrates its own velocity
//! `ẋ_ve = (√(2b)·u_r − f_ve)/b`, which matches the handle's mean velocity only in steady
//! state. During an impact the two part (Niemeyer & Slotine, "Telemanipulation with time
//! delays", IJRR 23(9), 2004, on position drift in wave-variable systems), and once the
//! handle rests the wall pushes with `K` times the VE's penetration, not the handle's: the
//! paper's run rests 13.2 mrad deep under 0.5 N·m with the VE 8.3 mrad shallower, a felt
//! stiffness of 38 N·m/rad for K = 100.
//!
//! # The correction
//! Every `u_r` carries the handle's measured angle when it was sent ([`UpWave`]). After each
//! update the VE moves its position by `gain·(θ_h − x_ve)`. The two positions describe the
//! same instant whatever the link's delay: the VE's position after the update of `u_r(k)` has
//! integrated exactly the waves the handle emitted up to `u_r(k)`'s send. A lost `u_r` is
//! replayed (see the wave scheme's notes on loss) and the next one brings a newer angle.
//!
//! Moving the VE's position changes the energy stored in the environment without any power
//! crossing the port, by `ΔE = E(x_new) − E(x_old)` ([`Environment::stored_energy`]): for the
//! wall, `K·(p_new² − p_old²)/2`. Unpaid, that energy would come back to the hand as work the
//! hand never put in. So the correction spends from an **energy tank** (Secchi, Stramigioli &
//! Fantuzzi, "Control of Interactive Robotic Interfaces: A Port-Hamiltonian Approach",
//! Springer 2007; Ryu & Hannaford's passivity observer, IEEE TCST 10(1), 2002, is the same
//! ledger seen from outside): the tank's level is the VE's passivity margin,
//!
//! `level = Σ (port work − ΔE_stored by the dynamics) − Σ ΔE_corrections − discarded`,
//!
//! i.e. what the VE has dissipated (the implicit spring's `K·Δx²/2` per update, the wall's
//! damper) less what corrections spent. A correction that releases stored energy (moving the
//! VE out of the wall) refills the tank; one that adds is made only as far as the level pays
//! for it (the largest fraction of the step whose cost fits, by bisection); the level is
//! capped at `capacity_j`, so a long run cannot bank energy for a large burst later (the
//! excess is paid down the channel to the hold, whose savings are capped in turn: see the
//! wave scheme's notes on loss).
//!
//! # When the environment itself generates: a passivity controller on the wave port
//! The level stays non-negative by the rules above only while every update dissipates. An
//! update that generates energy (the explicit spring's `K·Δx²/2`, an active environment)
//! credits a negative amount, and nothing would stop the level from going below zero: the
//! paper's wall, explicit, with the best configuration, took it to −10.8 J in 5 s, and the
//! device handed out 2.7 J. So after the credit, an update that leaves the level below zero
//! ([`DriftTank::is_overdrawn`]) is made up at once, passively ([`DriftTank::make_up`]):
//!
//! 1. **From the outgoing wave.** The VE's port takes in `u_r²/2·T_ve` and gives out
//!    `v_r²/2·T_ve` over the update (`ẋ·f = (u² − v²)/2`). Emitting `v_r'` with
//!    `v_r'² = v_r² − 2·d/T_ve` instead (same sign, smaller), for a deficit `d = −level`,
//!    makes the port's work larger by exactly `d`: the level returns to zero. This is Ryu &
//!    Hannaford's passivity controller (the observer going negative, a dissipative element
//!    taking out what it owes in the same step) placed on the wave port, where the energy
//!    leaving is `v_r²/2·T_ve` and shrinking it is the only way to take energy out without
//!    looking at what the haptic side does. Everything downstream sees the smaller `v_r`:
//!    the hold displays it, and the loss rules' account counts it.
//! 2. **From the position**, if `v_r' = 0` is not enough (an update that stores more than
//!    the whole incoming wave brought, as the explicit wall does when it first meets the
//!    surface: the spring at the start of the step is zero, and the end of the step is deep
//!    inside): the VE's position moves back along the update's step, from where the update
//!    left it towards where it started, as far as the stored energy this releases covers the
//!    rest (bisection, the least move that does). For an environment whose only state is the
//!    port's position, all the way back restores the stored energy it started with, so the
//!    level is then at least its value before the update plus `u_r²/2·T_ve ≥ 0`: the deficit
//!    is always covered. An environment with state of its own that an update can drive to
//!    more energy than this recovers refuses compensation instead
//!    ([`Environment::drift_correction`]: the block when explicit; the physics engine, whose
//!    stored energy ignores the position a correction would move, always).
//!
//! An update that does not overdraw the tank is left exactly as it was: the rule changes
//! nothing in a run whose level stays at or above zero.
//!
//! # Rounding
//! The level is a running sum of differences of energies (`work − (E_after − E_before)`), so
//! an update that dissipates nothing (a detent's energy-conserving discrete gradient, an
//! update at rest in contact) credits its rounding, a few ulps of the energies involved, and
//! the sum walks. Measured on the CLI's runs with compensation (implicit; every environment;
//! with loss, delay and encoder noise), the level's lowest was −9.2·10⁻¹⁶ J at 60 s and
//! −8.5·10⁻¹⁵ J at 600 s (detents without damping, the worst: about 7·10⁻¹⁹ J per update),
//! −1.2·10⁻¹⁵ J at 600 s with 20 % loss. The controller acts below [`OVERDRAWN_J`] = 1 nJ: at
//! that rate rounding reaches it after about 10⁹ updates, more than the longest run the
//! command line accepts (10⁶ s, 2·10⁷ updates at 20 Hz), so no run that is passive today has
//! a wave shrunk by rounding (the golden summaries are bit for bit); and 1 nJ is 10⁻⁵ of the
//! energy of one encoder count under the paper's push (0.5 N·m × 0.16 mrad = 80 µJ) and
//! 5·10⁻⁸ of the default tank, so a deficit below it matters to nobody. After the controller
//! acts, the level is zero to the rounding of `v_r'²` (10⁻¹⁷ J).
//!
//! # Passivity
//! Hence, with `E_0` the energy stored at the start and `absorbed` what the controller took
//! from `v_r` (counted in the port's work),
//!
//! `Σ port work = ΔE_stored + level + discarded ≥ −E_0`, with `level ≥ 0`:
//!
//! the VE with its compensation is passive at its port whatever the correction and the
//! environment's integration do, and the rest of the wave channel (mean downsampler, hold
//! on its credit) is passive on its own; the delay and loss rules are untouched. What it
//! costs an active environment is fidelity, not safety: the explicit wall through the best
//! configuration, 5 s, keeps the device's true energy at −16 mJ (−2.7 J without the
//! controller; 0 with the backward-difference velocity, whose zero-order hold generates
//! nothing here) but feels 7.7 of 100 N·m/rad and goes through: the controller removes
//! exactly what the spring generates, so the VE bounces losslessly on its surface and the
//! handle sinks (docs/results.md, "Rendering the wall as well as single rate").
//!
//! The same tank serves an `N`-axis port ([`crate::axes::drift`]: the positions vectors, the
//! outgoing wave shrunk along itself).
//!
//! [`UpWave`]: crate::scheme::wave::UpWave

use crate::observer::PassivityObserver;
use haptic_hal::range::{non_negative, OutOfRange};
use haptic_ve::Environment;

/// Whether and how the wave VE corrects its drift from the handle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum DriftCompensation {
    /// No correction (the paper's scheme).
    #[default]
    Off,
    /// Correction towards the handle paid from an energy tank.
    Tank {
        /// The fraction of the drift corrected per VE update, 0 to 1.
        gain: f64,
        /// The most energy the tank holds, J.
        capacity_j: f64,
    },
}

impl DriftCompensation {
    /// The default tank, the best point measured on the paper's experiment (README,
    /// "Rendering the wall as well as single rate"): 15 % of the drift each update, at most
    /// 20 mJ banked.
    pub const TANK: Self = Self::Tank { gain: 0.15, capacity_j: 0.02 };

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`OutOfRange`] naming `drift gain` (0 to 1) or `drift capacity` (finite, >= 0).
    pub fn validate(self) -> Result<Self, OutOfRange> {
        if let Self::Tank { gain, capacity_j } = self {
            if !(0.0..=1.0).contains(&gain) {
                return Err(OutOfRange::new("drift gain", gain, "from 0 to 1"));
            }
            non_negative("drift capacity", capacity_j)?;
        }
        Ok(self)
    }

    /// A short name with the parameters, as on the command line (`off`, `tank:0.15:0.02`).
    #[cfg(feature = "alloc")]
    #[must_use]
    pub fn label(self) -> alloc::string::String {
        match self {
            Self::Off => "off".into(),
            Self::Tank { gain, capacity_j } => alloc::format!("tank:{gain}:{capacity_j}"),
        }
    }
}

/// Below this level, J, the tank counts as overdrawn and [`DriftTank::make_up`] acts: 1 nJ,
/// far above what the level's rounding reaches in any run (see the module's notes,
/// "Rounding") and far below any energy that matters to the hand.
pub const OVERDRAWN_J: f64 = 1e-9;

/// Halvings of a bisection on a fraction of a move (2⁻⁴⁰ of it: well below a nanoradian).
const BISECTIONS: u32 = 40;

/// What [`DriftTank::make_up`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MadeUp {
    /// The outgoing wave the VE emits, `v_r` shrunk as far as needed.
    pub v_r: f64,
    /// The VE's position, rad, moved back along the update's step as far as needed.
    pub position_rad: f64,
    /// The energy taken from the outgoing wave, `(v_r² − v_r'²)/2·T_ve`, J.
    pub absorbed_j: f64,
}

/// The energy tank's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriftTank {
    gain: f64,
    /// The VE port's passivity observer, less what the corrections spent, capped.
    level: PassivityObserver,
}

/// What one correction did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Correction {
    /// The VE's position after the correction, rad.
    pub position_rad: f64,
    /// How far the position moved, rad.
    pub moved_rad: f64,
}

impl DriftTank {
    /// The tank `compensation` describes, or `None` for [`DriftCompensation::Off`].
    #[must_use]
    pub fn new(compensation: DriftCompensation) -> Option<Self> {
        match compensation {
            DriftCompensation::Off => None,
            DriftCompensation::Tank { gain, capacity_j } => Some(Self {
                gain: gain.clamp(0.0, 1.0),
                level: PassivityObserver::with_capacity(capacity_j.max(0.0)),
            }),
        }
    }

    /// Empties the tank (a new run).
    pub fn reset(&mut self) {
        self.level.reset();
    }

    /// The energy in the tank, J.
    #[must_use]
    pub fn level_j(&self) -> f64 {
        self.level.energy_j()
    }

    /// Credits what the environment dissipated in an update: the work into its port less the
    /// change of its stored energy, J (negative if the update generated energy).
    #[inline]
    pub fn credit(&mut self, work_j: f64, stored_before_j: f64, stored_after_j: f64) {
        let dissipated = work_j - (stored_after_j - stored_before_j);
        if dissipated.is_finite() {
            self.level.observe(dissipated);
        }
    }

    /// Whether the level is below zero by more than rounding ([`OVERDRAWN_J`]).
    #[inline]
    #[must_use]
    pub fn is_overdrawn(&self) -> bool {
        self.level.energy_j() < -OVERDRAWN_J
    }

    /// Makes up an overdrawn level after an update that generated energy: first from the
    /// outgoing wave `v_r` (shrunk so that the port's `(u_r² − v_r²)/2·T_ve` covers the
    /// deficit; `half_period_s` is `T_ve/2`), then, if `v_r = 0` is not enough, by moving the
    /// VE's position from `after_rad` back along the update's step towards `before_rad`, as
    /// far as the stored energy this releases covers the rest (see the module's notes). An
    /// update that is not overdrawn is left as it is.
    pub fn make_up<E: Environment>(
        &mut self,
        environment: &E,
        v_r: f64,
        half_period_s: f64,
        before_rad: f64,
        after_rad: f64,
    ) -> MadeUp {
        let mut made = MadeUp { v_r, position_rad: after_rad, absorbed_j: 0.0 };
        if !self.is_overdrawn() {
            return made;
        }
        let emitted_j = v_r * v_r * half_period_s;
        if emitted_j.is_finite() && emitted_j > 0.0 {
            let kept_j = emitted_j + self.level.energy_j();
            made.v_r =
                if kept_j > 0.0 { libm::copysign(libm::sqrt(kept_j / half_period_s), v_r) } else { 0.0 };
            made.absorbed_j = emitted_j - made.v_r * made.v_r * half_period_s;
            self.level.observe(made.absorbed_j);
        }
        if !(self.is_overdrawn() && before_rad.is_finite() && after_rad.is_finite()) {
            return made;
        }
        let stored_j = environment.stored_energy(after_rad);
        let step = before_rad - after_rad;
        let at = |fraction: f64| if fraction >= 1.0 { before_rad } else { after_rad + fraction * step };
        let fraction = self.release(|fraction| stored_j - environment.stored_energy(at(fraction)));
        made.position_rad = at(fraction);
        made
    }

    /// The least fraction of a move back, 0 to 1, whose release of stored energy
    /// (`released(fraction)`, J) covers the level's deficit (all of it if even that is not
    /// enough: what remains stays owed, paid from `v_r` first at the next updates); what it
    /// releases is credited.
    pub(crate) fn release(&mut self, released: impl Fn(f64) -> f64) -> f64 {
        let level_j = self.level.energy_j();
        let enough = |fraction: f64| level_j + released(fraction) >= 0.0;
        // the least move back that covers the deficit: keep `high` enough, `low` not
        let fraction = if enough(1.0) {
            let (mut low, mut high) = (0.0, 1.0);
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (low + high);
                if enough(mid) {
                    high = mid;
                } else {
                    low = mid;
                }
            }
            high
        } else {
            1.0
        };
        self.level.observe(released(fraction));
        fraction
    }

    /// The largest fraction of a move, 0 to 1, whose cost (`cost(fraction)`, the energy it
    /// stores, J; negative if it releases) the level pays; that cost is spent.
    pub(crate) fn afford(&mut self, cost: impl Fn(f64) -> f64) -> f64 {
        let level_j = self.level.energy_j();
        let affordable = |c: f64| c <= 0.0 || c <= level_j;
        let fraction = if affordable(cost(1.0)) {
            1.0
        } else {
            // the largest affordable fraction: keep `low` affordable, `high` not
            let (mut low, mut high) = (0.0, 1.0);
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (low + high);
                if affordable(cost(mid)) {
                    low = mid;
                } else {
                    high = mid;
                }
            }
            low
        };
        if fraction > 0.0 {
            self.level.observe(-cost(fraction));
        }
        fraction
    }

    /// The gain: the fraction of the drift corrected per update.
    pub(crate) fn gain(&self) -> f64 {
        self.gain
    }

    /// Takes `absorbed_j` out of the outgoing wave into the level.
    pub(crate) fn absorb(&mut self, absorbed_j: f64) {
        self.level.observe(absorbed_j);
    }

    /// Moves `position_rad` towards `target_rad` by the gain, as far as the tank pays for the
    /// energy the move stores in `environment`.
    pub fn correct<E: Environment>(
        &mut self,
        environment: &E,
        position_rad: f64,
        target_rad: f64,
    ) -> Correction {
        let unchanged = Correction { position_rad, moved_rad: 0.0 };
        let step = self.gain * (target_rad - position_rad);
        if !(step.is_finite() && position_rad.is_finite()) || step == 0.0 {
            return unchanged;
        }
        let before = environment.stored_energy(position_rad);
        let fraction =
            self.afford(|fraction| environment.stored_energy(position_rad + fraction * step) - before);
        if fraction == 0.0 {
            return unchanged;
        }
        let moved_rad = fraction * step;
        Correction { position_rad: position_rad + moved_rad, moved_rad }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_ve::VirtualWall;

    fn tank(level_j: f64) -> DriftTank {
        let mut tank = DriftTank::new(DriftCompensation::Tank { gain: 1.0, capacity_j: 0.05 }).unwrap();
        tank.credit(level_j, 0.0, 0.0);
        tank
    }

    #[test]
    fn a_correction_into_the_wall_is_made_only_as_far_as_the_tank_pays() {
        let wall = VirtualWall::paper();
        let s = wall.surface_rad();
        // from 5 mrad deep to 13 mrad deep stores 100/2·(0.013² − 0.005²) = 7.2 mJ
        let mut full = tank(0.01);
        let moved = full.correct(&wall, s + 0.005, s + 0.013);
        assert!((moved.position_rad - (s + 0.013)).abs() < 1e-15);
        assert!((full.level_j() - (0.01 - 0.0072)).abs() < 1e-12, "{}", full.level_j());
        // with 2 mJ: p² = 0.005² + 2·0.002/100, p = 7.9 mrad, and the tank is empty
        let mut partial = tank(0.002);
        let moved = partial.correct(&wall, s + 0.005, s + 0.013);
        let expected = (0.005_f64.powi(2) + 2.0 * 0.002 / 100.0).sqrt();
        assert!((moved.position_rad - s - expected).abs() < 1e-9, "{}", moved.position_rad - s);
        assert!(partial.level_j() >= 0.0 && partial.level_j() < 1e-9);
        // an empty tank moves nothing into the wall
        let mut empty = tank(0.0);
        assert_eq!(empty.correct(&wall, s + 0.005, s + 0.013).moved_rad, 0.0);
    }

    #[test]
    fn a_correction_out_of_the_wall_or_in_free_space_is_free_and_refills() {
        let wall = VirtualWall::paper();
        let s = wall.surface_rad();
        let mut t = tank(0.0);
        let out = t.correct(&wall, s + 0.01, s + 0.004);
        assert!((out.position_rad - (s + 0.004)).abs() < 1e-15);
        assert!((t.level_j() - 50.0 * (0.01_f64.powi(2) - 0.004_f64.powi(2))).abs() < 1e-12);
        let free = t.correct(&wall, s - 0.2, s - 0.1);
        assert!((free.moved_rad - 0.1).abs() < 1e-15);
    }

    #[test]
    fn the_level_is_capped_and_a_gain_moves_a_fraction() {
        let mut t = DriftTank::new(DriftCompensation::Tank { gain: 0.25, capacity_j: 0.001 }).unwrap();
        t.credit(1.0, 0.0, 0.0);
        assert_eq!(t.level_j(), 0.001);
        t.credit(0.0, 0.0, 0.5); // the dynamics generated 0.5 J: the observer goes negative
        assert!((t.level_j() + 0.499).abs() < 1e-12);
        let wall = VirtualWall::paper();
        let moved = t.correct(&wall, 0.0, 0.4);
        assert!((moved.moved_rad - 0.1).abs() < 1e-15, "free space: a quarter of the drift");
        assert_eq!(t.correct(&wall, wall.surface_rad(), f64::NAN).moved_rad, 0.0);
    }

    #[test]
    fn an_overdrawn_tank_is_made_up_from_the_outgoing_wave_then_from_the_position() {
        let wall = VirtualWall::paper();
        let s = wall.surface_rad();
        let half_period_s = 0.025;
        // not overdrawn (rounding): nothing changes
        let mut t = tank(0.0);
        t.credit(-1e-15, 0.0, 0.0);
        let same = t.make_up(&wall, -0.7, half_period_s, s, s + 0.01);
        assert_eq!(same, MadeUp { v_r: -0.7, position_rad: s + 0.01, absorbed_j: 0.0 });
        // 1 mJ owed, v_r = −1 emits 25 mJ: v_r'² = 1 − 2·0.001/0.05, the level back to zero
        let mut t = tank(0.0);
        t.credit(0.0, 0.0, 0.001);
        assert!(t.is_overdrawn());
        let made = t.make_up(&wall, -1.0, half_period_s, s, s + 0.01);
        assert!((made.v_r + (1.0_f64 - 0.04).sqrt()).abs() < 1e-15, "{made:?}");
        assert!((made.absorbed_j - 0.001).abs() < 1e-15);
        assert_eq!(made.position_rad, s + 0.01, "the wave was enough");
        assert!(t.level_j().abs() < 1e-17 && !t.is_overdrawn(), "{}", t.level_j());
        // an explicit step from the surface to 10 mrad deep stores 5 mJ; the wave brought
        // 2.5 mJ (v_r = u_r = √0.025 over T_ve/2 = 0.1 s, f = 0): v_r' = 0, and the VE moves back until the
        // stored energy covers the rest, K·p²/2 = 2.5 mJ at p = √0.5·10 mrad
        let mut t = tank(0.0);
        let v_r = 0.025_f64.sqrt();
        t.credit(0.0, 0.0, wall.stored_energy(s + 0.01));
        let made = t.make_up(&wall, v_r, 0.1, s, s + 0.01);
        assert_eq!(made.v_r, 0.0);
        assert!((made.absorbed_j - 0.005 / 2.0).abs() < 1e-15, "{made:?}");
        assert!((made.position_rad - s - 0.01 * 0.5_f64.sqrt()).abs() < 1e-12, "{made:?}");
        assert!(t.level_j() >= 0.0 && t.level_j() < 1e-12, "{}", t.level_j());
        // owing more than all the way back releases: back to the start, the rest still owed
        let mut t = tank(0.0);
        t.credit(-0.01, 0.0, 0.0);
        let made = t.make_up(&wall, 0.0, half_period_s, s + 0.002, s + 0.01);
        assert_eq!(made.position_rad, s + 0.002);
        assert!(
            (t.level_j() - (-0.01 + wall.stored_energy(s + 0.01) - wall.stored_energy(s + 0.002))).abs()
                < 1e-15
        );
    }

    #[test]
    fn labels_and_reset() {
        assert_eq!(DriftCompensation::Off.label(), "off");
        assert_eq!(DriftCompensation::TANK.label(), "tank:0.15:0.02");
        let mut t = tank(0.01);
        assert_eq!(t.level_j(), 0.01);
        t.reset();
        assert_eq!(t.level_j(), 0.0);
    }

    #[test]
    fn validation_names_the_parameter() {
        for (bad, name) in [
            (DriftCompensation::Tank { gain: 1.5, capacity_j: 0.1 }, "drift gain"),
            (DriftCompensation::Tank { gain: f64::NAN, capacity_j: 0.1 }, "drift gain"),
            (DriftCompensation::Tank { gain: 0.5, capacity_j: -1.0 }, "drift capacity"),
        ] {
            assert!(std::format!("{}", bad.validate().unwrap_err()).contains(name));
        }
        assert_eq!(DriftTank::new(DriftCompensation::Off), None);
    }
}
