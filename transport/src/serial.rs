//! Zero-delimited frames on a serial line.

use haptic_wire::{Frame, FrameError, Key, StreamDecoder, Transport};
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

    /// Authenticates every frame with `key` from now on, both ways (`None`: unkeyed frames,
    /// the default; see [`haptic_wire::codec::decode_with`]). Bytes of a frame already
    /// partly received are decoded with the new key.
    pub fn set_key(&mut self, key: Option<Key>) {
        *self.decoder = StreamDecoder::keyed(key);
    }

    /// Makes the line exclusive (`true`: every further `open(2)` of its path fails with
    /// `EBUSY`, for every process without `CAP_SYS_ADMIN`), or opens it to others again
    /// (`false`). On a pseudo-terminal this side made, it applies to the end a peer opens:
    /// call it once the peer has opened it (its hello arrived), so that no third process
    /// can read or write the line during the run. A port [`open`](Self::open)ed here is
    /// already exclusive (as `serialport` opens ports).
    ///
    /// # Errors
    /// The operating system's (`ENOTTY` on a file that is not a terminal).
    pub fn set_exclusive(&mut self, exclusive: bool) -> io::Result<()> {
        use std::os::fd::AsRawFd;
        let fd = self._other_end.as_ref().map_or(self.port.as_raw_fd(), AsRawFd::as_raw_fd);
        let request = if exclusive { libc::TIOCEXCL } else { libc::TIOCNXCL };
        // The second `unsafe` of the crate: `ioctl(2)` is variadic, hence unsafe to call.
        // SAFETY: TIOCEXCL and TIOCNXCL take no argument (none is passed) and only set or
        // clear a flag of the terminal; `fd` is a descriptor `self` owns (the port, or the
        // other end it holds), open for the whole call since `self` is borrowed mutably.
        #[allow(unsafe_code)]
        let result = unsafe { libc::ioctl(fd, request) };
        if result == -1 {
            return Err(io::Error::last_os_error());
        }
        Ok(())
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

    // The first `unsafe` of the crate: `serialport`'s port gives its descriptor only raw.
    #[allow(unsafe_code)]
    fn wait(&mut self, timeout_ns: u64) {
        use std::os::fd::{AsRawFd, BorrowedFd};
        // SAFETY: `borrow_raw` needs the descriptor to stay open for the borrow's lifetime. It
        // is the port's own, which `self` owns and keeps open (it closes on drop), and the
        // borrow lives only for this call, while `self` is borrowed mutably.
        let fd = unsafe { BorrowedFd::borrow_raw(self.port.as_raw_fd()) };
        crate::wait_readable(fd, timeout_ns);
    }

    fn key(&self) -> Option<&Key> {
        self.decoder.key()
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

    #[test]
    fn an_exclusive_pseudo_terminal_cannot_be_opened_again_without_cap_sys_admin() {
        let (mut board, path) = SerialTransport::pty().unwrap();
        let _host = std::fs::OpenOptions::new().read(true).write(true).open(&path).unwrap();
        board.set_exclusive(true).unwrap();
        // a third process, without CAP_SYS_ADMIN (which TIOCEXCL does not bind), when the
        // test runs as root: `setpriv` drops it from the bounding set before the exec
        let third = |path: &str| {
            std::process::Command::new("setpriv")
                .args([
                    "--inh-caps=-all",
                    "--bounding-set=-sys_admin",
                    "sh",
                    "-c",
                    &format!("exec 3<>{path}"),
                ])
                .output()
                .or_else(|_| {
                    std::process::Command::new("sh").args(["-c", &format!("exec 3<>{path}")]).output()
                })
                .unwrap()
        };
        let refused = third(&path);
        assert!(!refused.status.success(), "opened an exclusive line");
        assert!(String::from_utf8_lossy(&refused.stderr).contains("busy"), "{refused:?}");
        board.set_exclusive(false).unwrap();
        assert!(third(&path).status.success(), "open to others again");
    }

    #[test]
    fn a_keyed_line_takes_keyed_frames_only() {
        use haptic_wire::{End, KEY_LEN};
        let (mut board, path) = SerialTransport::pty().unwrap();
        let mut host = SerialTransport::open(&path, 115_200).unwrap();
        board.set_key(Some(Key::new(&[8; KEY_LEN], End::Acceptor)));
        let beat = Body::Heartbeat(Heartbeat { sent_ns: 1, echo_ns: 0 });
        assert!(Session::new(1).send(&mut host, beat), "unkeyed");
        host.set_key(Some(Key::new(&[8; KEY_LEN], End::Opener)));
        assert!(Session::new(1).send(&mut host, beat), "keyed");
        let mut seen = Vec::new();
        for _ in 0..500 {
            board.poll(|r| seen.push(r.map(|f| f.body)));
            if seen.len() == 2 {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(seen, vec![Err(FrameError::Unkeyed), Ok(beat)]);
        assert_eq!(board.key().map(Key::end), Some(End::Acceptor));
    }
}
