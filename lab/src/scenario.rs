//! A scenario: every parameter of a run, from presets, a TOML file and flags, validated.

use crate::environment::{Environment, VeParams, WallParams};
use crate::limits;
use crate::render::{DriftChoice, VelocityChoice};
use haptic_driver::rate::DownsampleRule;
use haptic_driver::safety::SafetyLimits;
use haptic_driver::scheme::{SchemeConfig, SchemeKind};
use haptic_hal::OutOfRange;
use haptic_sim::{DeviceParams, HandParams, Integrator, Intent};
use haptic_ve::{Integration, VirtualWall};
use serde::{Deserialize, Serialize};

/// The built-in experiments.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// The paper's Sec. V: a constant 0.5 N·m push into the wall from 0.2 rad outside it.
    #[default]
    PaperWall,
    /// Ramp the push up over 0.5 s, hold 2 s, release over 0.5 s, then let go.
    PushRelease,
    /// Move at a constant 0.5 rad/s away from the wall (transparency: the drag felt).
    FreeSpace,
}

haptic_hal::names!(Preset { PaperWall => "paper-wall", PushRelease => "push-release", FreeSpace => "free-space" });

impl Preset {
    /// The hand's intent in this experiment.
    fn intent(self) -> Intent {
        match self {
            Self::PaperWall => Intent::ConstantPush { torque_nm: 0.5 },
            Self::PushRelease => {
                Intent::RampPushHoldRelease { peak_nm: 0.5, ramp_s: 0.5, hold_s: 2.0, release_s: 0.5 }
            }
            Self::FreeSpace => Intent::ConstantSpeed { speed_rad_s: -0.5 },
        }
    }

    /// Where the handle starts, relative to the wall's surface, rad.
    fn start_from_surface_rad(self) -> f64 {
        match self {
            Self::PaperWall | Self::PushRelease => -0.2,
            Self::FreeSpace => -0.1,
        }
    }
}

/// How the simulated handle is integrated (`integrator`; see `haptic_sim::Integrator`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorChoice {
    /// `substeps` exact sub-steps per control period, the hand's intent sampled at each
    /// (default: the model every published figure was made with).
    #[default]
    Substepped,
    /// Each control period in one exact map of handle and hand, the intent integrated
    /// exactly; periods with a friction event or an intent's breakpoint in `substeps` exact
    /// sub-steps.
    Composed,
}

haptic_hal::names!(IntegratorChoice { Substepped => "substepped", Composed => "composed" });

/// Which device the run drives.
///
/// Only the built-in simulated handle can be selected from the command line; a real device
/// is a small crate implementing `haptic_hal::Encoder` and `haptic_hal::Motor` (see
/// `examples/embedded_adapters.rs` and `docs/bringing-up-a-real-device.md`), driven by the
/// same runner and controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Backend {
    /// The simulated handle and hand (`[device]`, `[hand]`).
    #[default]
    Sim,
}

/// The channel between the haptic side and the VE, in both runners.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkParams {
    /// One-way delay, each direction, ms (rounded to whole control periods). Default 0.
    pub delay_ms: f64,
    /// Probability that a message is lost, 0 to 1 (seeded by `seed`). Default 0.
    pub loss: f64,
    /// A burst in which every message, either way, is lost; default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub burst: Option<LossBurst>,
}

/// A stretch of the run in which the link loses everything (`[link] burst = { at_s = 20.0,
/// duration_ms = 500.0 }`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossBurst {
    /// When it starts, s.
    pub at_s: f64,
    /// How long it lasts, ms.
    pub duration_ms: f64,
}

/// What fails, for fault injection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// Encoder reads fail (not responding).
    Encoder,
    /// The motor driver reports a fault on every torque command.
    Motor,
    /// The VE answers NaN.
    NanVe,
}

/// A fault injected at a time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    /// What fails.
    pub kind: FaultKind,
    /// When, s after the start.
    pub at_s: f64,
}

impl std::str::FromStr for Fault {
    type Err = String;
    /// `encoder@1.5`, `motor@2`, `nan-ve@0.8`.
    fn from_str(text: &str) -> Result<Self, String> {
        let (kind, at) = text.split_once('@').ok_or_else(|| format!("'{text}' is not KIND@SECONDS"))?;
        let kind = match kind {
            "encoder" => FaultKind::Encoder,
            "motor" => FaultKind::Motor,
            "nan-ve" => FaultKind::NanVe,
            other => return Err(format!("unknown fault '{other}' (encoder, motor, nan-ve)")),
        };
        let at_s: f64 = at.parse().map_err(|_| format!("'{at}' is not a time in seconds"))?;
        Ok(Self { kind, at_s })
    }
}

