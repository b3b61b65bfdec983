//! A connection's bookkeeping: stamping outgoing frames, and validating incoming ones
//! (connection, sequence) over any [`Transport`], with a count of everything dropped.

use crate::codec::{encode_with, FrameError, MAX_ENCODED};
use crate::frame::{Body, Frame};
use crate::key::Key;

/// How far ahead of the newest frame taken a frame's sequence number may be, frames: a
/// jump further is a violation (counted in [`Counters::window`], the frame dropped), not a
/// new high-water mark, so that one frame with a huge `seq` cannot make every later one
/// stale. A connection's first frame must be numbered below it (peers count from 0).
///
/// Legitimate jumps are runs of lost frames. The fastest stream of the protocol is a
/// device's telemetry at 1 kHz; 4096 frames are 4.1 s of it, four times the longest link
/// timeout a device accepts by default (1 s) and eight times a run's default (500 ms): a
/// link that loses that many in a row has timed out long before. Only a run with a link
/// timeout above 4 s that loses more than 4096 frames of a 1-kHz stream and then recovers
/// would see its peer's frames refused, and end as a timeout.
pub const SEQ_WINDOW: u32 = 4096;

/// Moves encoded frames; never blocks.
pub trait Transport {
    /// Sends one encoded frame; `false` if it could not go now (the link is full or down):
    /// the frame is dropped, as a lossy link would.
    fn send(&mut self, frame: &[u8]) -> bool;
    /// Calls `each` with every frame, or framing error, that has arrived since the last call.
    fn poll<F: FnMut(Result<Frame, FrameError>)>(&mut self, each: F);
    /// Blocks until something may have arrived, or `timeout_ns` has passed: for the sides
    /// that have nothing else to do (a VE server, a host), so that they wait in the kernel
    /// instead of polling. Never called from a control step. The default returns at once
    /// (the caller then polls in a loop).
    fn wait(&mut self, timeout_ns: u64) {
        let _ = timeout_ns;
    }
    /// The key the transport authenticates frames with, both ways: [`Session::send`]
    /// encodes with it, and [`poll`](Self::poll) must decode with it
    /// ([`codec::decode_with`](crate::codec::decode_with)). The default: none (unkeyed).
    fn key(&self) -> Option<&Key> {
        None
    }
}

/// What a connection sent, took and dropped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Frames sent.
    pub sent: u64,
    /// Frames the transport could not send (dropped).
    pub send_failed: u64,
    /// Valid frames taken.
    pub received: u64,
    /// Dropped: longer than a frame can be.
    pub too_long: u64,
    /// Dropped: bad COBS framing or too short.
    pub framing: u64,
    /// Dropped: checksum mismatch.
    pub checksum: u64,
    /// Dropped: another protocol version.
    pub version: u64,
    /// Dropped: not a frame of this protocol.
    pub malformed: u64,
    /// Dropped: from another connection (an old one, a restarted peer) or address.
    pub foreign: u64,
    /// Dropped: not newer than a frame already taken (reordered or duplicated).
    pub stale: u64,
    /// Frames missing from the peer's sequence when a newer one arrived (lost, or
    /// overtaken and then dropped as stale).
    pub missing: u64,
    /// Dropped: numbered more than [`SEQ_WINDOW`] ahead of the newest frame taken.
    pub window: u64,
    /// Dropped: keyed while this side has no key, or unkeyed while it has one (one end was
    /// given a key, the other not).
    pub keying: u64,
    /// Dropped: keyed, and the tag is wrong (another key, a forged or reflected frame).
    pub unauthenticated: u64,
}

impl Counters {
    /// Counts a frame dropped for `error`.
    pub fn bad(&mut self, error: FrameError) {
        *match error {
            FrameError::TooLong => &mut self.too_long,
            FrameError::Framing => &mut self.framing,
            FrameError::Checksum => &mut self.checksum,
            FrameError::Version(_) => &mut self.version,
            FrameError::Malformed => &mut self.malformed,
            FrameError::Keyed | FrameError::Unkeyed => &mut self.keying,
            FrameError::Unauthenticated => &mut self.unauthenticated,
        } += 1;
    }

    /// Frames dropped as not valid frames of this protocol (garbage), the unauthenticated
    /// and the wrongly keyed included.
    #[must_use]
    pub fn invalid(&self) -> u64 {
        self.too_long
            + self.framing
            + self.checksum
            + self.version
            + self.malformed
            + self.keying
            + self.unauthenticated
    }
}

