//! Control schemes: each is a haptic half (every T) and a VE half (every `T_ve = n·T`)
//! exchanging small `Copy` messages through a [`Port`].
//!
//! ```text
//!  encoder ─► HapticHalf::step(θ, port) ─► force ─► motor (−f)
//!                    │ port.send(up)          ▲ port.recv() → down
//!                    ▼                        │
//!                  link (ideal | delayed | lossy) ◄──► VeHalf::step(up) → down
//! ```
//!
//! * [`wave`]: the paper's multirate wave transform (Fig. 4): `u` downsampled up, `v` held.
//! * [`conventional`]: power variables through the rate transitions (Fig. 1), plus a
//!   controller damper; with `n = 1` and no damper it is the single-rate ideal reference.
//! * [`filter_bank`]: the wave filter bank of the paper's successors (the low band to the
//!   VE, the high band to a local model), over the wave scheme's VE half.
//! * [`model_mediated`]: the VE's contact sent as a model (a surface, its spring and damper)
//!   and rendered locally at the haptic rate, the surface moved only as an energy reservoir
//!   allows.
//! * [`tdpa`], [`eba`], [`pspm`]: the methods labs use instead, each a haptic half over the
//!   conventional path (the same messages and VE half): the time-domain passivity observer
//!   and controller, the energy-bounding algorithm, passive set-position modulation.
//!
//! A scheme is chosen at run time from a [`SchemeConfig`], but dispatched statically: the
//! caller passes a [`SchemeVisitor`] that receives the concrete halves.

pub mod conventional;
pub mod eba;
pub mod filter_bank;
mod messages;
pub mod model_mediated;
pub mod pspm;
mod state;
pub mod tdpa;
pub mod wave;

pub use messages::{DownMessage, UpMessage};
pub use state::SchemeState;

use crate::drift::DriftCompensation;
use crate::rate::{DownsampleRule, RateRatio};
use crate::velocity::VelocityFilter;
use crate::wave::{Wave, WaveImpedance};
use haptic_hal::range::{non_negative, positive, OutOfRange};
use haptic_ve::{Environment, EnvironmentState, Integration, PlanarBodies};

/// A message between the halves, and what a failed one becomes. A lost message is simply not
/// delivered: what the receiving half does without it is the scheme's rule (for the wave
/// scheme, see [`wave`]'s notes on loss).
pub trait Message: Copy {
    /// Its form on the wire ([`UpMessage`] or [`DownMessage`]).
    type Wire;
    /// The message a failed environment sends: NaN in every number (fault injection).
    fn poisoned() -> Self;
    /// Its form on the wire.
    fn to_wire(self) -> Self::Wire;
    /// The message a wire form carries, if it is one of this scheme's.
    fn from_wire(wire: Self::Wire) -> Option<Self>;
}

/// The haptic half's view of the link to the VE half.
pub trait Port<Up, Down> {
    /// Sends a message towards the VE half.
    fn send(&mut self, message: Up);
    /// The message from the VE half that has arrived since the last call, if any.
    fn recv(&mut self) -> Option<Down>;
}

/// What a haptic half decided in one control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HapticOutput {
    /// The reaction force to display, N·m (the motor applies its negative).
    pub force_nm: f64,
    /// The velocity estimate the step used, rad/s.
    pub velocity_rad_s: f64,
    /// The haptic-side waves `(u_l, v_l)`, for wave schemes.
    pub wave: Option<Wave>,
}

