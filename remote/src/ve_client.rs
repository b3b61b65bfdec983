//! The haptic side's endpoint to a VE half in another process.

use super::connection::Connection;
use super::protocol::report_is_finite;
use super::LinkFault;
use haptic_driver::energy::EnergySample;
use haptic_driver::link::{Bytes, Parameter, Refusal};
use haptic_driver::scheme::{DownMessage, Message, UpMessage, VeOutput};
use haptic_realtime::{Durations, LinkStats, VeEndpoint};
use haptic_wire::{Body, Frame, Hello, Opening, Session, Stop, StopReason, Transport, Welcome};
use std::marker::PhantomData;
use std::time::{Duration, Instant};

/// How often a hello is repeated until it is answered.
const HELLO_EVERY: Duration = Duration::from_millis(100);

/// Sends `hello` (every 100 ms, each time behind the chunks of `config`, the VE's
/// configuration: see [`haptic_wire::config`]) until the peer welcomes or refuses it, or
/// `wait` has passed; on a welcome, `session` joins the connection it names. A peer busy
/// with another connection is asked again until `wait` is over. The hello's `config_len`
/// and `config_crc` are set from `config`.
///
/// # Errors
/// [`LinkFault::Refused`] or [`LinkFault::NoAnswer`].
pub(crate) fn handshake<T: Transport, O: Opening>(
    transport: &mut T,
    session: &mut Session,
    hello: O,
    config: &[u8],
    wait: Duration,
) -> Result<Welcome, LinkFault> {
    handshake_keeping(transport, session, hello, config, wait, &mut Vec::new())
}

/// [`handshake`], keeping in `after` the frames that arrived behind the welcome in the same
/// poll (a device starts streaming at once).
pub(crate) fn handshake_keeping<T: Transport, O: Opening>(
    transport: &mut T,
    session: &mut Session,
    hello: O,
    config: &[u8],
    wait: Duration,
    after: &mut Vec<Frame>,
) -> Result<Welcome, LinkFault> {
    let too_long =
        || LinkFault::Refused(Refusal::Config { reason: Bytes::truncated("longer than 4096 bytes") });
    let nonce = hello.nonce();
    let chunks: Vec<_> = haptic_wire::config::chunks(config, nonce).ok_or_else(too_long)?.collect();
    let hello = hello.with_config(
        u16::try_from(config.len()).map_err(|_| too_long())?,
        if config.is_empty() { 0 } else { haptic_wire::config::checksum(config) },
    );
    let started = Instant::now();
    let mut sent: Option<Instant> = None;
    // a peer busy with another connection (this side's previous one, before a restart, say)
    // may be free before `wait` is over: keep asking
    let mut busy = false;
    loop {
        if sent.is_none_or(|at| at.elapsed() >= HELLO_EVERY) {
            for chunk in &chunks {
                session.send(transport, Body::Config(*chunk));
            }
            session.send(transport, hello.body());
            sent = Some(Instant::now());
        }
        let mut answer = None;
        transport.poll(|result| match result {
            Ok(frame @ Frame { body: Body::Welcome(w), .. }) if w.nonce == nonce && answer.is_none() => {
                answer = Some(Ok((frame, w)));
            }
            Ok(Frame { body: Body::Refuse(r), .. }) if r.nonce == nonce => {
                busy = r.reason == Refusal::Busy;
                if !busy {
                    answer = Some(Err(LinkFault::Refused(r.reason)));
                }
            }
            Ok(frame) if matches!(answer, Some(Ok(_))) => after.push(frame),
            Ok(_) => session.counters.foreign += 1,
            Err(haptic_wire::FrameError::Version(theirs)) => {
                // a peer of another version answered: no use asking again
                session.counters.version += 1;
                answer = Some(Err(LinkFault::Refused(Refusal::Version { ours: theirs })));
            }
            Err(error) => session.counters.bad(error),
        });
        // one reading of the clock for both cases below
        let expired = started.elapsed() >= wait;
        match answer {
            Some(Ok((frame, welcome))) => {
                session.join(frame.conn);
                let _ = session.accept(frame);
                return Ok(welcome);
            }
            Some(Err(fault)) => return Err(fault),
            None if expired && busy => return Err(LinkFault::Refused(Refusal::Busy)),
            None if expired => {
                return Err(LinkFault::NoAnswer {
                    waited_ms: u32::try_from(wait.as_millis()).unwrap_or(u32::MAX),
                })
            }
            None => transport.wait(5_000_000),
        }
    }
}

