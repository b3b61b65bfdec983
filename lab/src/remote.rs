//! The halves in other processes: a run whose VE answers over a wire (`run --ve-at`), and a
//! run on a device at the other end of one (`run --backend udp:|serial:`).

use crate::reference::{AgainstReference, Feed, StoredReference};
use crate::run_report::RunReport;
use crate::scenario::Resolved;
use crate::simulate::{realtime_runner, summarize, summarize_against, Faulted};
use crate::visit::{self, Halves, Haptic, ScenarioVisitor, Ve};
use haptic_analysis::summary::SummarySink;
use haptic_driver::link::IdealLink;
use haptic_driver::runner::RunError;
use haptic_driver::telemetry::TelemetrySink;
use haptic_hal::clock::MonotonicClock;
use haptic_remote::{DeviceHost, RemoteVe};
use haptic_transport::{SerialTransport, UdpTransport};
use haptic_wire::{End, FrameError, Hello, Key, Transport};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Where the other half is: `udp:ADDR` or `serial:PATH`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Peer {
    /// A UDP socket address.
    Udp(std::net::SocketAddr),
    /// A serial port's path.
    Serial(String),
}

impl std::str::FromStr for Peer {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once(':') {
            Some(("udp", address)) => address
                .parse()
                .map(Self::Udp)
                .map_err(|_| format!("`{address}` is not a socket address (IP:PORT)")),
            Some(("serial", path)) if !path.is_empty() => Ok(Self::Serial(path.to_owned())),
            _ => Err(format!("`{s}` is not udp:IP:PORT or serial:PATH")),
        }
    }
}

impl std::fmt::Display for Peer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Udp(address) => write!(f, "udp:{address}"),
            Self::Serial(path) => write!(f, "serial:{path}"),
        }
    }
}

/// Either transport, chosen at run time (the control step still dispatches statically
/// within each arm).
#[derive(Debug)]
pub enum AnyTransport {
    /// UDP.
    Udp(UdpTransport),
    /// A serial line.
    Serial(SerialTransport),
}

/// The serial lines' bit rate (a pseudo-terminal ignores it).
pub const BAUD: u32 = 921_600;

impl AnyTransport {
    /// A transport to `peer`.
    ///
    /// # Errors
    /// One line saying why it cannot be opened.
    pub fn open(peer: &Peer) -> Result<Self, String> {
        match peer {
            Peer::Udp(address) => UdpTransport::connect(*address)
                .map(Self::Udp)
                .map_err(|e| format!("cannot open a UDP socket to {address}: {e}")),
            Peer::Serial(path) => SerialTransport::open(path, BAUD)
                .map(Self::Serial)
                .map_err(|e| format!("cannot open serial port {path}: {e}")),
        }
    }

    /// A transport to `peer` that authenticates every frame with `key`, if one is given.
    ///
    /// # Errors
    /// One line saying why it cannot be opened.
    pub fn open_keyed(peer: &Peer, key: Option<Key>) -> Result<Self, String> {
        let mut transport = Self::open(peer)?;
        transport.set_key(key);
        Ok(transport)
    }

    /// Authenticates every frame with `key` from now on (`None`: unkeyed).
    pub fn set_key(&mut self, key: Option<Key>) {
        match self {
            Self::Udp(t) => t.set_key(key),
            Self::Serial(t) => t.set_key(key),
        }
    }
}

/// What a frame keyed on one end only means, for the side that received it: `None` for
/// any other error.
#[must_use]
pub fn keying_mismatch(error: FrameError) -> Option<&'static str> {
    match error {
        FrameError::Keyed => Some(
            "the peer sends keyed frames and this side has no key: give both ends the same --key-file",
        ),
        FrameError::Unkeyed => Some(
            "the peer sends unkeyed frames and this side has a key (--key-file): give both ends the same key, or neither one",
        ),
        _ => None,
    }
}

/// Says once per process, on stderr, that the peer's frames are keyed and this side's not
/// (or the reverse), when `result` says so.
fn warn_keying(result: &Result<haptic_wire::Frame, FrameError>) {
    static SAID: AtomicBool = AtomicBool::new(false);
    if let Some(text) = result.as_ref().err().and_then(|&e| keying_mismatch(e)) {
        if !SAID.swap(true, Ordering::Relaxed) {
            eprintln!("error: {text}");
        }
    }
}