/// What a VE half computed in one update.
///
/// Serialized without [`bodies`](Self::bodies) and [`tuned`](Self::tuned) (a wire's report
/// of the update carries the rest).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VeOutput {
    /// The VE's position of the handle, rad.
    pub position_rad: f64,
    /// The VE's velocity of the handle, rad/s.
    pub velocity_rad_s: f64,
    /// The environment's force, N·m.
    pub force_nm: f64,
    /// Penetration into the wall, rad.
    pub penetration_rad: f64,
    /// The VE-side waves `(u_r, v_r)`, for wave schemes.
    pub wave: Option<Wave>,
    /// Energy into the VE port over this update, `ẋ_ve·f_ve·T_ve`, plus that of the updates
    /// it replayed for lost messages, J.
    pub work_j: f64,
    /// Updates replayed before this one, for messages lost on the way (wave scheme).
    pub replayed: u64,
    /// The energy the environment stores after the update, J.
    pub stored_j: f64,
    /// The energy it stored before the update, J (at the end of the previous one, or at the
    /// start): `work_j − (stored_j − stored_before_j)` is what the update dissipated, less
    /// what a drift correction moved.
    pub stored_before_j: f64,
    /// The drift compensation's tank after the update, J (`None` without compensation).
    pub tank_j: Option<f64>,
    /// How far the drift compensation moved the VE's position in this update, rad.
    pub correction_rad: f64,
    /// What the environment shows of itself after the update.
    pub state: EnvironmentState,
    /// The environment's planar bodies after the update (a physics engine's), for the scene;
    /// not serialized (a wire does not carry them).
    #[serde(skip)]
    pub bodies: PlanarBodies,
    /// What became of a request to tune a parameter (applied at this update, waiting, or
    /// refused), one an update (see [`crate::tuning`]).
    #[serde(skip)]
    pub tuned: Option<Tuned>,
}

impl VeOutput {
    /// Whether every number it holds is finite (an environment that blew up answers NaN).
    #[must_use]
    pub fn is_finite(&self) -> bool {
        let state = &self.state;
        let optional = |x: Option<f64>| x.is_none_or(f64::is_finite);
        [
            self.position_rad,
            self.velocity_rad_s,
            self.force_nm,
            self.penetration_rad,
            self.work_j,
            self.stored_j,
            self.stored_before_j,
        ]
        .iter()
        .all(|x| x.is_finite())
            && optional(self.tank_j)
            && (self.tank_j.is_none() || self.correction_rad.is_finite())
            && optional(self.wave.map(|w| w.u))
            && optional(self.wave.map(|w| w.v))
            && optional(state.surface_rad)
            && optional(state.body_rad)
            && optional(state.body_velocity_rad_s)
            && self
                .bodies
                .as_slice()
                .iter()
                .all(|b| b.x_m.is_finite() && b.y_m.is_finite() && b.angle_rad.is_finite())
    }
}

/// A change of an environment's parameter during a run (see [`crate::tuning`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuned {
    /// The parameter.
    pub name: &'static str,
    /// The value asked for.
    pub value: f64,
    /// What became of it at this update: applied, waiting until it can be without adding
    /// energy, or refused (and why).
    pub outcome: crate::tuning::TuningOutcome,
}

impl Tuned {
    /// Whether it took effect at this update.
    #[must_use]
    pub fn applied(&self) -> bool {
        self.outcome == crate::tuning::TuningOutcome::Applied
    }
}

/// The half of a scheme that runs every control period T.
pub trait HapticHalf {
    /// Message to the VE half.
    type Up: Message<Wire = UpMessage>;
    /// Message from the VE half.
    type Down: Message<Wire = DownMessage>;
    /// Resets to rest at the first measured position.
    fn start(&mut self, position_rad: f64);
    /// One control step at a newly measured position. Allocation-free and non-blocking.
    fn step<P: Port<Self::Up, Self::Down>>(&mut self, position_rad: f64, port: &mut P) -> HapticOutput;
    /// The energy the VE's answers returned beyond what the VE was sent, J: for a channel
    /// of wave variables, `Σ v_r²/2·T_ve − Σ u_r²/2·T_ve` over the answers received and the
    /// samples sent (a passive VE keeps it below what it stored at the start). The safety
    /// layer trips a run that takes it beyond its budget ([`crate::safety`]). 0 for power
    /// variables, whose answers the device energy's observer judges.
    fn channel_excess_j(&self) -> f64 {
        0.0
    }
    /// The scheme's own state after the last step (its observer, reservoir, bound or local
    /// model), for the recording; `None` for schemes that have none beyond the waves.
    fn state(&self) -> Option<SchemeState> {
        None
    }
}