/// Asks the VE at the other end of `transport` whether it would take `hello` (of either
/// kind) now, without opening a connection: a hello without a start, which a VE refuses as
/// `Invalid { position }` when everything else suits it, with its reason when not, and
/// answers `Busy` while it serves another haptic side (asked again until `wait` is over).
/// A run probes before it enables its motor, so that it neither waits with the motor on
/// nor starts the VE where the handle was before the wait.
///
/// # Errors
/// [`LinkFault::Refused`] with the VE's reason, or [`LinkFault::NoAnswer`].
pub fn probe<T: Transport, O: Opening>(
    transport: &mut T,
    hello: O,
    config: &[u8],
    wait: Duration,
) -> Result<(), LinkFault> {
    let mut session = Session::new(0);
    match handshake(transport, &mut session, hello.probe(), config, wait) {
        Err(LinkFault::Refused(Refusal::Invalid { parameter: Parameter::Position })) => Ok(()),
        // a VE that needs no position opened a connection: close it
        Ok(_) => {
            session.send(transport, Body::Stop(leaving()));
            Ok(())
        }
        Err(fault) => Err(fault),
    }
}

/// The stop of a side going away.
pub(crate) fn leaving() -> Stop {
    Stop {
        reason: StopReason::Leaving,
        ticks: 0,
        final_angle_rad: None,
        energy: EnergySample::default(),
        saturated_ticks: 0,
        telemetry_dropped: 0,
    }
}

/// A haptic half's VE on the other end of `transport`: up messages go out as frames, the
/// answers come back with the VE's report of each update. No valid frame for the hello's
/// timeout ends the run ([`LinkFault::Timeout`]), and so does a stop from the VE.
#[derive(Debug)]
pub struct RemoteVe<T, Up, Down> {
    connection: Connection<T>,
    fault: Option<LinkFault>,
    _messages: PhantomData<fn(Up) -> Down>,
}

impl<T: Transport, Up, Down> RemoteVe<T, Up, Down> {
    /// Opens a connection with `hello` (its position is where the VE starts) and the VE's
    /// configuration `config` (the text the VE renders; see [`haptic_wire::config`]),
    /// waiting at most `wait` for the answer.
    ///
    /// # Errors
    /// [`LinkFault::Refused`] (the VE says why) or [`LinkFault::NoAnswer`].
    pub fn connect(mut transport: T, hello: Hello, config: &[u8], wait: Duration) -> Result<Self, LinkFault> {
        let mut session = Session::new(0);
        handshake(&mut transport, &mut session, hello, config, wait)?;
        let timeout = Duration::from_millis(u64::from(hello.timeout_ms));
        Ok(Self {
            connection: Connection::new(transport, session, timeout),
            fault: None,
            _messages: PhantomData,
        })
    }
}

impl<T, Up, Down> VeEndpoint<Up, Down> for RemoteVe<T, Up, Down>
where
    T: Transport,
    Up: Message<Wire = UpMessage>,
    Down: Message<Wire = DownMessage>,
{
    fn offer(&mut self, message: Up, tick: u64) -> bool {
        let message = message.to_wire();
        self.connection.send_up(|sent_ns| Body::Up(haptic_wire::Up { tick, sent_ns, message }))
    }

    fn answers<F: FnMut(Down, VeOutput, Duration)>(&mut self, mut each: F) {
        let fault = &mut self.fault;
        self.connection.poll(|body, tally, now_ns| match body {
            Body::Down(down) => {
                let Some(message) = Down::from_wire(down.message) else {
                    *fault = Some(LinkFault::WrongScheme);
                    return;
                };
                let trip = tally.answer(down.echo_ns, now_ns);
                let mut ve = down.report;
                if !report_is_finite(&down) {
                    ve.force_nm = f64::NAN; // refused by the runner, which stops
                }
                each(message, ve, Duration::from_nanos(trip));
            }
            Body::Stop(_) => *fault = Some(LinkFault::PeerLeft),
            _ => {}
        });
    }

    fn check(&mut self) -> Result<(), LinkFault> {
        if let Some(fault) = self.fault.or_else(|| self.connection.silent()) {
            return Err(fault);
        }
        self.connection.keep_alive();
        Ok(())
    }

    fn link_stats(&self) -> Option<LinkStats> {
        Some(self.connection.link_stats())
    }

    fn close(&mut self) {
        self.connection.close();
    }
}

