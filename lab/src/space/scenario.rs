//! A run on a multi-axis device: which device, which environment where, the rates and the
//! wave impedance, and the hand's push.

use crate::render::{DriftChoice, VelocityChoice};
use crate::scenario::CpuChoice;
use haptic_driver::axes::{AxesConfig, Impedance};
use haptic_driver::drift::DriftCompensation;
use haptic_driver::rate::{DownsampleRule, RateRatio};
use haptic_driver::safety::SafetyLimits;
use haptic_hal::range::{non_negative, positive};
use haptic_hal::OutOfRange;
use haptic_ve::Integration;
use haptic_ve_rapier::TableParams;
use serde::{Deserialize, Serialize};

/// A multi-axis simulated device.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpaceDevice {
    /// The 2-DOF five-bar pantograph (Haply-2DIY-like, `haptic_sim::pantograph`); the hand
    /// starts at its home pose (unless [`SpaceScenario::start_rad`] says another) and pushes
    /// up, 15° left of `+y`.
    Pantograph,
    /// The 3-DOF Cartesian device (`haptic_sim::cartesian`); the hand starts at the origin
    /// (unless [`SpaceScenario::start_rad`] says another) and pushes along `(1, 1, 1)` (with the boxes, along the floor: `(1, 1, 0)`).
    Cartesian,
}

haptic_hal::names!(SpaceDevice { Pantograph => "pantograph", Cartesian => "cartesian" });

/// An environment of the multi-axis devices, placed relative to where the end effector
/// starts and the direction the hand pushes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpaceVe {
    /// A flat wall (half-plane, half-space) across the push, [`SpaceScenario::gap_m`] ahead.
    Wall,
    /// A disc (pantograph) or sphere (3-DOF) of radius [`SpaceScenario::radius_m`] whose
    /// surface is [`SpaceScenario::gap_m`] ahead, the hand pushing at its centre.
    Sphere,
    /// A line through the start the end effector is held to, 45° from the push: the hand
    /// feels the fixture across the line and nothing along it.
    Fixture,
    /// A rapier world of boxes: the end effector's puck pushes a row of
    /// [`SpaceScenario::boxes`] boxes, the first [`SpaceScenario::gap_m`] ahead, against a
    /// fixed rail, and rests against them. On the pantograph a rapier2d table top seen from
    /// above (`haptic_ve_rapier::Table`); on the Cartesian device a rapier3d floor under
    /// gravity along `−z`, the push along it (`haptic_ve_rapier::Floor`).
    Boxes,
}

haptic_hal::names!(SpaceVe { Wall => "wall", Sphere => "sphere", Fixture => "fixture", Boxes => "boxes" });

/// Where the wave transform runs (see `haptic_driver::axes::joint` for what each means).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Space {
    /// In task space, at `b·I` N·s/m.
    Task,
    /// Per joint, at the joint impedance that is `b·I` in task space at the start pose
    /// (`B_q = Jᵀ·b·J` there, N·m·s/rad).
    Joint,
}

haptic_hal::names!(Space { Task => "task", Joint => "joint" });

/// The longest delay, control periods (the link reserves room for every message in flight).
const MAX_DELAY_PERIODS: f64 = 1e6;

/// How long after the push ends the slide ([`SpaceScenario::slide_m`]) starts, s: the
/// contact has settled by then.
pub const SLIDE_AFTER_S: f64 = 1.0;

/// The joint angles a run starts at instead of its device's home pose (`[device] start_rad`,
/// `--start-rad`): as many as the device has joints, rad. The run refuses one outside the
/// workspace or near a singular pose, naming it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointStart {
    rad: [f64; 3],
    joints: u8,
}

impl JointStart {
    /// The start at `rad` (one to three joint angles).
    ///
    /// # Errors
    /// [`OutOfRange`] for none, more than three, or one that is not finite.
    pub fn new(rad: &[f64]) -> Result<Self, OutOfRange> {
        let Some(joints) = u8::try_from(rad.len()).ok().filter(|j| (1..=3).contains(j)) else {
            return Err(OutOfRange::new(
                "start_rad's count of angles",
                rad.len() as f64,
                "1 to 3 joint angles",
            ));
        };
        for &angle in rad {
            haptic_hal::range::finite("start_rad", angle)?;
        }
        let mut all = [0.0; 3];
        all[..rad.len()].copy_from_slice(rad);
        Ok(Self { rad: all, joints })
    }