/// The half of a scheme that runs once per VE period, on each message from the haptic half.
pub trait VeHalf {
    /// Message from the haptic half.
    type Up: Message<Wire = UpMessage>;
    /// Message to the haptic half.
    type Down: Message<Wire = DownMessage>;
    /// Resets to rest at the handle's initial position.
    fn start(&mut self, position_rad: f64);
    /// One VE update, what it computed written over `out` (whole: every field is set). The
    /// output is large (an environment's planar bodies), so the runners keep one and have it
    /// written in place rather than moved out of each update.
    fn update(&mut self, message: Self::Up, out: &mut VeOutput) -> Self::Down;
    /// One VE update, returning what it computed ([`update`](Self::update) into a fresh
    /// output).
    fn step(&mut self, message: Self::Up) -> (Self::Down, VeOutput) {
        let mut out = VeOutput::default();
        let down = self.update(message, &mut out);
        (down, out)
    }
    /// The VE period, s.
    fn period_s(&self) -> f64;
    /// The environment this half renders, and the VE's position of the handle now, so that
    /// it can be tuned between updates ([`crate::tuning`]); `None` if it cannot be reached.
    fn tunable_environment(&mut self) -> Option<(&mut dyn Environment, f64)> {
        None
    }
}

/// Which scheme to run.
///
/// Serialized by name (`wave`, `conventional`, `single-rate`, `tdpa`, `eba`, `pspm`,
/// `wave-filter-bank`, `model-mediated`) in text formats, by variant index (in this order) on the wire.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SchemeKind {
    /// The multirate wave transform (the paper).
    #[default]
    Wave,
    /// Power variables through the rate transitions, with a controller damper.
    Conventional,
    /// The VE updated every control period, no damper: the ideal reference.
    SingleRate,
    /// The conventional scheme under a passivity observer and controller ([`tdpa`]).
    Tdpa,
    /// The conventional scheme's force through the energy-bounding algorithm ([`eba`]).
    Eba,
    /// The conventional scheme's force through passive set-position modulation ([`pspm`]).
    Pspm,
    /// The wave scheme with its outgoing wave split: the low band to the VE, the high band to
    /// a local model ([`filter_bank`]).
    WaveFilterBank,
    /// The VE's contact sent as a model and rendered at the haptic rate, the surface moved
    /// as an energy reservoir allows ([`model_mediated`]).
    ModelMediated,
}

haptic_hal::names!(SchemeKind {
    Wave => "wave",
    Conventional => "conventional",
    SingleRate => "single-rate",
    Tdpa => "tdpa",
    Eba => "eba",
    Pspm => "pspm",
    WaveFilterBank => "wave-filter-bank",
    ModelMediated => "model-mediated",
});

impl SchemeKind {
    /// Whether wave variables pass its rate transitions (the wave scheme's VE half, its
    /// impedance `b` and drift compensation): `wave` and `wave-filter-bank`.
    #[must_use]
    pub fn is_wave(self) -> bool {
        matches!(self, Self::Wave | Self::WaveFilterBank)
    }
}