/// A fresh random `u32` from the operating system, never 0.
fn random_nonzero() -> u32 {
    // the OS's generator does not fail on a running Linux; if it did, the clock and the
    // process id (guessable, as the ids were before) are better than no connection
    getrandom::u32().unwrap_or_else(|_| clock_nonce()).max(1)
}

/// A connection id for a connection this side accepts: random (from the operating
/// system), never 0, so that no one can guess the next one from the last.
#[must_use]
pub fn connection_id() -> u32 {
    random_nonzero()
}

/// The key in the file at `path` for the side at `end`: 64 hex digits (32 bytes;
/// whitespace ignored), e.g. made by `openssl rand -hex 32 > link.key`. The file's content
/// is never quoted.
///
/// # Errors
/// One line naming the file and what is wrong with it (unreadable, not a key).
pub fn read_key(path: &std::path::Path, end: End) -> Result<Key, String> {
    let text = std::fs::read(path).map_err(|e| format!("cannot read key file {}: {e}", path.display()))?;
    Key::from_hex(&text, end).map_err(|e| format!("key file {} is not a key: {e}", path.display()))
}

impl AnyTransport {
    /// Datagrams dropped for coming from another address than the peer (UDP).
    #[must_use]
    pub fn foreign(&self) -> u64 {
        match self {
            Self::Udp(t) => t.foreign(),
            Self::Serial(_) => 0,
        }
    }
}

impl Transport for AnyTransport {
    fn send(&mut self, frame: &[u8]) -> bool {
        match self {
            Self::Udp(t) => t.send(frame),
            Self::Serial(t) => t.send(frame),
        }
    }
    fn poll<F: FnMut(Result<haptic_wire::Frame, haptic_wire::FrameError>)>(&mut self, mut each: F) {
        let each = |result| {
            warn_keying(&result);
            each(result);
        };
        match self {
            Self::Udp(t) => t.poll(each),
            Self::Serial(t) => t.poll(each),
        }
    }
    fn key(&self) -> Option<&Key> {
        match self {
            Self::Udp(t) => t.key(),
            Self::Serial(t) => t.key(),
        }
    }
    fn wait(&mut self, timeout_ns: u64) {
        match self {
            Self::Udp(t) => t.wait(timeout_ns),
            Self::Serial(t) => t.wait(timeout_ns),
        }
    }
}

/// `body` as an encoded frame outside any connection (a refusal), keyed with `key` if
/// there is one, and its length.
#[must_use]
pub fn unconnected(
    body: haptic_wire::Body,
    key: Option<&Key>,
) -> Option<([u8; haptic_wire::MAX_ENCODED], usize)> {
    let frame = haptic_wire::Session::new(0).frame(body);
    let mut out = [0; haptic_wire::MAX_ENCODED];
    haptic_wire::codec::encode_with(&frame, key, &mut out).ok().map(|len| (out, len))
}

/// One step's telemetry in how many a device at `peer` streams unless told: every step over
/// UDP and a pseudo-terminal (no bit rate); over a serial port at [`BAUD`] (8N1: 10 bits a
/// byte), as many as fill half the line, the other half left to the scheme's messages.
#[must_use]
pub fn telemetry_every(peer: &Peer, resolved: &Resolved) -> u32 {
    match peer {
        Peer::Serial(path) if !path.starts_with("/dev/pts/") => {
            let sample = haptic_driver::telemetry::TickSample {
                wave: Some(haptic_driver::wave::Wave::default()),
                truth: Some(haptic_hal::HandleTruth::default()),
                energy: haptic_driver::energy::EnergySample {
                    true_j: Some(0.0),
                    ..haptic_driver::energy::EnergySample::default()
                },
                tick: u64::from(u32::MAX),
                time_ns: u64::MAX,
                scheme: Some(haptic_driver::scheme::SchemeState::Tdpa {
                    observer_j: 0.0,
                    damping_nms_per_rad: 0.0,
                }),
                ..haptic_driver::telemetry::TickSample::default()
            };
            let full = haptic_wire::Telemetry { sample, lateness_ns: 0 };
            let bytes = unconnected(haptic_wire::Body::Telemetry(full), None)
                .map_or(haptic_wire::MAX_ENCODED, |(_, n)| n);
            let wanted_bits_per_s = bytes as f64 * 10.0 / resolved.scheme.period_s();
            (wanted_bits_per_s / (0.5 * f64::from(BAUD))).ceil().clamp(1.0, f64::from(u32::MAX)) as u32
        }
        _ => 1,
    }
}

