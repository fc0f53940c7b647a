//! A serial port (or pty) as a [`Transport`]: raw termios, 8N1, the given baud rate, `poll`
//! for the read timeout. Unix only; rustix's termios, so no libudev.

use crate::emulator::{EmulatorConfig, GripperEmulator};
use crate::transport::Transport;
use rustix::event::{PollFd, PollFlags, Timespec, poll};
use rustix::fd::{AsFd, OwnedFd};
use rustix::fs::{Mode, OFlags};
use rustix::termios::{self, ControlModes, OptionalActions, QueueSelector, SpecialCodeIndex};
use std::io;
use std::path::Path;
use std::time::Duration;

/// The Robotiq link's baud rate.
pub const ROBOTIQ_BAUD: u32 = 115_200;

/// A tty opened raw at 8N1 (the Robotiq USB adapter is `/dev/ttyUSB*`).
#[derive(Debug)]
pub struct SerialTransport {
    fd: OwnedFd,
}

impl SerialTransport {
    /// Opens `path` read/write (not as the controlling terminal) and configures it.
    pub fn open(path: impl AsRef<Path>, baud: u32) -> io::Result<Self> {
        let fd = rustix::fs::open(
            path.as_ref(),
            OFlags::RDWR | OFlags::NOCTTY | OFlags::CLOEXEC | OFlags::NONBLOCK,
            Mode::empty(),
        )?;
        Self::from_fd(fd, baud)
    }

    /// Configures an open tty: raw, 8 data bits, no parity, 1 stop bit, no flow control,
    /// `baud`, reads return what is there (VMIN = VTIME = 0); then flushes both queues.
    pub fn from_fd(fd: OwnedFd, baud: u32) -> io::Result<Self> {
        let mut t = termios::tcgetattr(&fd)?;
        t.make_raw();
        t.control_modes
            .remove(ControlModes::CSIZE | ControlModes::PARENB | ControlModes::CSTOPB);
        t.control_modes.remove(ControlModes::CRTSCTS);
        t.control_modes
            .insert(ControlModes::CS8 | ControlModes::CREAD | ControlModes::CLOCAL);
        t.special_codes[SpecialCodeIndex::VMIN] = 0;
        t.special_codes[SpecialCodeIndex::VTIME] = 0;
        t.set_speed(baud)?;
        termios::tcsetattr(&fd, OptionalActions::Now, &t)?;
        termios::tcflush(&fd, QueueSelector::IOFlush)?;
        Ok(Self { fd })
    }

    /// The configured input speed, as the tty reports it.
    pub fn speed(&self) -> io::Result<u32> {
        Ok(termios::tcgetattr(&self.fd)?.input_speed())
    }
}

/// Waits for `fd` to be readable or `timeout`; true if readable.
fn wait_readable(fd: impl AsFd, timeout: Duration) -> io::Result<bool> {
    let ts = Timespec {
        tv_sec: timeout.as_secs().min(i64::MAX as u64) as i64,
        tv_nsec: i64::from(timeout.subsec_nanos()),
    };
    let mut fds = [PollFd::new(&fd, PollFlags::IN)];
    loop {
        match poll(&mut fds, Some(&ts)) {
            Ok(n) => {
                let ev = fds[0].revents();
                if ev.intersects(PollFlags::ERR | PollFlags::NVAL) {
                    return Err(io::ErrorKind::BrokenPipe.into());
                }
                return Ok(n > 0);
            }
            Err(rustix::io::Errno::INTR) => continue,
            Err(e) => return Err(e.into()),
        }
    }
}

