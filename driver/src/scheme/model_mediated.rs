//! The model-mediated scheme: the VE describes its contact as a surface with a spring and a
//! damper ([`ContactModel`]), once per VE update, and the haptic side renders that model at
//! the haptic rate against the current angle: the intermediate representation of Adachi,
//! Kumano & Ogino ("Intermediate representation for stiff virtual objects", IEEE VRAIS 1995,
//! a plane the slow simulation updates, the contact force computed every servo period) and
//! model-mediated teleoperation (Mitra & Niemeyer, "Model-mediated telemanipulation",
//! Presence 17(2), 2008). Over a delayed link nothing bounces between the two ends: once the
//! model has arrived, the contact is rendered without delay. The haptic half starts with the
//! environment's model as it is at the start ([`ModelMediatedHaptic::with_initial_model`]:
//! exchanged with the configuration both ends run, before the clock starts); later models
//! arrive over the link, delayed and lossy like any message.
//!
//! ```text
//!  θ ─► velocity ─► downsample ─► (θ, θ̇) ──────────────────► VE (every T_ve)
//!  │                                                            │ contact model
//!  └─► local surface y ◄── modulated towards the model's ◄──────┘ (surface s, K, D)
//!        │ (energy reservoir R)
//!        ▼
//!      f = max(0, K·max(0, θ − y) + D·θ̇) for θ > s, else 0
//! ```
//!
//! **What is passive, and how.** Two parts, argued separately:
//!
//! * *The rendering*: the model's spring and damper evaluated every control period at the
//!   measured angle is the single-rate rendering of that contact, exactly (with the model
//!   from the start, a wall that does not change and the handle starting outside it, a run
//!   is the single-rate reference's, bit for bit, whatever the link's delay and loss). It is
//!   as passive as that reference,
//!   not by construction: a spring sampled at `T` hands out up to `½K·Δθ²` a period more
//!   than it stores (Colgate), and a damper on a backward-difference velocity hands out
//!   work when the velocity reverses within a period (on encoder noise, `D·σ²/T` a period on
//!   average), which the device's and the hand's damping must absorb. Measured on the true
//!   device energy, not assumed. (A rule that also withheld the force whenever the port's
//!   surplus went below zero was tried: with one count of encoder noise the surplus drifts
//!   down at rest, and the handle went through the wall.)
//! * *The model's changes* are paid for. A model that arrives, or changes, with the handle
//!   inside its surface would push the handle out with energy the port never took in (a
//!   stiffness tuned up in contact; a surface moved into the handle; a first model over a
//!   link that did not exchange one). So the surface rendered, `y`, moves towards the model's
//!   `s` only as far as the port's surplus pays: the rule of passive set-position modulation
//!   (Lee & Huang, IEEE T-RO 26(2), 2010, Sec. III, eq. (8)–(10)) on a one-sided spring, with
//!   the port's observed energy as the reservoir (as [`pspm`](super::pspm) keeps it):
//!   `R = W − E`, `W = Σ f_{j−1}·(θ_j − θ_{j−1})` the work the displayed force (after the
//!   limit) did on the port through the zero-order hold, `E = ½K·max(0, θ − y)²` what the
//!   rendered spring holds. Each step, at the new angle, a move from `y_old` (under the old
//!   model's `K_old`) to `y` (under the new `K`) changes the spring's energy by
//!   `ΔP = ½K·max(0, θ − y)² − ½K_old·max(0, θ − y_old)²`; `y` is `s` if
//!   `½K·max(0, θ − s)² ≤ E_old + max(0, R)`, else `max(s, θ − √(2·(E_old + max(0, R))/K))`,
//!   and `R ← R − ΔP`. So a move that stores energy is made only while the port has taken in
//!   more than the spring holds, and only as far as that surplus: every joule a move puts
//!   into the spring is one the port took in and had not got back. A move that stores
//!   nothing (the handle outside the surface) is free. `R` can go below zero by the
//!   rendering's own doing (the sampled spring's and damper's, below); the surface then
//!   stays where it is until the port's surplus is back. A first model that finds the handle
//!   inside starts with the surface on the handle; the damper alone then acts and its work
//!   makes the surplus that moves the surface out.
//!
//! Before the first model arrives the handle is in free space (no force); a lost update
//! keeps the last model (a wall that does not move loses nothing). The VE half runs the
//! environment on the handle's sampled state as the conventional scheme does (its energy and
//! state are recorded the same way); its force is not displayed.

