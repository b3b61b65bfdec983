//! A multi-axis run across an in-memory wire: the haptic side's [`RemoteAxesVe`] and a
//! [`VeService`] serving the VE half, every frame encoded, decoded and checked as on a real
//! transport, the service answering as soon as a frame is sent. The answers then arrive in
//! the step that sent `u_r`, as the in-process VE's do: the run must be the in-process run,
//! bit for bit, with or without messages lost on the way (the VE replaying them). A VE that
//! leaves or falls silent ends the run, and says why.

use haptic_driver::axes::{
    AxesConfig, AxesHaptic, AxesRunner, DownAxes, InlineVe, TaskHaptic, TaskVe, UpAxes, VeEnd, Vector,
};
use haptic_driver::link::{IdealLink, Link};
use haptic_hal::axes::MultiAxis;
use haptic_hal::kinematics::Kinematics;
use haptic_hal::VirtualClock;
use haptic_remote::{Axes, RemoteAxesVe, ServiceEnd, VeService};
use haptic_sim::pantograph::{PantographParams, SimPantograph};
use haptic_sim::task_hand::TaskHand;
use haptic_ve::space::HalfSpace;
use haptic_wire::{codec, AxesHello, Body, Frame, FrameError, Transport};
use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;
use std::time::Duration;

type Ve = TaskVe<2, HalfSpace<2>>;

/// Frames on their way to one end, encoded.
type Queue = Rc<RefCell<VecDeque<Vec<u8>>>>;

/// One end's sending half: into the other end's queue.
struct Into(Queue);

impl Transport for Into {
    fn send(&mut self, frame: &[u8]) -> bool {
        self.0.borrow_mut().push_back(frame.to_vec());
        true
    }
    fn poll<F: FnMut(Result<Frame, FrameError>)>(&mut self, _each: F) {}
}

/// The haptic side's transport: what it sends is handed to the VE's service at once (the
/// service opened by the first hello with a start), whose answers wait in `inbox`; an up
/// message whose sequence number `lost` picks is lost on the way.
struct Wire {
    inbox: Queue,
    service: Option<VeService<Axes<Ve, 2>>>,
    ve: Option<Ve>,
    ended: Option<ServiceEnd>,
    lost: fn(u64) -> bool,
}

impl Transport for Wire {
    fn send(&mut self, bytes: &[u8]) -> bool {
        let frame = codec::decode(&mut bytes.to_vec()).expect("a valid frame");
        let mut to_haptic = Into(Rc::clone(&self.inbox));
        match (&mut self.service, frame.body) {
            (None, Body::AxesHello(hello @ AxesHello { start: Some(_), .. })) => {
                let ve = self.ve.take().expect("one connection");
                self.service = Some(VeService::accept_axes(ve, &hello, 7, &mut to_haptic));
            }
            (Some(_), Body::AxesUp(up)) if (self.lost)(up.seq) => {}
            (Some(service), _) => self.ended = self.ended.or(service.handle(&mut to_haptic, frame)),
            _ => {}
        }
        true
    }
    fn poll<F: FnMut(Result<Frame, FrameError>)>(&mut self, mut each: F) {
        while let Some(mut bytes) = self.inbox.borrow_mut().pop_front() {
            each(codec::decode(&mut bytes));
        }
    }
}

fn wall() -> HalfSpace<2> {
    HalfSpace::new(Vector::<2>::new(0.0, 0.11), Vector::<2>::new(0.0, -1.0), 1000.0, 0.5).unwrap()
}

/// Loses the up messages `lost` picks by their sequence number (as the wire above does).
struct Losing {
    lost: fn(u64) -> bool,
    up: Option<UpAxes<2>>,
    down: Option<DownAxes<2>>,
}

impl Link<UpAxes<2>, DownAxes<2>> for Losing {
    fn send_up(&mut self, _tick: u64, message: UpAxes<2>) {
        if !(self.lost)(message.seq) {
            self.up = Some(message);
        }
    }
    fn take_up(&mut self, _tick: u64) -> Option<UpAxes<2>> {
        self.up.take()
    }
    fn send_down(&mut self, _tick: u64, message: DownAxes<2>) {
        self.down = Some(message);
    }
    fn take_down(&mut self, _tick: u64) -> Option<DownAxes<2>> {
        self.down.take()
    }
}

