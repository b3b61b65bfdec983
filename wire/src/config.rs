//! The VE's configuration, sent by the haptic side ahead of its hello in [`Config`] chunks:
//! what the VE renders (the environment and its parameters, its integration, drift
//! compensation, faults to inject) as the text of a scenario file's VE part (TOML). The
//! hello says its length and CRC-32; a VE takes the hello once it holds every chunk of the
//! configuration the hello names, and renders it or refuses it ([`Refusal::Config`]).
//!
//! [`Refusal::Config`]: haptic_driver::link::Refusal::Config

pub use crate::frame::{Config, CONFIG_CHUNK};
use crate::opening::Opening;
use haptic_driver::link::Bytes;

/// The longest configuration, bytes.
pub const MAX_CONFIG: usize = 4096;

/// The CRC-32 of a configuration (IEEE, as zlib computes it), for the hello's `config_crc`.
#[must_use]
pub fn checksum(config: &[u8]) -> u32 {
    crc32fast::hash(config)
}

/// The chunks that carry `config` for the hello with `nonce` (none for an empty one).
/// `None` if it is longer than [`MAX_CONFIG`].
pub fn chunks(config: &[u8], nonce: u32) -> Option<impl Iterator<Item = Config> + '_> {
    let total = u16::try_from(config.len()).ok().filter(|&t| usize::from(t) <= MAX_CONFIG)?;
    Some(config.chunks(CONFIG_CHUNK).enumerate().map(move |(i, bytes)| Config {
        nonce,
        offset: (i * CONFIG_CHUNK) as u16,
        total,
        bytes: Bytes::new(bytes).unwrap_or_default(),
    }))
}

/// A configuration gathered from its chunks, in a fixed buffer (no allocation).
#[derive(Clone, Debug)]
pub struct ConfigBuffer {
    nonce: u32,
    total: u16,
    /// Bit `i`: chunk `i` has arrived.
    received: u32,
    data: [u8; MAX_CONFIG],
}

impl Default for ConfigBuffer {
    fn default() -> Self {
        Self { nonce: 0, total: 0, received: 0, data: [0; MAX_CONFIG] }
    }
}

impl ConfigBuffer {
    /// Takes a chunk; one of another hello (nonce) or length starts the buffer anew. A chunk
    /// that does not fit the configuration it claims to belong to is ignored.
    pub fn take(&mut self, chunk: &Config) {
        let (offset, total, len) =
            (usize::from(chunk.offset), usize::from(chunk.total), chunk.bytes.as_slice().len());
        let index = offset / CONFIG_CHUNK;
        let full = offset % CONFIG_CHUNK == 0
            && total <= MAX_CONFIG
            && offset + len <= total
            && (len == CONFIG_CHUNK || offset + len == total);
        if !full {
            return;
        }
        if (chunk.nonce, chunk.total) != (self.nonce, self.total) {
            (self.nonce, self.total, self.received) = (chunk.nonce, chunk.total, 0);
        }
        self.data[offset..offset + len].copy_from_slice(chunk.bytes.as_slice());
        self.received |= 1 << index;
    }

