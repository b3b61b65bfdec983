//! The haptic side's end of a connection to a VE in another process, whatever the scheme's
//! messages: the transport and session, the clock its frames are stamped with, the round
//! trips of the answers, keeping a quiet link alive, and when it has been silent too long.

use super::ve_client::{leaving, link_stats};
use super::LinkFault;
use haptic_realtime::{Durations, LinkStats};
use haptic_wire::{Body, Heartbeat, Session, Transport};
use std::time::{Duration, Instant};

/// The answers' figures: their round trips, and those that came after the next message.
#[derive(Debug)]
pub(crate) struct Tally {
    round_trip: Box<Durations>,
    late: u64,
    last_up_ns: u64,
}

impl Tally {
    /// An answer echoing `echo_ns` taken at `now_ns`: its round trip, ns.
    pub(crate) fn answer(&mut self, echo_ns: u64, now_ns: u64) -> u64 {
        let trip = now_ns.saturating_sub(echo_ns);
        self.round_trip.record(trip);
        self.late += u64::from(echo_ns < self.last_up_ns);
        trip
    }
}

/// A connection's haptic end.
#[derive(Debug)]
pub(crate) struct Connection<T> {
    pub(crate) transport: T,
    pub(crate) session: Session,
    timeout: Duration,
    origin: Instant,
    heard: Instant,
    last_sent: Instant,
    longest_silence: Duration,
    tally: Tally,
}

impl<T: Transport> Connection<T> {
    /// `session` on `transport`, silent for `timeout` at most; its clock starts now.
    pub(crate) fn new(transport: T, session: Session, timeout: Duration) -> Self {
        let now = Instant::now();
        Self {
            transport,
            session,
            timeout,
            origin: now,
            heard: now,
            last_sent: now,
            longest_silence: Duration::ZERO,
            tally: Tally { round_trip: Box::new(Durations::new()), late: 0, last_up_ns: 0 },
        }
    }

    /// Starts the clock anew (the connection has just opened).
    pub(crate) fn restart(&mut self) {
        let now = Instant::now();
        (self.origin, self.heard, self.last_sent) = (now, now, now);
    }

    /// Now on the connection's clock, ns.
    pub(crate) fn now_ns(&self) -> u64 {
        u64::try_from(self.origin.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    /// Sends `body`; `false` if the transport could not take it.
    pub(crate) fn send(&mut self, body: Body) -> bool {
        self.last_sent = Instant::now();
        self.session.send(&mut self.transport, body)
    }

    /// Sends the up message `body` makes of its `sent_ns`, the time its answer echoes.
    pub(crate) fn send_up(&mut self, body: impl FnOnce(u64) -> Body) -> bool {
        let sent_ns = self.now_ns();
        self.tally.last_up_ns = sent_ns;
        self.send(body(sent_ns))
    }

    /// Every valid frame's body that has arrived, to `each` with the tally and the time it
    /// was taken at.
    pub(crate) fn poll<F: FnMut(Body, &mut Tally, u64)>(&mut self, mut each: F) {
        let now_ns = self.now_ns();
        let (session, transport, tally) = (&mut self.session, &mut self.transport, &mut self.tally);
        let mut heard = false;
        session.poll(transport, |body| {
            heard = true;
            each(body, tally, now_ns);
        });
        if heard {
            let now = Instant::now();
            self.longest_silence = self.longest_silence.max(now - self.heard);
            self.heard = now;
        }
    }

    /// The timeout, if nothing valid has arrived for longer.
    pub(crate) fn silent(&self) -> Option<LinkFault> {
        (self.heard.elapsed() > self.timeout).then(|| LinkFault::Timeout {
            timeout_ms: u32::try_from(self.timeout.as_millis()).unwrap_or(u32::MAX),
        })
    }

    /// Sends a heartbeat if nothing was sent for a quarter of the timeout.
    pub(crate) fn keep_alive(&mut self) {
        if self.last_sent.elapsed() > self.timeout / 4 {
            let sent_ns = self.now_ns();
            self.send(Body::Heartbeat(Heartbeat { sent_ns, echo_ns: 0 }));
        }
    }

    /// What the connection sent, took and dropped, and its round trips.
    pub(crate) fn link_stats(&self) -> LinkStats {
        let silence = self.longest_silence.max(self.heard.elapsed());
        link_stats(&self.session.counters, &self.tally.round_trip, self.tally.late, silence)
    }

    /// Tells the peer this side is going away (three times: a datagram may be lost).
    pub(crate) fn close(&mut self) {
        for _ in 0..3 {
            self.send(Body::Stop(leaving()));
        }
    }
}
