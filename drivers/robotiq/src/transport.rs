//! The byte link under Modbus RTU, and an in-memory duplex for tests and the emulator.

use std::collections::VecDeque;
use std::io;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// A byte stream with a bounded read: a serial port, a pty, a TCP tunnel, an in-memory pipe.
pub trait Transport: Send + 'static {
    /// Writes all of `bytes`.
    fn send(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// Reads what has arrived into `buf`, waiting at most `timeout` for the first byte.
    /// `Ok(0)` means nothing arrived in time.
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize>;
    /// Drops whatever has arrived and not been read (resynchronisation after a bad frame).
    fn discard_input(&mut self) -> io::Result<()> {
        let mut buf = [0u8; 256];
        while self.recv(&mut buf, Duration::ZERO)? > 0 {}
        Ok(())
    }
}

impl<T: Transport + ?Sized> Transport for Box<T> {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        (**self).send(bytes)
    }
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        (**self).recv(buf, timeout)
    }
    fn discard_input(&mut self) -> io::Result<()> {
        (**self).discard_input()
    }
}

#[derive(Debug, Default)]
struct Pipe {
    bytes: Mutex<(VecDeque<u8>, bool)>,
    arrived: Condvar,
}

/// One end of an in-memory full-duplex byte link ([`duplex`]). Dropping an end closes it: the
/// other end's reads then fail with `BrokenPipe` once drained, and its writes fail at once.
#[derive(Debug)]
pub struct DuplexEnd {
    rx: Arc<Pipe>,
    tx: Arc<Pipe>,
}

/// Two connected ends: what one sends, the other receives.
pub fn duplex() -> (DuplexEnd, DuplexEnd) {
    let a = Arc::new(Pipe::default());
    let b = Arc::new(Pipe::default());
    (
        DuplexEnd {
            rx: a.clone(),
            tx: b.clone(),
        },
        DuplexEnd { rx: b, tx: a },
    )
}

impl Transport for DuplexEnd {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        let mut g = self.tx.bytes.lock().unwrap_or_else(|p| p.into_inner());
        if g.1 {
            return Err(io::ErrorKind::BrokenPipe.into());
        }
        g.0.extend(bytes);
        self.tx.arrived.notify_all();
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let deadline = Instant::now() + timeout;
        let mut g = self.rx.bytes.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            if !g.0.is_empty() {
                let n = buf.len().min(g.0.len());
                for (slot, b) in buf.iter_mut().zip(g.0.drain(..n)) {
                    *slot = b;
                }
                return Ok(n);
            }
            if g.1 {
                return Err(io::ErrorKind::BrokenPipe.into());
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(0);
            }
            g = self
                .rx
                .arrived
                .wait_timeout(g, deadline - now)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }
}

impl Drop for DuplexEnd {
    fn drop(&mut self) {
        for pipe in [&self.rx, &self.tx] {
            pipe.bytes.lock().unwrap_or_else(|p| p.into_inner()).1 = true;
            pipe.arrived.notify_all();
        }
    }
}

/// Reads one frame whose length `len_of` tells from its first bytes, within `timeout` in all.
///
/// `Ok(None)`: nothing at all arrived. A frame cut short by the timeout is returned as it is
/// (the decoder reports it as short).
pub(crate) fn read_frame<T: Transport + ?Sized>(
    t: &mut T,
    timeout: Duration,
    len_of: impl Fn(&[u8]) -> Result<Option<usize>, crate::protocol::FrameError>,
) -> io::Result<Option<Result<Vec<u8>, crate::protocol::FrameError>>> {
    let deadline = Instant::now() + timeout;
    let mut frame = Vec::with_capacity(16);
    let mut buf = [0u8; crate::protocol::MAX_FRAME];
    loop {
        let want = match len_of(&frame) {
            Ok(Some(n)) => n.min(crate::protocol::MAX_FRAME),
            Ok(None) => frame.len() + 1,
            Err(e) => return Ok(Some(Err(e))),
        };
        if frame.len() >= want {
            return Ok(Some(Ok(frame)));
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(if frame.is_empty() {
                None
            } else {
                Some(Ok(frame))
            });
        }
        let n = t.recv(&mut buf[..want - frame.len()], left)?;
        frame.extend_from_slice(&buf[..n]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplex_carries_bytes_both_ways_and_times_out() {
        let (mut a, mut b) = duplex();
        a.send(&[1, 2, 3]).unwrap();
        let mut buf = [0u8; 8];
        assert_eq!(b.recv(&mut buf, Duration::from_millis(10)).unwrap(), 3);
        assert_eq!(&buf[..3], &[1, 2, 3]);
        assert_eq!(b.recv(&mut buf, Duration::from_millis(5)).unwrap(), 0);
        b.send(&[4]).unwrap();
        assert_eq!(a.recv(&mut buf, Duration::from_millis(10)).unwrap(), 1);
        drop(b);
        assert!(a.send(&[0]).is_err());
        assert!(a.recv(&mut buf, Duration::from_millis(5)).is_err());
    }
}