/// How long a hello is repeated before the run gives up.
pub const HELLO_WAIT: Duration = Duration::from_secs(3);

/// The link timeout a run uses unless told: 500 ms, or four VE periods for a VE slower than
/// 8 Hz (an update may take a whole period, and a VE cannot send while it computes), at most
/// 60 s. Both ends send a heartbeat when they have been quiet for a quarter of it, so the
/// silence a healthy link shows is at most a VE period: on a 2-core machine with three busy
/// processes and the VE unprioritized, the longest silence of 60-s runs was 76–96 ms at
/// 20 Hz, and a VE stopped for 150 ms (a paused process, a page-in) is silent for ~200 ms.
#[must_use]
pub fn default_timeout_ms(resolved: &Resolved) -> u32 {
    timeout_for_ve_period(resolved.scheme.period_s() * 1e3 * f64::from(resolved.scheme.effective_n()))
}

/// [`default_timeout_ms`] of a VE period of `ve_period_ms`.
#[must_use]
pub fn timeout_for_ve_period(ve_period_ms: f64) -> u32 {
    (4.0 * ve_period_ms).clamp(500.0, 60_000.0).round() as u32
}

/// A fresh hello nonce: random (from the operating system), never 0.
#[must_use]
pub fn nonce() -> u32 {
    random_nonzero()
}

/// The clock's nanoseconds and the process id: distinct across processes and runs, not
/// secret.
fn clock_nonce() -> u32 {
    let t =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    t ^ std::process::id().rotate_left(16)
}

/// The hello a run of `resolved` sends, the link silent for `timeout_ms` at most (its
/// configuration's length and checksum are set by the handshake that sends it).
#[must_use]
pub fn hello(
    resolved: &Resolved,
    position_rad: Option<f64>,
    ticks: u64,
    timeout_ms: u32,
    telemetry_every: u32,
) -> Hello {
    let scheme = &resolved.scheme;
    let (downsample, velocity) = haptic_remote::haptic_options(scheme);
    Hello {
        nonce: nonce(),
        scheme: scheme.kind,
        period_ns: scheme.period_ns,
        n: scheme.effective_n(),
        b: scheme.b.b(),
        damping_nms_per_rad: scheme.damping_nms_per_rad,
        tuning: haptic_remote::tuning(scheme),
        downsample,
        velocity,
        position_rad,
        ticks,
        timeout_ms,
        telemetry_every,
        velocity_limit_rad_s: resolved.scenario.watchdog_rad_s.unwrap_or(f64::INFINITY),
        config_len: 0,
        config_crc: 0,
    }
}

/// Runs the haptic half on the simulated handle in real time against the VE at `peer`.
struct AgainstRemoteVe<'a, S> {
    resolved: &'a Resolved,
    sink: S,
    stop: &'a AtomicBool,
    transport: AnyTransport,
    timeout_ms: u32,
}

