//! What the fuzz targets (`fuzz/`) feed, one entry per parser of outside input: the TOML
//! scenario, a recording's bytes, and a sweep axis. Each entry must return whatever the
//! bytes are; a panic is the bug the fuzzer looks for. The inputs it found are replayed by
//! the regression tests on stable (`cli/tests/fuzz_regressions.rs`).

/// A scenario file: parsed, and if it parses, validated and built as a run would be.
pub fn scenario_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(scenario) = crate::scenario_file::parse_scenario(text, "fuzz.toml".into()) {
        let _ = scenario.resolve();
    }
}

/// A recording: opened, inspected, audited, and judged again, as `haptic inspect` does.
pub fn recording(data: &[u8]) {
    if let Ok(recording) = haptic_logger::read::Recording::from_bytes("fuzz.mcap", data) {
        let _ = recording.inspect();
        let _ = crate::judge::judge(&recording);
    }
}

/// A sweep axis, `X` or `LO:HI:COUNT`, by each of its parsers.
pub fn axis(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = crate::axis::parse("b", text);
    let _ = crate::axis::parse_log("frequencies", text);
    let _ = crate::axis::parse_integers("n", text);
}

/// Bytes off a wire: decoded as a datagram and as a stream cut in two at a point the bytes
/// choose; every frame decoded must encode again, and is handed to a device's receive path
/// (on connection of the first frame), which then runs a few control steps.
pub fn wire(data: &[u8]) {
    use haptic_wire::{codec, Frame, StreamDecoder, Transport};
    let mut frames = Vec::new();
    let _ = codec::decode(&mut data.to_vec()).map(|f| frames.push(f));
    let cut = data.first().map_or(0, |&b| usize::from(b) % (data.len() + 1));
    let mut decoder = StreamDecoder::new();
    for piece in [&data[..cut], &data[cut..]] {
        decoder.feed(piece, |r| frames.extend(r.ok()));
    }
    for frame in &frames {
        let mut out = [0; haptic_wire::MAX_ENCODED];
        assert!(codec::encode(frame, &mut out).is_ok(), "a decoded frame encodes again: {frame:?}");
    }
    /// The frames, once, then nothing; whatever the device sends is dropped.
    struct Replay(Vec<Frame>);
    impl Transport for Replay {
        fn send(&mut self, _frame: &[u8]) -> bool {
            true
        }
        fn poll<F: FnMut(Result<Frame, haptic_wire::FrameError>)>(&mut self, each: F) {
            self.0.drain(..).map(Ok).for_each(each);
        }
    }
    let conn = frames.first().map_or(1, |f| f.conn);
    let hello = haptic_wire::Hello {
        nonce: 1,
        scheme: haptic_driver::scheme::SchemeKind::Wave,
        period_ns: 1_000_000,
        n: 5,
        b: 1.5,
        damping_nms_per_rad: 0.0,
        tuning: haptic_wire::Tuning::DEFAULT,
        downsample: haptic_wire::Downsample::Mean,
        velocity: haptic_wire::Velocity::Backward,
        position_rad: None,
        ticks: 20,
        timeout_ms: 5,
        telemetry_every: 1,
        velocity_limit_rad_s: 100.0,
        config_len: 0,
        config_crc: 0,
    };
    let Ok(scheme) = haptic_remote::scheme_config(&hello) else { return };
    struct Device(haptic_wire::Hello, u32, Replay);
    impl haptic_driver::scheme::SchemeVisitor for Device {
        type Output = ();
        fn visit<H, V>(mut self, haptic: H, _ve: V)
        where
            H: haptic_driver::scheme::HapticHalf + Send,
            H::Up: Send,
            H::Down: Send,
            V: haptic_driver::scheme::VeHalf<Up = H::Up, Down = H::Down> + Send,
        {
            let clock = haptic_hal::VirtualClock::new();
            let mut handle = haptic_sim::SimHandle::builder().build(&clock);
            let mut core = haptic_remote::DeviceCore::new(haptic, self.0, self.1);
            let mut result = core.begin(&mut handle, &mut self.2, 0);
            for tick in 0..30_u64 {
                clock.set_ns(tick * 1_000_000);
                match result.and_then(|()| core.step(&mut handle, &mut self.2, tick * 1_000_000, 0)) {
                    Ok(true) => result = Ok(()),
                    Ok(false) => break,
                    Err(e) => {
                        result = Err(e);
                        break;
                    }
                }
            }
            let _ = core.end(&mut handle, &mut self.2, result);
            assert!(!handle.is_enabled(), "the motor is off whatever arrived");
        }
    }
    scheme.build(haptic_ve::VirtualWall::paper(), Device(hello, conn, Replay(frames)));
}
