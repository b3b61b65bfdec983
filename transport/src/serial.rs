//! Zero-delimited frames on a serial line.

use haptic_wire::{Frame, FrameError, StreamDecoder, Transport};
use serialport::{SerialPort, TTYPort};
use std::io::{self, Read, Write};
use std::time::Duration;

/// A serial port (or one end of a pseudo-terminal) carrying frames, read and written
/// without blocking.
pub struct SerialTransport {
    port: TTYPort,
    /// The other end of a pseudo-terminal this side created, held open so that the line
    /// stays up while no one is on it.
    _other_end: Option<TTYPort>,
    decoder: Box<StreamDecoder>,
    buffer: Box<[u8; 1024]>,
    path: String,
}

impl core::fmt::Debug for SerialTransport {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SerialTransport").field("path", &self.path).finish_non_exhaustive()
    }
}

impl SerialTransport {
    /// Opens the serial port at `path` at `baud` bits per second, raw, 8N1.
    ///
    /// # Errors
    /// The port's error, naming what failed.
    pub fn open(path: &str, baud: u32) -> Result<Self, serialport::Error> {
        let port = serialport::new(path, baud).timeout(Duration::ZERO).open_native()?;
        Ok(Self::over(port, None, path.to_owned()))
    }

    /// A new pseudo-terminal: this side holds its master end; a peer opens the returned
    /// path as if it were a serial port ([`open`](Self::open)).
    ///
    /// # Errors
    /// The operating system's, if no pseudo-terminal can be made.
    pub fn pty() -> Result<(Self, String), serialport::Error> {
        let (mut master, slave) = TTYPort::pair()?;
        let path = slave.name().ok_or_else(|| {
            serialport::Error::new(serialport::ErrorKind::Unknown, "the pseudo-terminal has no name")
        })?;
        master.set_timeout(Duration::ZERO)?;
        Ok((Self::over(master, Some(slave), path.clone()), path))
    }

    fn over(port: TTYPort, other_end: Option<TTYPort>, path: String) -> Self {
        Self {
            port,
            _other_end: other_end,
            decoder: Box::new(StreamDecoder::new()),
            buffer: Box::new([0; 1024]),
            path,
        }
    }

    /// The port's path (for a pseudo-terminal: the path of the end a peer opens).
    #[must_use]
    pub fn path(&self) -> &str {
        &self.path
    }
}

impl Transport for SerialTransport {
    fn send(&mut self, frame: &[u8]) -> bool {
        // a frame cut short is resynchronized by the next delimiter; the peer counts it bad
        let mut written = 0;
        for _ in 0..4 {
            match self.port.write(&frame[written..]) {
                Ok(n) => written += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(_) => break,
            }
            if written == frame.len() {
                return true;
            }
        }
        false
    }

    fn poll<F: FnMut(Result<Frame, FrameError>)>(&mut self, mut each: F) {
        for _ in 0..crate::POLL_BUDGET_FRAMES {
            match self.port.read(&mut self.buffer[..]) {
                Ok(0) => return,
                Ok(n) => self.decoder.feed(&self.buffer[..n], &mut each),
                // nothing waiting (timed out), or no one on the other end (hung up)
                Err(_) => return,
            }
        }
    }

    // The one `unsafe` of the workspace: `serialport`'s port gives its descriptor only raw.
    #[allow(unsafe_code)]
    fn wait(&mut self, timeout_ns: u64) {
        use std::os::fd::{AsRawFd, BorrowedFd};
        // SAFETY: `borrow_raw` needs the descriptor to stay open for the borrow's lifetime. It
        // is the port's own, which `self` owns and keeps open (it closes on drop), and the
        // borrow lives only for this call, while `self` is borrowed mutably.
        let fd = unsafe { BorrowedFd::borrow_raw(self.port.as_raw_fd()) };
        crate::wait_readable(fd, timeout_ns);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_wire::{Body, Heartbeat, Session};

    #[test]
    fn frames_cross_a_pseudo_terminal_in_both_directions_and_garbage_is_skipped() {
        let (mut board, path) = SerialTransport::pty().unwrap();
        let mut host = SerialTransport::open(&path, 115_200).unwrap();
        let (mut a, mut b) = (Session::new(1), Session::new(1));
        let beat = |ns| Body::Heartbeat(Heartbeat { sent_ns: ns, echo_ns: 0 });
        assert!(host.send(&[0x55; 40]), "garbage, no delimiter yet");
        assert!(a.send(&mut host, beat(1)));
        assert!(b.send(&mut board, beat(2)));
        let (mut at_board, mut at_host) = (Vec::new(), Vec::new());
        for _ in 0..500 {
            b.poll(&mut board, |body| at_board.push(body));
            a.poll(&mut host, |body| at_host.push(body));
            if !at_board.is_empty() && !at_host.is_empty() {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        // the garbage ran into the first frame: both are one bad frame, counted
        assert_eq!(
            (at_board.len(), at_host, b.counters.checksum + b.counters.framing),
            (0, vec![beat(2)], 1)
        );
        assert!(a.send(&mut host, beat(3)));
        for _ in 0..500 {
            b.poll(&mut board, |body| at_board.push(body));
            if !at_board.is_empty() {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(at_board, vec![beat(3)]);
    }
}