/// Everything that selects and parameterizes a scheme.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SchemeConfig {
    /// Which scheme.
    pub kind: SchemeKind,
    /// Control period T, ns.
    pub period_ns: u64,
    /// Rate ratio `n = T_ve / T` (forced to 1 for single-rate).
    pub n: RateRatio,
    /// Wave impedance (wave scheme).
    pub b: WaveImpedance,
    /// Controller damper, N·m·s/rad (conventional scheme).
    pub damping_nms_per_rad: f64,
    /// Downsampling rule on u (wave) or velocity (conventional).
    pub downsample: DownsampleRule,
    /// Where the VE evaluates its spring (default: implicit for the wave scheme, explicit
    /// for the others; see [`Integration`]).
    pub integration: Integration,
    /// The haptic side's velocity estimator (default: the backward difference).
    pub velocity: VelocityFilter,
    /// The wave VE's drift compensation (default: off; ignored by the other schemes).
    pub drift: DriftCompensation,
    /// The device's physical damping the energy bounds count on, N·m·s/rad (`eba`, `pspm`;
    /// default 0: nothing).
    pub device_damping_nms_per_rad: f64,
    /// The coupling spring of set-position modulation, N·m/rad (`pspm`; default 1000).
    pub coupling_nm_per_rad: f64,
    /// The passivity controller's largest damping, N·m·s/rad (`tdpa`; default infinite: the
    /// uncapped controller of Hannaford & Ryu).
    pub max_pc_damping_nms_per_rad: f64,
    /// The filter bank's local model: its spring, N·m/rad, and damper, N·m·s/rad
    /// (`wave-filter-bank`; default the paper's wall, 100 and 0.5).
    pub local_model: (f64, f64),
    /// The largest force the device displays, N·m, which the model-mediated scheme's
    /// reservoir counts (default infinite: no limit).
    pub force_limit_nm: f64,
    /// Whether the model-mediated haptic half starts with the environment's model as it is
    /// at the start (default true: both ends run one configuration); false where the haptic
    /// half cannot know the VE's environment (a device process: it starts in free space and
    /// takes the first model that arrives).
    pub model_at_start: bool,
}

impl SchemeConfig {
    /// Validates and assembles a configuration.
    ///
    /// # Errors
    /// [`OutOfRange`] naming the first invalid parameter: `period` (T must be at least 1 ns),
    /// `n` (>= 1), `b` (> 0), `damping` (>= 0).
    pub fn new(
        kind: SchemeKind,
        period_s: f64,
        n: u32,
        b: f64,
        damping_nms_per_rad: f64,
        downsample: DownsampleRule,
    ) -> Result<Self, OutOfRange> {
        let period_ns = period_s * 1e9;
        if !(1.0..1e15).contains(&period_ns) {
            return Err(OutOfRange::new("period", period_s, "finite, >= 1e-9 s and < 1e6 s"));
        }
        Ok(Self {
            kind,
            period_ns: libm::round(period_ns) as u64,
            n: RateRatio::new(n)?,
            b: WaveImpedance::new(b)?,
            damping_nms_per_rad: non_negative("damping", damping_nms_per_rad)?,
            downsample,
            integration: Self::default_integration(kind),
            velocity: VelocityFilter::Backward,
            drift: DriftCompensation::Off,
            device_damping_nms_per_rad: 0.0,
            coupling_nm_per_rad: Self::COUPLING_NM_PER_RAD,
            max_pc_damping_nms_per_rad: f64::INFINITY,
            local_model: Self::LOCAL_MODEL,
            force_limit_nm: f64::INFINITY,
            model_at_start: true,
        })
    }

    /// The filter bank's local model unless told otherwise: the paper's wall (K = 100 N·m/rad,
    /// D = 0.5 N·m·s/rad).
    pub const LOCAL_MODEL: (f64, f64) = (100.0, 0.5);

    /// The same configuration with the filter bank's local model: a spring
    /// `stiffness_nm_per_rad` and a damper `damping_nms_per_rad`.
    ///
    /// # Errors
    /// [`OutOfRange`] naming `local-stiffness` or `local-damping` (each finite and >= 0).
    pub fn with_local_model(
        mut self,
        stiffness_nm_per_rad: f64,
        damping_nms_per_rad: f64,
    ) -> Result<Self, OutOfRange> {
        self.local_model = (
            non_negative("local-stiffness", stiffness_nm_per_rad)?,
            non_negative("local-damping", damping_nms_per_rad)?,
        );
        Ok(self)
    }

    /// The same configuration with the device's largest force, N·m: what the model-mediated
    /// scheme commands at most, so that its reservoir counts the force the motor applies.
    ///
    /// # Errors
    /// [`OutOfRange`] naming `force-limit` (> 0; infinite for none).
    pub fn with_force_limit(mut self, force_limit_nm: f64) -> Result<Self, OutOfRange> {
        if force_limit_nm.is_nan() || force_limit_nm <= 0.0 {
            return Err(OutOfRange::new("force-limit", force_limit_nm, "> 0 N·m"));
        }
        self.force_limit_nm = force_limit_nm;
        Ok(self)
    }

