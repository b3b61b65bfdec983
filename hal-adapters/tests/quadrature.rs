//! The polled quadrature decoder, pin transaction by pin transaction.

use embedded_hal_mock::eh1::digital::{Mock, State, State::High, State::Low, Transaction as T};
use embedded_hal_mock::eh1::MockError;
use haptic_hal::encoder::{Error as _, ErrorKind};
use haptic_hal::Encoder;
use haptic_hal_adapters::quadrature::{QuadratureEncoder, QuadratureError};

/// The Gray sequence counting up (A leads B).
const FORWARD: [(State, State); 4] = [(Low, Low), (High, Low), (High, High), (Low, High)];

/// Pins that read `states` in turn (the first read is the constructor's).
fn pins(states: &[(State, State)]) -> (Mock, Mock) {
    let a: Vec<T> = states.iter().map(|&(a, _)| T::get(a)).collect();
    let b: Vec<T> = states.iter().map(|&(_, b)| T::get(b)).collect();
    (Mock::new(&a), Mock::new(&b))
}

#[test]
fn every_transition_counts_up_forward_and_down_backward() {
    for start in 0..4 {
        // forward: start, start+1, ..., around the cycle twice
        let forward: Vec<_> = (0..9).map(|k| FORWARD[(start + k) % 4]).collect();
        let (mut a, mut b) = pins(&forward);
        let mut encoder = QuadratureEncoder::new(a.clone(), b.clone(), 400).unwrap();
        for expected in 1..=8 {
            assert_eq!(encoder.read_counts().unwrap(), expected, "forward from {start}");
        }
        a.done();
        b.done();
        // backward
        let backward: Vec<_> = (0..9).map(|k| FORWARD[(start + 4 * 3 - k) % 4]).collect();
        let (mut a, mut b) = pins(&backward);
        let mut encoder = QuadratureEncoder::new(a.clone(), b.clone(), 400).unwrap();
        for expected in 1..=8 {
            assert_eq!(encoder.read_counts().unwrap(), -expected, "backward from {start}");
        }
        assert_eq!(encoder.illegal_transitions(), 0);
        a.done();
        b.done();
    }
}

#[test]
fn no_change_no_count() {
    let (mut a, mut b) = pins(&[(High, Low), (High, Low), (High, Low)]);
    let mut encoder = QuadratureEncoder::new(a.clone(), b.clone(), 400).unwrap();
    assert_eq!(encoder.read_counts().unwrap(), 0);
    assert_eq!(encoder.read_counts().unwrap(), 0);
    a.done();
    b.done();
}

#[test]
fn an_illegal_transition_is_an_error_and_is_counted() {
    // 00 → 11: both channels changed
    let (mut a, mut b) = pins(&[(Low, Low), (High, High), (Low, High)]);
    let mut encoder = QuadratureEncoder::new(a.clone(), b.clone(), 400).unwrap();
    let error = encoder.read_counts().unwrap_err();
    assert_eq!(error, QuadratureError::IllegalTransition);
    assert_eq!(error.kind(), ErrorKind::IllegalTransition);
    assert_eq!(encoder.illegal_transitions(), 1);
    // decoding resumes from the new state: 11 → 01 is one step forward
    assert_eq!(encoder.read_counts().unwrap(), 1);
    a.done();
    b.done();
}

#[test]
fn the_index_zeroes_the_count_on_its_rising_edge() {
    let (mut a, mut b) = pins(&[(Low, Low), (High, Low), (High, High), (Low, High), (Low, Low)]);
    let mut index = Mock::new(&[T::get(Low), T::get(Low), T::get(High), T::get(High), T::get(Low)]);
    let mut encoder = QuadratureEncoder::with_index(a.clone(), b.clone(), index.clone(), 400).unwrap();
    assert_eq!(encoder.read_counts().unwrap(), 1);
    assert_eq!(encoder.read_counts().unwrap(), 0, "rising edge: zeroed");
    assert_eq!(encoder.read_counts().unwrap(), 1, "still high: no second zeroing");
    assert_eq!(encoder.read_counts().unwrap(), 2);
    a.done();
    b.done();
    index.done();
}

#[test]
fn a_pin_error_propagates_as_not_responding() {
    let error = MockError::Io(std::io::ErrorKind::NotConnected);
    let mut a = Mock::new(&[T::get(Low), T::get(High)]);
    let mut b = Mock::new(&[T::get(Low), T::get(Low).with_error(error.clone())]);
    let mut encoder = QuadratureEncoder::new(a.clone(), b.clone(), 400).unwrap();
    let failure = encoder.read_counts().unwrap_err();
    assert_eq!(failure, QuadratureError::PinB(error));
    assert_eq!(failure.kind(), ErrorKind::NotResponding);
    assert!(std::error::Error::source(&failure).is_some());
    assert_eq!(failure.to_string(), "quadrature channel B pin failed");
    a.done();
    b.done();
}

#[test]
fn angle_follows_counts_per_rev() {
    let (mut a, mut b) = pins(&[(Low, Low), (High, Low)]);
    let mut encoder = QuadratureEncoder::new(a.clone(), b.clone(), 400).unwrap();
    let angle = encoder.read_angle().unwrap();
    assert!((angle.0 - std::f64::consts::TAU / 400.0).abs() < 1e-15);
    a.done();
    b.done();
}