impl<S: TelemetrySink> ScenarioVisitor for AgainstRemoteVe<'_, S> {
    /// The outcome, and whether the handle's motor was enabled at the end.
    type Output = (haptic_realtime::RealTimeOutcome, Option<bool>);

    fn visit<H: Haptic, V: Ve<H>>(mut self, mut halves: Halves<H, V>) -> Self::Output {
        let r = self.resolved;
        let clock = MonotonicClock::at_first_step();
        let mut handle = halves.builder.build(&clock);
        let runner = realtime_runner(r, crate::simulate::runner(r).ticks());
        let transport = self.transport;
        let hello = hello(r, None, 0, self.timeout_ms, 0);
        let config = crate::ve_config::VeConfig::of(r).to_text();
        let connect = |start_rad: f64| {
            RemoteVe::<_, H::Up, H::Down>::connect(
                transport,
                Hello { position_rad: Some(start_rad), ..hello },
                config.as_bytes(),
                HELLO_WAIT,
            )
        };
        let result = runner.run_remote(
            &mut handle,
            &clock,
            &mut halves.haptic,
            connect,
            &mut IdealLink::default(),
            &mut self.sink,
            self.stop,
        );
        (result, Some(handle.is_enabled()))
    }
}

/// The summary of a run whose figures `summary` gathered.
fn figures(summary: &mut SummarySink, resolved: &Resolved, started: Instant) -> RunReport {
    let mut figures = summarize(summary, &resolved.scenario);
    figures.wall_seconds = started.elapsed().as_secs_f64();
    figures
}

/// `run --ve-at PEER`: the haptic half here (simulated handle, real time), the VE at `peer`.
///
/// # Errors
/// [`Faulted`] if the run faulted or the link failed (the motor disabled first).
pub fn run_against_remote_ve<S: TelemetrySink>(
    resolved: &Resolved,
    transport: AnyTransport,
    timeout_ms: u32,
    sink: S,
    stop: &AtomicBool,
) -> Result<RunReport, Box<Faulted>> {
    let mut summary = crate::simulate::summary_sink(resolved);
    // in real time: a stored reference, run before the haptic loop starts
    let mut feed = StoredReference::run(resolved).map(Feed::stored);
    let started = Instant::now();
    let against = AgainstReference { summary: &mut summary, feed: feed.as_mut() };
    let visitor = AgainstRemoteVe { resolved, sink: (against, sink), stop, transport, timeout_ms };
    let (result, motor_enabled) = visit::build(&resolved.scheme, resolved, visitor);
    let reference = feed.and_then(Feed::finish);
    let mut figures = summarize_against(&mut summary, &resolved.scenario, reference.as_ref());
    figures.wall_seconds = started.elapsed().as_secs_f64();
    figures.summary.end.motor_enabled_at_end = motor_enabled;
    figures.timing = Some(result.timing);
    match result.outcome {
        Ok(_) => Ok(figures),
        Err(error) => Err(Box::new(Faulted { error, summary: figures })),
    }
}

/// Runs the VE half here for the device at the other end of the transport.
struct ForRemoteDevice<'a, S> {
    sink: S,
    stop: &'a AtomicBool,
    transport: AnyTransport,
    hello: Hello,
}

impl<S: TelemetrySink> ScenarioVisitor for ForRemoteDevice<'_, S> {
    type Output = Result<haptic_remote::HostOutcome, RunError>;

    fn visit<H: Haptic, V: Ve<H>>(mut self, mut halves: Halves<H, V>) -> Self::Output {
        let mut outcome = DeviceHost { wait: HELLO_WAIT }.run(
            &mut self.transport,
            self.hello,
            &mut halves.ve,
            &mut self.sink,
            self.stop,
        )?;
        // the datagrams the socket dropped for coming from another address than the device's
        outcome.link.foreign += self.transport.foreign();
        Ok(outcome)
    }
}