/// Which CPU the haptic thread is pinned to in real time. In TOML: `cpu = 1`, `cpu = "auto"`
/// or `cpu = "none"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "CpuSpec", into = "CpuSpec")]
pub enum CpuChoice {
    /// The last CPU the process may run on, away from CPU 0 where interrupts usually land,
    /// when there are two or more.
    #[default]
    Auto,
    /// Not pinned.
    None,
    /// This CPU.
    Index(usize),
}

/// How a [`CpuChoice`] is written: a number or a word.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum CpuSpec {
    Index(i64),
    Word(String),
}

impl TryFrom<CpuSpec> for CpuChoice {
    type Error = String;
    fn try_from(spec: CpuSpec) -> Result<Self, String> {
        match spec {
            CpuSpec::Index(cpu) => {
                usize::try_from(cpu).map(Self::Index).map_err(|_| format!("{cpu} is not a CPU index"))
            }
            CpuSpec::Word(word) => word.parse(),
        }
    }
}

impl From<CpuChoice> for CpuSpec {
    fn from(choice: CpuChoice) -> Self {
        match choice {
            CpuChoice::Auto => Self::Word("auto".to_owned()),
            CpuChoice::None => Self::Word("none".to_owned()),
            CpuChoice::Index(cpu) => Self::Index(i64::try_from(cpu).unwrap_or(i64::MAX)),
        }
    }
}

/// The real-time service a haptic loop asks for: `SCHED_FIFO` at `rt_priority` with its
/// memory locked (0: the default scheduler), pinned as `cpu` says.
#[must_use]
pub fn scheduling(rt_priority: u8, cpu: CpuChoice) -> haptic_realtime::Scheduling {
    haptic_realtime::Scheduling {
        fifo_priority: (rt_priority > 0).then_some(rt_priority),
        cpu: cpu.resolve(),
        lock_memory: rt_priority > 0,
    }
}

impl CpuChoice {
    /// The CPU to pin to on this machine, if any.
    #[must_use]
    pub fn resolve(self) -> Option<usize> {
        match self {
            Self::Index(cpu) => Some(cpu),
            Self::None => None,
            Self::Auto => haptic_realtime::last_allowed_cpu(),
        }
    }
}

impl std::str::FromStr for CpuChoice {
    type Err = String;
    /// `auto`, `none` or a CPU index.
    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "auto" => Ok(Self::Auto),
            "none" => Ok(Self::None),
            index => index
                .parse()
                .map(Self::Index)
                .map_err(|_| format!("'{index}' is not auto, none or a CPU index")),
        }
    }
}

