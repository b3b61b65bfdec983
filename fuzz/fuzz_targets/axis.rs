//! `haptic_lab::fuzzing::axis` on arbitrary bytes: it must return, never panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| haptic_lab::fuzzing::axis(data));
