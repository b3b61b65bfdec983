//! The haptic side's end of a multi-axis VE half in another process: the runner's
//! [`VeEnd`] over a wire.

use super::axes_protocol::{answer, bodies, to_wire, up_frame};
use super::connection::Connection;
use super::ve_client::handshake;
use super::LinkFault;
use haptic_driver::axes::{Answer, UpAxes, VeEnd, Vector};
use haptic_realtime::LinkStats;
use haptic_ve::PlanarBodies;
use haptic_wire::{AxesHello, Body, Session, Transport};
use std::time::Duration;

/// A multi-axis VE half on the other end of `transport`, for the runner
/// ([`AxesRunner::run_with`](haptic_driver::axes::AxesRunner::run_with), in real time
/// `haptic_realtime::RealTimeRunner::run_axes_at`).
///
/// The connection opens with [`connect`](Self::connect), before the run, the hello carrying
/// the haptic half's first measured port, read with the motors off (probe the VE first with
/// [`probe`](super::probe), and give the connection a hello of its own nonce); a run started
/// without it ends at its first step ([`LinkFault::NotConnected`]), no torque commanded.
/// Each `u_r` goes out as a frame at once; the answers are
/// taken in the first step after they arrive, and until then the hold bridges on its
/// account, as across any link. A refusal, no valid frame for the hello's timeout, or a
/// stop from the VE ends the run ([`alive`](VeEnd::alive) turns `false`;
/// [`fault`](Self::fault) says why).
#[derive(Debug)]
pub struct RemoteAxesVe<Tr, const T: usize> {
    connection: Connection<Tr>,
    hello: AxesHello,
    config: Vec<u8>,
    wait: Duration,
    /// The control step of the next message (counted by [`VeEnd::arrived`], once a step).
    tick: u64,
    /// An answer is due (a message sent, its answer not taken).
    awaiting: bool,
    stalls: u64,
    bodies: PlanarBodies,
    fault: Option<LinkFault>,
}

impl<Tr: Transport, const T: usize> RemoteAxesVe<Tr, T> {
    /// The VE `hello` asks for (its `start` is set when it connects), configured with
    /// `config` (for `haptic serve-ve`, the multi-axis scenario file), the handshake waiting
    /// at most `wait` for the answer.
    #[must_use]
    pub fn new(transport: Tr, hello: AxesHello, config: &[u8], wait: Duration) -> Self {
        let timeout = Duration::from_millis(u64::from(hello.timeout_ms));
        Self {
            connection: Connection::new(transport, Session::new(0), timeout),
            hello,
            config: config.to_vec(),
            wait,
            tick: 0,
            awaiting: false,
            stalls: 0,
            bodies: PlanarBodies::new(),
            fault: None,
        }
    }

    /// Why the VE can no longer answer (`None` while it can).
    #[must_use]
    pub fn fault(&self) -> Option<LinkFault> {
        self.fault
    }

    /// What the connection sent, took and dropped, and its round trips.
    #[must_use]
    pub fn link_stats(&self) -> LinkStats {
        self.connection.link_stats()
    }

    /// Messages sent while the answer to the one before had not been taken (the VE, or the
    /// wire, slower than a VE period).
    #[must_use]
    pub fn stalls(&self) -> u64 {
        self.stalls
    }

    /// Tells the VE the run is over (three times: a datagram may be lost), if it connected.
    pub fn close(&mut self) {
        if self.connection.session.conn() != 0 {
            self.connection.close();
        }
    }

    /// Opens the connection, the VE's port starting at `at` (the haptic half's port, measured
    /// with the motors off), waiting at most the wait given for the answer.
    ///
    /// # Errors
    /// [`LinkFault::Refused`] (the VE says why) or [`LinkFault::NoAnswer`]; the VE can then
    /// not answer ([`fault`](Self::fault)).
    pub fn connect(&mut self, at: Vector<T>) -> Result<(), LinkFault> {
        let hello = AxesHello { start: Some(to_wire(&at)), ..self.hello };
        let Connection { transport, session, .. } = &mut self.connection;
        match handshake(transport, session, hello, &self.config, self.wait) {
            Ok(_) => {
                self.connection.restart();
                Ok(())
            }
            Err(fault) => {
                self.fault = Some(fault);
                Err(fault)
            }
        }
    }
}

impl<Tr: Transport, const T: usize> VeEnd<T> for RemoteAxesVe<Tr, T> {
    /// Nothing to do once [`connect`](RemoteAxesVe::connect) has opened the connection (the
    /// VE's port started where it said); without it the run ends at its first step: a
    /// handshake here would wait with the motors enabled.
    fn start(&mut self, _at: Vector<T>) {
        if self.connection.session.conn() == 0 {
            self.fault = self.fault.or(Some(LinkFault::NotConnected));
        }
    }

    fn deliver<F: FnMut(Answer<T>)>(&mut self, up: &UpAxes<T>, _answered: F) {
        // the answer comes back later, through `arrived`
        self.stalls += u64::from(std::mem::replace(&mut self.awaiting, true));
        let tick = self.tick;
        self.connection.send_up(|sent_ns| Body::AxesUp(up_frame(up, tick, sent_ns)));
    }

    fn arrived<F: FnMut(Answer<T>)>(&mut self, mut answered: F) {
        self.tick += 1;
        if self.fault.is_some() {
            return;
        }
        let (fault, shown, awaiting) = (&mut self.fault, &mut self.bodies, &mut self.awaiting);
        self.connection.poll(|body, tally, now_ns| match body {
            Body::AxesDown(down) => {
                tally.answer(down.echo_ns, now_ns);
                bodies(&down, shown);
                *awaiting = false;
                answered(answer(&down));
            }
            Body::Down(_) => *fault = Some(LinkFault::WrongScheme),
            Body::Stop(_) => *fault = Some(LinkFault::PeerLeft),
            _ => {}
        });
        self.fault = self.fault.or_else(|| self.connection.silent());
        self.connection.keep_alive();
    }

    fn bodies(&self, bodies: &mut PlanarBodies) {
        *bodies = self.bodies;
    }

    fn alive(&self) -> bool {
        self.fault.is_none()
    }
}