    /// The joint angles, rad.
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.rad[..usize::from(self.joints)]
    }

    /// The angles of an `N`-joint device, or `None` if it has another number of joints.
    #[must_use]
    pub fn of<const N: usize>(&self) -> Option<[f64; N]> {
        (usize::from(self.joints) == N).then(|| core::array::from_fn(|i| self.rad[i]))
    }
}

impl Serialize for JointStart {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.as_slice().serialize(serializer)
    }
}

/// Everything a multi-axis run is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SpaceScenario {
    /// The device.
    pub device: SpaceDevice,
    /// The environment.
    pub ve: SpaceVe,
    /// Where the wave transform runs (default task space).
    pub space: Space,
    /// The wave impedance, the same along every direction, N·s/m (default 10).
    pub b_ns_per_m: f64,
    /// The rate ratio `n = T_ve / T` (default 50).
    pub n: u32,
    /// The control period `T`, s (default 1 ms).
    pub period_s: f64,
    /// The environment's stiffness, N/m (default 1 000).
    pub stiffness_n_per_m: f64,
    /// The environment's damping, N·s/m (default 0).
    pub damping_ns_per_m: f64,
    /// The coefficient of Coulomb friction along the wall's or the sphere's surface (default
    /// 0, frictionless; the fixture's line takes none; the boxes take [`box_friction`](Self::box_friction)).
    pub friction: f64,
    /// The coefficient of friction of every contact on the table or the floor (`boxes` only; default 0.3:
    /// frictionless, a row pushed by a round puck buckles sideways and the puck goes round it).
    pub box_friction: f64,
    /// How many boxes the row holds (`boxes` only; default 2).
    pub boxes: u32,
    /// Each box's mass, kg (`boxes` only; default 0.2).
    pub box_mass_kg: f64,
    /// How the VE integrates its update (default implicit).
    #[serde(serialize_with = "by_name")]
    pub integration: Integration,
    /// The downsampling rule on `u` (default mean).
    #[serde(serialize_with = "by_name")]
    pub downsample: DownsampleRule,
    /// How long the run lasts, s (default 5).
    pub duration_s: f64,
    /// How far ahead of the end effector the surface starts, m (default 15 mm).
    pub gap_m: f64,
    /// The sphere's radius, m (default 50 mm: the hand's reference ends between the surface and
    /// the centre, so the rest on the push's line is stable; at or past the centre, it is neutral
    /// around the surface, and the end effector drifts round it).
    pub radius_m: f64,
    /// How far the hand's reference travels, m (default 35 mm: 20 mm beyond the surface).
    pub push_m: f64,
    /// How fast it travels, m/s (default 5 cm/s).
    pub push_speed_m_s: f64,
    /// How far the reference then slides along the surface, m, as fast, starting
    /// [`SLIDE_AFTER_S`] after the push ends (default 0: no slide). Along the wall or the
    /// sphere's tangent across the push, along the fixture's line.
    pub slide_m: f64,
    /// The joint angles the device starts at (default its home pose).
    pub start_rad: Option<JointStart>,
    /// Each joint encoder's counts per revolution (default the device's, 40 000).
    pub counts_per_rev: u32,
    /// Each joint's velocity estimator (default the backward difference; the adaptive
    /// window's noise bound defaults to one joint encoder count).
    pub velocity: VelocityChoice,
    /// The VE's drift compensation (default off): its port pulled towards the device's
    /// (`haptic_driver::axes::drift`), in metres in task space, in radians per joint.
    pub drift: DriftChoice,
    /// The safety layer's energy and wave-channel budgets over the joints (default the
    /// one-axis defaults; `AxesRunner::with_budgets`): a breach trips the run.
    pub safety: SafetyLimits,
    /// The link's one-way delay between the haptic side and the VE, each direction, ms,
    /// rounded to whole control periods (default 0; `haptic_driver::axes::link`).
    pub delay_ms: f64,
    /// The probability that a message on the link is lost, each direction (default 0).
    pub loss: f64,
    /// The seed of the link's losses (default 0).
    pub seed: u64,
    /// Run in wall-clock time (the loop at deadlines, the VE half on a thread of its own,
    /// `haptic_realtime::RealTimeRunner::run_axes`) instead of virtual time (default off).
    pub realtime: bool,
    /// Emulated cost of each VE update in real time, ms (default 0).
    pub ve_cost_ms: f64,
    /// `SCHED_FIFO` priority of the haptic thread in real time (1–99), with its memory
    /// locked; 0: the default scheduler (default 80; without the privilege it is refused, the
    /// run goes on and says so).
    pub rt_priority: u8,
    /// The CPU the haptic thread is pinned to in real time (default auto).
    pub cpu: CpuChoice,
}

