//! The communication channel between the haptic half and the VE half.
//!
//! [`IdealLink`] delivers every message within the step it was sent in. [`LossyDelayLink`]
//! (std) delays each direction by a whole number of control steps and loses messages with a
//! seeded probability. A lost message is not delivered; the receiving half's rule covers the
//! gap (the wave scheme rebuilds a lost `u_r` and holds `v_r` on an energy credit; the
//! conventional scheme keeps its last value). Both runners use the same links, so delay and
//! loss cost one type, not a rewrite.
//!
//! A link across a wire (`haptic-wire`) opens with a hello the peer may refuse: the
//! [`Refusal`]s and the [`PROTOCOL_VERSION`] are here, with the faults they become.

pub mod bytes;
mod refusal;

pub use bytes::Bytes;
pub use refusal::{Parameter, Refusal, REASON_LEN};

/// The version of the protocol between the halves across a wire (`haptic_wire::VERSION`).
/// Its frames carry the driver's own types (the schemes' messages, the VE's report, a
/// control step, the energy accounts, the refusals): a change to any of them is a change of
/// protocol, and of this number.
pub const PROTOCOL_VERSION: u16 = 6;

/// How the link to the other half failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinkFault {
    /// No valid frame from the peer for `timeout_ms`.
    Timeout {
        /// The timeout, ms.
        timeout_ms: u32,
    },
    /// The device stopped: it heard nothing valid from the host for `timeout_ms`.
    DeviceTimeout {
        /// The device's timeout, ms.
        timeout_ms: u32,
    },
    /// No answer to the hello within `waited_ms`.
    NoAnswer {
        /// How long the hello was repeated, ms.
        waited_ms: u32,
    },
    /// The peer refused the hello.
    Refused(Refusal),
    /// The peer said it was leaving.
    PeerLeft,
    /// The peer sent a message of another scheme.
    WrongScheme,
    /// The device sent a control step the run cannot have reached (`haptic-remote`'s host
    /// checks every step a device reports: its step before the run's planned end, its time
    /// that step's, no further ahead of the host's own clock than the timeout, and after the
    /// step before): a peer that breaks the protocol, whose word is not recorded.
    Implausible {
        /// The step the frame claimed.
        tick: u64,
        /// The time it claimed, ns.
        time_ns: u64,
    },
    /// Asked to stop, the peer went on for `waited_ms` without saying it had stopped.
    StopIgnored {
        /// How long it was given, ms.
        waited_ms: u32,
    },
    /// The VE half of this process (a thread of its own) ended mid-run: it panicked.
    VeStopped,
    /// The run started before the connection to the VE was opened (a caller's mistake: the
    /// connection opens with the motors off, before the run).
    NotConnected,
}

impl core::fmt::Display for LinkFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Timeout { timeout_ms } => {
                write!(f, "link lost: no valid frame from the peer for {timeout_ms} ms")
            }
            Self::DeviceTimeout { timeout_ms } => {
                write!(f, "the device heard nothing valid from the host for {timeout_ms} ms and stopped")
            }
            Self::NoAnswer { waited_ms } => write!(f, "no answer to the hello within {waited_ms} ms"),
            Self::Refused(refusal) => write!(f, "refused: {}", refusal),
            Self::PeerLeft => f.write_str("the peer left"),
            Self::WrongScheme => f.write_str("the peer sent a message of another scheme"),
            Self::Implausible { tick, time_ns } => write!(
                f,
                "the device reported step {tick} at {time_ns} ns, which the run cannot have reached \
                 (past its planned end, ahead of this side's clock, or not after the step before)"
            ),
            Self::StopIgnored { waited_ms } => {
                write!(f, "the peer did not say it had stopped within {waited_ms} ms of being asked")
            }
            Self::VeStopped => f.write_str("the VE half stopped (its thread ended)"),
            Self::NotConnected => f.write_str("the run started before the connection to the VE was opened"),
        }
    }
}