/// Every parameter of a run. Unset optional fields come from the preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Which built-in experiment.
    pub scenario: Preset,
    /// Which control scheme.
    pub scheme: SchemeKind,
    /// Control period T, s.
    pub period_s: f64,
    /// Rate ratio n = T_ve / T.
    pub n: u32,
    /// Wave impedance b, N·m·s/rad.
    pub b: f64,
    /// Controller damper of the conventional scheme, N·m·s/rad.
    pub damping_nms_per_rad: f64,
    /// The device's physical damping the energy bounds of `eba` and `pspm` count on,
    /// N·m·s/rad (default: the simulated device's default viscous friction, 0.002).
    pub device_damping_nms_per_rad: f64,
    /// The coupling spring of `pspm`, N·m/rad (default: the wall's stiffness).
    pub coupling_nm_per_rad: Option<f64>,
    /// The largest damping of `tdpa`'s passivity controller, N·m·s/rad (default: none, the
    /// uncapped controller).
    pub max_pc_damping_nms_per_rad: Option<f64>,
    /// The spring of `wave-filter-bank`'s local model, N·m/rad (default 100, the paper's wall,
    /// whatever the wall: a stiffer local spring meets the zero-order hold's limit).
    pub local_stiffness_nm_per_rad: Option<f64>,
    /// The damper of `wave-filter-bank`'s local model, N·m·s/rad (default 0.5).
    pub local_damping_nms_per_rad: Option<f64>,
    /// Downsampling rule.
    pub downsample: DownsampleRule,
    /// Where the VE evaluates its spring: `"implicit"` (end of the VE step) or
    /// `"explicit"` (start). Default: implicit for the wave scheme, explicit for the others.
    pub ve_integration: Option<Integration>,
    /// The haptic side's velocity estimator: `"backward"` (default, the paper's),
    /// `"lowpass:HZ"` or `"foaw[:WINDOW[:NOISE_RAD]]"` (noise bound default: one count).
    pub velocity: VelocityChoice,
    /// The wave VE's drift compensation: `"off"` (default, the paper's) or
    /// `"tank[:GAIN[:CAPACITY_J]]"` (default gain 0.15, capacity 0.02 J).
    pub drift_compensation: DriftChoice,
    /// Duration of the run, s (default 5).
    pub duration_s: f64,
    /// Seed of everything random.
    pub seed: u64,
    /// Physics sub-steps per control period (the composed integrator's resolution of
    /// friction events).
    pub substeps: u32,
    /// How the simulated handle is integrated: `"substepped"` (default) or `"composed"`.
    pub integrator: IntegratorChoice,
    /// Start angle, rad (default: the preset's, relative to the wall).
    pub initial_angle_rad: Option<f64>,
    /// The hand's intent (default: the preset's).
    pub intent: Option<Intent>,
    /// The device backend (`[backend]`, `kind = "sim"`).
    pub backend: Backend,
    /// The channel between the halves (`[link]`).
    pub link: LinkParams,
    /// Faults to inject (`faults = [{ kind = "motor", at_s = 2.0 }]`).
    pub faults: Vec<Fault>,
    /// Velocity watchdog, rad/s: the run stops safely beyond it. Default: none.
    pub watchdog_rad_s: Option<f64>,
    /// Run in wall-clock time (threads, deadlines) instead of virtual time. Default off.
    pub realtime: bool,
    /// Emulated cost of each VE update in real time, ms. Default 0.
    pub ve_cost_ms: f64,
    /// `SCHED_FIFO` priority of the haptic thread in real time (1–99), with its memory locked;
    /// 0: the default scheduler. Default 80. Needs root or `CAP_SYS_NICE`; refused, the run
    /// goes on and says so.
    pub rt_priority: u8,
    /// The CPU to pin the haptic thread to in real time: an index, `"auto"` (default: the
    /// last CPU, when there are two or more) or `"none"`.
    pub cpu: CpuChoice,
    /// The virtual wall (and the block's face and contact).
    pub wall: WallParams,
    /// The virtual environment (`[ve]`, `kind = "wall"` by default).
    pub ve: VeParams,
    /// The device.
    pub device: DeviceParams,
    /// The hand.
    pub hand: HandParams,
    /// The device's safety limits, tightened (`[safety]`; each unset one is the device's).
    pub safety: SafetyRequest,
}

/// Safety limits tighter than the device's own (`[safety]`): each unset one is the device's
/// (see `haptic_driver::safety`); a looser one is refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyRequest {
    /// The handle speed that, sustained, trips the run, rad/s (at most
    /// `device.speed_limit_rad_s`).
    pub velocity_rad_s: Option<f64>,
    /// How long the speed may stay beyond it, s (at most 0.02).
    pub sustain_s: Option<f64>,
    /// The energy the device may hand out beyond what it took in, J (at most 5).
    pub energy_budget_j: Option<f64>,
    /// The wave energy the VE may return beyond what it was sent, J (at most 25).
    pub channel_budget_j: Option<f64>,
}

impl SafetyRequest {
    /// The limits a device whose speed limit is `speed_limit_rad_s` enforces with this
    /// request.
    ///
    /// # Errors
    /// [`OutOfRange`] for a limit that is not a positive number, or looser than the
    /// device's.
    pub fn limits(&self, speed_limit_rad_s: f64) -> Result<SafetyLimits, OutOfRange> {
        let device = SafetyLimits::for_device(speed_limit_rad_s);
        let requested = SafetyLimits {
            velocity_rad_s: self.velocity_rad_s.unwrap_or(device.velocity_rad_s),
            sustain_s: self.sustain_s.unwrap_or(device.sustain_s),
            energy_budget_j: self.energy_budget_j.unwrap_or(device.energy_budget_j),
            channel_budget_j: self.channel_budget_j.unwrap_or(device.channel_budget_j),
        }
        .validate()?;
        device.tightened(requested).map_err(|loosened| {
            OutOfRange::new(
                loosened.name,
                loosened.requested,
                "at most the device's own limit: safety limits can only be tightened",
            )
        })
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            scenario: Preset::PaperWall,
            scheme: SchemeKind::Wave,
            period_s: 1e-3,
            n: 50,
            b: 1.5,
            damping_nms_per_rad: 0.0,
            device_damping_nms_per_rad: DeviceParams::default().viscous_nms_per_rad,
            coupling_nm_per_rad: None,
            local_stiffness_nm_per_rad: None,
            local_damping_nms_per_rad: None,
            max_pc_damping_nms_per_rad: None,
            downsample: DownsampleRule::Mean,
            ve_integration: None,
            velocity: VelocityChoice::Backward,
            drift_compensation: DriftChoice::default(),
            duration_s: 5.0,
            seed: 0,
            substeps: 10,
            integrator: IntegratorChoice::Substepped,
            initial_angle_rad: None,
            intent: None,
            backend: Backend::Sim,
            link: LinkParams::default(),
            faults: Vec::new(),
            watchdog_rad_s: None,
            realtime: false,
            ve_cost_ms: 0.0,
            rt_priority: 80,
            cpu: CpuChoice::default(),
            wall: WallParams::default(),
            ve: VeParams::default(),
            device: DeviceParams::default(),
            hand: HandParams::default(),
            safety: SafetyRequest::default(),
        }
    }
}