    /// The same configuration with the passivity controller's damping capped (`tdpa`).
    ///
    /// # Errors
    /// [`OutOfRange`] naming `max-pc-damping` (finite, > 0; without a cap, do not call this).
    pub fn with_max_pc_damping(mut self, max_pc_damping_nms_per_rad: f64) -> Result<Self, OutOfRange> {
        self.max_pc_damping_nms_per_rad = positive("max-pc-damping", max_pc_damping_nms_per_rad)?;
        Ok(self)
    }

    /// The coupling spring of set-position modulation unless told otherwise, N·m/rad.
    pub const COUPLING_NM_PER_RAD: f64 = 1000.0;

    /// The same configuration with the device damping the energy bounds count on and the
    /// coupling spring of set-position modulation.
    ///
    /// # Errors
    /// [`OutOfRange`] naming `device-damping` (>= 0) or `coupling` (> 0).
    pub fn with_energy_bounds(
        mut self,
        device_damping_nms_per_rad: f64,
        coupling_nm_per_rad: f64,
    ) -> Result<Self, OutOfRange> {
        self.device_damping_nms_per_rad = non_negative("device-damping", device_damping_nms_per_rad)?;
        self.coupling_nm_per_rad = positive("coupling", coupling_nm_per_rad)?;
        Ok(self)
    }

    /// The VE integration a scheme uses unless told otherwise: implicit for the wave scheme,
    /// explicit for the conventional and single-rate schemes.
    #[must_use]
    pub fn default_integration(kind: SchemeKind) -> Integration {
        match kind {
            SchemeKind::Wave | SchemeKind::WaveFilterBank => Integration::Implicit,
            SchemeKind::Conventional
            | SchemeKind::SingleRate
            | SchemeKind::Tdpa
            | SchemeKind::Eba
            | SchemeKind::Pspm
            | SchemeKind::ModelMediated => Integration::Explicit,
        }
    }

    /// The same configuration with the VE's spring evaluated as `integration` says.
    #[must_use]
    pub fn with_integration(mut self, integration: Integration) -> Self {
        self.integration = integration;
        self
    }

    /// The same configuration with the velocity estimator `velocity`.
    ///
    /// # Errors
    /// [`OutOfRange`] for an estimator's invalid parameter (see [`VelocityFilter::validate`]).
    pub fn with_velocity(mut self, velocity: VelocityFilter) -> Result<Self, OutOfRange> {
        self.velocity = velocity.validate()?;
        Ok(self)
    }

    /// The same configuration with the wave VE's drift compensation `drift`.
    ///
    /// # Errors
    /// [`OutOfRange`] for an invalid gain or capacity (see [`DriftCompensation::validate`]).
    pub fn with_drift_compensation(mut self, drift: DriftCompensation) -> Result<Self, OutOfRange> {
        self.drift = drift.validate()?;
        Ok(self)
    }

    /// Checks that `environment` takes this configuration's drift compensation: a wave VE
    /// with a tank corrects only an environment that accepts a correction under its
    /// integration ([`Environment::drift_correction`]).
    ///
    /// # Errors
    /// [`OutOfRange`] naming `a drift compensation`, with the environment's requirement.
    pub fn check_drift_compensation<E: Environment>(&self, environment: &E) -> Result<(), OutOfRange> {
        if let (true, DriftCompensation::Tank { .. }) = (self.kind.is_wave(), self.drift) {
            environment
                .drift_correction(self.integration)
                .map_err(|requirement| OutOfRange::setting("a drift compensation", requirement))?;
        }
        Ok(())
    }

    /// Checks that `environment` can run under this scheme: the model-mediated scheme needs
    /// an environment that describes its contact as a model ([`Environment::contact_model`]).
    ///
    /// # Errors
    /// [`OutOfRange`] naming `the model-mediated scheme`, with what it needs.
    pub fn check_contact_model<E: Environment>(&self, environment: &E) -> Result<(), OutOfRange> {
        if self.kind == SchemeKind::ModelMediated && environment.contact_model().is_none() {
            return Err(OutOfRange::setting(
                "the model-mediated scheme",
                "run with an environment that describes its contact as a surface (--ve wall)",
            ));
        }
        Ok(())
    }

