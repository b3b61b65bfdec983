//! The multirate wave transform (paper Fig. 4): the haptic side encodes `u_l` every T, the
//! downsampler sends one `u_r` per VE period, the VE side answers with `v_r`, and the haptic
//! side holds it as `v_l` until the next one.
//!
//! Loss, late answers and stalls: wave variables carry energy, not position, so a rule that
//! only keeps the channel passive (a lost sample read as zero, Secchi et al.) lets the handle
//! and the VE drift apart: with a zero in place of a lost `v_r`, the handle sinks about
//! `f·T_ve/(2b)` further into the wall per lost sample, for good. Two energy-safe rules keep
//! them together instead:
//!
//! * Up: `u_r` carries its sequence number and the running sum of every `u_r` sent (a wave
//!   integral, after Niemeyer & Slotine). The VE skips the update of a lost `u_r`; the next one
//!   tells it how many were lost and their sum, and it replays the missed updates with their
//!   mean (no more energy than they carried, by Cauchy–Schwarz), dropping those answers as if
//!   lost on the way. Its position is then where it would have been.
//! * Down: `v_r` carries what the VE had paid into the channel before it (`Σ v_r²`, dropped
//!   answers included, and its grants, below), and the haptic side's [`WaveHold`] bridges a
//!   missing `v_r` by holding the last one on its account, settled when the next arrives. In
//!   steady contact the lost sample equals the held one, and the bridge costs nothing.
//! * Grants: what the environment dissipates and the drift tank cannot bank (all of it
//!   without a tank) is paid down as if emitted, `2·E/T_ve` into `Σ v_r²`: the hold's savings,
//!   capped at [`WaveHold::SAVINGS_J`], from which it bridges gaps and settles debts that
//!   would otherwise shrink samples to zero. Energy the VE really dissipated, spent once.
//!
//! The interface is then passive up to the hold's credit (at most [`WaveHold::CREDIT_J`]),
//! and a gap longer than its account leaves zero.
//!
//! Timing: a returning `v_r` takes effect from the control step after it arrives, because
//! the step that emitted `u_l` had already used the old `v_l` (the wave identity
//! `ẋ·f = (u_l² − v_l²)/2` holds step by step). That one-step latency is a delay on a wave
//! variable, which is passive.

use super::{DownMessage, HapticHalf, HapticOutput, Message, Port, UpMessage, VeHalf, VeOutput};
use crate::drift::{DriftCompensation, DriftTank};
use crate::observer::PassivityObserver;
use crate::rate::{DownsampleRule, Downsampler, RateRatio, WaveHold};
use crate::velocity::{VelocityEstimator, VelocityFilter};
use crate::wave::{Wave, WaveImpedance};
use haptic_ve::{Environment, Integration, PlanarBodies, Step};

/// `v_r` on its way down, with the energy account the haptic side's hold settles against.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DownWave {
    /// The sample `v_r`.
    pub v: f64,
    /// `Σ v_r²` of every answer the VE emitted before this one (lost or replayed ones too),
    /// and of its grants (`2·E/T_ve` for `E` joules the environment dissipated and the drift
    /// tank did not bank).
    pub emitted_before: f64,
}

/// `u_r` on its way up, with what the VE needs to rebuild lost ones.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpWave {
    /// The sample `u_r`.
    pub u: f64,
    /// Its sequence number, from 0.
    pub seq: u64,
    /// The sum of every `u_r` sent so far, this one included.
    pub sum: f64,
    /// The handle's measured angle when this was sent, rad (for drift compensation).
    pub position_rad: f64,
}

impl Message for UpWave {
    type Wire = UpMessage;
    fn poisoned() -> Self {
        Self { u: f64::NAN, seq: 0, sum: f64::NAN, position_rad: f64::NAN }
    }
    fn to_wire(self) -> UpMessage {
        UpMessage::Wave { u: self.u, seq: self.seq, sum: self.sum, position_rad: self.position_rad }
    }
    fn from_wire(wire: UpMessage) -> Option<Self> {
        match wire {
            UpMessage::Wave { u, seq, sum, position_rad } => Some(Self { u, seq, sum, position_rad }),
            UpMessage::Power { .. } => None,
        }
    }
}

impl Message for DownWave {
    type Wire = DownMessage;
    fn poisoned() -> Self {
        Self { v: f64::NAN, emitted_before: f64::NAN }
    }
    fn to_wire(self) -> DownMessage {
        DownMessage::Wave { v: self.v, emitted_before: self.emitted_before }
    }
    fn from_wire(wire: DownMessage) -> Option<Self> {
        match wire {
            DownMessage::Wave { v, emitted_before } => Some(Self { v, emitted_before }),
            DownMessage::Power { .. } | DownMessage::Model { .. } => None,
        }
    }
}

