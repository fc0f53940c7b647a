//! Modbus RTU frames tunnelled over TCP, as an RS-485-to-Ethernet gateway (a serial-device
//! server) or the UR RS485 URCap (port 54321) carries them: the same bytes as on the wire, CRC
//! included, no MBAP header. This is not Modbus TCP (port 502), which frames differently.
//!
//! - [`TcpTransport`]: the driver's end, a [`Transport`] over a `TcpStream`.
//! - [`TcpEmulatorServer`]: a [`GripperEmulator`] behind a `TcpListener`, for tests and
//!   `emulate`; the gripper keeps its state across connections, as a gripper behind a gateway
//!   does when the TCP link drops.

use crate::emulator::{EmulatorConfig, GripperEmulator};
use crate::transport::Transport;
use std::io::{self, ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How long a write may block before it is an error (a peer that stopped reading).
const WRITE_TIMEOUT: Duration = Duration::from_secs(1);

/// The driver's end of an RTU-over-TCP link.
#[derive(Debug)]
pub struct TcpTransport {
    stream: TcpStream,
}

impl TcpTransport {
    /// Connects to `addr` within `timeout`. Nagle is off: Modbus frames are small and each one
    /// waits for its reply.
    pub fn connect(addr: SocketAddr, timeout: Duration) -> io::Result<Self> {
        Self::from_stream(TcpStream::connect_timeout(&addr, timeout)?)
    }

    /// As [`TcpTransport::connect`], to the first address of a host name (`"gateway:54321"`)
    /// that answers.
    pub fn connect_to(addr: impl ToSocketAddrs, timeout: Duration) -> io::Result<Self> {
        let mut last = io::Error::new(ErrorKind::InvalidInput, "no address to connect to");
        for a in addr.to_socket_addrs()? {
            match Self::connect(a, timeout) {
                Ok(t) => return Ok(t),
                Err(e) => last = e,
            }
        }
        Err(last)
    }

    /// Uses a connected stream.
    pub fn from_stream(stream: TcpStream) -> io::Result<Self> {
        stream.set_nodelay(true)?;
        stream.set_nonblocking(false)?;
        stream.set_write_timeout(Some(WRITE_TIMEOUT))?;
        Ok(Self { stream })
    }

    /// The gateway's address.
    pub fn peer_addr(&self) -> io::Result<SocketAddr> {
        self.stream.peer_addr()
    }
}

/// `Ok(0)` from a TCP read is the peer closing, which must not read as "nothing in time".
fn closed() -> io::Error {
    io::Error::new(
        ErrorKind::BrokenPipe,
        "RTU-over-TCP peer closed the connection",
    )
}

/// One read that does not block: `Ok(0)` when nothing is waiting.
fn read_now(stream: &mut TcpStream, buf: &mut [u8]) -> io::Result<usize> {
    stream.set_nonblocking(true)?;
    let r = stream.read(buf);
    stream.set_nonblocking(false)?;
    match r {
        Ok(0) => Err(closed()),
        Ok(n) => Ok(n),
        Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::Interrupted) => Ok(0),
        Err(e) => Err(e),
    }
}

impl Transport for TcpTransport {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.stream.write_all(bytes)
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        // `set_read_timeout(Some(ZERO))` is an error: a zero wait is a non-blocking read.
        if timeout.is_zero() {
            return read_now(&mut self.stream, buf);
        }
        self.stream.set_read_timeout(Some(timeout))?;
        match self.stream.read(buf) {
            Ok(0) => Err(closed()),
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(e),
        }
    }

    fn discard_input(&mut self) -> io::Result<()> {
        let mut buf = [0u8; 256];
        // Bounded: a peer streaming garbage cannot hold us here.
        for _ in 0..64 {
            if read_now(&mut self.stream, &mut buf)? == 0 {
                break;
            }
        }
        Ok(())
    }
}

/// The emulator's end: a listener that serves one connection at a time. A new connection
/// replaces the current one (a gateway whose client vanished without closing must not lock the
/// next one out); with no connection, reads wait for one and replies are dropped.
struct AcceptingTransport {
    listener: TcpListener,
    stream: Option<TcpStream>,
    connections: Arc<AtomicU64>,
}

impl AcceptingTransport {
    /// Takes a waiting connection, if any.
    fn accept(&mut self) {
        // WouldBlock (nobody waiting) or a connection reset before accept: nothing to take.
        let Ok((stream, _)) = self.listener.accept() else {
            return;
        };
        let ready = stream.set_nodelay(true).is_ok()
            && stream.set_nonblocking(true).is_ok()
            && stream.set_write_timeout(Some(WRITE_TIMEOUT)).is_ok();
        if ready {
            self.stream = Some(stream);
            self.connections.fetch_add(1, Ordering::SeqCst);
        }
    }
}