    /// The paper's experiment: wave scheme, T = 1 ms, n = 50, b = 1.5 N·m·s/rad.
    #[must_use]
    pub fn paper() -> Self {
        Self::new(SchemeKind::Wave, 1e-3, 50, 1.5, 0.0, DownsampleRule::Mean)
            .unwrap_or_else(|_| unreachable!("the paper's parameters are valid"))
    }

    /// The rate ratio in effect (1 for single-rate).
    #[must_use]
    pub fn effective_n(&self) -> u32 {
        match self.kind {
            SchemeKind::SingleRate => 1,
            _ => self.n.get(),
        }
    }

    /// The control period T, s.
    #[must_use]
    pub fn period_s(&self) -> f64 {
        self.period_ns as f64 * 1e-9
    }

    /// The wave scheme's VE half around `environment`, at the VE rate.
    fn wave_ve<E: Environment>(&self, environment: E) -> wave::WaveVe<E> {
        wave::WaveVe::with_integration(
            self.b,
            self.period_s() * f64::from(self.n.get()),
            environment,
            self.integration,
        )
        .with_drift_compensation(self.drift)
    }

    /// The conventional path's VE half around `environment`, at the VE rate.
    fn power_ve<E: Environment>(&self, environment: E) -> conventional::PowerVe<E> {
        conventional::PowerVe::with_integration(
            self.period_s() * f64::from(self.n.get()),
            environment,
            self.integration,
        )
    }

    /// Builds the two halves around `environment` and hands them to `visitor`.
    pub fn build<E, V>(&self, environment: E, visitor: V) -> V::Output
    where
        E: Environment + Send,
        V: SchemeVisitor,
    {
        let t = self.period_s();
        let (n, rule, damping) = (self.n, self.downsample, self.damping_nms_per_rad);
        match self.kind {
            SchemeKind::Wave => visitor.visit(
                wave::WaveHaptic::new(self.b, t, self.n, self.downsample).with_velocity(self.velocity),
                self.wave_ve(environment),
            ),
            SchemeKind::WaveFilterBank => {
                let (stiffness, damping) = self.local_model;
                let local = filter_bank::LocalModel::new(self.b, stiffness, damping, t);
                visitor.visit(
                    filter_bank::FilterBankHaptic::new(self.b, t, self.n, self.downsample, local)
                        .with_velocity(self.velocity),
                    self.wave_ve(environment),
                )
            }
            SchemeKind::Conventional => visitor.visit(
                conventional::PowerHaptic::new(t, n, rule, damping).with_velocity(self.velocity),
                self.power_ve(environment),
            ),
            SchemeKind::Tdpa => visitor.visit(
                tdpa::TdpaHaptic::new(t, n, rule, damping)
                    .with_max_damping(self.max_pc_damping_nms_per_rad)
                    .with_velocity(self.velocity),
                self.power_ve(environment),
            ),
            SchemeKind::Eba => visitor.visit(
                eba::EbaHaptic::new(t, n, rule, damping, self.device_damping_nms_per_rad)
                    .with_velocity(self.velocity),
                self.power_ve(environment),
            ),
            SchemeKind::Pspm => visitor.visit(
                pspm::PspmHaptic::new(
                    t,
                    n,
                    rule,
                    damping,
                    self.device_damping_nms_per_rad,
                    self.coupling_nm_per_rad,
                )
                .with_velocity(self.velocity),
                self.power_ve(environment),
            ),
            SchemeKind::ModelMediated => visitor.visit(
                model_mediated::ModelMediatedHaptic::new(t, n, rule)
                    .with_initial_model(if self.model_at_start { environment.contact_model() } else { None })
                    .with_force_limit(self.force_limit_nm)
                    .with_velocity(self.velocity),
                model_mediated::ModelVe::new(self.power_ve(environment)),
            ),
            SchemeKind::SingleRate => {
                let one = RateRatio::new(1).unwrap_or_else(|_| unreachable!("1 is a valid ratio"));
                visitor.visit(
                    conventional::PowerHaptic::new(t, one, DownsampleRule::First, 0.0)
                        .with_velocity(self.velocity),
                    conventional::PowerVe::with_integration(t, environment, self.integration),
                )
            }
        }
    }
}