/// The haptic side's end of the wave channel to the VE: the downsampler on `u`, the hold on
/// `v`, the count and running sum of the samples sent, and the channel's energy observer.
/// [`WaveHaptic`] feeds it the transform's `u_l`; [`super::filter_bank`] its low band.
#[derive(Clone, Copy, Debug)]
pub struct WaveChannel {
    period_s: f64,
    downsampler: Downsampler,
    hold: WaveHold,
    n: RateRatio,
    sent: u64,
    sum: f64,
    /// The last `u_r` sent and `v_r` received.
    last: (f64, f64),
    /// Wave energy into the channel towards the VE: `u_r²/2·T_ve` in, `v_r²/2·T_ve` out.
    channel: PassivityObserver,
    /// `T_ve/2`, s.
    half_ve_period_s: f64,
}

impl WaveChannel {
    /// The channel at control period `period_s` and ratio `n`, downsampling by `rule`.
    #[must_use]
    pub fn new(period_s: f64, n: RateRatio, rule: DownsampleRule) -> Self {
        Self {
            period_s,
            downsampler: Downsampler::new(rule, n),
            hold: WaveHold::new(n).with_energy_limits(period_s, WaveHold::CREDIT_J, WaveHold::SAVINGS_J),
            n,
            sent: 0,
            sum: 0.0,
            last: (0.0, 0.0),
            channel: PassivityObserver::new(),
            half_ve_period_s: 0.5 * f64::from(n.get()) * period_s,
        }
    }

    /// Back to rest: nothing sent, nothing held.
    pub fn start(&mut self) {
        self.hold =
            WaveHold::new(self.n).with_energy_limits(self.period_s, WaveHold::CREDIT_J, WaveHold::SAVINGS_J);
        (self.sent, self.sum, self.last) = (0, 0.0, (0.0, 0.0));
        self.channel.reset();
    }

    /// The held `v_l` for this step.
    #[inline]
    pub fn take(&mut self) -> f64 {
        self.hold.take()
    }

    /// Takes this step's `u` (sent as `u_r` when it completes a VE period, with the handle's
    /// angle `position_rad`) and receives the VE's answer, if one arrived, for the hold.
    // (always inlined: called out of line, its stores of the last samples reach the caller's
    // reads only through memory; inlined, the wave step measures 9 ns against 10.5 on a quiet
    // machine)
    #[inline(always)]
    pub fn exchange<P: Port<UpWave, DownWave>>(&mut self, u: f64, position_rad: f64, port: &mut P) {
        if let Some(u_r) = self.downsampler.push(u) {
            self.sum += u_r;
            self.channel.observe(u_r * u_r * self.half_ve_period_s);
            port.send(UpWave { u: u_r, seq: self.sent, sum: self.sum, position_rad });
            self.sent += 1;
            self.last.0 = u_r;
        }
        if let Some(DownWave { v, emitted_before }) = port.recv() {
            self.channel.observe(-v * v * self.half_ve_period_s);
            self.hold.set(v, emitted_before);
            self.last.1 = v;
        }
    }

    /// Whether the VE's last answer renders a force: the last `v_r` differs from the last
    /// `u_r` beyond rounding (`f_ve = √(b/2)·(u_r − v_r)`).
    #[inline]
    #[must_use]
    pub fn renders_force(&self) -> bool {
        let (u_r, v_r) = self.last;
        (u_r - v_r).abs() > 1e-9 * (u_r.abs() + v_r.abs())
    }

    /// See [`HapticHalf::channel_excess_j`].
    #[must_use]
    pub fn excess_j(&self) -> f64 {
        -self.channel.energy_j()
    }
}

/// Haptic side of the wave scheme: transform I, then the [`WaveChannel`] (downsampler on `u`,
/// hold on `v`).
#[derive(Clone, Copy, Debug)]
pub struct WaveHaptic {
    b: WaveImpedance,
    period_s: f64,
    velocity: VelocityEstimator,
    channel: WaveChannel,
}

impl WaveHaptic {
    /// The haptic half at impedance `b`, control period `period_s`, ratio `n`.
    #[must_use]
    pub fn new(b: WaveImpedance, period_s: f64, n: RateRatio, rule: DownsampleRule) -> Self {
        Self {
            b,
            period_s,
            velocity: VelocityEstimator::new(VelocityFilter::Backward, period_s),
            channel: WaveChannel::new(period_s, n, rule),
        }
    }

