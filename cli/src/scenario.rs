//! A scenario: every parameter of a run, from presets, a TOML file and flags, validated.

use haptic_driver::rate::DownsampleRule;
use haptic_driver::scheme::{SchemeConfig, SchemeKind};
use haptic_driver::ve::VirtualWall;
use haptic_hal::OutOfRange;
use haptic_sim::{DeviceParams, HandParams, Intent};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// The built-in experiments.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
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

/// Which device the run drives.
///
/// Only the built-in simulated handle can be selected from the command line; a real device
/// is a small crate implementing `haptic_hal::Encoder` and `haptic_hal::Motor` (see
/// `examples/embedded_adapters.rs` and `docs/bringing-up-a-real-device.md`), driven by the
/// same runner and controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Backend {
    /// The simulated handle and hand (`[device]`, `[hand]`).
    #[default]
    Sim,
}

/// The virtual wall's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WallParams {
    /// Surface angle θ_w, rad. Default π/2 (90°).
    pub surface_rad: f64,
    /// Stiffness K, N·m/rad. Default 100.
    pub stiffness_nm_per_rad: f64,
    /// Damping D, N·m·s/rad. Default 0.5.
    pub damping_nms_per_rad: f64,
}

impl Default for WallParams {
    fn default() -> Self {
        Self { surface_rad: FRAC_PI_2, stiffness_nm_per_rad: 100.0, damping_nms_per_rad: 0.5 }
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
    /// Downsampling rule.
    pub downsample: DownsampleRule,
    /// Duration of the run, s (default 5).
    pub duration_s: f64,
    /// Seed of everything random.
    pub seed: u64,
    /// Physics sub-steps per control period.
    pub substeps: u32,
    /// Start angle, rad (default: the preset's, relative to the wall).
    pub initial_angle_rad: Option<f64>,
    /// The hand's intent (default: the preset's).
    pub intent: Option<Intent>,
    /// The device backend (`[backend]`, `kind = "sim"`).
    pub backend: Backend,
    /// The virtual wall.
    pub wall: WallParams,
    /// The device.
    pub device: DeviceParams,
    /// The hand.
    pub hand: HandParams,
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
            downsample: DownsampleRule::Mean,
            duration_s: 5.0,
            seed: 0,
            substeps: 10,
            initial_angle_rad: None,
            intent: None,
            backend: Backend::Sim,
            wall: WallParams::default(),
            device: DeviceParams::default(),
            hand: HandParams::default(),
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
    /// The validated wall.
    pub wall: VirtualWall,
    /// The hand's intent in effect.
    pub intent: Intent,
    /// Start angle, rad.
    pub initial_angle_rad: f64,
    /// Physics sub-step, ns.
    pub substep_ns: u64,
}

impl Scenario {
    /// Validates every parameter and builds the run's parts.
    ///
    /// # Errors
    /// The first parameter out of range, by name.
    pub fn resolve(&self) -> Result<Resolved, OutOfRange> {
        let scheme = SchemeConfig::new(
            self.scheme,
            self.period_s,
            self.n,
            self.b,
            self.damping_nms_per_rad,
            self.downsample,
        )?;
        let wall = VirtualWall::new(
            self.wall.surface_rad,
            self.wall.stiffness_nm_per_rad,
            self.wall.damping_nms_per_rad,
        )?;
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 1e6) {
            return Err(OutOfRange::new("duration", self.duration_s, "finite, > 0 and <= 1e6 s"));
        }
        if self.duration_s < scheme.period_s() * 4.0 {
            return Err(OutOfRange::new("duration", self.duration_s, "at least four control periods"));
        }
        if self.substeps == 0 || scheme.period_ns < u64::from(self.substeps) {
            return Err(OutOfRange::new(
                "substeps",
                f64::from(self.substeps),
                ">= 1 and at most one per nanosecond of the period",
            ));
        }
        self.device.validate()?;
        self.hand.validate()?;
        let intent = self.intent.unwrap_or_else(|| self.scenario.intent());
        intent.validate()?;
        let initial_angle_rad =
            self.initial_angle_rad.unwrap_or(self.wall.surface_rad + self.scenario.start_from_surface_rad());
        if !initial_angle_rad.is_finite() {
            return Err(OutOfRange::new("initial_angle_rad", initial_angle_rad, "finite"));
        }
        Ok(Resolved {
            scenario: self.clone(),
            scheme,
            wall,
            intent,
            initial_angle_rad,
            substep_ns: scheme.period_ns / u64::from(self.substeps),
        })
    }
}