fn by_name<T: core::fmt::Display, S: serde::Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(value)
}

impl Default for SpaceScenario {
    fn default() -> Self {
        Self {
            device: SpaceDevice::Pantograph,
            ve: SpaceVe::Wall,
            space: Space::Task,
            b_ns_per_m: 10.0,
            n: 50,
            period_s: 1e-3,
            stiffness_n_per_m: 1000.0,
            damping_ns_per_m: 0.0,
            friction: 0.0,
            box_friction: TableParams::default().friction,
            boxes: TableParams::default().boxes,
            box_mass_kg: TableParams::default().box_mass_kg,
            integration: Integration::Implicit,
            downsample: DownsampleRule::Mean,
            duration_s: 5.0,
            gap_m: 0.015,
            radius_m: 0.05,
            push_m: 0.035,
            push_speed_m_s: 0.05,
            slide_m: 0.0,
            start_rad: None,
            counts_per_rev: 40_000,
            velocity: VelocityChoice::Backward,
            drift: DriftChoice::default(),
            safety: SafetyLimits::default(),
            delay_ms: 0.0,
            loss: 0.0,
            seed: 0,
            realtime: false,
            ve_cost_ms: 0.0,
            rt_priority: 80,
            cpu: CpuChoice::Auto,
        }
    }
}

impl SpaceScenario {
    /// The controller's configuration.
    ///
    /// # Errors
    /// [`OutOfRange`] for a parameter that is not a finite positive number (`n` at least 1;
    /// damping, gap and push may be 0), or a period under 1 µs or over 1 s.
    pub fn config<const N: usize>(&self) -> Result<AxesConfig<N>, OutOfRange> {
        self.validate()?;
        if !(1_000..=1_000_000_000).contains(&self.period_ns()) {
            return Err(OutOfRange::new("period", self.period_s, "between 1 µs and 1 s"));
        }
        if self.duration_s < 4.0 * self.period_s {
            return Err(OutOfRange::new("duration", self.duration_s, "at least four control periods"));
        }
        if let Some((_, end_s)) = self.slide_window_s() {
            if self.duration_s < end_s + SLIDE_AFTER_S {
                return Err(OutOfRange::new(
                    "duration",
                    self.duration_s,
                    "at least the time push_m and slide_m take at push_speed_m_s, plus 2 s",
                ));
            }
        }
        Ok(AxesConfig {
            period_ns: self.period_ns(),
            n: RateRatio::new(self.n)?,
            impedance: Impedance::isotropic(self.b_ns_per_m)?,
            rule: self.downsample,
            integration: self.integration,
            velocity: self
                .velocity
                .filter(core::f64::consts::TAU / f64::from(self.counts_per_rev))
                .validate()?,
        })
    }

