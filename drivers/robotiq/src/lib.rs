//! Robotiq 2F-85 driver: Modbus RTU over RS-485 (slave 9, 115200 8N1).
//!
//! - [`protocol`]: CRC-16/MODBUS and the frames of FC03, FC04, FC16 and FC23, exception replies,
//!   typed decode errors.
//! - [`registers`]: the action request (rACT, rGTO, rATR, rARD, rPR, rSP, rFR), the status
//!   (gACT, gGTO, gSTA, gOBJ, gFLT, kFLT, gPR, gPO, gCU) and the [`Calibration`] between 0–255
//!   and SI.
//! - [`RobotiqGripper`]: `driver_api::Gripper` over any [`Transport`], with a background status
//!   poll stamped on the injected clock and a bounded `activate()`.
//! - [`emulator::GripperEmulator`]: a 2F-85 on the other end of a transport, for tests.
//!
//! - `serial::SerialTransport` (Unix): a tty opened raw at 115200 8N1 through rustix termios;
//!   `serial::pty_pair` / `pty_pair_with_path` for tests over a pseudo-terminal, and
//!   `GripperEmulator::serve_pty` (the emulator on a pty whose slave path a driver opens).
//! - [`tcp::TcpTransport`]: RTU frames over TCP (a serial-device server, the UR RS485 URCap's
//!   54321), and [`GripperEmulator::serve_tcp`](emulator::GripperEmulator::serve_tcp).
//! - [`RobotiqInfo`] ([`RobotiqGripper::info`]): what can be known of a gripper over Modbus
//!   (no firmware version or serial number: the register map has none).

pub mod emulator;
mod gripper;
pub mod protocol;
pub mod registers;
#[cfg(unix)]
pub mod serial;
pub mod tcp;
mod transport;

pub use gripper::{
    LinkError, RobotiqConfig, RobotiqGripper, RobotiqInfo, RobotiqStats, StatusRead,
};
pub use protocol::{ExceptionCode, FrameError, Request, Response};
pub use registers::{ActionRequest, ActivationStatus, Calibration, GripperStatus};
pub use tcp::{TcpEmulatorServer, TcpTransport};
pub use transport::{DuplexEnd, Transport, duplex};