    /// The configuration `hello` names, once every chunk of it has arrived and its checksum
    /// matches (an empty one at once); `None` until then.
    #[must_use]
    pub fn complete<O: Opening>(&self, hello: &O) -> Option<&[u8]> {
        let (len, crc) = hello.config();
        if len == 0 {
            return Some(&[]);
        }
        let total = usize::from(len);
        let chunks = total.div_ceil(CONFIG_CHUNK);
        let all = if chunks >= 32 { u32::MAX } else { (1 << chunks) - 1 };
        let ours = (self.nonce, self.total) == (hello.nonce(), len);
        let config = self.data.get(..total)?;
        (ours && self.received & all == all && checksum(config) == crc).then_some(config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Hello;
    use crate::frame::{Downsample, Velocity};
    use haptic_driver::link::Bytes;
    use haptic_driver::scheme::SchemeKind;

    fn hello(config: &[u8]) -> Hello {
        Hello {
            nonce: 5,
            scheme: SchemeKind::Wave,
            period_ns: 1_000_000,
            n: 50,
            b: 1.5,
            damping_nms_per_rad: 0.0,
            tuning: crate::Tuning::DEFAULT,
            downsample: Downsample::Mean,
            velocity: Velocity::Backward,
            position_rad: None,
            ticks: 0,
            timeout_ms: 500,
            telemetry_every: 0,
            velocity_limit_rad_s: f64::INFINITY,
            config_len: config.len() as u16,
            config_crc: checksum(config),
        }
    }

    #[test]
    fn a_configuration_is_complete_once_every_chunk_has_arrived_in_any_order() {
        let config: std::vec::Vec<u8> = (0..500_u32).map(|i| b'a' + (i % 26) as u8).collect();
        let mut parts: std::vec::Vec<Config> = chunks(&config, 5).unwrap().collect();
        assert_eq!(parts.len(), 3);
        parts.reverse();
        let mut buffer = ConfigBuffer::default();
        let h = hello(&config);
        for (i, part) in parts.iter().enumerate() {
            assert_eq!(buffer.complete(&h), None, "{i} of 3");
            buffer.take(part);
        }
        assert_eq!(buffer.complete(&h), Some(&config[..]));
        // another hello's chunks start anew; a wrong checksum is never complete
        buffer.take(&Config { nonce: 6, ..parts[0] });
        assert_eq!(buffer.complete(&h), None);
        assert_eq!(buffer.complete(&Hello { config_crc: 1, ..h }), None);
        assert_eq!(buffer.complete(&hello(b"")), Some(&b""[..]));
    }

    #[test]
    fn a_chunk_that_breaks_any_rule_leaves_a_complete_configuration_as_it_was() {
        let config = [b'c'; 200];
        let h = Hello { nonce: 5, ..hello(&config) };
        let mut buffer = ConfigBuffer::default();
        chunks(&config, 5).unwrap().for_each(|part| buffer.take(&part));
        assert_eq!(buffer.complete(&h), Some(&config[..]));
        let full = Bytes::new(&[b'Z'; CONFIG_CHUNK]).unwrap();
        for bad in [
            // not at a chunk's place (else it would fit)
            Config { nonce: 5, offset: 1, total: 200, bytes: full },
            // past the configuration's end (at a chunk's place, full length)
            Config { nonce: 5, offset: 192, total: 200, bytes: full },
        ] {
            buffer.take(&bad);
            assert_eq!(buffer.complete(&h), Some(&config[..]), "{bad:?}");
        }
    }

    #[test]
    fn a_new_hellos_configuration_needs_every_chunk_again_whatever_the_buffer_still_holds() {
        let config = [b'c'; 400];
        let mut buffer = ConfigBuffer::default();
        chunks(&config, 5).unwrap().for_each(|part| buffer.take(&part));
        // the same text for a new hello, its last chunk not arrived: the old bytes are there,
        // but they are not this hello's
        chunks(&config, 6).unwrap().take(2).for_each(|part| buffer.take(&part));
        let h = Hello { nonce: 6, ..hello(&config) };
        assert_eq!(buffer.complete(&h), None);
        chunks(&config, 6).unwrap().skip(2).for_each(|part| buffer.take(&part));
        assert_eq!(buffer.complete(&h), Some(&config[..]));
    }

    #[test]
    fn chunks_that_do_not_fit_their_configuration_are_ignored() {
        let mut buffer = ConfigBuffer::default();
        let h = hello(b"xyz");
        let part = chunks(b"xyz", 5).unwrap().next().unwrap();
        for bad in [
            Config { offset: 1, ..part },
            Config { total: 2, ..part },
            Config { offset: 192, ..part },
            Config { total: 5000, ..part },
        ] {
            buffer.take(&bad);
            assert_eq!(buffer.complete(&h), None, "{bad:?}");
        }
        buffer.take(&part);
        assert_eq!(buffer.complete(&h), Some(&b"xyz"[..]));
        assert!(chunks(&[0; MAX_CONFIG + 1], 1).is_none());
    }
}