use super::conventional::{PowerSample, PowerVe};
use super::{DownMessage, HapticHalf, HapticOutput, Message, Port, SchemeState, VeHalf, VeOutput};
use crate::observer::PassivityObserver;
use crate::rate::{DownsampleRule, Downsampler, RateRatio};
use crate::velocity::{VelocityEstimator, VelocityFilter};
use haptic_ve::{ContactModel, Environment};

impl Message for ContactModel {
    type Wire = DownMessage;
    fn poisoned() -> Self {
        Self { surface_rad: f64::NAN, stiffness_nm_per_rad: f64::NAN, damping_nms_per_rad: f64::NAN }
    }
    fn to_wire(self) -> DownMessage {
        DownMessage::Model {
            surface_rad: self.surface_rad,
            stiffness_nm_per_rad: self.stiffness_nm_per_rad,
            damping_nms_per_rad: self.damping_nms_per_rad,
        }
    }
    fn from_wire(wire: DownMessage) -> Option<Self> {
        match wire {
            DownMessage::Model { surface_rad, stiffness_nm_per_rad, damping_nms_per_rad } => {
                Some(Self { surface_rad, stiffness_nm_per_rad, damping_nms_per_rad })
            }
            DownMessage::Wave { .. } | DownMessage::Power { .. } => None,
        }
    }
}

/// The energy a one-sided spring `k` stores with the handle at `position_rad` and its
/// surface at `surface_rad`, J.
#[inline]
fn stored(k: f64, position_rad: f64, surface_rad: f64) -> f64 {
    let p = (position_rad - surface_rad).max(0.0);
    0.5 * k * p * p
}

/// Whether a model can be rendered: a finite surface, a spring and a damper finite and not
/// negative (a model that is not, a failed VE's or a peer's, is ignored: the last one stays).
fn usable(model: &ContactModel) -> bool {
    model.surface_rad.is_finite()
        && (0.0..f64::INFINITY).contains(&model.stiffness_nm_per_rad)
        && (0.0..f64::INFINITY).contains(&model.damping_nms_per_rad)
}

/// Haptic side of the model-mediated scheme.
#[derive(Clone, Copy, Debug)]
pub struct ModelMediatedHaptic {
    velocity: VelocityEstimator,
    period_s: f64,
    downsampler: Downsampler,
    /// The last model received, if any.
    model: Option<ContactModel>,
    /// The model it starts with, if any.
    initial: Option<ContactModel>,
    /// The surface rendered, rad (meaningful once a model has arrived).
    surface_rad: f64,
    reservoir: PassivityObserver,
    position_rad: f64,
    force_nm: f64,
    force_limit_nm: f64,
}

impl ModelMediatedHaptic {
    /// The haptic half at control period `period_s`, sending the VE its state every `n`
    /// periods by `rule`.
    #[must_use]
    pub fn new(period_s: f64, n: RateRatio, rule: DownsampleRule) -> Self {
        Self {
            velocity: VelocityEstimator::new(VelocityFilter::Backward, period_s),
            period_s,
            downsampler: Downsampler::new(rule, n),
            model: None,
            initial: None,
            surface_rad: 0.0,
            reservoir: PassivityObserver::new(),
            position_rad: 0.0,
            force_nm: 0.0,
            force_limit_nm: f64::INFINITY,
        }
    }

    /// The same half commanding at most `force_limit_nm` (the device's torque limit: the
    /// reservoir then counts the force the motor applies, not one it cannot).
    #[must_use]
    pub fn with_force_limit(mut self, force_limit_nm: f64) -> Self {
        self.force_limit_nm = force_limit_nm;
        self
    }

    /// The same half estimating velocity with `filter`.
    #[must_use]
    pub fn with_velocity(mut self, filter: VelocityFilter) -> Self {
        self.velocity = VelocityEstimator::new(filter, self.period_s);
        self
    }

