//! ATI Net F/T driver: the six-axis wrist sensor over RDT (UDP 49152).
//!
//! - [`protocol`]: the 8- and 14-byte requests, the 36-byte big-endian records (one per
//!   datagram in real-time mode, N in buffered mode) and the status word, with typed errors.
//! - [`calibration`]: counts-per-force/torque and their units, read from the box over TCP 49151
//!   READCALINFO or, as the fallback, from `GET /netftapi2.xml`; never hard-coded.
//! - [`NetFtSensor`]: `driver_api::ForceTorqueSensor` with a background receiver thread, drop and
//!   out-of-order counters, staleness on the injected clock and the box's software bias.
//! - [`info`]: the box's identity (serial number, firmware, configuration, calibration, RDT
//!   rate) from `netftapi2.xml`; [`NetFtSensor::measure_rate`] for the rate that arrives.
//! - [`emulator::NetFtEmulator`]: a loopback box for tests and `emulate` (127.0.0.1, ephemeral or
//!   chosen ports).
//!
//! ```no_run
//! use driver_api::{ForceTorqueSensor, SharedClock, WallClock};
//! use driver_netft::{NetFtConfig, NetFtSensor};
//! use std::sync::Arc;
//! use std::time::Duration;
//!
//! let clock: SharedClock = Arc::new(WallClock::new());
//! let config = NetFtConfig::new("192.168.1.1".parse().unwrap());
//! let mut ft = NetFtSensor::connect(config, clock)?;
//! ft.wait_for_record(Duration::from_secs(1))?;
//! ft.bias()?;
//! let reading = ft.read()?;
//! println!("{:?} N at {:?}", reading.wrench.force, reading.stamp);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod calibration;
pub mod emulator;
pub mod info;
pub mod protocol;
mod sensor;

pub use calibration::{Calibration, CalibrationError, CalibrationSource, ForceUnit, TorqueUnit};
pub use info::{NetFtInfo, read_info};
pub use protocol::{Command, DecodeError, RdtStatus, Record, Request, StatusClass};
pub use sensor::{
    CalibrationSetting, NetFtConfig, NetFtError, NetFtSensor, NetFtStats, StreamMode, StreamRate,
};