    fn validate(&self) -> Result<(), OutOfRange> {
        positive("b", self.b_ns_per_m)?;
        positive("period", self.period_s)?;
        positive("stiffness", self.stiffness_n_per_m)?;
        non_negative("wall damping", self.damping_ns_per_m)?;
        non_negative("friction", self.friction)?;
        self.drift.0.validate()?;
        self.safety.validate()?;
        if self.ve == SpaceVe::Boxes {
            self.table().validate()?;
            if self.friction > 0.0 {
                return Err(OutOfRange::new(
                    "friction",
                    self.friction,
                    "0 with boxes (their contacts' friction is box_friction)",
                ));
            }
            if self.integration != Integration::Implicit {
                return Err(OutOfRange::setting(
                    "ve_integration = \"explicit\"",
                    "implicit with boxes (the engine's step answers the port at its end)",
                ));
            }
            let rest_m = self.table().rest_m(self.gap_m);
            if self.push_m <= rest_m {
                return Err(OutOfRange::new(
                    "push_m (how far the hand pushes)",
                    self.push_m,
                    "beyond where the row rests on the rail (gap_m + boxes × 5 mm: more boxes need a longer push)",
                ));
            }
            if self.drift.0 != DriftCompensation::Off {
                return Err(OutOfRange::setting(
                    "a drift compensation",
                    "off with boxes (the engine integrates its own puck: a correction of the VE's \
                     position would move nothing and cost nothing)",
                ));
            }
        }
        if self.friction > 0.0 && self.ve == SpaceVe::Fixture {
            return Err(OutOfRange::new(
                "friction",
                self.friction,
                "0 on the fixture (its line is frictionless)",
            ));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 1e6) {
            return Err(OutOfRange::new("duration", self.duration_s, "finite, > 0 and <= 1e6 s"));
        }
        non_negative("gap_m", self.gap_m)?;
        positive("radius_m", self.radius_m)?;
        non_negative("push_m", self.push_m)?;
        positive("push_speed_m_s", self.push_speed_m_s)?;
        non_negative("slide_m", self.slide_m)?;
        if let Some(start) = self.start_rad {
            let (joints, what) = match self.device {
                SpaceDevice::Pantograph => (2, "2 joint angles on the pantograph"),
                SpaceDevice::Cartesian => (3, "3 joint angles on the Cartesian device"),
            };
            if start.as_slice().len() != joints {
                return Err(OutOfRange::new(
                    "start_rad's count of angles",
                    start.as_slice().len() as f64,
                    what,
                ));
            }
        }
        if !(self.delay_ms.is_finite() && (0.0..=10_000.0).contains(&self.delay_ms)) {
            return Err(OutOfRange::new("delay-ms", self.delay_ms, "from 0 to 10000 ms"));
        }
        if self.delay_ms * 1e-3 > MAX_DELAY_PERIODS * self.period_s {
            return Err(OutOfRange::new("delay-ms", self.delay_ms, "at most a million control periods"));
        }
        if !(0.0..1.0).contains(&self.loss) {
            return Err(OutOfRange::new("loss", self.loss, "from 0 to below 1"));
        }
        positive("counts_per_rev", f64::from(self.counts_per_rev))?;
        if non_negative("ve-cost-ms", self.ve_cost_ms)? > crate::limits::MAX_VE_COST_MS {
            return Err(OutOfRange::new("ve-cost-ms", self.ve_cost_ms, "at most 10000 ms"));
        }
        if self.ve_cost_ms > 0.0 && !self.realtime {
            // in virtual time the VE's cost is not felt: it would be silently ignored
            return Err(OutOfRange::new("ve-cost-ms", self.ve_cost_ms, "0 unless the run is in real time"));
        }
        if self.rt_priority > 99 {
            return Err(OutOfRange::new("rt-priority", f64::from(self.rt_priority), "0 (none) to 99"));
        }
        Ok(())
    }

    /// The real-time service its haptic loop asks for (in real time).
    #[must_use]
    pub fn scheduling(&self) -> haptic_realtime::Scheduling {
        crate::scenario::scheduling(self.rt_priority, self.cpu)
    }

    /// The control period, ns (the scenario's period rounded).
    #[must_use]
    pub fn period_ns(&self) -> u64 {
        (self.period_s * 1e9).round() as u64
    }

