//! `haptic serve-ve`: the VE half for one haptic side at a time, over UDP, rendering what
//! each haptic side's hello and configuration ask for (see [`haptic_lab::ve_config`]; a
//! multi-axis run's, [`haptic_lab::space::remote`]).

use super::run::Signals;
use super::Failure;
use crate::args::ServeVeArgs;
use haptic_driver::axes::AxesVe;
use haptic_driver::link::{Parameter, Refusal};
use haptic_lab::scenario::Resolved;
use haptic_lab::space::remote::{build_ve, scenario_for as space_scenario_for, VeVisitor};
use haptic_lab::space::scenario::SpaceScenario;
use haptic_lab::ve_config::scenario_for;
use haptic_lab::visit::{self, Halves, Haptic, ScenarioVisitor, Ve};
use haptic_remote::{check_hello, Answers, ServiceEnd, VeService};
use haptic_transport::UdpTransport;
use haptic_ve::Environment as _;
use haptic_wire::{AxesHello, Body, ConfigBuffer, Frame, Hello, Refuse, Transport as _};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};

/// Serves VEs until a signal (or, with `--once`, one connection).
///
/// # Errors
/// [`Failure::BadInput`] for a bad timeout or an address that cannot be bound;
/// [`Failure::Failed`] if the one connection of `--once` ended without the haptic side's stop.
pub fn serve_ve(args: &ServeVeArgs) -> Result<(), Failure> {
    if let Some(ms) = args.link_timeout_ms.filter(|ms| !(1..=60_000).contains(ms)) {
        return Err(Failure::BadInput(format!("link-timeout-ms = {ms} is invalid: must be 1 to 60000 ms")));
    }
    let key = match &args.key_file {
        Some(path) => {
            Some(haptic_lab::remote::read_key(path, haptic_wire::End::Acceptor).map_err(Failure::BadInput)?)
        }
        None => None,
    };
    let mut socket = UdpTransport::bind(args.udp)
        .map_err(|e| Failure::BadInput(format!("cannot bind {}: {e}", args.udp)))?;
    socket.set_key(key);
    let signals = Signals::register()?;
    let address = socket.local_addr().map_err(|e| Failure::Failed(e.to_string()))?;
    eprintln!("serving the VE each haptic side configures on udp:{address}");
    let mut config = Box::<ConfigBuffer>::default();
    while !signals.stop.load(Ordering::Relaxed) {
        let Some((peer, asked)) = wait_for_hello(&mut socket, &mut config, &signals.stop) else {
            break;
        };
        // random: one connection's id tells nothing of the next
        let conn = haptic_lab::remote::connection_id();
        socket.lock(Some(peer));
        let timeout = args.link_timeout_ms;
        let (end, updates, dropped) = match asked {
            Asked::OneAxis(mut hello, resolved) => {
                hello.timeout_ms = timeout.unwrap_or(hello.timeout_ms);
                eprintln!(
                    "connection {conn} from {peer}: the {} VE ({} scheme, T = {} s, n = {}, b = {})",
                    resolved.environment.name(),
                    resolved.scheme.kind.name(),
                    resolved.scheme.period_s(),
                    resolved.scheme.effective_n(),
                    resolved.scheme.b.b(),
                );
                let visitor = Serve { socket: &mut socket, hello, conn, stop: &signals.stop };
                visit::build(&resolved.scheme, &resolved, visitor)
            }
            Asked::Axes(mut hello, scenario) => {
                hello.timeout_ms = timeout.unwrap_or(hello.timeout_ms);
                eprintln!(
                    "connection {conn} from {peer}: the {} VE of the {} ({} axes, wave scheme in {} space, T = {} s, n = {}, b = {} N·s/m)",
                    scenario.ve, scenario.device, hello.axes, scenario.space, scenario.period_s, scenario.n, scenario.b_ns_per_m,
                );
                let visitor = ServeAxes { socket: &mut socket, hello, conn, stop: &signals.stop };
                // (built once already, when the hello was judged)
                build_ve(&scenario, visitor).unwrap_or_else(|e| {
                    eprintln!("connection {conn} from {peer}: {}", super::in_plain_words(&e.to_string()));
                    (None, 0, Dropped::default())
                })
            }
        };
        socket.lock(None);
        let said = match end {
            Some(ServiceEnd::Stopped) => "the haptic side stopped",
            Some(ServiceEnd::Timeout) => "the haptic side fell silent (timeout)",
            None => "this server was stopped",
        };
        haptic_remote::rate_limited_log::flush_refused();
        eprintln!(
            "connection {conn} from {peer}: {updates} VE updates; {said}; dropped {} invalid frames, {} datagrams from other addresses",
            dropped.invalid, dropped.foreign
        );
        if args.once {
            return match (end, signals.exit_code()) {
                (Some(ServiceEnd::Stopped), _) => Ok(()),
                (None, Some(code)) => Err(Failure::Interrupted(code)),
                _ => Err(Failure::Failed(format!("connection {conn} from {peer}: {said}"))),
            };
        }
    }
    haptic_remote::rate_limited_log::flush_refused();
    signals.exit_code().map_or(Ok(()), |code| Err(Failure::Interrupted(code)))
}

