//! A short byte string of fixed capacity that is `Copy` (a frame's text or a chunk of one),
//! on the wire as postcard's bytes: a varint length, then the bytes.

use core::fmt;
use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// At most `N` bytes, held inline.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Bytes<const N: usize> {
    len: usize,
    data: [u8; N],
}

impl<const N: usize> Bytes<N> {
    /// The bytes of `slice`, or `None` if it is longer than `N`.
    #[must_use]
    pub fn new(slice: &[u8]) -> Option<Self> {
        let mut data = [0; N];
        data.get_mut(..slice.len())?.copy_from_slice(slice);
        Some(Self { len: slice.len(), data })
    }

    /// As much of `text` as fits, cut at a character boundary.
    #[must_use]
    pub fn truncated(text: &str) -> Self {
        let mut end = text.len().min(N);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        Self::new(&text.as_bytes()[..end]).unwrap_or_default()
    }

    /// The bytes.
    #[must_use]
    pub fn as_slice(&self) -> &[u8] {
        &self.data[..self.len]
    }

    /// The bytes as text (invalid UTF-8 shown as `?`).
    #[must_use]
    pub fn as_str(&self) -> &str {
        core::str::from_utf8(self.as_slice()).unwrap_or("?")
    }
}

impl<const N: usize> Default for Bytes<N> {
    fn default() -> Self {
        Self { len: 0, data: [0; N] }
    }
}

impl<const N: usize> fmt::Debug for Bytes<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl<const N: usize> Serialize for Bytes<N> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_bytes(self.as_slice())
    }
}

impl<'de, const N: usize> Deserialize<'de> for Bytes<N> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Inline<const N: usize>;
        impl<const N: usize> Visitor<'_> for Inline<N> {
            type Value = Bytes<N>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "at most {N} bytes")
            }
            fn visit_bytes<E: de::Error>(self, bytes: &[u8]) -> Result<Bytes<N>, E> {
                Bytes::new(bytes).ok_or_else(|| E::invalid_length(bytes.len(), &self))
            }
        }
        deserializer.deserialize_bytes(Inline::<N>)
    }
}

#[cfg(test)]
mod tests {
    use super::Bytes;
    use std::format;

    #[test]
    fn bytes_round_trip_and_refuse_what_does_not_fit() {
        let b = Bytes::<4>::new(b"abc").unwrap();
        assert_eq!(b.as_slice(), b"abc");
        let mut out = [0; 8];
        let used = postcard::to_slice(&b, &mut out).unwrap();
        assert_eq!(used, &[3, b'a', b'b', b'c']);
        assert_eq!(postcard::from_bytes::<Bytes<4>>(&[3, b'a', b'b', b'c']), Ok(b));
        assert!(postcard::from_bytes::<Bytes<2>>(&[3, b'a', b'b', b'c']).is_err());
        assert!(Bytes::<2>::new(b"abc").is_none());
        // shown as the text it holds
        assert_eq!(format!("{b:?}"), "\"abc\"");
        assert_eq!(Bytes::<4>::new(&[0xFF]).unwrap().as_str(), "?");
        // cut at a character boundary: "é" is two bytes
        assert_eq!(Bytes::<2>::truncated("aé").as_str(), "a");
        assert_eq!(Bytes::<3>::truncated("aé").as_str(), "aé");
    }
}