/// Receives the concrete halves of the scheme a [`SchemeConfig`] selects.
pub trait SchemeVisitor {
    /// What the visit returns.
    type Output;
    /// Called once with the haptic and VE halves (plain data: they can move to threads).
    fn visit<H, V>(self, haptic: H, ve: V) -> Self::Output
    where
        H: HapticHalf + Send,
        H::Up: Send,
        H::Down: Send,
        V: VeHalf<Up = H::Up, Down = H::Down> + Send;
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_ve::PlanarBody;
    use std::string::ToString;

    #[test]
    fn a_scheme_parses_from_its_name_and_displays_it() {
        for kind in SchemeKind::ALL {
            assert_eq!(kind.to_string(), kind.name());
            assert_eq!(kind.name().parse::<SchemeKind>(), Ok(kind));
        }
        let names = SchemeKind::ALL.map(SchemeKind::name);
        assert_eq!(
            names,
            [
                "wave",
                "conventional",
                "single-rate",
                "tdpa",
                "eba",
                "pspm",
                "wave-filter-bank",
                "model-mediated"
            ]
        );
        for wrong in ["", "wavee", "Wave", "single_rate", " wave"] {
            let error = wrong.parse::<SchemeKind>().unwrap_err();
            assert_eq!(
                error.to_string(),
                "expected one of: wave, conventional, single-rate, tdpa, eba, pspm, wave-filter-bank, model-mediated",
                "{wrong:?}"
            );
            assert_eq!(error.expected(), &SchemeKind::ALL);
        }
        assert_eq!(std::format!("[{:<13}]", SchemeKind::Wave), "[wave         ]", "Display pads");
    }

    #[test]
    fn an_output_is_finite_only_if_every_number_it_holds_is() {
        let fine = VeOutput {
            tank_j: Some(1e308),
            correction_rad: 1e308, // large, and finite: no sum may overflow into a verdict
            wave: Some(Wave { u: 1.0, v: -1.0 }),
            ..VeOutput::default()
        };
        assert!(fine.is_finite());
        assert!(VeOutput { correction_rad: f64::NAN, tank_j: None, ..fine }.is_finite(), "no tank: unused");
        let broken: [fn(&mut VeOutput); 14] = [
            |o| o.position_rad = f64::NAN,
            |o| o.velocity_rad_s = f64::INFINITY,
            |o| o.force_nm = f64::NAN,
            |o| o.penetration_rad = f64::NAN,
            |o| o.work_j = f64::NAN,
            |o| o.stored_j = f64::NEG_INFINITY,
            |o| o.stored_before_j = f64::NAN,
            |o| o.tank_j = Some(f64::NAN),
            |o| o.correction_rad = f64::NAN,
            |o| o.wave = Some(Wave { u: f64::NAN, v: 0.0 }),
            |o| o.wave = Some(Wave { u: 0.0, v: f64::NAN }),
            |o| o.state.surface_rad = Some(f64::NAN),
            |o| o.state.body_rad = Some(f64::NAN),
            |o| o.state.body_velocity_rad_s = Some(f64::NAN),
        ];
        for (k, breaks) in broken.iter().enumerate() {
            let mut out = fine;
            breaks(&mut out);
            assert!(!out.is_finite(), "case {k}: {out:?}");
        }
        for field in 0..3 {
            let mut out = fine;
            let mut body = PlanarBody::default();
            match field {
                0 => body.x_m = f32::NAN,
                1 => body.y_m = f32::NAN,
                _ => body.angle_rad = f32::NAN,
            }
            assert!(out.bodies.push(body));
            assert!(!out.is_finite(), "body field {field}");
        }
    }
}