    /// The same half estimating velocity with `filter` (see [`crate::velocity`]).
    #[must_use]
    pub fn with_velocity(mut self, filter: VelocityFilter) -> Self {
        self.velocity = VelocityEstimator::new(filter, self.period_s);
        self
    }
}

impl HapticHalf for WaveHaptic {
    /// `u_r`, one per VE period.
    type Up = UpWave;
    /// `v_r`, one per VE period.
    type Down = DownWave;

    fn start(&mut self, position_rad: f64) {
        self.velocity.start(position_rad);
        self.channel.start();
    }

    #[inline]
    fn step<P: Port<UpWave, DownWave>>(&mut self, position_rad: f64, port: &mut P) -> HapticOutput {
        let velocity = self.velocity.update(position_rad);
        let v_l = self.channel.take();
        let (force_nm, u_l) = self.b.haptic_side(velocity, v_l);
        self.channel.exchange(u_l, position_rad, port);
        HapticOutput { force_nm, velocity_rad_s: velocity, wave: Some(Wave { u: u_l, v: v_l }) }
    }

    #[inline]
    fn channel_excess_j(&self) -> f64 {
        self.channel.excess_j()
    }
}

/// VE side of the wave scheme: transform II around the environment `E`, with the VE's own
/// position of the handle.
///
/// The algebraic loop (the environment's force depends on the velocity the wave implies, and
/// that velocity on the force) is solved by [`Environment::wave_step`]: exactly for the
/// environments that know their structure (the wall), by the generic solver otherwise; with
/// the environment evaluated at the end of the VE step by default (implicit, hence passive;
/// see [`Integration`]). The VE position then advances by `ẋ_ve·T_ve`. Updates missed for
/// lost `u_r` are replayed first (see the module's notes on loss).
#[derive(Clone, Copy, Debug)]
pub struct WaveVe<E> {
    b: WaveImpedance,
    step: Step,
    environment: E,
    position_rad: f64,
    expected: u64,
    sum: f64,
    emitted: f64,
    /// What the environment dissipated that the drift tank did not bank, J, not yet paid
    /// into the channel (negative: generated, to be made up before anything is paid).
    unbanked_j: f64,
    tank: Option<DriftTank>,
}

/// The most missed updates one message replays; a longer gap replays its last ones.
pub const MAX_REPLAY: u64 = 100_000;

impl<E: Environment> WaveVe<E> {
    /// The VE half at impedance `b` and VE period `period_s`, its environment implicit.
    #[must_use]
    pub fn new(b: WaveImpedance, period_s: f64, environment: E) -> Self {
        Self::with_integration(b, period_s, environment, Integration::Implicit)
    }

    /// The VE half evaluating its environment as `integration` says.
    #[must_use]
    pub fn with_integration(
        b: WaveImpedance,
        period_s: f64,
        environment: E,
        integration: Integration,
    ) -> Self {
        Self {
            b,
            step: Step::new(period_s, integration),
            environment,
            position_rad: 0.0,
            expected: 0,
            sum: 0.0,
            emitted: 0.0,
            unbanked_j: 0.0,
            tank: None,
        }
    }

    /// The same half correcting its drift from the handle as `drift` says (see
    /// [`crate::drift`]).
    #[must_use]
    pub fn with_drift_compensation(mut self, drift: DriftCompensation) -> Self {
        self.tank = DriftTank::new(drift);
        self
    }

    /// The environment.
    #[must_use]
    pub fn environment(&self) -> &E {
        &self.environment
    }

