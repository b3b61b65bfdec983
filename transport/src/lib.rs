//! Transports for the haptic wire protocol ([`haptic_wire`]): [`UdpTransport`] (one frame
//! per datagram) and [`SerialTransport`] (zero-delimited frames on a serial line, or on a
//! pseudo-terminal standing in for one). Both implement [`haptic_wire::Transport`]: sends
//! and receives never block, so a control loop can call them every step.
//!
//! ```
//! use haptic_transport::UdpTransport;
//! use haptic_wire::{Body, Heartbeat, Session, Transport};
//! let mut server = UdpTransport::bind("127.0.0.1:0".parse().unwrap()).unwrap();
//! let mut client = UdpTransport::connect(server.local_addr().unwrap()).unwrap();
//! let mut session = Session::new(0);
//! assert!(session.send(&mut client, Body::Heartbeat(Heartbeat { sent_ns: 1, echo_ns: 0 })));
//! let mut got = None;
//! for _ in 0..1000 {
//!     server.poll(|frame| got = Some(frame));
//!     if got.is_some() { break }
//!     std::thread::sleep(std::time::Duration::from_millis(1));
//! }
//! assert_eq!(got.unwrap().unwrap().seq, 0);
//! ```

#![deny(unsafe_code)] // two exceptions, each with its argument: `serial.rs`, `SerialTransport::wait` and `set_exclusive`
#![warn(missing_docs)]

mod serial;
mod udp;

pub use serial::SerialTransport;
pub use udp::UdpTransport;

/// Blocks until `fd` is readable or `timeout_ns` has passed.
fn wait_readable<Fd: std::os::fd::AsFd>(fd: Fd, timeout_ns: u64) {
    use rustix::event::{poll, PollFd, PollFlags, Timespec};
    let timeout = Timespec {
        tv_sec: i64::try_from(timeout_ns / 1_000_000_000).unwrap_or(i64::MAX),
        tv_nsec: (timeout_ns % 1_000_000_000) as _,
    };
    let mut fds = [PollFd::new(&fd, PollFlags::IN)];
    // an error (a signal) returns early: the caller polls and waits again
    let _ = poll(&mut fds, Some(&timeout));
}

/// The most datagrams or bytes one poll takes, so that a flood cannot stall the caller's
/// step: what is left waits for the next poll (or is dropped by the operating system).
pub const POLL_BUDGET_FRAMES: usize = 64;
