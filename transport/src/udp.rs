//! One frame per UDP datagram.

use haptic_wire::{codec, Frame, FrameError, Key, Transport};
use std::io;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, UdpSocket};

/// A non-blocking UDP socket that talks to one peer at a time.
#[derive(Debug)]
pub struct UdpTransport {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    foreign: u64,
    buffer: Box<[u8; 2048]>,
    key: Option<Key>,
}

impl UdpTransport {
    /// A socket bound to `local` (use `127.0.0.1`: binding another address is explicit) that
    /// takes frames from anyone until [`lock`](Self::lock)ed to a peer.
    ///
    /// # Errors
    /// The operating system's, if the address cannot be bound.
    pub fn bind(local: SocketAddr) -> io::Result<Self> {
        let socket = UdpSocket::bind(local)?;
        socket.set_nonblocking(true)?;
        Ok(Self { socket, peer: None, foreign: 0, buffer: Box::new([0; 2048]), key: None })
    }

    /// A socket that talks to `peer` only, bound to an ephemeral port of the loopback
    /// interface when the peer is on it, else of every interface.
    ///
    /// # Errors
    /// The operating system's.
    pub fn connect(peer: SocketAddr) -> io::Result<Self> {
        let any: IpAddr = match (peer.ip().is_loopback(), peer) {
            (true, SocketAddr::V4(_)) => Ipv4Addr::LOCALHOST.into(),
            (true, SocketAddr::V6(_)) => Ipv6Addr::LOCALHOST.into(),
            (false, SocketAddr::V4(_)) => Ipv4Addr::UNSPECIFIED.into(),
            (false, SocketAddr::V6(_)) => Ipv6Addr::UNSPECIFIED.into(),
        };
        let mut transport = Self::bind(SocketAddr::new(any, 0))?;
        transport.lock(Some(peer));
        Ok(transport)
    }

    /// The address the socket is bound to.
    ///
    /// # Errors
    /// The operating system's.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Talks to `peer` only from now on (`None`: takes frames from anyone, and sends to no
    /// one). Datagrams from other addresses are dropped and counted.
    pub fn lock(&mut self, peer: Option<SocketAddr>) {
        self.peer = peer;
    }

    /// Authenticates every frame with `key` from now on, both ways (`None`: unkeyed frames,
    /// the default): frames are sent keyed, and only keyed frames of the other end with a
    /// right tag are taken (see [`haptic_wire::codec::decode_with`]).
    pub fn set_key(&mut self, key: Option<Key>) {
        self.key = key;
    }

    /// The peer it is locked to.
    #[must_use]
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }

    /// Datagrams dropped for coming from another address than the peer.
    #[must_use]
    pub fn foreign(&self) -> u64 {
        self.foreign
    }

    /// Sends an encoded frame to `to`, without blocking.
    pub fn send_to(&mut self, to: SocketAddr, frame: &[u8]) -> bool {
        matches!(self.socket.send_to(frame, to), Ok(n) if n == frame.len())
    }

    /// Calls `each` with the sender and the frame (or error) of every datagram waiting, at
    /// most [`POLL_BUDGET_FRAMES`](crate::POLL_BUDGET_FRAMES) of them; from every address.
    pub fn poll_from<F: FnMut(SocketAddr, Result<Frame, FrameError>)>(&mut self, mut each: F) {
        for _ in 0..crate::POLL_BUDGET_FRAMES {
            match self.socket.recv_from(&mut self.buffer[..]) {
                Ok((len, from)) => each(from, codec::decode_with(&mut self.buffer[..len], self.key.as_ref())),
                // nothing waiting; or an ICMP error from an earlier send (the peer is gone),
                // which the caller's timeout covers
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => return,
                Err(_) => {}
            }
        }
    }
}

impl Transport for UdpTransport {
    fn send(&mut self, frame: &[u8]) -> bool {
        match self.peer {
            Some(peer) => self.send_to(peer, frame),
            None => false,
        }
    }

    fn poll<F: FnMut(Result<Frame, FrameError>)>(&mut self, mut each: F) {
        let peer = self.peer;
        let mut foreign = 0;
        self.poll_from(|from, result| {
            if peer.is_none_or(|p| p == from) {
                each(result);
            } else {
                foreign += 1;
            }
        });
        self.foreign += foreign;
    }

    fn wait(&mut self, timeout_ns: u64) {
        crate::wait_readable(&self.socket, timeout_ns);
    }

    fn key(&self) -> Option<&Key> {
        self.key.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn datagrams_from_another_address_are_dropped_and_counted() {
        let mut server = UdpTransport::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        let address = server.local_addr().unwrap();
        let mut friend = UdpTransport::connect(address).unwrap();
        let mut stranger = UdpTransport::connect(address).unwrap();
        server.lock(Some(friend.local_addr().unwrap()));
        let mut session = haptic_wire::Session::new(0);
        let body = haptic_wire::Body::Heartbeat(haptic_wire::Heartbeat { sent_ns: 0, echo_ns: 0 });
        assert!(session.send(&mut stranger, body));
        assert!(session.send(&mut friend, body));
        let mut taken = 0;
        for _ in 0..500 {
            server.poll(|r| taken += u32::from(r.is_ok()));
            if taken > 0 && server.foreign() > 0 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        assert_eq!((taken, server.foreign()), (1, 1));
    }

    #[test]
    fn with_a_key_only_the_other_ends_keyed_frames_are_taken() {
        use haptic_wire::{Body, End, Heartbeat, Session, KEY_LEN};
        let mut server = UdpTransport::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        let address = server.local_addr().unwrap();
        server.set_key(Some(Key::new(&[3; KEY_LEN], End::Acceptor)));
        let mut friend = UdpTransport::connect(address).unwrap();
        friend.set_key(Some(Key::new(&[3; KEY_LEN], End::Opener)));
        let mut stranger = UdpTransport::connect(address).unwrap();
        let mut forger = UdpTransport::connect(address).unwrap();
        forger.set_key(Some(Key::new(&[4; KEY_LEN], End::Opener)));
        let body = Body::Heartbeat(Heartbeat { sent_ns: 0, echo_ns: 0 });
        assert!(Session::new(0).send(&mut stranger, body));
        assert!(Session::new(0).send(&mut forger, body));
        assert!(Session::new(0).send(&mut friend, body));
        let mut results = Vec::new();
        for _ in 0..500 {
            server.poll(|r| results.push(r.map(|f| f.body)));
            if results.len() == 3 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        results.sort_by_key(|r| format!("{r:?}"));
        assert_eq!(results, vec![Err(FrameError::Unauthenticated), Err(FrameError::Unkeyed), Ok(body)]);
        assert!(!format!("{server:?}").contains("[3"), "no secret in Debug: {server:?}");
    }
}