/// A connection's figures.
pub(crate) fn link_stats(
    c: &haptic_wire::Counters,
    round_trip: &Durations,
    late: u64,
    longest_silence: Duration,
) -> LinkStats {
    LinkStats {
        round_trip: round_trip.percentiles(),
        sent: c.sent,
        send_failed: c.send_failed,
        received: c.received,
        lost: c.missing,
        reordered: c.stale,
        late,
        invalid: c.invalid(),
        foreign: c.foreign,
        longest_silence_ms: longest_silence.as_secs_f64() * 1e3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_driver::scheme::SchemeKind;
    use haptic_wire::{FrameError, Heartbeat, Refuse};
    use std::collections::VecDeque;

    /// Answers each poll with the next batch, then nothing; counts the hellos sent.
    struct Scripted {
        batches: VecDeque<Vec<Result<Frame, FrameError>>>,
        sent: usize,
    }

    impl Transport for Scripted {
        fn send(&mut self, _frame: &[u8]) -> bool {
            self.sent += 1;
            true
        }
        fn poll<F: FnMut(Result<Frame, FrameError>)>(&mut self, each: F) {
            self.batches.pop_front().unwrap_or_default().into_iter().for_each(each);
        }
    }

    fn hello() -> Hello {
        Hello {
            nonce: 8,
            scheme: SchemeKind::Wave,
            period_ns: 1_000_000,
            n: 50,
            b: 1.5,
            damping_nms_per_rad: 0.0,
            tuning: haptic_wire::Tuning::DEFAULT,
            downsample: haptic_wire::Downsample::Mean,
            velocity: haptic_wire::Velocity::Backward,
            position_rad: Some(0.0),
            ticks: 0,
            timeout_ms: 100,
            telemetry_every: 0,
            velocity_limit_rad_s: f64::INFINITY,
            config_len: 0,
            config_crc: 0,
        }
    }

    fn frame(conn: u32, seq: u32, body: Body) -> Result<Frame, FrameError> {
        Ok(Frame { version: haptic_wire::VERSION, conn, seq, body })
    }

    fn shake(
        batches: Vec<Vec<Result<Frame, FrameError>>>,
    ) -> (Result<Welcome, LinkFault>, Vec<Frame>, Session) {
        let mut link = Scripted { batches: batches.into(), sent: 0 };
        let (mut session, mut after) = (Session::new(0), Vec::new());
        let result =
            handshake_keeping(&mut link, &mut session, hello(), b"", Duration::from_millis(60), &mut after);
        (result, after, session)
    }

    const WELCOME: Welcome = Welcome { nonce: 8, position_rad: 0.0, counts_per_rev: 0, torque_limit_nm: 0.0 };

    #[test]
    fn a_welcome_joins_its_connection_and_keeps_what_came_behind_it() {
        let beat = Body::Heartbeat(Heartbeat { sent_ns: 0, echo_ns: 0 });
        let old = Welcome { nonce: 7, ..WELCOME };
        let (result, after, session) = shake(vec![vec![
            frame(4, 0, Body::Welcome(old)),
            frame(9, 0, Body::Welcome(WELCOME)),
            frame(9, 1, beat),
        ]]);
        assert_eq!(result, Ok(WELCOME));
        assert_eq!(session.conn(), 9);
        assert_eq!(after.len(), 1, "the heartbeat behind the welcome");
        assert_eq!(session.counters.foreign, 1, "the answer to an older hello");
    }

    #[test]
    fn a_busy_peer_is_asked_again_and_a_refusal_or_another_version_ends_the_handshake() {
        let busy = |nonce| frame(0, 0, Body::Refuse(Refuse { nonce, reason: Refusal::Busy }));
        let (result, _, _) =
            shake(vec![vec![busy(8)], vec![busy(8)], vec![frame(3, 0, Body::Welcome(WELCOME))]]);
        assert_eq!(result, Ok(WELCOME), "busy, busy, then free");
        let (result, _, _) = shake(vec![vec![busy(8)]]);
        assert_eq!(result, Err(LinkFault::Refused(Refusal::Busy)), "still busy when the wait is over");
        let (result, _, _) = shake(vec![]);
        assert_eq!(result, Err(LinkFault::NoAnswer { waited_ms: 60 }));
        let mismatch = Refusal::Mismatch { parameter: Parameter::Impedance, ours: 2.0 };
        let (result, _, _) =
            shake(vec![vec![busy(1), frame(0, 0, Body::Refuse(Refuse { nonce: 8, reason: mismatch }))]]);
        assert_eq!(result, Err(LinkFault::Refused(mismatch)), "a refusal of another hello is not ours");
        let (result, _, _) = shake(vec![vec![Err(FrameError::Version(2))]]);
        assert_eq!(result, Err(LinkFault::Refused(Refusal::Version { ours: 2 })));
    }
}