    /// The same half starting with `model` (the environment as it is at the start, exchanged
    /// with the configuration before the run), rather than in free space until the first
    /// model arrives.
    #[must_use]
    pub fn with_initial_model(mut self, model: Option<ContactModel>) -> Self {
        self.initial = model.filter(usable);
        self
    }

    /// The reservoir, J: the energy the port took in beyond what the rendered spring holds,
    /// `W − ½K·max(0, θ − y)²` (below zero when the rendering handed out more, as a sampled
    /// spring and damper can; the surface then does not move out).
    #[must_use]
    pub fn reservoir_j(&self) -> f64 {
        self.reservoir.energy_j()
    }

    /// The surface rendered after the last step, rad (`None` before the first model).
    #[must_use]
    pub fn surface_rad(&self) -> Option<f64> {
        self.model.map(|_| self.surface_rad)
    }

    /// The last contact model received.
    #[must_use]
    pub fn model(&self) -> Option<ContactModel> {
        self.model
    }
}

impl HapticHalf for ModelMediatedHaptic {
    type Up = PowerSample;
    type Down = ContactModel;

    fn start(&mut self, position_rad: f64) {
        self.velocity.start(position_rad);
        self.downsampler.reset();
        self.model = self.initial;
        self.reservoir.reset();
        self.position_rad = position_rad;
        self.surface_rad = self.initial.map_or(position_rad, |m| position_rad.max(m.surface_rad));
        self.force_nm = 0.0;
    }

    #[inline]
    fn step<P: Port<PowerSample, ContactModel>>(&mut self, position_rad: f64, port: &mut P) -> HapticOutput {
        let velocity = self.velocity.update(position_rad);
        if let Some(velocity_rad_s) = self.downsampler.push(velocity) {
            port.send(PowerSample { position_rad, velocity_rad_s });
        }
        let before = self.model;
        let old_k = before.map_or(0.0, |m| m.stiffness_nm_per_rad);
        // R = W − E: the force held over the period did work on the port, and the motion
        // stretched (or relaxed) the spring at the old surface
        let d = position_rad - self.position_rad;
        let e_old = stored(old_k, position_rad, self.surface_rad);
        self.reservoir
            .observe(self.force_nm * d - (e_old - stored(old_k, self.position_rad, self.surface_rad)));
        self.position_rad = position_rad;
        if let Some(model) = port.recv().filter(usable) {
            self.model = Some(model);
        }
        let Some(model) = self.model else {
            self.force_nm = 0.0;
            return HapticOutput { force_nm: 0.0, velocity_rad_s: velocity, wave: None };
        };
        // the surface as close to the model's as the port's surplus pays for (Lee & Huang):
        // a move may store at most what the spring held plus a positive surplus
        let k = model.stiffness_nm_per_rad;
        let allowed = e_old + self.reservoir.energy_j().max(0.0);
        let target = model.surface_rad;
        // (with K = 0 the spring stores nothing and the first branch is taken: allowed ≥ 0)
        let surface = if stored(k, position_rad, target) <= allowed {
            target
        } else {
            (position_rad - libm::sqrt(2.0 * allowed / k)).max(target)
        };
        self.reservoir.observe(e_old - stored(k, position_rad, surface));
        self.surface_rad = surface;
        let depth = position_rad - surface;
        let damper = model.damping_nms_per_rad * velocity;
        self.force_nm = if position_rad > target {
            (k * depth.max(0.0) + damper).clamp(0.0, self.force_limit_nm)
        } else {
            0.0
        };
        HapticOutput { force_nm: self.force_nm, velocity_rad_s: velocity, wave: None }
    }

    #[inline]
    fn state(&self) -> Option<SchemeState> {
        self.model.map(|model| SchemeState::ModelMediated {
            reservoir_j: self.reservoir.energy_j(),
            shortfall_rad: self.surface_rad - model.surface_rad,
        })
    }
}

/// VE side of the model-mediated scheme: the conventional VE half on the sampled state, and
/// the environment's [`ContactModel`] sent back.
#[derive(Clone, Copy, Debug)]
pub struct ModelVe<E> {
    power: PowerVe<E>,
}

impl<E: Environment> ModelVe<E> {
    /// Around the conventional VE half `power`.
    #[must_use]
    pub fn new(power: PowerVe<E>) -> Self {
        Self { power }
    }
}

