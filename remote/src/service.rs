//! A VE half answering one haptic side over a wire: a one-axis scheme's ([`OneAxis`]) or a
//! multi-axis one's ([`Axes`]).

use super::axes_protocol::{down_frame, from_wire, up_message};
use super::protocol::scheme_config;
use super::scheme_index;
use haptic_driver::axes::{AxesVe, Receiver};
use haptic_driver::energy::EnergySample;
use haptic_driver::link::{Parameter, Refusal};
use haptic_driver::scheme::{Message, SchemeConfig, VeHalf};
use haptic_ve::PlanarBodies;
use haptic_wire::{
    AxesHello, Body, Down, Frame, Heartbeat, Hello, Session, Stop, StopReason, Transport, Welcome,
};
use std::time::{Duration, Instant};

/// What a VE service answers the haptic side's messages with.
pub trait Answers {
    /// The answer to `body` from the haptic side (`None`: no message of this VE's).
    fn answer(&mut self, body: &Body) -> Option<Body>;
}

/// A one-axis VE half: `Up` answered with `Down` and the VE's report.
#[derive(Debug)]
pub struct OneAxis<V>(pub V);

impl<V: VeHalf> Answers for OneAxis<V> {
    fn answer(&mut self, body: &Body) -> Option<Body> {
        let Body::Up(up) = body else { return None };
        let message = V::Up::from_wire(up.message)?;
        let (down, report) = self.0.step(message);
        Some(Body::Down(Down { echo_ns: up.sent_ns, message: down.to_wire(), report }))
    }
}

/// A multi-axis VE half on a `T`-dimensional port: `AxesUp` answered with `AxesDown`, the
/// lost messages replayed by its [`Receiver`], the environment's bodies after each update
/// carried for the scene.
#[derive(Debug)]
pub struct Axes<V, const T: usize> {
    ve: V,
    receiver: Receiver<T>,
    bodies: PlanarBodies,
}

impl<V: AxesVe<T>, const T: usize> Axes<V, T> {
    /// `ve`, nothing received yet.
    pub fn new(ve: V) -> Self {
        Self { ve, receiver: Receiver::new(), bodies: PlanarBodies::new() }
    }
}

impl<V: AxesVe<T>, const T: usize> Answers for Axes<V, T> {
    fn answer(&mut self, body: &Body) -> Option<Body> {
        let Body::AxesUp(up) = body else { return None };
        let answer = self.receiver.answer(&mut self.ve, &up_message(up));
        self.ve.bodies(&mut self.bodies);
        Some(Body::AxesDown(down_frame(&answer, up.sent_ns, &self.bodies)))
    }
}

/// How a VE service's connection ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ServiceEnd {
    /// The haptic side said it was done.
    Stopped,
    /// Nothing valid arrived from it for the hello's timeout.
    Timeout,
}

/// A VE half serving the haptic side that opened connection `conn`.
#[derive(Debug)]
pub struct VeService<A> {
    answers: A,
    session: Session,
    welcome: Welcome,
    timeout: Duration,
    heard: Instant,
    last_sent: Instant,
    updates: u64,
}

/// Whether `hello` asks for the scheme `ours` runs: the same scheme, T, n and b (and a start
/// position, a timeout).
///
/// # Errors
/// The [`Refusal`] to answer with.
pub fn check_hello(hello: &Hello, ours: &SchemeConfig) -> Result<(), Refusal> {
    let theirs = scheme_config(hello).map_err(|parameter| Refusal::Invalid { parameter })?;
    let mismatch = |parameter, ours| Err(Refusal::Mismatch { parameter, ours });
    if theirs.kind != ours.kind {
        return mismatch(Parameter::Scheme, scheme_index(ours.kind));
    }
    if theirs.period_ns != ours.period_ns {
        return mismatch(Parameter::Period, ours.period_s());
    }
    if theirs.effective_n() != ours.effective_n() {
        return mismatch(Parameter::Ratio, f64::from(ours.effective_n()));
    }
    if ours.kind.is_wave() && theirs.b.b() != ours.b.b() {
        return mismatch(Parameter::Impedance, ours.b.b());
    }
    if !hello.position_rad.is_some_and(f64::is_finite) {
        return Err(Refusal::Invalid { parameter: Parameter::Position });
    }
    if hello.timeout_ms == 0 {
        return Err(Refusal::Invalid { parameter: Parameter::Timeout });
    }
    Ok(())
}

impl<V: VeHalf> VeService<OneAxis<V>> {
    /// Accepts `hello` (checked with [`check_hello`]) as connection `conn`: starts `ve` at
    /// the hello's position and welcomes the haptic side on `transport`.
    pub fn accept<T: Transport>(mut ve: V, hello: &Hello, conn: u32, transport: &mut T) -> Self {
        let position_rad = hello.position_rad.unwrap_or(0.0);
        ve.start(position_rad);
        Self::open(OneAxis(ve), (hello.nonce, position_rad, hello.timeout_ms), conn, transport)
    }
}

impl<V: AxesVe<T>, const T: usize> VeService<Axes<V, T>> {
    /// Accepts a multi-axis `hello` (checked by the caller: its axes `T`) as connection
    /// `conn`: starts `ve`'s port at the hello's start and welcomes the haptic side on
    /// `transport`.
    pub fn accept_axes<Tr: Transport>(mut ve: V, hello: &AxesHello, conn: u32, transport: &mut Tr) -> Self {
        ve.start(from_wire(&hello.start.unwrap_or_default()));
        Self::open(Axes::new(ve), (hello.nonce, 0.0, hello.timeout_ms), conn, transport)
    }
}