/// A scenario that passed validation, with everything the run needs built.
#[derive(Clone, Debug)]
pub struct Resolved {
    /// The scenario as given (for records).
    pub scenario: Scenario,
    /// The validated scheme.
    pub scheme: SchemeConfig,
    /// The validated wall (the `[wall]` table, whatever the environment).
    pub wall: VirtualWall,
    /// The validated environment, at rest.
    pub environment: Environment,
    /// The hand's intent in effect.
    pub intent: Intent,
    /// Start angle, rad.
    pub initial_angle_rad: f64,
    /// Physics sub-step, ns.
    pub substep_ns: u64,
    /// How the simulated handle is integrated.
    pub integrator: Integrator,
    /// One-way link delay, control periods.
    pub delay_ticks: u64,
    /// The link's loss burst, as control steps `(from, how many)`; `(0, 0)` without one.
    pub burst_ticks: (u64, u64),
    /// The device's safety limits in effect (its own, tightened by `[safety]`).
    pub safety: SafetyLimits,
}

impl Scenario {
    /// Validates every parameter and builds the run's parts.
    ///
    /// # Errors
    /// The first parameter out of range, by name.
    pub fn resolve(&self) -> Result<Resolved, OutOfRange> {
        let scheme = self.scheme_config()?;
        let wall = VirtualWall::new(
            self.wall.surface_rad,
            self.wall.stiffness_nm_per_rad,
            self.wall.damping_nms_per_rad,
        )?;
        let environment = self.environment(&scheme)?;
        self.check_duration(&scheme)?;
        self.device.validate()?;
        self.hand.validate()?;
        let intent = self.intent.unwrap_or_else(|| self.scenario.intent());
        intent.validate()?;
        let initial_angle_rad = self.initial_angle()?;
        let delay_ticks = self.link_delay_ticks(&scheme)?;
        self.check_run_options()?;
        let safety = self.safety.limits(self.device.speed_limit_rad_s)?;
        Ok(Resolved {
            delay_ticks,
            burst_ticks: self.link.burst.map_or((0, 0), |burst| {
                let period_s = scheme.period_ns as f64 * 1e-9;
                ((burst.at_s / period_s).round() as u64, (burst.duration_ms * 1e-3 / period_s).round() as u64)
            }),
            safety,
            scenario: self.clone(),
            scheme,
            wall,
            environment,
            intent,
            initial_angle_rad,
            substep_ns: scheme.period_ns / u64::from(self.substeps),
            integrator: match self.integrator {
                IntegratorChoice::Substepped => Integrator::Substepped,
                IntegratorChoice::Composed => Integrator::Composed { substeps: self.substeps },
            },
        })
    }

    /// The scheme: its kind, rates and impedance, the VE's integration, the velocity
    /// estimator and the drift compensation.
    fn scheme_config(&self) -> Result<SchemeConfig, OutOfRange> {
        let scheme = SchemeConfig::new(
            self.scheme,
            self.period_s,
            self.n,
            self.b,
            self.damping_nms_per_rad,
            self.downsample,
        )?;
        let scheme = match self.ve_integration {
            Some(integration) => scheme.with_integration(integration),
            None => scheme,
        };
        let count_rad = core::f64::consts::TAU / f64::from(self.device.counts_per_rev.max(1));
        scheme
            .with_velocity(self.velocity.filter(count_rad))?
            .with_drift_compensation(self.drift_compensation.0)
            .and_then(|scheme| match self.scheme {
                SchemeKind::Eba | SchemeKind::Pspm => scheme.with_energy_bounds(
                    self.device_damping_nms_per_rad,
                    self.coupling_nm_per_rad.unwrap_or(self.wall.stiffness_nm_per_rad),
                ),
                SchemeKind::WaveFilterBank => {
                    let (stiffness, damping) = SchemeConfig::LOCAL_MODEL;
                    scheme.with_local_model(
                        self.local_stiffness_nm_per_rad.unwrap_or(stiffness),
                        self.local_damping_nms_per_rad.unwrap_or(damping),
                    )
                }
                SchemeKind::ModelMediated => scheme.with_force_limit(self.device.torque_limit_nm),
                SchemeKind::Tdpa => match self.max_pc_damping_nms_per_rad {
                    Some(cap) => scheme.with_max_pc_damping(cap),
                    None => Ok(scheme),
                },
                _ => Ok(scheme),
            })
    }

