//! Framing: postcard bytes, then their CRC-32 (IEEE, as zlib computes it) in 4
//! little-endian bytes, COBS-encoded and ended by a zero byte. The same bytes go in one
//! UDP datagram or on a byte stream (a serial line), where the zeros delimit the frames.
//!
//! A keyed frame (both ends configured with the same [`Key`]) is, before its CRC:
//! [`KEYED_MARK`] (a zero byte: no unkeyed frame starts with one, since version 0 is never
//! used), the sender's [`End`] (1 or 2), the postcard bytes, then the
//! [`TAG_LEN`]-byte tag of all that. Unkeyed frames are as they always were.

use crate::frame::Frame;
use crate::key::{End, Key, TAG_LEN};

/// The first byte of a keyed frame's bytes (before COBS).
pub const KEYED_MARK: u8 = 0;
/// What a key adds to a frame, bytes: the mark, the sender's end, the tag.
pub const KEYED_OVERHEAD: usize = 2 + TAG_LEN;

/// The longest frame before COBS (postcard bytes and checksum), bytes.
pub const MAX_PAYLOAD: usize = 256;
/// The longest encoded frame, zero delimiter included, bytes.
pub const MAX_ENCODED: usize = MAX_PAYLOAD + MAX_PAYLOAD / 254 + 2;
/// The checksum's length, bytes.
const CRC_LEN: usize = 4;

/// Why a frame could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooLong;

impl core::fmt::Display for TooLong {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "the frame is longer than {MAX_PAYLOAD} bytes")
    }
}

impl core::error::Error for TooLong {}

/// Why received bytes are not a frame. Each is counted by the receiver and the bytes
/// dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Longer than [`MAX_ENCODED`] (or, on a stream, no delimiter within that many bytes).
    TooLong,
    /// Shorter than a checksum, or not valid COBS.
    Framing,
    /// The checksum does not match.
    Checksum,
    /// Another protocol version (the one the frame says).
    Version(u16),
    /// The bytes do not decode as a frame (unknown variant, truncated, trailing bytes).
    Malformed,
    /// A keyed frame, and this side has no key: the peer was given one, this side not.
    Keyed,
    /// An unkeyed frame, and this side has a key: this side was given one, the peer not.
    Unkeyed,
    /// A keyed frame whose tag is wrong: another key, a forgery, a corruption the checksum
    /// missed, or this side's own frame sent back to it.
    Unauthenticated,
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TooLong => write!(f, "frame longer than {MAX_ENCODED} bytes"),
            Self::Framing => f.write_str("bad COBS framing"),
            Self::Checksum => f.write_str("checksum mismatch"),
            Self::Version(v) => write!(f, "protocol version {v}, this side speaks {}", crate::VERSION),
            Self::Malformed => f.write_str("malformed frame"),
            Self::Keyed => f.write_str("a keyed frame, and this side has no key"),
            Self::Unkeyed => f.write_str("an unkeyed frame, and this side requires a key"),
            Self::Unauthenticated => f.write_str("authentication failed (another key, or a forged frame)"),
        }
    }
}

impl core::error::Error for FrameError {}

/// Encodes `frame` into `out`, zero delimiter included; returns the length.
///
/// # Errors
/// [`TooLong`] if the frame does not fit [`MAX_PAYLOAD`] (no frame of this protocol does
/// not).
pub fn encode(frame: &Frame, out: &mut [u8; MAX_ENCODED]) -> Result<usize, TooLong> {
    encode_with(frame, None, out)
}