impl<A: Answers> VeService<A> {
    /// Serves `answers` on connection `conn`, welcoming the hello of `nonce` (the welcome
    /// saying `position_rad`), ending the service after `timeout_ms` of silence.
    fn open<T: Transport>(
        answers: A,
        (nonce, position_rad, timeout_ms): (u32, f64, u32),
        conn: u32,
        transport: &mut T,
    ) -> Self {
        let welcome = Welcome { nonce, position_rad, counts_per_rev: 0, torque_limit_nm: 0.0 };
        let mut session = Session::new(conn);
        session.send(transport, Body::Welcome(welcome));
        let now = Instant::now();
        Self {
            answers,
            session,
            welcome,
            timeout: Duration::from_millis(u64::from(timeout_ms)),
            heard: now,
            last_sent: now,
            updates: 0,
        }
    }

    /// VE updates answered so far.
    #[must_use]
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// What the connection sent, took and dropped.
    #[must_use]
    pub fn counters(&self) -> haptic_wire::Counters {
        self.session.counters
    }

    /// Handles a frame from the haptic side: an up message is answered at once; a repeated
    /// hello gets the welcome again; a stop ends the service.
    pub fn handle<T: Transport>(&mut self, transport: &mut T, frame: Frame) -> Option<ServiceEnd> {
        let nonce = match frame.body {
            Body::Hello(Hello { nonce, .. }) | Body::AxesHello(AxesHello { nonce, .. }) => Some(nonce),
            _ => None,
        };
        if let Some(nonce) = nonce {
            if frame.conn == 0 && nonce == self.welcome.nonce {
                self.send(transport, Body::Welcome(self.welcome));
            }
            return None;
        }
        match self.session.accept(frame)? {
            body @ (Body::Up(_) | Body::AxesUp(_)) => {
                self.heard = Instant::now();
                if let Some(answer) = self.answers.answer(&body) {
                    self.updates += 1;
                    self.send(transport, answer);
                }
                None
            }
            Body::Stop(_) => Some(ServiceEnd::Stopped),
            _ => {
                self.heard = Instant::now();
                None
            }
        }
    }

    /// Called when nothing arrived for a while: keeps a quiet connection alive, and ends it
    /// when the haptic side has been silent for the timeout.
    pub fn idle<T: Transport>(&mut self, transport: &mut T) -> Option<ServiceEnd> {
        if self.heard.elapsed() > self.timeout {
            return Some(ServiceEnd::Timeout);
        }
        if self.last_sent.elapsed() > self.timeout / 4 {
            self.send(transport, Body::Heartbeat(Heartbeat { sent_ns: 0, echo_ns: 0 }));
        }
        None
    }

    /// Tells the haptic side this VE is going away (shutting down).
    pub fn leave<T: Transport>(&mut self, transport: &mut T) {
        let stop = Stop {
            reason: StopReason::Leaving,
            ticks: self.updates,
            final_angle_rad: None,
            energy: EnergySample::default(),
            saturated_ticks: 0,
            telemetry_dropped: 0,
        };
        for _ in 0..3 {
            self.send(transport, Body::Stop(stop));
        }
    }

    fn send<T: Transport>(&mut self, transport: &mut T, body: Body) {
        self.session.send(transport, body);
        self.last_sent = Instant::now();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_driver::scheme::SchemeKind;

    fn hello() -> Hello {
        Hello {
            nonce: 1,
            scheme: SchemeKind::Wave,
            period_ns: 1_000_000,
            n: 50,
            b: 1.5,
            damping_nms_per_rad: 0.0,
            tuning: haptic_wire::Tuning::DEFAULT,
            downsample: haptic_wire::Downsample::Mean,
            velocity: haptic_wire::Velocity::Backward,
            position_rad: Some(0.0),
            ticks: 0,
            timeout_ms: 200,
            telemetry_every: 0,
            velocity_limit_rad_s: f64::INFINITY,
            config_len: 0,
            config_crc: 0,
        }
    }

    #[test]
    fn a_hello_must_ask_for_the_scheme_this_ve_runs() {
        let ours = SchemeConfig::paper();
        assert_eq!(check_hello(&hello(), &ours), Ok(()));
        let mismatch = |parameter, ours| Err(Refusal::Mismatch { parameter, ours });
        assert_eq!(
            check_hello(&Hello { scheme: SchemeKind::Conventional, ..hello() }, &ours),
            mismatch(Parameter::Scheme, 0.0)
        );
        assert_eq!(
            check_hello(&Hello { period_ns: 500_000, ..hello() }, &ours),
            mismatch(Parameter::Period, 1e-3)
        );
        assert_eq!(check_hello(&Hello { n: 20, ..hello() }, &ours), mismatch(Parameter::Ratio, 50.0));
        assert_eq!(check_hello(&Hello { b: 2.0, ..hello() }, &ours), mismatch(Parameter::Impedance, 1.5));
        let invalid = |parameter| Err(Refusal::Invalid { parameter });
        assert_eq!(
            check_hello(&Hello { position_rad: None, ..hello() }, &ours),
            invalid(Parameter::Position)
        );
        assert_eq!(
            check_hello(&Hello { position_rad: Some(f64::NAN), ..hello() }, &ours),
            invalid(Parameter::Position)
        );
        assert_eq!(check_hello(&Hello { timeout_ms: 0, ..hello() }, &ours), invalid(Parameter::Timeout));
        assert_eq!(check_hello(&Hello { b: 0.0, ..hello() }, &ours), invalid(Parameter::Impedance));
        // b is the wave scheme's: a conventional VE takes any
        let conventional = SchemeConfig { kind: haptic_driver::scheme::SchemeKind::Conventional, ..ours };
        let asked = Hello { scheme: SchemeKind::Conventional, b: 9.0, ..hello() };
        assert_eq!(check_hello(&asked, &conventional), Ok(()));
    }
}