    /// The environment, at rest, if the scheme can drive it.
    fn environment(&self, scheme: &SchemeConfig) -> Result<Environment, OutOfRange> {
        let environment = self.ve.build(&self.wall)?;
        scheme.check_drift_compensation(&environment)?;
        scheme.check_contact_model(&environment)?;
        Ok(environment)
    }

    /// The run's length, and the physics sub-steps of each control period.
    fn check_duration(&self, scheme: &SchemeConfig) -> Result<(), OutOfRange> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 1e6) {
            return Err(OutOfRange::new("duration", self.duration_s, "finite, > 0 and <= 1e6 s"));
        }
        if self.duration_s < scheme.period_s() * 4.0 {
            return Err(OutOfRange::new("duration", self.duration_s, "at least four control periods"));
        }
        if self.substeps == 0 {
            return Err(OutOfRange::new("substeps", 0.0, ">= 1"));
        }
        if scheme.period_ns < u64::from(self.substeps) {
            // the period is what the user set; the sub-steps are a default
            return Err(OutOfRange::new(
                "period",
                self.period_s,
                "at least one nanosecond per physics sub-step (`substeps`, 10 by default)",
            ));
        }
        Ok(())
    }

    /// Where the handle starts, rad (checked with the wall's surface: both within the
    /// encoder's range).
    fn initial_angle(&self) -> Result<f64, OutOfRange> {
        let initial_angle_rad =
            self.initial_angle_rad.unwrap_or(self.wall.surface_rad + self.scenario.start_from_surface_rad());
        for (name, angle) in
            [("wall.surface_rad", self.wall.surface_rad), ("initial_angle_rad", initial_angle_rad)]
        {
            if !angle.is_finite() || angle.abs() > limits::MAX_ANGLE_RAD {
                return Err(OutOfRange::new(name, angle, "finite and within ±1e6 rad (the encoder's range)"));
            }
        }
        Ok(initial_angle_rad)
    }

    /// The link's one-way delay in control periods (with its loss checked).
    fn link_delay_ticks(&self, scheme: &SchemeConfig) -> Result<u64, OutOfRange> {
        let delay_ms = haptic_hal::range::non_negative("delay-ms", self.link.delay_ms)?;
        let delay_periods = delay_ms * 1e6 / scheme.period_ns as f64;
        if delay_periods.round() > limits::MAX_DELAY_TICKS as f64 {
            return Err(OutOfRange::new(
                "delay-ms",
                delay_ms,
                "at most 100000 control periods (100 s at 1 kHz): each message in flight is held",
            ));
        }
        let delay_ticks = delay_periods.round() as u64;
        if !(0.0..=1.0).contains(&self.link.loss) {
            return Err(OutOfRange::new("loss", self.link.loss, "a probability from 0 to 1"));
        }
        if let Some(burst) = self.link.burst {
            haptic_hal::range::non_negative("burst at_s", burst.at_s)?;
            haptic_hal::range::non_negative("burst duration_ms", burst.duration_ms)?;
        }
        Ok(delay_ticks)
    }

    /// The faults' times, the watchdog, and the real-time options.
    fn check_run_options(&self) -> Result<(), OutOfRange> {
        for fault in &self.faults {
            if haptic_hal::range::non_negative("fault time", fault.at_s)? >= self.duration_s {
                return Err(OutOfRange::new(
                    "fault time",
                    fault.at_s,
                    "before the run ends (its duration: --duration, `duration_s`)",
                ));
            }
        }
        if let Some(limit) = self.watchdog_rad_s {
            haptic_hal::range::positive("watchdog", limit)?;
        }
        if haptic_hal::range::non_negative("ve-cost-ms", self.ve_cost_ms)? > limits::MAX_VE_COST_MS {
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
}