impl<E: Environment> VeHalf for ModelVe<E> {
    type Up = PowerSample;
    type Down = ContactModel;

    fn start(&mut self, position_rad: f64) {
        self.power.start(position_rad);
    }

    fn update(&mut self, sample: PowerSample, out: &mut VeOutput) -> ContactModel {
        self.power.update(sample, out);
        // an environment without a model is refused before the run (`check_environment`)
        self.power.environment().contact_model().unwrap_or(ContactModel::poisoned())
    }

    fn period_s(&self) -> f64 {
        self.power.period_s()
    }

    fn tunable_environment(&mut self) -> Option<(&mut dyn Environment, f64)> {
        self.power.tunable_environment()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 1e-3;
    const WALL: ContactModel =
        ContactModel { surface_rad: 0.0, stiffness_nm_per_rad: 100.0, damping_nms_per_rad: 0.5 };

    /// A VE answering every period with the same model (or none).
    struct Answer(Option<ContactModel>);

    impl Port<PowerSample, ContactModel> for Answer {
        fn send(&mut self, _: PowerSample) {}
        fn recv(&mut self) -> Option<ContactModel> {
            self.0
        }
    }

    fn half(initial: Option<ContactModel>, start_rad: f64) -> ModelMediatedHaptic {
        let mut h = ModelMediatedHaptic::new(T, RateRatio::new(50).unwrap(), DownsampleRule::Mean)
            .with_initial_model(initial);
        h.start(start_rad);
        h
    }

    #[test]
    fn with_the_model_from_the_start_it_renders_the_wall_at_the_haptic_rate() {
        let mut h = half(Some(WALL), -0.01);
        let mut previous = -0.01;
        for k in 1..=300 {
            let theta = -0.01 + 1e-4 * f64::from(k); // 0.1 rad/s, into the wall at k = 100
            let out = h.step(theta, &mut Answer(None));
            let velocity = (theta - previous) / T;
            previous = theta;
            let expected = if theta > 0.0 { 100.0 * theta + 0.5 * velocity } else { 0.0 };
            assert!((out.force_nm - expected).abs() < 1e-9, "{k}: {} vs {expected}", out.force_nm);
        }
        assert_eq!(h.surface_rad(), Some(0.0));
    }

    #[test]
    fn a_model_that_arrives_with_the_handle_inside_moves_its_surface_out_only_with_the_ports_surplus() {
        // in free space (no model) the handle went from outside to 0.15 rad into a wall it
        // did not know of
        let mut h = half(None, -0.05);
        for k in 1..=20 {
            assert_eq!(h.step(-0.05 + 0.01 * f64::from(k), &mut Answer(None)).force_nm, 0.0);
        }
        // held still, the model arrives: the surface is put on the handle, nothing pushes
        for _ in 0..100 {
            assert_eq!(h.step(0.15, &mut Answer(Some(WALL))).force_nm, 0.0);
        }
        assert_eq!(h.surface_rad(), Some(0.15));
        // pressed on at 1 rad/s: the damper's work is the port's surplus, and the surface
        // moves out only by what that pays for; the force is the model's at the surface
        // rendered, and the reservoir the port's work less what the spring holds
        let (mut work, mut force, mut theta) = (0.0, 0.0, 0.15);
        let spring = |theta: f64, y: f64| 0.5 * 100.0 * (theta - y).max(0.0).powi(2);
        for k in 0..200 {
            let surface_before = h.surface_rad().unwrap();
            let previous = theta;
            theta += 1e-3;
            work += force * (theta - previous); // the step as the half sees it, rounded
            let surplus_before_move = work - spring(theta, surface_before);
            force = h.step(theta, &mut Answer(Some(WALL))).force_nm;
            let surface = h.surface_rad().unwrap();
            assert!((0.0..=surface_before).contains(&surface), "{k}: {surface}");
            let stored_by_move = spring(theta, surface) - spring(theta, surface_before);
            if stored_by_move > 0.0 {
                assert!(surplus_before_move > 0.0, "{k}: moved on a surplus of {surplus_before_move}");
                assert!(
                    stored_by_move <= surplus_before_move + 1e-13 * (1.0 + work.abs()),
                    "{k}: no further than it pays: {stored_by_move} > {surplus_before_move}"
                );
            }
            let expected = 100.0 * (theta - surface).max(0.0) + 0.5 * 1.0;
            assert!((force - expected).abs() < 1e-9, "{k}: {force} vs {expected}");
            let reservoir = work - spring(theta, surface);
            assert!((h.reservoir_j() - reservoir).abs() < 1e-12, "{k}: {} vs {reservoir}", h.reservoir_j());
        }
        assert!(h.surface_rad().unwrap() < 0.35 - 0.01, "the surface moved out");
        assert!(h.surface_rad().unwrap() > 0.0, "but not all the way: the damper's work is small");
    }

    #[test]
    fn it_ignores_a_model_it_cannot_render_and_commands_at_most_its_limit() {
        let mut h = half(Some(WALL), 0.0).with_force_limit(1.0);
        h.start(0.0);
        for broken in [
            ContactModel { surface_rad: f64::NAN, ..WALL },
            ContactModel { stiffness_nm_per_rad: -1.0, ..WALL },
            ContactModel { damping_nms_per_rad: f64::INFINITY, ..WALL },
            ContactModel { stiffness_nm_per_rad: f64::INFINITY, ..WALL },
            ContactModel::poisoned(),
        ] {
            let out = h.step(0.05, &mut Answer(Some(broken)));
            assert_eq!(h.model(), Some(WALL), "{broken:?}");
            assert_eq!(out.force_nm, 1.0, "5 N·m limited to 1");
        }
        assert!(half(Some(ContactModel::poisoned()), 0.0).model().is_none(), "no unusable initial model");
    }

    #[test]
    fn a_model_crosses_the_wire_as_itself_and_only_as_a_model() {
        assert_eq!(ContactModel::from_wire(WALL.to_wire()), Some(WALL));
        assert_eq!(ContactModel::from_wire(DownMessage::Power { force_nm: 1.0 }), None);
        assert_eq!(ContactModel::from_wire(DownMessage::Wave { v: 1.0, emitted_before: 0.0 }), None);
        let poisoned = ContactModel::poisoned();
        assert!(poisoned.surface_rad.is_nan() && poisoned.stiffness_nm_per_rad.is_nan());
        assert!(poisoned.damping_nms_per_rad.is_nan());
    }

    #[test]
    fn its_state_is_the_reservoir_and_how_far_the_surface_is_short_of_the_models() {
        let mut h = half(None, 0.15);
        h.step(0.15, &mut Answer(None));
        assert_eq!(h.state(), None, "no model, no state");
        h.step(0.15, &mut Answer(Some(ContactModel { surface_rad: 0.05, ..WALL })));
        let Some(SchemeState::ModelMediated { reservoir_j, shortfall_rad }) = h.state() else {
            panic!("the model-mediated state: {:?}", h.state())
        };
        assert_eq!(reservoir_j, 0.0);
        assert!(
            (shortfall_rad - 0.1).abs() < 1e-15,
            "the surface on the handle, 0.1 rad short: {shortfall_rad}"
        );
    }

    #[test]
    fn the_ve_half_sends_its_environments_model_and_runs_it_as_the_conventional_half_does() {
        use haptic_ve::VirtualWall;
        let wall = VirtualWall::new(0.1, 300.0, 0.2).unwrap();
        let mut ve = ModelVe::new(PowerVe::new(0.05, wall));
        let mut power = PowerVe::new(0.05, wall);
        ve.start(0.3);
        power.start(0.3);
        assert_eq!(ve.period_s(), 0.05);
        let sample = PowerSample { position_rad: 0.12, velocity_rad_s: 0.5 };
        let (model, out) = ve.step(sample);
        let (_, expected) = power.step(sample);
        assert_eq!(
            model,
            ContactModel { surface_rad: 0.1, stiffness_nm_per_rad: 300.0, damping_nms_per_rad: 0.2 }
        );
        assert_eq!(out, expected, "its recorded output is the conventional VE's");
        let (_, position) = ve.tunable_environment().expect("tunable");
        assert_eq!(position, 0.12);
    }
}