/// Encodes `frame` into `out` as [`encode`] does, authenticated with `key` if there is one
/// (see the [module's notes](self)); returns the length.
///
/// # Errors
/// [`TooLong`] if the frame does not fit [`MAX_PAYLOAD`] (no frame of this protocol does
/// not, keyed or not).
pub fn encode_with(frame: &Frame, key: Option<&Key>, out: &mut [u8; MAX_ENCODED]) -> Result<usize, TooLong> {
    let mut raw = [0_u8; MAX_PAYLOAD];
    let used = match key {
        None => postcard::to_slice(frame, &mut raw[..MAX_PAYLOAD - CRC_LEN]).map_err(|_| TooLong)?.len(),
        Some(key) => {
            raw[0] = KEYED_MARK;
            raw[1] = key.end() as u8;
            let body = postcard::to_slice(frame, &mut raw[2..MAX_PAYLOAD - CRC_LEN - TAG_LEN])
                .map_err(|_| TooLong)?
                .len();
            let tag = key.tag(&raw[..2 + body]);
            raw[2 + body..2 + body + TAG_LEN].copy_from_slice(&tag);
            2 + body + TAG_LEN
        }
    };
    let crc = crc32fast::hash(&raw[..used]);
    raw[used..used + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
    let encoded =
        cobs::try_encode(&raw[..used + CRC_LEN], &mut out[..MAX_ENCODED - 1]).map_err(|_| TooLong)?;
    out[encoded] = 0;
    Ok(encoded + 1)
}

/// Decodes one encoded frame in place (a datagram, or the bytes of a stream up to a
/// delimiter), with or without its zero delimiter. A keyed frame is
/// [`FrameError::Keyed`].
///
/// # Errors
/// [`FrameError`] saying what is wrong with the bytes.
pub fn decode(bytes: &mut [u8]) -> Result<Frame, FrameError> {
    decode_with(bytes, None)
}

/// Decodes one encoded frame in place as [`decode`] does; with a `key`, only a keyed frame
/// of the other [`End`] whose tag is right: an unkeyed one is [`FrameError::Unkeyed`], a
/// wrong tag (or this side's own end) [`FrameError::Unauthenticated`].
///
/// # Errors
/// [`FrameError`] saying what is wrong with the bytes.
pub fn decode_with(bytes: &mut [u8], key: Option<&Key>) -> Result<Frame, FrameError> {
    let bytes = match bytes.split_last_mut() {
        Some((0, rest)) => rest,
        _ => bytes,
    };
    // (MAX_ENCODED counts the delimiter)
    if bytes.len() >= MAX_ENCODED {
        return Err(FrameError::TooLong);
    }
    let len = cobs::decode_in_place(bytes).map_err(|_| FrameError::Framing)?;
    if len < CRC_LEN {
        return Err(FrameError::Framing);
    }
    let (payload, crc) = bytes[..len].split_at(len - CRC_LEN);
    let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if crc32fast::hash(payload) != crc {
        return Err(FrameError::Checksum);
    }
    let keyed = payload.first() == Some(&KEYED_MARK);
    let payload = match (key, keyed) {
        (None, false) => payload,
        (None, true) => return Err(FrameError::Keyed),
        (Some(_), false) => return Err(FrameError::Unkeyed),
        (Some(key), true) => {
            if payload.len() < KEYED_OVERHEAD {
                return Err(FrameError::Unauthenticated);
            }
            let (signed, tag) = payload.split_at(payload.len() - TAG_LEN);
            if End::from_byte(signed[1]) != Some(key.end().other()) || !key.verify(signed, tag) {
                return Err(FrameError::Unauthenticated);
            }
            &signed[2..]
        }
    };
    // the version first: a peer of another version may lay out its bodies differently
    let (version, _) = postcard::take_from_bytes::<u16>(payload).map_err(|_| FrameError::Malformed)?;
    if version != crate::VERSION {
        return Err(FrameError::Version(version));
    }
    match postcard::take_from_bytes::<Frame>(payload) {
        Ok((frame, [])) => Ok(frame),
        _ => Err(FrameError::Malformed),
    }
}

/// Splits a byte stream at its zero delimiters and decodes each frame, in a fixed buffer
/// (no allocation): bytes go in as they arrive, in any pieces.
#[derive(Clone, Debug)]
pub struct StreamDecoder {
    buffer: [u8; MAX_ENCODED],
    len: usize,
    overflowed: bool,
    key: Option<Key>,
}

impl Default for StreamDecoder {
    fn default() -> Self {
        Self { buffer: [0; MAX_ENCODED], len: 0, overflowed: false, key: None }
    }
}

impl StreamDecoder {
    /// An empty decoder of unkeyed frames.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty decoder that authenticates every frame with `key` (see [`decode_with`]).
    #[must_use]
    pub fn keyed(key: Option<Key>) -> Self {
        Self { key, ..Self::default() }
    }

    /// The key it authenticates with.
    #[must_use]
    pub fn key(&self) -> Option<&Key> {
        self.key.as_ref()
    }

    /// Takes `bytes` and calls `each` with every frame (or error) they complete. A frame
    /// longer than [`MAX_ENCODED`] is reported once as [`FrameError::TooLong`] and skipped
    /// to the next delimiter; empty frames (two zeros in a row) are skipped silently.
    pub fn feed<F: FnMut(Result<Frame, FrameError>)>(&mut self, bytes: &[u8], mut each: F) {
        for &byte in bytes {
            if byte == 0 {
                if self.overflowed {
                    each(Err(FrameError::TooLong));
                } else if self.len > 0 {
                    each(decode_with(&mut self.buffer[..self.len], self.key.as_ref()));
                }
                (self.len, self.overflowed) = (0, false);
            } else if self.len < MAX_ENCODED - 1 {
                self.buffer[self.len] = byte;
                self.len += 1;
            } else {
                self.overflowed = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Body, Heartbeat};
    use crate::Opening as _;

    fn heartbeat(seq: u32) -> Frame {
        Frame {
            version: crate::VERSION,
            conn: 7,
            seq,
            body: Body::Heartbeat(Heartbeat { sent_ns: 5, echo_ns: 0 }),
        }
    }

    #[test]
    fn a_frame_round_trips_and_its_only_zero_is_the_delimiter() {
        let mut out = [0; MAX_ENCODED];
        let len = encode(&heartbeat(3), &mut out).unwrap();
        assert_eq!(out[len - 1], 0);
        assert!(!out[..len - 1].contains(&0));
        assert_eq!(decode(&mut out[..len]), Ok(heartbeat(3)));
    }

    #[test]
    fn every_corruption_is_named() {
        let mut out = [0; MAX_ENCODED];
        let len = encode(&heartbeat(3), &mut out).unwrap();
        let mut flipped = out;
        flipped[3] ^= 0x10;
        assert_eq!(decode(&mut flipped[..len]), Err(FrameError::Checksum));
        assert_eq!(decode(&mut [1, 1, 0]), Err(FrameError::Framing), "shorter than a checksum");
        assert_eq!(decode(&mut [5, 1, 0]), Err(FrameError::Framing), "a code past the end");
        assert_eq!(decode(&mut [1; MAX_ENCODED + 1]), Err(FrameError::TooLong));
        // checksummed correctly, of version 9
        let mut other = heartbeat(0);
        other.version = 9;
        assert_eq!(decode(&mut framed(&postcard::to_allocvec(&other).unwrap())), Err(FrameError::Version(9)));
        // checksummed correctly, this version, a byte too many
        let mut long = postcard::to_allocvec(&heartbeat(0)).unwrap();
        long.push(0xAA);
        assert_eq!(decode(&mut framed(&long)), Err(FrameError::Malformed));
        // checksummed correctly, an unknown body
        let mut unknown = postcard::to_allocvec(&heartbeat(0)).unwrap();
        unknown[3] = 42; // the body's variant index (version, conn and seq take a byte each)
        assert_eq!(decode(&mut framed(&unknown)), Err(FrameError::Malformed));
    }

    #[test]
    fn the_longest_frame_is_the_worst_case_of_cobs_over_the_longest_payload() {
        // 256 non-zero bytes: COBS adds a code byte per 254, then the delimiter
        assert_eq!(cobs::encode_vec(&[7; MAX_PAYLOAD]).len() + 1, MAX_ENCODED);
        assert_eq!(MAX_ENCODED, 259);
    }

    #[test]
    fn a_frame_decodes_with_or_without_its_delimiter_and_an_empty_payload_is_malformed() {
        let mut out = [0; MAX_ENCODED];
        let len = encode(&heartbeat(1), &mut out).unwrap();
        let mut copy = out;
        assert_eq!(decode(&mut copy[..len - 1]), Ok(heartbeat(1)), "no delimiter");
        assert_eq!(decode(&mut out[..len]), Ok(heartbeat(1)), "with it");
        // just a checksum (of nothing): framed correctly, not a frame
        assert_eq!(decode(&mut framed(&[])), Err(FrameError::Malformed));
    }

    #[test]
    fn the_length_limit_is_exact() {
        // MAX_ENCODED counts the delimiter: MAX_ENCODED bytes before it are one too many;
        // MAX_ENCODED − 1 are judged on their content (here: bad COBS or checksum)
        let mut at_limit = [1_u8; MAX_ENCODED];
        assert_eq!(decode(&mut at_limit), Err(FrameError::TooLong));
        let mut below = [1_u8; MAX_ENCODED - 1];
        assert_ne!(decode(&mut below), Err(FrameError::TooLong));
        let mut decoder = StreamDecoder::new();
        let mut seen = Vec::new();
        decoder.feed(&[1; MAX_ENCODED - 1], |r| seen.push(r));
        decoder.feed(&[0], |r| seen.push(r));
        decoder.feed(&[1; MAX_ENCODED], |r| seen.push(r));
        decoder.feed(&[0], |r| seen.push(r));
        assert_ne!(seen[0], Err(FrameError::TooLong), "a buffer's worth is decoded");
        assert_eq!(seen[1], Err(FrameError::TooLong), "one byte more is not");
        let mut empty = 0;
        decoder.feed(&[0, 0, 0], |_| empty += 1);
        assert_eq!(empty, 0, "zeros in a row are no frames");
    }

    #[test]
    fn errors_say_what_is_wrong() {
        assert_eq!(TooLong.to_string(), "the frame is longer than 256 bytes");
        let texts = [
            (FrameError::TooLong, "frame longer than 259 bytes"),
            (FrameError::Framing, "bad COBS framing"),
            (FrameError::Checksum, "checksum mismatch"),
            (FrameError::Version(9), "protocol version 9, this side speaks 6"),
            (FrameError::Malformed, "malformed frame"),
            (FrameError::Keyed, "a keyed frame, and this side has no key"),
            (FrameError::Unkeyed, "an unkeyed frame, and this side requires a key"),
            (FrameError::Unauthenticated, "authentication failed (another key, or a forged frame)"),
        ];
        for (error, text) in texts {
            assert_eq!(error.to_string(), text);
        }
    }

    fn keys() -> (Key, Key) {
        let secret = [0x5A; crate::KEY_LEN];
        (Key::new(&secret, End::Opener), Key::new(&secret, End::Acceptor))
    }

    #[test]
    fn a_keyed_frame_round_trips_between_the_two_ends_only() {
        let (opener, acceptor) = keys();
        let mut out = [0; MAX_ENCODED];
        let plain = encode(&heartbeat(3), &mut out).unwrap();
        let len = encode_with(&heartbeat(3), Some(&opener), &mut out).unwrap();
        assert_eq!(len, plain + KEYED_OVERHEAD, "the mark, the end, the tag");
        assert!(!out[..len - 1].contains(&0));
        let copy = out;
        assert_eq!(decode_with(&mut out[..len], Some(&acceptor)), Ok(heartbeat(3)));
        // sent back to the opener: its own end, refused
        assert_eq!(decode_with(&mut { copy }[..len], Some(&opener)), Err(FrameError::Unauthenticated));
        // another key
        let stranger = Key::new(&[1; crate::KEY_LEN], End::Acceptor);
        assert_eq!(decode_with(&mut { copy }[..len], Some(&stranger)), Err(FrameError::Unauthenticated));
        // one side without a key, either way round: named, not silence
        assert_eq!(decode(&mut { copy }[..len]), Err(FrameError::Keyed));
        encode(&heartbeat(3), &mut out).unwrap();
        assert_eq!(decode_with(&mut out[..plain], Some(&acceptor)), Err(FrameError::Unkeyed));
    }

    /// The multi-axis frames at their longest (every number at its widest varint, every
    /// body carried) fit a keyed frame, and come back as they went.
    #[test]
    fn the_longest_multi_axis_frames_fit_a_keyed_frame() {
        use crate::frame::{AxesDown, AxesHello, AxesUp, WIRE_BODIES};
        let (opener, acceptor) = keys();
        let wide = [f64::MIN_POSITIVE, -f64::MAX, f64::NAN];
        let bodies = [
            AxesHello {
                nonce: u32::MAX,
                axes: 3,
                period_ns: u64::MAX,
                n: u32::MAX,
                b: f64::MAX,
                start: Some(wide),
                timeout_ms: u32::MAX,
                config_len: u16::MAX,
                config_crc: u32::MAX,
            }
            .body(),
            Body::AxesUp(AxesUp {
                tick: u64::MAX,
                sent_ns: u64::MAX,
                u: wide,
                seq: u64::MAX,
                sum: wide,
                sent_at: wide,
            }),
            Body::AxesDown(AxesDown {
                echo_ns: u64::MAX,
                v: wide,
                emitted_before: f64::MAX,
                work_j: -f64::MAX,
                finite: true,
                body_count: WIRE_BODIES as u8,
                bodies: [[f32::MAX; 5]; WIRE_BODIES],
            }),
        ];
        for body in bodies {
            let frame = Frame { version: crate::VERSION, conn: u32::MAX, seq: u32::MAX, body };
            let mut out = [0; MAX_ENCODED];
            let len = encode_with(&frame, Some(&opener), &mut out).unwrap_or_else(|_| panic!("{body:?}"));
            let back = decode_with(&mut out[..len], Some(&acceptor)).unwrap();
            // (NaN is not equal to itself: compare the bytes)
            assert_eq!(format!("{back:?}"), format!("{frame:?}"));
        }
    }

    #[test]
    fn a_keyed_frame_altered_anywhere_with_its_checksum_fixed_is_unauthenticated() {
        let (opener, acceptor) = keys();
        let mut out = [0; MAX_ENCODED];
        let len = encode_with(&heartbeat(9), Some(&opener), &mut out).unwrap();
        let mut raw = out[..len - 1].to_vec();
        let n = cobs::decode_in_place(&mut raw).unwrap();
        raw.truncate(n - CRC_LEN);
        for at in 1..raw.len() {
            for flip in [0x01, 0x80] {
                let mut altered = raw.clone();
                altered[at] ^= flip;
                assert_eq!(
                    decode_with(&mut framed(&altered), Some(&acceptor)),
                    Err(FrameError::Unauthenticated),
                    "byte {at} ^ {flip:#x}"
                );
            }
        }
        assert_eq!(
            decode_with(&mut framed(&raw[..KEYED_OVERHEAD - 1]), Some(&acceptor)),
            Err(FrameError::Unauthenticated)
        );
        assert_eq!(decode_with(&mut framed(&raw), Some(&acceptor)), Ok(heartbeat(9)));
    }

    #[test]
    fn a_keyed_stream_decodes_with_its_key() {
        let (opener, acceptor) = keys();
        let mut out = [0; MAX_ENCODED];
        let len = encode_with(&heartbeat(4), Some(&opener), &mut out).unwrap();
        let mut seen = Vec::new();
        let mut keyed = StreamDecoder::keyed(Some(acceptor));
        assert!(format!("{keyed:?}").contains("Key { end: Acceptor, .. }"), "no secret in Debug");
        keyed.feed(&out[..len], |r| seen.push(r));
        StreamDecoder::new().feed(&out[..len], |r| seen.push(r));
        assert_eq!(seen, vec![Ok(heartbeat(4)), Err(FrameError::Keyed)]);
    }

    /// `payload` with a correct checksum, COBS-encoded.
    fn framed(payload: &[u8]) -> Vec<u8> {
        let mut raw = payload.to_vec();
        raw.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
        cobs::encode_vec(&raw)
    }

    #[test]
    fn a_stream_in_any_pieces_gives_the_same_frames_and_skips_an_overlong_one() {
        let mut stream = [0u8; 3 * MAX_ENCODED + 400];
        let mut at = 0;
        let mut out = [0; MAX_ENCODED];
        for seq in 0..2 {
            let len = encode(&heartbeat(seq), &mut out).unwrap();
            stream[at..at + len].copy_from_slice(&out[..len]);
            at += len;
        }
        // garbage with no delimiter for longer than a frame, then its delimiter
        stream[at..at + 300].fill(0x55);
        at += 300;
        stream[at] = 0;
        at += 1;
        let len = encode(&heartbeat(2), &mut out).unwrap();
        stream[at..at + len].copy_from_slice(&out[..len]);
        at += len;
        for piece in [1, 2, 7, 1000] {
            let mut decoder = StreamDecoder::new();
            let mut seen = [None; 8];
            let mut count = 0;
            for chunk in stream[..at].chunks(piece) {
                decoder.feed(chunk, |r| {
                    seen[count] = Some(r.map(|f| f.seq));
                    count += 1;
                });
            }
            assert_eq!(count, 4, "pieces of {piece}");
            assert_eq!(seen[..4], [Some(Ok(0)), Some(Ok(1)), Some(Err(FrameError::TooLong)), Some(Ok(2))]);
        }
    }
}