/// A 3-s push into the wall on the pantograph, the VE half behind `end` (`open` given the
/// port the device is first read at, motors off, before the run: a wire connects there),
/// across `link`: every step's record and the outcome.
fn run<E: VeEnd<2>, L: Link<UpAxes<2>, DownAxes<2>>>(
    end: &mut E,
    open: fn(&mut E, Vector<2>),
    link: &mut L,
) -> (Vec<String>, String) {
    let clock = VirtualClock::new();
    let params = PantographParams::default();
    let hand = TaskHand::pushing([0.0, 1.0], 0.05, 0.03);
    let mut device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
    let config = AxesConfig::paper(10.0).unwrap();
    let mut haptic = TaskHaptic::new(params.kinematics, &config);
    let first = haptic.start(&device.read_angles().unwrap()).unwrap();
    open(end, first);
    let mut steps = Vec::new();
    let outcome = AxesRunner::new(config.period_ns, 3_000)
        .run_with(&mut device, &clock, &mut haptic, end, link, |tick, _| {
            steps.push(format!("{tick:?}"));
        })
        .unwrap();
    (steps, format!("{outcome:?}"))
}

/// The VE at the other end of an in-memory wire, its answers into `inbox`.
fn remote(inbox: &Queue, lost: fn(u64) -> bool) -> RemoteAxesVe<Wire, 2> {
    let config = AxesConfig::paper(10.0).unwrap();
    let ve = Some(TaskVe::new(wall(), &config));
    let wire = Wire { inbox: Rc::clone(inbox), service: None, ve, ended: None, lost };
    RemoteAxesVe::new(wire, hello(), b"", Duration::from_secs(1))
}

/// Where the pantograph's end effector starts, m (its home pose).
fn home() -> Vector<2> {
    let kinematics = PantographParams::default().kinematics;
    Vector::<2>::from(kinematics.forward(&kinematics.home()).unwrap())
}

/// A run started without the connection ends at its first step, no torque commanded.
#[test]
fn a_run_started_before_the_connection_ends_at_its_first_step() {
    let mut remote = remote(&Queue::default(), |_| false);
    let clock = VirtualClock::new();
    let params = PantographParams::default();
    let hand = TaskHand::pushing([0.0, 1.0], 0.05, 0.03);
    let mut device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
    let config = AxesConfig::paper(10.0).unwrap();
    let mut haptic = TaskHaptic::new(params.kinematics, &config);
    let mut link = IdealLink::default();
    let result = AxesRunner::new(config.period_ns, 100).run_with(
        &mut device,
        &clock,
        &mut haptic,
        &mut remote,
        &mut link,
        |_, _| panic!("no step recorded"),
    );
    assert_eq!(result, Err(haptic_driver::axes::AxesError::VeStopped { tick: 0 }));
    assert_eq!(remote.fault(), Some(haptic_remote::LinkFault::NotConnected));
    assert_eq!(remote.link_stats().sent, 0, "no hello sent with the motors on");
}

/// The pantograph's hello (its start set by the connection).
fn hello() -> AxesHello {
    AxesHello {
        nonce: 3,
        axes: 2,
        period_ns: 1_000_000,
        n: 50,
        b: 10.0,
        start: None,
        timeout_ms: 60_000,
        config_len: 0,
        config_crc: 0,
    }
}

/// The run across the wire losing the up messages `lost` picks, against the in-process
/// run across a link that loses the same ones: step by step equal; the wire's figures.
fn across_the_wire_as_in_process(lost: fn(u64) -> bool) -> haptic_realtime::LinkStats {
    let config = AxesConfig::paper(10.0).unwrap();
    let mut inline_ve = TaskVe::new(wall(), &config);
    let mut link = Losing { lost, up: None, down: None };
    let (inline_steps, inline_outcome) = run(&mut InlineVe::new(&mut inline_ve), |_, _| {}, &mut link);

    let mut remote = remote(&Queue::default(), lost);
    let connect = |remote: &mut RemoteAxesVe<Wire, 2>, at| assert_eq!(remote.connect(at), Ok(()));
    let (steps, outcome) = run(&mut remote, connect, &mut IdealLink::default());
    assert_eq!(remote.fault(), None);
    assert_eq!(outcome, inline_outcome);
    assert_eq!(steps.len(), inline_steps.len());
    for (k, (ours, theirs)) in steps.iter().zip(&inline_steps).enumerate() {
        assert_eq!(ours, theirs, "step {k}");
    }
    remote.close();
    remote.link_stats()
}