/// One side of a connection: its id, the sequence numbers both ways, the counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Session {
    conn: u32,
    next_seq: u32,
    last_seen: Option<u32>,
    /// What was sent, taken and dropped.
    pub counters: Counters,
}

impl Session {
    /// A session on connection `conn` (0 until a welcome names one).
    #[must_use]
    pub fn new(conn: u32) -> Self {
        Self { conn, ..Self::default() }
    }

    /// The connection id.
    #[must_use]
    pub fn conn(&self) -> u32 {
        self.conn
    }

    /// Moves to connection `conn` (a welcome named it): both sequences start afresh.
    pub fn join(&mut self, conn: u32) {
        (self.conn, self.next_seq, self.last_seen) = (conn, 0, None);
    }

    /// `body` stamped as this side's next frame.
    pub fn frame(&mut self, body: Body) -> Frame {
        let seq = self.next_seq;
        self.next_seq = self.next_seq.wrapping_add(1);
        Frame { version: crate::VERSION, conn: self.conn, seq, body }
    }

    /// Encodes `body` as the next frame (keyed with the transport's [`key`](Transport::key),
    /// if it has one) and sends it on `transport`.
    pub fn send<T: Transport>(&mut self, transport: &mut T, body: Body) -> bool {
        let frame = self.frame(body);
        let mut out = [0; MAX_ENCODED];
        let sent =
            encode_with(&frame, transport.key(), &mut out).is_ok_and(|len| transport.send(&out[..len]));
        if sent {
            self.counters.sent += 1;
        } else {
            self.counters.send_failed += 1;
        }
        sent
    }

    /// The body of `frame` if it belongs to this connection, is newer than every frame
    /// taken so far and at most [`SEQ_WINDOW`] ahead of the newest (the first at most that
    /// far from 0); else `None`, counted.
    pub fn accept(&mut self, frame: Frame) -> Option<Body> {
        if frame.conn != self.conn {
            self.counters.foreign += 1;
            return None;
        }
        // frames ahead of the newest taken (the first: of the one before 0), modulo wrap-around
        let ahead = frame.seq.wrapping_sub(self.last_seen.unwrap_or(u32::MAX)) as i32;
        if ahead <= 0 && self.last_seen.is_some() {
            self.counters.stale += 1;
            return None;
        }
        if ahead.unsigned_abs() > SEQ_WINDOW || ahead <= 0 {
            self.counters.window += 1;
            return None;
        }
        self.counters.missing += u64::from(ahead.unsigned_abs() - 1);
        self.last_seen = Some(frame.seq);
        self.counters.received += 1;
        Some(frame.body)
    }

