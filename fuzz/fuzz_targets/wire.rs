//! `haptic_lab::fuzzing::wire` on arbitrary bytes: decoding, re-encoding and a device's
//! receive path must return, never panic, and leave the motor off.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| haptic_lab::fuzzing::wire(data));