#[test]
fn a_run_across_the_wire_is_the_in_process_run_bit_for_bit() {
    let link = across_the_wire_as_in_process(|_| false);
    assert_eq!((link.received, link.lost, link.invalid), (61, 0, 0), "the welcome and 60 answers");
}

/// The VE replays what was lost from the running sums the frames carry, as in one process;
/// the haptic side's hold bridges the missing answers on its account.
#[test]
fn a_wire_that_loses_every_third_message_is_a_link_that_does() {
    let link = across_the_wire_as_in_process(|seq| seq % 3 == 1);
    assert_eq!(link.received, 1 + 40, "the welcome and the answers to 40 of 60");
}

#[test]
fn a_ve_that_falls_silent_ends_the_run_within_its_timeout_kept_alive_until_then() {
    /// Welcomes the hello, then says nothing; counts the heartbeats it is sent.
    struct Silent {
        inbox: VecDeque<Vec<u8>>,
        heartbeats: Rc<RefCell<u32>>,
    }
    impl Transport for Silent {
        fn send(&mut self, bytes: &[u8]) -> bool {
            match codec::decode(&mut bytes.to_vec()).unwrap().body {
                Body::AxesHello(hello) => {
                    let mut to_haptic = Into(Rc::default());
                    let welcome = haptic_wire::Welcome {
                        nonce: hello.nonce,
                        position_rad: 0.0,
                        counts_per_rev: 0,
                        torque_limit_nm: 0.0,
                    };
                    haptic_wire::Session::new(9).send(&mut to_haptic, Body::Welcome(welcome));
                    self.inbox.extend(to_haptic.0.take());
                }
                Body::Heartbeat(_) => *self.heartbeats.borrow_mut() += 1,
                _ => {}
            }
            true
        }
        fn poll<F: FnMut(Result<Frame, FrameError>)>(&mut self, mut each: F) {
            while let Some(mut bytes) = self.inbox.pop_front() {
                each(codec::decode(&mut bytes));
            }
        }
    }
    let heartbeats = Rc::default();
    let silent = Silent { inbox: VecDeque::new(), heartbeats: Rc::clone(&heartbeats) };
    // (long enough that a stall of the test's thread of a few tens of ms, seen on a loaded
    // machine, cannot leave fewer than two quarters of it)
    let hello = AxesHello { timeout_ms: 400, ..hello() };
    let mut remote = RemoteAxesVe::<_, 2>::new(silent, hello, b"", Duration::from_secs(1));
    assert_eq!(remote.connect(Vector::<2>::zeros()), Ok(()));
    let started = std::time::Instant::now();
    while remote.alive() && started.elapsed() < Duration::from_secs(2) {
        remote.arrived(|_| panic!("no answer"));
        std::thread::sleep(Duration::from_millis(1));
    }
    let took = started.elapsed();
    assert_eq!(remote.fault(), Some(haptic_remote::LinkFault::Timeout { timeout_ms: 400 }));
    assert!(took >= Duration::from_millis(400) && took < Duration::from_millis(1500), "{took:?}");
    // a heartbeat every quarter of the timeout while nothing else was sent
    assert!(*heartbeats.borrow() >= 2, "{} heartbeats", heartbeats.borrow());
}

#[test]
fn a_ve_that_leaves_ends_the_run_and_says_why() {
    let inbox = Queue::default();
    let mut remote = remote(&inbox, |_| false);
    assert_eq!(remote.connect(home()), Ok(()));
    remote.start(home());
    assert!(remote.alive());
    // the VE says it is going away
    {
        let stop = Body::Stop(haptic_wire::Stop {
            reason: haptic_wire::StopReason::Leaving,
            ticks: 0,
            final_angle_rad: None,
            energy: Default::default(),
            saturated_ticks: 0,
            telemetry_dropped: 0,
        });
        let frame = Frame { version: haptic_wire::VERSION, conn: 7, seq: 1, body: stop };
        let mut bytes = [0; haptic_wire::MAX_ENCODED];
        let len = codec::encode(&frame, &mut bytes).unwrap();
        inbox.borrow_mut().push_back(bytes[..len].to_vec());
    }
    remote.arrived(|_| panic!("no answer"));
    assert!(!remote.alive());
    assert_eq!(remote.fault(), Some(haptic_remote::LinkFault::PeerLeft));
}
