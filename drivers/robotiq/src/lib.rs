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
//! - `serial::SerialTransport` (Unix): a tty opened raw at 115200 8N1 through rustix termios, and
//!   `serial::pty_pair` for tests over a pseudo-terminal.

pub mod emulator;
mod gripper;
pub mod protocol;
pub mod registers;
#[cfg(unix)]
pub mod serial;
mod transport;

pub use gripper::{LinkError, RobotiqConfig, RobotiqGripper, RobotiqStats, StatusRead};
pub use protocol::{ExceptionCode, FrameError, Request, Response};
pub use registers::{ActionRequest, ActivationStatus, Calibration, GripperStatus};
pub use transport::{DuplexEnd, Transport, duplex};