impl Transport for SerialTransport {
    fn send(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        while !bytes.is_empty() {
            match rustix::io::write(&self.fd, bytes) {
                Ok(n) => bytes = &bytes[n..],
                Err(rustix::io::Errno::INTR) => {}
                Err(rustix::io::Errno::AGAIN) => {
                    let mut fds = [PollFd::new(&self.fd, PollFlags::OUT)];
                    let ts = Timespec {
                        tv_sec: 1,
                        tv_nsec: 0,
                    };
                    if poll(&mut fds, Some(&ts))? == 0 {
                        return Err(io::ErrorKind::TimedOut.into());
                    }
                }
                Err(e) => return Err(e.into()),
            }
        }
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        if !wait_readable(&self.fd, timeout)? {
            return Ok(0);
        }
        match rustix::io::read(&self.fd, buf) {
            Ok(0) => Err(io::ErrorKind::UnexpectedEof.into()),
            Ok(n) => Ok(n),
            Err(rustix::io::Errno::AGAIN | rustix::io::Errno::INTR) => Ok(0),
            // A pty's master reads EIO once its slave is closed.
            Err(rustix::io::Errno::IO) => Err(io::ErrorKind::BrokenPipe.into()),
            Err(e) => Err(e.into()),
        }
    }

    fn discard_input(&mut self) -> io::Result<()> {
        termios::tcflush(&self.fd, QueueSelector::IFlush)?;
        Ok(())
    }
}

/// A pseudo-terminal pair: `(master, slave)`, both raw 8N1 at `baud`. The slave stands in for
/// the gripper's serial port; the master is the wire's far end (e.g. for the emulator).
pub fn pty_pair(baud: u32) -> io::Result<(SerialTransport, SerialTransport)> {
    pty_pair_with_path(baud).map(|(master, slave, _)| (master, slave))
}

/// As [`pty_pair`], with the slave's path (`/dev/pts/N`), which another process (or a cell
/// file's `serial_device`) can open with [`SerialTransport::open`].
pub fn pty_pair_with_path(
    baud: u32,
) -> io::Result<(SerialTransport, SerialTransport, std::path::PathBuf)> {
    use rustix::pty::{OpenptFlags, grantpt, openpt, ptsname, unlockpt};
    use std::os::unix::ffi::OsStrExt;
    let master = openpt(OpenptFlags::RDWR | OpenptFlags::NOCTTY | OpenptFlags::CLOEXEC)?;
    grantpt(&master)?;
    unlockpt(&master)?;
    let name = ptsname(&master, Vec::new())?;
    let path = Path::new(std::ffi::OsStr::from_bytes(name.to_bytes())).to_path_buf();
    let slave = SerialTransport::open(&path, baud)?;
    let master = SerialTransport::from_fd(master, baud)?;
    Ok((master, slave, path))
}

/// A [`GripperEmulator`] on the master side of a pty, until dropped; a driver opens
/// [`PtyEmulatorServer::slave_path`] as if it were `/dev/ttyUSB0`.
///
/// It keeps its own descriptor of the slave open and never reads it: on Linux a master whose
/// slave has no open descriptor reads `EIO`, which would end the emulator between two drivers.
/// It dereferences to the emulator for scripting.
pub struct PtyEmulatorServer {
    emulator: GripperEmulator,
    slave_path: std::path::PathBuf,
    _slave_held_open: SerialTransport,
}

impl PtyEmulatorServer {
    /// The path a driver opens (`/dev/pts/N`).
    pub fn slave_path(&self) -> &Path {
        &self.slave_path
    }

    pub fn emulator(&self) -> &GripperEmulator {
        &self.emulator
    }
}

impl std::ops::Deref for PtyEmulatorServer {
    type Target = GripperEmulator;
    fn deref(&self) -> &GripperEmulator {
        &self.emulator
    }
}

impl GripperEmulator {
    /// Opens a pty at `baud` and serves the emulator on its master.
    pub fn serve_pty(baud: u32, config: EmulatorConfig) -> io::Result<PtyEmulatorServer> {
        let (master, slave, slave_path) = pty_pair_with_path(baud)?;
        Ok(PtyEmulatorServer {
            emulator: GripperEmulator::with_config(master, config),
            slave_path,
            _slave_held_open: slave,
        })
    }
}
