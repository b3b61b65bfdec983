//! The hardware-counter encoder: wrap-around in both directions.

use haptic_hal::encoder::{Error as _, ErrorKind};
use haptic_hal::Encoder;
use haptic_hal_adapters::counter::{CounterEncoder, QuadratureCounter};

struct Timer {
    reads: Vec<Result<u32, &'static str>>,
    bits: u32,
}

impl QuadratureCounter for Timer {
    type Error = &'static str;
    fn count(&mut self) -> Result<u32, Self::Error> {
        self.reads.remove(0)
    }
    fn width_bits(&self) -> u32 {
        self.bits
    }
}

#[test]
fn a_16_bit_counter_unwraps_both_ways() {
    let reads = [65_530, 4, 65_000, 65_530, 100].map(Ok).to_vec();
    let mut encoder = CounterEncoder::new(Timer { reads, bits: 16 }, 4_000).unwrap();
    assert_eq!(encoder.read_counts().unwrap(), 10); // forward through the wrap
    assert_eq!(encoder.read_counts().unwrap(), 10 - 540); // backward through the wrap
    assert_eq!(encoder.read_counts().unwrap(), 0); // 65 000 → 65 530: +530
    assert_eq!(encoder.read_counts().unwrap(), 106); // forward through the wrap again
}

#[test]
fn a_32_bit_counter_unwraps() {
    let reads = [u32::MAX - 1, 3].map(Ok).to_vec();
    let mut encoder = CounterEncoder::new(Timer { reads, bits: 32 }, 4_000).unwrap();
    assert_eq!(encoder.read_counts().unwrap(), 5);
}

#[test]
fn a_counter_error_is_not_responding() {
    let reads = vec![Ok(0), Err("bus fault")];
    let mut encoder = CounterEncoder::new(Timer { reads, bits: 16 }, 4_000).unwrap();
    assert_eq!(encoder.read_counts().unwrap_err().kind(), ErrorKind::NotResponding);
}