/// A channel, indexed by control step.
pub trait Link<Up, Down> {
    /// The haptic half sends `message` at step `tick`.
    fn send_up(&mut self, tick: u64, message: Up);
    /// The next message that has reached the VE half by step `tick`.
    fn take_up(&mut self, tick: u64) -> Option<Up>;
    /// The VE half answers with `message` at step `tick`.
    fn send_down(&mut self, tick: u64, message: Down);
    /// The newest message that has reached the haptic half by step `tick` (older ones that
    /// arrived in the same step are superseded, as a hold would).
    fn take_down(&mut self, tick: u64) -> Option<Down>;
}

/// No delay, no loss: a message is there within the step it was sent in.
#[derive(Clone, Copy, Debug)]
pub struct IdealLink<Up, Down> {
    up: Option<Up>,
    down: Option<Down>,
}

impl<Up, Down> Default for IdealLink<Up, Down> {
    fn default() -> Self {
        Self { up: None, down: None }
    }
}

impl<Up, Down> Link<Up, Down> for IdealLink<Up, Down> {
    #[inline]
    fn send_up(&mut self, _tick: u64, message: Up) {
        self.up = Some(message);
    }
    #[inline]
    fn take_up(&mut self, _tick: u64) -> Option<Up> {
        self.up.take()
    }
    #[inline]
    fn send_down(&mut self, _tick: u64, message: Down) {
        self.down = Some(message);
    }
    #[inline]
    fn take_down(&mut self, _tick: u64) -> Option<Down> {
        self.down.take()
    }
}

/// Delay and loss on both directions, deterministic for a seed.
#[cfg(feature = "alloc")]
#[derive(Clone, Debug)]
pub struct LossyDelayLink<Up, Down> {
    delay_ticks: u64,
    loss: f64,
    rng: rand_pcg::Pcg64,
    up: alloc::collections::VecDeque<(u64, Up)>,
    down: alloc::collections::VecDeque<(u64, Down)>,
    lost_up: u64,
    lost_down: u64,
    /// Every message sent in these control steps is lost, both ways (`from..until`).
    burst: core::ops::Range<u64>,
}

#[cfg(feature = "alloc")]
impl<Up, Down> LossyDelayLink<Up, Down> {
    /// A channel that delays each direction by `delay_ticks` steps and loses each message
    /// with probability `loss` (0 to 1), drawn from `seed`. Room for every message in flight
    /// is reserved here, so sending never allocates.
    #[must_use]
    pub fn new(delay_ticks: u64, loss: f64, seed: u64) -> Self {
        use rand::SeedableRng;
        let room = usize::try_from(delay_ticks).unwrap_or(usize::MAX / 2).saturating_add(2);
        Self {
            delay_ticks,
            loss: loss.clamp(0.0, 1.0),
            rng: rand_pcg::Pcg64::seed_from_u64(seed),
            up: alloc::collections::VecDeque::with_capacity(room),
            down: alloc::collections::VecDeque::with_capacity(room),
            lost_up: 0,
            lost_down: 0,
            burst: 0..0,
        }
    }

    /// The same channel, losing besides every message sent, either way, in the `ticks`
    /// control steps from step `from` (a burst: a cable pulled, a radio shadowed). The seeded
    /// draws are made as without it, so the rest of the run loses what it would have.
    #[must_use]
    pub fn with_burst(mut self, from: u64, ticks: u64) -> Self {
        self.burst = from..from.saturating_add(ticks);
        self
    }

    /// Messages lost so far, haptic → VE and VE → haptic.
    #[must_use]
    pub fn lost(&self) -> (u64, u64) {
        (self.lost_up, self.lost_down)
    }

    /// `message` sent at step `tick`, unless it is lost on the way (counted in `lost`).
    fn admit<M>(&mut self, tick: u64, message: M, lost: fn(&mut Self) -> &mut u64) -> Option<M> {
        use rand::Rng;
        let drawn = self.loss > 0.0 && self.rng.random::<f64>() < self.loss;
        if drawn || self.burst.contains(&tick) {
            *lost(self) += 1;
            None
        } else {
            Some(message)
        }
    }
}