impl Transport for AcceptingTransport {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        let Some(stream) = self.stream.as_mut() else {
            return Ok(());
        };
        // The stream is non-blocking for reads; a reply is tiny, so a short retry on WouldBlock
        // is enough. A dead peer drops the connection, not the emulator.
        let deadline = Instant::now() + WRITE_TIMEOUT;
        let mut rest = bytes;
        while !rest.is_empty() {
            match stream.write(rest) {
                Ok(0) => break,
                Ok(n) => rest = &rest[n..],
                Err(e) if e.kind() == ErrorKind::WouldBlock && Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_micros(200));
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(_) => break,
            }
        }
        if !rest.is_empty() {
            self.stream = None;
        }
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let deadline = Instant::now() + timeout;
        loop {
            self.accept();
            if let Some(stream) = self.stream.as_mut() {
                match stream.read(buf) {
                    Ok(0) => self.stream = None, // the client closed: wait for the next
                    Ok(n) => return Ok(n),
                    Err(e)
                        if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::Interrupted) => {}
                    Err(_) => self.stream = None,
                }
            }
            if Instant::now() >= deadline {
                return Ok(0);
            }
            std::thread::sleep(Duration::from_micros(500));
        }
    }
}

/// A [`GripperEmulator`] served over TCP (RTU frames, no MBAP) until dropped.
///
/// It dereferences to the emulator, so a test scripts it as usual
/// (`server.set_object_width(..)`, `server.set_fault(..)`, `server.set_silent(..)`, ...).
pub struct TcpEmulatorServer {
    emulator: GripperEmulator,
    local_addr: SocketAddr,
    connections: Arc<AtomicU64>,
}

impl TcpEmulatorServer {
    /// The address it listens on (the real port when bound to port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// Connections accepted so far.
    pub fn connections(&self) -> u64 {
        self.connections.load(Ordering::SeqCst)
    }

    /// The emulator behind the listener.
    pub fn emulator(&self) -> &GripperEmulator {
        &self.emulator
    }
}

impl std::ops::Deref for TcpEmulatorServer {
    type Target = GripperEmulator;
    fn deref(&self) -> &GripperEmulator {
        &self.emulator
    }
}

impl GripperEmulator {
    /// Listens on `addr` (e.g. `127.0.0.1:0` for an ephemeral port, `127.0.0.1:54321`) and
    /// serves RTU frames over each accepted connection in turn. Binding errors are returned;
    /// connection errors later only end that connection.
    pub fn serve_tcp(addr: SocketAddr, config: EmulatorConfig) -> io::Result<TcpEmulatorServer> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let local_addr = listener.local_addr()?;
        let connections = Arc::new(AtomicU64::new(0));
        let transport = AcceptingTransport {
            listener,
            stream: None,
            connections: Arc::clone(&connections),
        };
        Ok(TcpEmulatorServer {
            emulator: GripperEmulator::with_config(transport, config),
            local_addr,
            connections,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transport_reads_writes_times_out_and_sees_the_close() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let mut client = TcpTransport::connect(addr, Duration::from_secs(1)).unwrap();
        let (mut server, _) = listener.accept().unwrap();
        assert_eq!(client.peer_addr().unwrap(), addr);

        client.send(&[1, 2, 3]).unwrap();
        let mut buf = [0u8; 8];
        server
            .set_read_timeout(Some(Duration::from_secs(1)))
            .unwrap();
        assert_eq!(server.read(&mut buf).unwrap(), 3);

        let t = Instant::now();
        assert_eq!(client.recv(&mut buf, Duration::from_millis(20)).unwrap(), 0);
        assert!(t.elapsed() >= Duration::from_millis(15));
        assert_eq!(client.recv(&mut buf, Duration::ZERO).unwrap(), 0);

        server.write_all(&[9, 9, 9, 9]).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        client.discard_input().unwrap();
        assert_eq!(client.recv(&mut buf, Duration::from_millis(5)).unwrap(), 0);

        server.write_all(&[7]).unwrap();
        assert_eq!(client.recv(&mut buf, Duration::from_secs(1)).unwrap(), 1);
        assert_eq!(buf[0], 7);

        drop(server);
        let err = client.recv(&mut buf, Duration::from_secs(1)).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::BrokenPipe);
    }

    #[test]
    fn connecting_to_nothing_is_an_error() {
        let addr = {
            let l = TcpListener::bind("127.0.0.1:0").unwrap();
            l.local_addr().unwrap()
        };
        assert!(TcpTransport::connect(addr, Duration::from_millis(300)).is_err());
        assert!(TcpTransport::connect_to("127.0.0.1:1", Duration::from_millis(300)).is_err());
    }
}
