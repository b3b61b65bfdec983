//! What opens a connection: a one-axis [`Hello`] or a multi-axis [`AxesHello`], alike to the
//! handshake (repeated behind its configuration until answered, echoed by nonce) and to the
//! gathering of its configuration ([`ConfigBuffer::complete`](crate::ConfigBuffer::complete)).

use crate::frame::{AxesHello, Body, Hello};

/// A hello of either kind.
pub trait Opening: Copy {
    /// The nonce its answer echoes.
    fn nonce(&self) -> u32;
    /// The length and CRC-32 of the configuration it names.
    fn config(&self) -> (u16, u32);
    /// It, naming a configuration of `len` bytes with checksum `crc`.
    #[must_use]
    fn with_config(self, len: u16, crc: u32) -> Self;
    /// It without a start (a one-axis hello's position, a multi-axis one's port): a probe,
    /// which a VE that would take the hello refuses as `Invalid { position }`.
    #[must_use]
    fn probe(self) -> Self;
    /// It as a frame's body.
    fn body(self) -> Body;
}

/// [`Opening`] for a hello type whose start is the field `$start` and whose body is `$body`.
macro_rules! opening {
    ($hello:ident, $start:ident, $body:ident) => {
        impl Opening for $hello {
            fn nonce(&self) -> u32 {
                self.nonce
            }
            fn config(&self) -> (u16, u32) {
                (self.config_len, self.config_crc)
            }
            fn with_config(self, config_len: u16, config_crc: u32) -> Self {
                Self { config_len, config_crc, ..self }
            }
            fn probe(self) -> Self {
                Self { $start: None, ..self }
            }
            fn body(self) -> Body {
                Body::$body(self)
            }
        }
    };
}

opening!(Hello, position_rad, Hello);
opening!(AxesHello, start, AxesHello);