/// `run --backend PEER`: the VE half and the recording here, the haptic half on the device
/// at `peer`, streaming a telemetry frame every `telemetry_every` steps.
///
/// # Errors
/// [`Faulted`] if the device reported a fault or the link failed.
pub fn run_on_remote_device<S: TelemetrySink>(
    resolved: &Resolved,
    transport: AnyTransport,
    timeout_ms: u32,
    telemetry_every: u32,
    sink: S,
    stop: &AtomicBool,
) -> Result<(RunReport, Option<haptic_remote::HostOutcome>), Box<Faulted>> {
    let ticks = crate::simulate::runner(resolved).ticks();
    let mut summary = crate::simulate::summary_sink(resolved);
    let started = Instant::now();
    let hello = hello(resolved, None, ticks, timeout_ms, telemetry_every);
    let visitor = ForRemoteDevice { sink: (&mut summary, sink), stop, transport, hello };
    let result = visit::build(&resolved.scheme, resolved, visitor);
    let mut figures = figures(&mut summary, resolved, started);
    let outcome = match result {
        Ok(outcome) => outcome,
        Err(error) => return Err(Box::new(Faulted { error, summary: figures })),
    };
    // the device's timing, as its telemetry tells it (no period error: not sent)
    figures.timing = Some(haptic_realtime::TimingStats {
        steps: outcome.telemetry,
        lateness: outcome.lateness,
        deadline_misses: outcome.deadline_misses,
        link: Some(outcome.link),
        from_device: true,
        ..haptic_realtime::TimingStats::default()
    });
    match outcome.error {
        None => {
            // the device disables its motor whenever it ends a run, and said it ended
            figures.summary.end.motor_enabled_at_end = Some(false);
            Ok((figures, Some(outcome)))
        }
        Some(error) => {
            // a device that did not say it stopped (silent, or ignoring the stop) may not have
            // disabled its motor: unknown
            let said_so = outcome.stop.is_some();
            figures.summary.end.motor_enabled_at_end = said_so.then_some(false);
            Err(Box::new(Faulted { error, summary: figures }))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn telemetry_is_decimated_only_on_a_line_too_slow_for_every_step() {
        let resolved = crate::scenario::Scenario::default().resolve().unwrap();
        let udp: Peer = "udp:127.0.0.1:9".parse().unwrap();
        let pty: Peer = "serial:/dev/pts/3".parse().unwrap();
        let port: Peer = "serial:/dev/ttyUSB0".parse().unwrap();
        assert_eq!((telemetry_every(&udp, &resolved), telemetry_every(&pty, &resolved)), (1, 1));
        // a full telemetry frame is 140–170 bytes: at 1 kHz, 1.4–1.7 Mbit/s against half of
        // 921.6 kbit/s
        assert_eq!(telemetry_every(&port, &resolved), 4);
        let slow = crate::scenario::Scenario { period_s: 0.01, ..crate::scenario::Scenario::default() };
        assert_eq!(telemetry_every(&port, &slow.resolve().unwrap()), 1, "100 Hz fits");
    }

    #[test]
    fn connection_ids_are_random_and_keys_come_from_files_of_64_hex_digits() {
        let ids: std::collections::HashSet<u32> = (0..1000).map(|_| connection_id()).collect();
        assert_eq!(ids.len(), 1000, "no repeats, no + 1 sequence");
        assert!(!ids.contains(&0));
        let mut sorted: Vec<_> = ids.into_iter().collect();
        sorted.sort_unstable();
        assert!(sorted.windows(2).filter(|w| w[1] == w[0] + 1).count() < 3, "not consecutive");
        let dir = std::env::temp_dir().join(format!("haptic-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.key");
        let secret = "0123456789abcdef".repeat(4);
        std::fs::write(&good, format!("{secret}\n")).unwrap();
        let key = read_key(&good, End::Opener).unwrap();
        assert!(!format!("{key:?}").contains("0123"), "{key:?}");
        let short = dir.join("short.key");
        std::fs::write(&short, &secret[..40]).unwrap();
        let error = read_key(&short, End::Opener).unwrap_err();
        assert!(error.contains("short.key is not a key: 40 hex digits, a key is 64"), "{error}");
        assert!(!error.contains("0123"), "never the content: {error}");
        let missing = read_key(&dir.join("none.key"), End::Opener).unwrap_err();
        assert!(missing.starts_with("cannot read key file ") && !missing.contains('\n'), "{missing}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn peers_are_udp_addresses_or_serial_paths() {
        assert_eq!("udp:127.0.0.1:5".parse::<Peer>().unwrap().to_string(), "udp:127.0.0.1:5");
        assert_eq!("serial:/dev/x".parse::<Peer>(), Ok(Peer::Serial("/dev/x".into())));
        for bad in ["udp:nowhere", "serial:", "tcp:1.2.3.4:5", "udp"] {
            assert!(bad.parse::<Peer>().is_err(), "{bad}");
        }
    }
}