/// Sends `body` to `to` outside any connection.
fn answer(socket: &mut UdpTransport, to: SocketAddr, body: Body) {
    if let Some((out, len)) = haptic_lab::remote::unconnected(body, socket.key()) {
        socket.send_to(to, &out[..len]);
    }
}

/// A hello this VE accepts, and what it serves for it.
// one a connection, moved once: its size costs nothing
#[allow(clippy::large_enum_variant)]
enum Asked {
    /// A one-axis scheme's, and its scenario.
    OneAxis(Hello, Resolved),
    /// A multi-axis one's, and its scenario.
    Axes(AxesHello, SpaceScenario),
}

/// What this VE makes of a hello whose configuration has arrived: the scenario to serve, or
/// the refusal.
fn judge(hello: &Hello, config: &[u8]) -> Result<Resolved, Refusal> {
    let resolved = scenario_for(hello, config)?;
    check_hello(hello, &resolved.scheme)?;
    Ok(resolved)
}

/// A hello's nonce, whether it has a start (a probe has none), and what this VE makes of it
/// once its configuration `config` has arrived (`None` until then).
fn opened(hello: &Body, config: &ConfigBuffer) -> Option<(u32, bool, Result<Asked, Refusal>)> {
    match *hello {
        Body::Hello(hello) => {
            let text = config.complete(&hello)?;
            let asked = judge(&hello, text).map(|resolved| Asked::OneAxis(hello, resolved));
            Some((hello.nonce, hello.position_rad.is_some(), asked))
        }
        Body::AxesHello(hello) => {
            let text = config.complete(&hello)?;
            let asked = space_scenario_for(&hello, text).map(|scenario| Asked::Axes(hello, scenario));
            Some((hello.nonce, hello.start.is_some(), asked))
        }
        _ => None,
    }
}

/// The next hello this VE accepts, with the scenario it asks for, refusing the others
/// (another version, a configuration it cannot render) with the reason; `None` when stopped.
/// A hello whose configuration has not all arrived waits for its repetition.
fn wait_for_hello(
    socket: &mut UdpTransport,
    config: &mut ConfigBuffer,
    stop: &AtomicBool,
) -> Option<(SocketAddr, Asked)> {
    let (mut refusals, mut probes) = (Vec::new(), Vec::new());
    while !stop.load(Ordering::Relaxed) {
        let (mut accepted, mut mismatched, mut outside, mut invalid) = (None, None, 0_u64, 0_u64);
        socket.poll_from(|from, result| match result {
            Ok(Frame { conn: 0, body: Body::Config(chunk), .. }) => config.take(&chunk),
            Ok(Frame { conn: 0, body: body @ (Body::Hello(_) | Body::AxesHello(_)), .. })
                if accepted.is_none() =>
            {
                let Some((nonce, started, asked)) = opened(&body, config) else { return };
                match asked {
                    Ok(asked) => accepted = Some((from, asked)),
                    // a hello without a start asks whether this VE would take it (a probe):
                    // answered, not logged
                    Err(reason @ Refusal::Invalid { parameter: Parameter::Position }) if !started => {
                        probes.push((from, nonce, reason));
                    }
                    Err(reason) => refusals.push((from, nonce, reason, None)),
                }
            }
            Err(haptic_wire::FrameError::Version(theirs)) => {
                refusals.push((from, 0, Refusal::Version { ours: haptic_wire::VERSION }, Some(theirs)));
            }
            Err(error) if haptic_lab::remote::keying_mismatch(error).is_some() => {
                mismatched = Some((from, error))
            }
            // a frame of no connection (an old one's), or no frame of this protocol: dropped
            Ok(_) => outside += 1,
            Err(_) => invalid += 1,
        });
        if let Some((to, error)) = mismatched {
            let text = haptic_lab::remote::keying_mismatch(error).unwrap_or_default();
            haptic_remote::rate_limited_log::refused("refused hellos", 1, || {
                format!("refused a hello from {to}: {text}")
            });
            // answered in this side's own keying (at most once a wait), so that the haptic side
            // finds the mismatch too
            answer(socket, to, Body::Refuse(Refuse { nonce: 0, reason: Refusal::Busy }));
        }
        for (to, nonce, reason, theirs) in refusals.drain(..) {
            // the refusal says this side's version; the log says the peer's
            haptic_remote::rate_limited_log::refused("refused hellos", 1, || match theirs {
                Some(theirs) => format!(
                    "refused a frame from {to}: it speaks protocol version {theirs}, this side version {}",
                    haptic_wire::VERSION
                ),
                None => format!("refused a hello from {to}: {reason}"),
            });
            answer(socket, to, Body::Refuse(Refuse { nonce, reason }));
        }
        // (worded without "connection": no line of an idle server names one)
        haptic_remote::rate_limited_log::refused("stray frames", outside, || {
            format!("dropped {outside} stray frame(s): not a hello, and nothing is being served")
        });
        haptic_remote::rate_limited_log::refused("invalid datagrams", invalid, || {
            format!("dropped {invalid} datagram(s) that are no frame of this protocol")
        });
        for (to, nonce, reason) in probes.drain(..) {
            answer(socket, to, Body::Refuse(Refuse { nonce, reason }));
        }
        if accepted.is_some() {
            return accepted;
        }
        socket.wait(50_000_000);
    }
    None
}