#[cfg(feature = "alloc")]
impl<Up, Down> Link<Up, Down> for LossyDelayLink<Up, Down> {
    fn send_up(&mut self, tick: u64, message: Up) {
        if let Some(message) = self.admit(tick, message, |link| &mut link.lost_up) {
            self.up.push_back((tick + self.delay_ticks, message));
        }
    }
    fn take_up(&mut self, tick: u64) -> Option<Up> {
        match self.up.front() {
            Some(&(arrival, _)) if arrival <= tick => self.up.pop_front().map(|(_, m)| m),
            _ => None,
        }
    }
    fn send_down(&mut self, tick: u64, message: Down) {
        if let Some(message) = self.admit(tick, message, |link| &mut link.lost_down) {
            self.down.push_back((tick + self.delay_ticks, message));
        }
    }
    fn take_down(&mut self, tick: u64) -> Option<Down> {
        let mut newest = None;
        while let Some(&(arrival, _)) = self.down.front() {
            if arrival > tick {
                break;
            }
            newest = self.down.pop_front().map(|(_, m)| m);
        }
        newest
    }
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    use super::*;
    use crate::scheme::conventional::ForceSample;

    #[test]
    fn a_delayed_message_arrives_exactly_delay_steps_later() {
        let mut link: LossyDelayLink<ForceSample, ForceSample> = LossyDelayLink::new(100, 0.0, 0);
        link.send_up(7, ForceSample(1.0));
        assert_eq!(link.take_up(106), None);
        assert_eq!(link.take_up(107), Some(ForceSample(1.0)));
        link.send_down(10, ForceSample(2.0));
        link.send_down(11, ForceSample(3.0));
        assert_eq!(link.take_down(111), Some(ForceSample(3.0)), "the newer of two arrivals wins");
        assert_eq!(link.take_down(200), None);
    }

    #[test]
    fn a_lost_message_is_not_delivered_and_is_counted() {
        let mut link: LossyDelayLink<ForceSample, ForceSample> = LossyDelayLink::new(0, 1.0, 0);
        link.send_up(0, ForceSample(4.0));
        link.send_down(0, ForceSample(5.0));
        assert_eq!((link.take_up(0), link.take_down(0)), (None, None));
        assert_eq!(link.lost(), (1, 1));
    }

    #[test]
    fn a_burst_loses_everything_sent_in_it_and_leaves_the_draws_as_they_were() {
        let mut plain: LossyDelayLink<ForceSample, ForceSample> = LossyDelayLink::new(3, 0.2, 7);
        let mut burst: LossyDelayLink<ForceSample, ForceSample> =
            LossyDelayLink::new(3, 0.2, 7).with_burst(100, 50);
        for tick in 0..400 {
            plain.send_up(tick, ForceSample(tick as f64));
            burst.send_up(tick, ForceSample(tick as f64));
            let (a, b) = (plain.take_up(tick), burst.take_up(tick));
            if (103..153).contains(&tick) {
                assert_eq!(b, None, "tick {tick}");
            } else {
                assert_eq!(a, b, "tick {tick}");
            }
        }
        let lost_in_burst = (100..150).count() as u64;
        assert!(burst.lost().0 > plain.lost().0 && burst.lost().0 <= plain.lost().0 + lost_in_burst);
    }

    #[test]
    fn the_loss_rate_is_the_probability() {
        let mut link: LossyDelayLink<ForceSample, ForceSample> = LossyDelayLink::new(0, 0.2, 42);
        for tick in 0..10_000 {
            link.send_up(tick, ForceSample(1.0));
            let _ = link.take_up(tick);
        }
        let (lost, _) = link.lost();
        assert!((1_800..2_200).contains(&lost), "{lost} of 10 000");
    }
}