    /// Polls `transport` and calls `each` with the body of every valid frame of this
    /// connection; everything else is counted and dropped.
    pub fn poll<T: Transport, F: FnMut(Body)>(&mut self, transport: &mut T, mut each: F) {
        transport.poll(|result| match result {
            Ok(frame) => {
                if let Some(body) = self.accept(frame) {
                    each(body);
                }
            }
            Err(error) => self.counters.bad(error),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Heartbeat;

    fn frame(conn: u32, seq: u32) -> Frame {
        Frame {
            version: crate::VERSION,
            conn,
            seq,
            body: Body::Heartbeat(Heartbeat { sent_ns: 0, echo_ns: 0 }),
        }
    }

    #[test]
    fn frames_of_another_connection_or_not_newer_are_dropped_and_gaps_counted() {
        let mut session = Session::new(5);
        assert!(session.accept(frame(5, 0)).is_some());
        assert!(session.accept(frame(4, 1)).is_none(), "another connection");
        assert!(session.accept(frame(5, 3)).is_some());
        assert!(session.accept(frame(5, 2)).is_none(), "overtaken");
        assert!(session.accept(frame(5, 3)).is_none(), "duplicate");
        assert!(session.accept(frame(5, 4)).is_some());
        let c = session.counters;
        assert_eq!((c.received, c.foreign, c.stale, c.missing), (3, 1, 2, 2));
        // a new connection starts the peer's count afresh
        session.join(9);
        assert!(session.accept(frame(5, 10)).is_none());
        assert!(session.accept(frame(9, 0)).is_some());
        assert_eq!(session.counters.missing, 2);
    }

    /// A transport that takes `capacity` frames, and hands back `incoming`.
    struct Fixed {
        capacity: usize,
        sent: Vec<Vec<u8>>,
        incoming: Vec<Result<Frame, FrameError>>,
    }

    impl Transport for Fixed {
        fn send(&mut self, frame: &[u8]) -> bool {
            let room = self.sent.len() < self.capacity;
            if room {
                self.sent.push(frame.to_vec());
            }
            room
        }
        fn poll<F: FnMut(Result<Frame, FrameError>)>(&mut self, each: F) {
            self.incoming.drain(..).for_each(each);
        }
    }

    #[test]
    fn sending_counts_what_went_and_what_the_transport_could_not_take() {
        let mut session = Session::new(3);
        let mut link = Fixed { capacity: 2, sent: Vec::new(), incoming: Vec::new() };
        let body = Body::Heartbeat(Heartbeat { sent_ns: 9, echo_ns: 0 });
        assert_eq!([0; 3].map(|_| session.send(&mut link, body)), [true, true, false]);
        assert_eq!((session.counters.sent, session.counters.send_failed), (2, 1));
        let mut first = link.sent[0].clone();
        assert_eq!(crate::codec::decode(&mut first), Ok(frame_with(3, 0, body)));
        assert_eq!(session.conn(), 3);
    }

    fn frame_with(conn: u32, seq: u32, body: Body) -> Frame {
        Frame { version: crate::VERSION, conn, seq, body }
    }

    #[test]
    fn polling_hands_on_valid_frames_only_and_counts_each_kind_of_garbage() {
        let mut session = Session::new(1);
        let errors = [
            FrameError::TooLong,
            FrameError::Framing,
            FrameError::Framing,
            FrameError::Checksum,
            FrameError::Checksum,
            FrameError::Checksum,
            FrameError::Version(2),
            FrameError::Malformed,
        ];
        let mut incoming: Vec<_> = errors.iter().map(|&e| Err(e)).collect();
        incoming.push(Ok(frame(1, 0)));
        incoming.push(Ok(frame(2, 1)));
        let mut link = Fixed { capacity: 0, sent: Vec::new(), incoming };
        let mut taken = Vec::new();
        session.poll(&mut link, |body| taken.push(body));
        assert_eq!(taken, vec![frame(1, 0).body]);
        let c = session.counters;
        assert_eq!((c.too_long, c.framing, c.checksum, c.version, c.malformed), (1, 2, 3, 1, 1));
        assert_eq!((c.invalid(), c.foreign, c.received), (8, 1, 1));
    }

    #[test]
    fn sequence_numbers_wrap_around() {
        let mut session = Session::new(1);
        session.last_seen = Some(u32::MAX - 1);
        assert!(session.accept(frame(1, u32::MAX)).is_some());
        assert!(session.accept(frame(1, 0)).is_some());
        assert!(session.accept(frame(1, u32::MAX)).is_none());
        assert!(session.accept(frame(1, SEQ_WINDOW)).is_some(), "the window's edge, across the wrap");
        assert_eq!((session.counters.stale, session.counters.missing), (1, SEQ_WINDOW as u64 - 1));
    }

    #[test]
    fn a_jump_beyond_the_window_is_a_violation_not_a_new_high_water_mark() {
        let mut session = Session::new(1);
        assert!(session.accept(frame(1, SEQ_WINDOW)).is_none(), "a first frame far from 0");
        assert!(session.accept(frame(1, SEQ_WINDOW - 1)).is_some(), "the first frame's limit");
        let last = SEQ_WINDOW - 1;
        // the spoofed heartbeat of the issue: 2³¹ − 10 ahead
        assert!(session.accept(frame(1, (1 << 31) - 10)).is_none());
        assert!(session.accept(frame(1, last + SEQ_WINDOW + 1)).is_none(), "one past the window");
        assert!(session.accept(frame(1, last + 1)).is_some(), "the real frames still count");
        assert!(session.accept(frame(1, last + 1 + SEQ_WINDOW)).is_some(), "the window's edge");
        let c = session.counters;
        assert_eq!((c.window, c.stale, c.received), (3, 0, 3));
        assert_eq!(c.missing, u64::from(SEQ_WINDOW - 1) + u64::from(SEQ_WINDOW - 1));
    }

    #[test]
    fn outgoing_frames_are_numbered_from_zero_on_the_connection() {
        let mut session = Session::new(3);
        let body = Body::Heartbeat(Heartbeat { sent_ns: 1, echo_ns: 2 });
        let (a, b) = (session.frame(body), session.frame(body));
        assert_eq!((a.conn, a.seq, b.seq, a.version), (3, 0, 1, crate::VERSION));
    }
}