/// Serves one connection with the VE half the scheme builds.
struct Serve<'a> {
    socket: &'a mut UdpTransport,
    hello: Hello,
    conn: u32,
    stop: &'a AtomicBool,
}

/// The datagrams a connection dropped.
#[derive(Clone, Copy, Debug, Default)]
struct Dropped {
    /// From the haptic side, and no frame of this protocol (framing, checksum, version,
    /// payload) or of another connection.
    invalid: u64,
    /// From another address than the haptic side's (hellos of others, refused as busy,
    /// apart).
    foreign: u64,
}

impl ScenarioVisitor for Serve<'_> {
    /// How the connection ended (`None`: stopped by a signal), the VE updates served, and the
    /// datagrams dropped.
    type Output = (Option<ServiceEnd>, u64, Dropped);

    fn visit<H: Haptic, V: Ve<H>>(self, halves: Halves<H, V>) -> Self::Output {
        let service = VeService::accept(halves.ve, &self.hello, self.conn, self.socket);
        serve_connection(self.socket, service, self.conn, self.stop)
    }
}

/// Serves one multi-axis connection with the VE half the scenario builds.
struct ServeAxes<'a> {
    socket: &'a mut UdpTransport,
    hello: AxesHello,
    conn: u32,
    stop: &'a AtomicBool,
}

impl VeVisitor for ServeAxes<'_> {
    /// As [`Serve`]'s.
    type Out = (Option<ServiceEnd>, u64, Dropped);

    fn visit<V: AxesVe<N> + Send, const N: usize>(self, ve: V) -> Self::Out {
        let service = VeService::accept_axes(ve, &self.hello, self.conn, self.socket);
        serve_connection(self.socket, service, self.conn, self.stop)
    }
}

/// Serves connection `conn` with `service` until it ends or `stop` is set: how it ended
/// (`None`: stopped), the VE updates served, the datagrams dropped. Hellos from other
/// addresses are refused as busy.
fn serve_connection<A: Answers>(
    socket: &mut UdpTransport,
    mut service: VeService<A>,
    conn: u32,
    stop: &AtomicBool,
) -> (Option<ServiceEnd>, u64, Dropped) {
    let peer = socket.peer();
    let (mut frames, mut busy) = (Vec::new(), Vec::new());
    let mut dropped = Dropped::default();
    let end = |end, service: &VeService<A>, dropped: Dropped| {
        let counters = service.counters();
        let invalid = dropped.invalid + counters.invalid() + counters.foreign;
        (end, service.updates(), Dropped { invalid, ..dropped })
    };
    loop {
        if stop.load(Ordering::Relaxed) {
            service.leave(socket);
            return end(None, &service, dropped);
        }
        let (mut invalid, mut foreign) = (0, 0);
        socket.poll_from(|from, result| match result {
            Ok(frame) if Some(from) == peer => frames.push(frame),
            Ok(Frame {
                conn: 0,
                body: Body::Hello(Hello { nonce, .. }) | Body::AxesHello(AxesHello { nonce, .. }),
                ..
            }) => {
                busy.push((from, nonce));
            }
            Err(_) if Some(from) == peer => invalid += 1,
            _ => foreign += 1,
        });
        for (to, nonce) in busy.drain(..) {
            haptic_remote::rate_limited_log::refused("hellos refused as busy", 1, || {
                format!("refused a hello from {to}: serving connection {conn} of another address")
            });
            answer(socket, to, Body::Refuse(Refuse { nonce, reason: Refusal::Busy }));
        }
        haptic_remote::rate_limited_log::refused("datagrams from another address", foreign, || {
            format!("dropped {foreign} datagram(s) from another address than the haptic side's")
        });
        haptic_remote::rate_limited_log::refused("invalid frames", invalid, || {
            format!("dropped {invalid} invalid datagram(s) from the haptic side")
        });
        dropped.foreign += foreign;
        dropped.invalid += invalid;
        let quiet = frames.is_empty();
        for frame in frames.drain(..) {
            if let Some(ended) = service.handle(socket, frame) {
                return end(Some(ended), &service, dropped);
            }
        }
        if quiet {
            if let Some(ended) = service.idle(socket) {
                return end(Some(ended), &service, dropped);
            }
            socket.wait(5_000_000);
        }
    }
}
