//! DENSO RC8 driver over b-CAP (TCP or UDP, port 5007).
//!
//! - [`protocol`]: the packet and VARIANT codec (and the CRC of the serial transport), with
//!   typed errors; untrusted bytes never panic it.
//! - [`client`]: one call at a time over TCP or UDP, bounded in time, with serial matching,
//!   S_EXECUTING, UDP retries, and every HRESULT mapped to a [`BcapError`] and on to a
//!   `driver_api::DeviceError`.
//! - [`Rc8Arm`]: `driver_api::Arm` in slave mode 0x202, `slvMove` every 8 ms from a thread,
//!   Cartesian commands turned into joint targets by `arm-kinematics`.
//! - [`emulator::Rc8Emulator`]: a loopback RC8 with switchable faults.
//!
//! ```
//! use driver_api::{Arm, JointProfile, JointVector, SharedClock, WallClock};
//! use driver_bcap::emulator::{EmulatorConfig, Rc8Emulator};
//! use driver_bcap::{Rc8Arm, Rc8Config};
//! use std::sync::Arc;
//!
//! let emu = Rc8Emulator::start(EmulatorConfig::ephemeral())?;
//! let clock: SharedClock = Arc::new(WallClock::new());
//! let mut config = Rc8Config::loopback(emu.port());
//! config.slave_call_timeout = std::time::Duration::from_millis(500);
//! let mut arm = Rc8Arm::connect(config, arm_kinematics::ArmModel::vs060(), clock)?;
//! let q = arm.joint_state()?.positions;
//! let _id = arm.move_joints(&(q + JointVector::repeat(0.01)), &JointProfile::default())?;
//! arm.close()?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod client;
pub mod emulator;
pub mod protocol;
mod session;

pub use client::{BcapClient, BcapError, ClientConfig, ClientStats, Hresult, Transport};
pub use session::{RECV_FORMAT_J, Rc8Arm, Rc8Config, Rc8Info, SLAVE_MODE_J_SYNC, SlaveStats};
