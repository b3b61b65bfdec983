//! Framing: postcard bytes, then their CRC-32 (IEEE, as zlib computes it) in 4
//! little-endian bytes, COBS-encoded and ended by a zero byte. The same bytes go in one
//! UDP datagram or on a byte stream (a serial line), where the zeros delimit the frames.

use crate::frame::Frame;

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
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TooLong => write!(f, "frame longer than {MAX_ENCODED} bytes"),
            Self::Framing => f.write_str("bad COBS framing"),
            Self::Checksum => f.write_str("checksum mismatch"),
            Self::Version(v) => write!(f, "protocol version {v}, this side speaks {}", crate::VERSION),
            Self::Malformed => f.write_str("malformed frame"),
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
    let mut raw = [0_u8; MAX_PAYLOAD];
    let used = postcard::to_slice(frame, &mut raw[..MAX_PAYLOAD - CRC_LEN]).map_err(|_| TooLong)?.len();
    let crc = crc32fast::hash(&raw[..used]);
    raw[used..used + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
    let encoded =
        cobs::try_encode(&raw[..used + CRC_LEN], &mut out[..MAX_ENCODED - 1]).map_err(|_| TooLong)?;
    out[encoded] = 0;
    Ok(encoded + 1)
}

/// Decodes one encoded frame in place (a datagram, or the bytes of a stream up to a
/// delimiter), with or without its zero delimiter.
///
/// # Errors
/// [`FrameError`] saying what is wrong with the bytes.
pub fn decode(bytes: &mut [u8]) -> Result<Frame, FrameError> {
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
}

impl Default for StreamDecoder {
    fn default() -> Self {
        Self { buffer: [0; MAX_ENCODED], len: 0, overflowed: false }
    }
}

impl StreamDecoder {
    /// An empty decoder.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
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
                    each(decode(&mut self.buffer[..self.len]));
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
            (FrameError::Version(3), "protocol version 3, this side speaks 2"),
            (FrameError::Malformed, "malformed frame"),
        ];
        for (error, text) in texts {
            assert_eq!(error.to_string(), text);
        }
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
