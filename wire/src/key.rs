//! Keyed frames: a secret both ends share authenticates every frame with HMAC-SHA-256,
//! truncated to [`TAG_LEN`] bytes, over the frame's bytes (see [`crate::codec`] for where the
//! tag goes and `docs/wire-protocol.md` for the threat model).
//!
//! A [`Key`] is the secret and the [`End`] of the connection this side is: the tag covers
//! the sender's end, so a frame reflected back to its sender (its own heartbeat, say) fails
//! authentication. The secret never appears in [`Debug`](core::fmt::Debug) output.

use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

/// A key's length, bytes (256 bits, HMAC-SHA-256's block-size-friendly choice).
pub const KEY_LEN: usize = 32;
/// The tag's length on the wire, bytes: HMAC-SHA-256 truncated to 128 bits (RFC 2104 §5
/// allows truncation to half the output; a forger's chance per frame is 2⁻¹²⁸).
pub const TAG_LEN: usize = 16;

/// Which end of a connection a side is: the tag says who sent the frame, so that one end's
/// frames are never taken by that same end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The side that sends the hello (a host to its device, a haptic side to its VE).
    Opener = 1,
    /// The side that answers it (a device, a VE server).
    Acceptor = 2,
}

impl End {
    /// The other end.
    #[must_use]
    pub fn other(self) -> Self {
        match self {
            Self::Opener => Self::Acceptor,
            Self::Acceptor => Self::Opener,
        }
    }

    /// The end a byte on the wire names.
    pub(crate) fn from_byte(byte: u8) -> Option<Self> {
        match byte {
            1 => Some(Self::Opener),
            2 => Some(Self::Acceptor),
            _ => None,
        }
    }
}

/// Why a key's text is not a key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyError {
    /// Not `2 × KEY_LEN` hex digits (the length found, whitespace excluded).
    Length(usize),
    /// A character that is not a hex digit.
    NotHex,
}

impl core::fmt::Display for KeyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Length(n) => write!(f, "{n} hex digits, a key is {} ({KEY_LEN} bytes)", 2 * KEY_LEN),
            Self::NotHex => f.write_str("not hex digits (a key is 64 of 0-9, a-f)"),
        }
    }
}

impl core::error::Error for KeyError {}

/// A shared secret and this side's end of the connection: what keyed encoding and decoding
/// need. Keeps HMAC's keyed state (the key's inner and outer blocks already hashed), so a
/// frame costs two SHA-256 compressions plus its bytes'.
#[derive(Clone)]
pub struct Key {
    mac: Hmac<Sha256>,
    end: End,
}

impl core::fmt::Debug for Key {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        // never the secret
        f.debug_struct("Key").field("end", &self.end).finish_non_exhaustive()
    }
}

impl Key {
    /// The key `secret` for the side at `end`.
    #[must_use]
    pub fn new(secret: &[u8; KEY_LEN], end: End) -> Self {
        #[allow(clippy::expect_used)]
        let mac = <Hmac<Sha256> as KeyInit>::new_from_slice(secret).expect("HMAC takes keys of any length");
        Self { mac, end }
    }

    /// The key written as `2 × KEY_LEN` hex digits (either case; whitespace around and
    /// between them ignored, so a file's final newline is fine), for the side at `end`.
    ///
    /// # Errors
    /// [`KeyError`] saying what is wrong, never quoting the text.
    pub fn from_hex(text: &[u8], end: End) -> Result<Self, KeyError> {
        let mut secret = [0_u8; KEY_LEN];
        let mut digits = 0_usize;
        for &c in text {
            if c.is_ascii_whitespace() {
                continue;
            }
            let value = match c {
                b'0'..=b'9' => c - b'0',
                b'a'..=b'f' => c - b'a' + 10,
                b'A'..=b'F' => c - b'A' + 10,
                _ => return Err(KeyError::NotHex),
            };
            if digits < 2 * KEY_LEN {
                secret[digits / 2] |= value << if digits.is_multiple_of(2) { 4 } else { 0 };
            }
            digits += 1;
        }
        if digits != 2 * KEY_LEN {
            return Err(KeyError::Length(digits));
        }
        let key = Self::new(&secret, end);
        secret.fill(0);
        Ok(key)
    }

    /// This side's end.
    #[must_use]
    pub fn end(&self) -> End {
        self.end
    }

    /// The tag of `bytes` (what [`codec::encode_with`](crate::codec::encode_with) appends to
    /// a frame's bytes).
    #[must_use]
    pub fn tag(&self, bytes: &[u8]) -> [u8; TAG_LEN] {
        let mut mac = self.mac.clone();
        mac.update(bytes);
        let full = mac.finalize().into_bytes();
        let mut tag = [0; TAG_LEN];
        tag.copy_from_slice(&full[..TAG_LEN]);
        tag
    }

    /// Whether `tag` is the tag of `bytes` (compared in constant time).
    pub(crate) fn verify(&self, bytes: &[u8], tag: &[u8]) -> bool {
        let mut mac = self.mac.clone();
        mac.update(bytes);
        mac.verify_truncated_left(tag).is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEX: &str = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";

    #[test]
    fn a_key_is_64_hex_digits_and_its_debug_hides_it() {
        let key = Key::from_hex(format!("  {}\n", HEX.to_uppercase()).as_bytes(), End::Opener).unwrap();
        let mut secret = [0; KEY_LEN];
        for (i, b) in secret.iter_mut().enumerate() {
            *b = i as u8;
        }
        assert_eq!(key.tag(b"abc"), Key::new(&secret, End::Acceptor).tag(b"abc"), "same secret, same tag");
        assert_ne!(key.tag(b"abc"), Key::new(&[9; KEY_LEN], End::Opener).tag(b"abc"));
        assert_eq!(format!("{key:?}"), "Key { end: Opener, .. }");
        assert_eq!(Key::from_hex(&HEX.as_bytes()[2..], End::Opener).unwrap_err(), KeyError::Length(62));
        assert_eq!(Key::from_hex(b"", End::Opener).unwrap_err(), KeyError::Length(0));
        assert_eq!(
            Key::from_hex(format!("{HEX}00").as_bytes(), End::Opener).unwrap_err(),
            KeyError::Length(66)
        );
        assert_eq!(
            Key::from_hex(HEX.replace('a', "g").as_bytes(), End::Opener).unwrap_err(),
            KeyError::NotHex
        );
        assert_eq!(KeyError::Length(3).to_string(), "3 hex digits, a key is 64 (32 bytes)");
    }

    #[test]
    fn the_tag_is_hmac_sha256_truncated() {
        // RFC 4231 test case 2: key "Jefe", data "what do ya want for nothing?"
        let mac = <Hmac<Sha256> as KeyInit>::new_from_slice(b"Jefe").unwrap();
        let key = Key { mac, end: End::Opener };
        let tag = key.tag(b"what do ya want for nothing?");
        assert_eq!(
            tag,
            [0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e, 0x6a, 0x04, 0x24, 0x26, 0x08, 0x95, 0x75, 0xc7]
        );
        assert!(key.verify(b"what do ya want for nothing?", &tag));
        assert!(!key.verify(b"what do ya want for nothing!", &tag));
        assert_eq!(
            (End::Opener.other(), End::from_byte(2), End::from_byte(0)),
            (End::Acceptor, Some(End::Acceptor), None)
        );
    }
}