    /// When the push ends and, with a slide, when the slide starts and ends, s.
    #[must_use]
    pub fn slide_window_s(&self) -> Option<(f64, f64)> {
        let start = self.push_m / self.push_speed_m_s + SLIDE_AFTER_S;
        (self.slide_m > 0.0).then(|| (start, start + self.slide_m / self.push_speed_m_s))
    }

    /// The link's one-way delay, control steps.
    #[must_use]
    pub fn delay_ticks(&self) -> u64 {
        (self.delay_ms * 1e-3 / self.period_s).round() as u64
    }

    /// Control steps in the run.
    #[must_use]
    pub fn ticks(&self) -> u64 {
        (self.duration_s / self.period_s).round() as u64
    }

    /// The stiffness a hand resting against the environment feels through the wave scheme
    /// without drift compensation: the environment in series with the VE's steady drift
    /// `F·(T_ve + 2·delay)/(2b)` (wave variables carry no position; the round trip of a
    /// delayed link drifts as a VE period does), `1/(1/K + (n·T + 2·delay)/(2b))`, N/m.
    #[must_use]
    pub fn closed_form_n_per_m(&self) -> f64 {
        1.0 / (self.surface_compliance_m_per_n() + self.drift_window_s() / (2.0 * self.b_ns_per_m))
    }

    /// The time over which the wave's drift builds up in steady contact, s: the VE period and
    /// the link's round trip, `n·T + 2·delay` (the delay rounded to control periods); in real
    /// time `⌊c/T⌋ + 1` control periods more for a VE update that costs `c`
    /// ([`ve_cost_ms`](Self::ve_cost_ms), below its period): the VE's answer comes back from
    /// its thread to the first step after it is ready, where in virtual time it arrives
    /// within the step that sent `u_r`.
    #[must_use]
    pub fn drift_window_s(&self) -> f64 {
        let thread = if self.realtime { (self.ve_cost_ms * 1e-3 / self.period_s).floor() + 1.0 } else { 0.0 };
        (f64::from(self.n) + 2.0 * self.delay_ticks() as f64 + thread) * self.period_s
    }

    /// The environment's own compliance along its normal, `1/K`, m/N: 0 for the boxes, whose
    /// contacts the engine keeps rigid.
    #[must_use]
    pub fn surface_compliance_m_per_n(&self) -> f64 {
        if self.ve == SpaceVe::Boxes {
            0.0
        } else {
            1.0 / self.stiffness_n_per_m
        }
    }

    /// The table of a `boxes` run: the defaults, with the scenario's box count, box mass and
    /// box friction.
    #[must_use]
    pub fn table(&self) -> TableParams {
        TableParams {
            boxes: self.boxes,
            box_mass_kg: self.box_mass_kg,
            friction: self.box_friction,
            ..TableParams::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_parameter_is_named() {
        let bad = |s: SpaceScenario| s.config::<2>().unwrap_err().to_string();
        assert!(bad(SpaceScenario { b_ns_per_m: -1.0, ..SpaceScenario::default() }).starts_with("b = -1"));
        assert!(bad(SpaceScenario { n: 0, ..SpaceScenario::default() }).starts_with("n = 0"));
        let nan = bad(SpaceScenario { stiffness_n_per_m: f64::NAN, ..SpaceScenario::default() });
        assert!(nan.starts_with("stiffness = NaN"), "{nan}");
        assert!(bad(SpaceScenario { period_s: 1e-7, ..SpaceScenario::default() }).starts_with("period"));
        let short = bad(SpaceScenario { duration_s: 0.003, ..SpaceScenario::default() });
        assert!(short.ends_with("at least four control periods"), "{short}");
        assert!(SpaceScenario::default().config::<3>().is_ok());
    }

    #[test]
    fn the_closed_form_is_the_wall_in_series_with_the_drift() {
        // 1/(1/1000 + 0.05/20) = 285.71
        assert!((SpaceScenario::default().closed_form_n_per_m() - 2000.0 / 7.0).abs() < 1e-9);
    }
}