    /// One update with `u_r`, the position advanced. With a drift tank, what the environment
    /// dissipated is credited to it, and an update that overdraws it is made up (a smaller
    /// `v_r`, whose absorbed energy the port's work includes, then the position moved back:
    /// [`DriftTank::make_up`]).
    #[inline]
    fn advance(&mut self, u_r: f64) -> Update {
        let w = self.b.sqrt_2b() * u_r;
        let before = self.position_rad;
        let stored_before = self.environment.stored_energy(before);
        let (velocity, force) = self.environment.wave_step(before, w, self.b.b(), self.step);
        let (_, v_r) = self.b.environment_side(u_r, force);
        self.position_rad += velocity * self.step.duration_s;
        let mut update = Update {
            velocity,
            force,
            v_r,
            work_j: velocity * force * self.step.duration_s,
            moved_back_rad: 0.0,
        };
        let stored_after = self.environment.stored_energy(self.position_rad);
        let dissipated_j = update.work_j - (stored_after - stored_before);
        // what the tank cannot bank (all of it without a tank) goes to the hold's account
        let unbanked_j = match &mut self.tank {
            Some(tank) => {
                let level_j = tank.level_j();
                tank.credit(update.work_j, stored_before, stored_after);
                let unbanked_j = level_j + dissipated_j - tank.level_j();
                if tank.is_overdrawn() {
                    let half_period_s = 0.5 * self.step.duration_s;
                    let made = tank.make_up(&self.environment, v_r, half_period_s, before, self.position_rad);
                    update.v_r = made.v_r;
                    update.work_j += made.absorbed_j;
                    update.moved_back_rad = made.position_rad - self.position_rad;
                    self.position_rad = made.position_rad;
                }
                unbanked_j
            }
            None => dissipated_j,
        };
        if unbanked_j.is_finite() {
            self.unbanked_j += unbanked_j;
        }
        update
    }
}

/// What one update of the environment answered.
#[derive(Clone, Copy, Debug)]
struct Update {
    /// `ẋ_ve`, rad/s.
    velocity: f64,
    /// `f_ve`, N·m.
    force: f64,
    /// The outgoing wave.
    v_r: f64,
    /// The energy into the port, J.
    work_j: f64,
    /// How far making up an overdrawn tank moved the position back, rad.
    moved_back_rad: f64,
}

impl<E: Environment> VeHalf for WaveVe<E> {
    type Up = UpWave;
    type Down = DownWave;

    fn start(&mut self, position_rad: f64) {
        self.position_rad = position_rad;
        self.environment.reset(position_rad);
        (self.expected, self.sum, self.emitted, self.unbanked_j) = (0, 0.0, 0.0, 0.0);
        if let Some(tank) = &mut self.tank {
            tank.reset();
        }
    }

    fn update(&mut self, up: UpWave, out: &mut VeOutput) -> DownWave {
        let stored_before_j = self.environment.stored_energy(self.position_rad);
        let missed = up.seq.saturating_sub(self.expected);
        let (mut work_j, mut moved_back_rad) = (0.0, 0.0);
        if missed > 0 {
            let mean = (up.sum - up.u - self.sum) / missed as f64;
            for _ in 0..missed.min(MAX_REPLAY) {
                // the answer is dropped, as if lost on the way: emitted, never delivered
                let update = self.advance(mean);
                work_j += update.work_j;
                moved_back_rad += update.moved_back_rad;
                self.emitted += update.v_r * update.v_r;
            }
        }
        if up.seq >= self.expected {
            // (the links keep order; a stale message must not wind the count back)
            (self.expected, self.sum) = (up.seq + 1, up.sum);
        }
        let u_r = up.u;
        let Update { velocity, force, v_r, work_j: work, moved_back_rad: moved_back } = self.advance(u_r);
        work_j += work;
        moved_back_rad += moved_back;
        if self.unbanked_j > 0.0 {
            // paid into the channel as if emitted (`T_ve·v²/2` per unit of `Σ v²`)
            self.emitted += 2.0 * self.unbanked_j / self.step.duration_s;
            self.unbanked_j = 0.0;
        }
        let down = DownWave { v: v_r, emitted_before: self.emitted };
        self.emitted += v_r * v_r;
        let correction_rad = match &mut self.tank {
            Some(tank) => {
                let correction = tank.correct(&self.environment, self.position_rad, up.position_rad);
                self.position_rad = correction.position_rad;
                correction.moved_rad + moved_back_rad
            }
            None => 0.0,
        };
        *out = VeOutput {
            position_rad: self.position_rad,
            velocity_rad_s: velocity,
            force_nm: force,
            penetration_rad: self.environment.penetration(self.position_rad),
            wave: Some(Wave { u: u_r, v: v_r }),
            work_j,
            replayed: missed.min(MAX_REPLAY),
            stored_j: self.environment.stored_energy(self.position_rad),
            stored_before_j,
            tank_j: self.tank.map(|tank| tank.level_j()),
            correction_rad,
            state: self.environment.state(),
            bodies: PlanarBodies::new(),
            tuned: None,
        };
        self.environment.bodies(&mut out.bodies);
        down
    }

    fn period_s(&self) -> f64 {
        self.step.duration_s
    }

    fn tunable_environment(&mut self) -> Option<(&mut dyn Environment, f64)> {
        Some((&mut self.environment, self.position_rad))
    }
}
