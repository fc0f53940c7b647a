//! The `robotiq` backend: a Robotiq 2F-85 over Modbus RTU (`driver-robotiq`).

use super::{SettingsError, check_positive_ms};
use driver_api::{Gripper, SharedClock};
use driver_robotiq::serial::{ROBOTIQ_BAUD, SerialTransport};
use driver_robotiq::{RobotiqConfig, RobotiqGripper, StatusRead, TcpTransport, Transport};
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::PathBuf;
use std::time::Duration;

/// How to reach one 2F-85. Defaults are the gripper's factory settings.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotiqSettings {
    /// The serial device of the USB/RS-485 adapter (`/dev/ttyUSB0`). Give this or `tcp`.
    #[serde(default)]
    pub serial: Option<PathBuf>,
    /// `host:port` of a serial-device server that tunnels the RTU frames over TCP (an
    /// RS-485-to-Ethernet gateway; not Modbus TCP). Give this or `serial`.
    #[serde(default)]
    pub tcp: Option<String>,
    /// Baud rate (the 2F-85 talks 115200 8N1).
    #[serde(default = "default_baud")]
    pub baud: u32,
    /// Modbus slave id.
    #[serde(default = "default_slave_id")]
    pub slave_id: u8,
    /// `input_registers` (FC04, the current manual) or `holding_registers` (FC03, older ones).
    #[serde(default)]
    pub status_read: RobotiqStatusRead,
    /// Pause between status polls, ms (about 100 Hz at 10).
    #[serde(default = "default_poll_ms")]
    pub poll_interval_ms: f64,
    /// Bound on one request/reply exchange, ms.
    #[serde(default = "default_reply_ms")]
    pub reply_timeout_ms: f64,
    /// An action-request write with a lost or garbled reply is sent again this many times
    /// (0..=10) before the command fails and the role's protective stop latches.
    #[serde(default = "default_write_retries")]
    pub write_retries: u32,
    /// A status older than this is stale: the watchdog latches a protective stop (ms).
    #[serde(default = "default_stale_ms")]
    pub stale_after_ms: f64,
    /// Bound on the activation sequence, ms (a real 2F-85 takes a few seconds).
    #[serde(default = "default_activation_ms")]
    pub activation_timeout_ms: f64,
    /// Bound on waiting for the first status when connecting, ms.
    #[serde(default = "default_connect_ms")]
    pub connect_timeout_ms: f64,
    /// Run the activation sequence when the cell starts (the fingers open and close once).
    #[serde(default = "default_true")]
    pub activate: bool,
}

/// Which function code reads the status block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RobotiqStatusRead {
    #[default]
    InputRegisters,
    HoldingRegisters,
}

fn default_baud() -> u32 {
    ROBOTIQ_BAUD
}
fn default_slave_id() -> u8 {
    driver_robotiq::protocol::SLAVE_ID
}
fn default_poll_ms() -> f64 {
    10.0
}
fn default_reply_ms() -> f64 {
    100.0
}
fn default_write_retries() -> u32 {
    2
}
fn default_stale_ms() -> f64 {
    250.0
}
fn default_activation_ms() -> f64 {
    10_000.0
}
fn default_connect_ms() -> f64 {
    1000.0
}
fn default_true() -> bool {
    true
}

fn ms(x: f64) -> Duration {
    Duration::from_secs_f64(x / 1000.0)
}

impl RobotiqSettings {
    /// Checks what serde cannot.
    pub fn validate(&self) -> Result<(), SettingsError> {
        match (&self.serial, &self.tcp) {
            (Some(p), None) if p.as_os_str().is_empty() => {
                return Err(SettingsError::new(
                    "serial",
                    "the serial device path is empty",
                ));
            }
            (None, Some(a))
                if a.rsplit_once(':')
                    .is_none_or(|(h, p)| h.is_empty() || p == "0" || p.parse::<u16>().is_err()) =>
            {
                return Err(SettingsError::new(
                    "tcp",
                    format!("expected HOST:PORT with a port in 1..=65535, got `{a}`"),
                ));
            }
            (Some(_), Some(_)) => {
                return Err(SettingsError::new(
                    "tcp",
                    "give `serial` or `tcp`, not both",
                ));
            }
            (None, None) => {
                return Err(SettingsError::new(
                    "serial",
                    "say how to reach the gripper: `serial: /dev/ttyUSB0` or `tcp: HOST:PORT`",
                ));
            }
            _ => {}
        }
        if !(1..=247).contains(&self.slave_id) {
            return Err(SettingsError::new(
                "slave_id",
                format!("Modbus slave ids are 1..=247, not {}", self.slave_id),
            ));
        }
        if self.baud == 0 {
            return Err(SettingsError::new("baud", "must be > 0"));
        }
        check_positive_ms("poll_interval_ms", self.poll_interval_ms)?;
        check_positive_ms("reply_timeout_ms", self.reply_timeout_ms)?;
        if self.write_retries > 10 {
            return Err(SettingsError::new(
                "write_retries",
                format!("must be 0..=10, got {}", self.write_retries),
            ));
        }
        check_positive_ms("stale_after_ms", self.stale_after_ms)?;
        check_positive_ms("activation_timeout_ms", self.activation_timeout_ms)?;
        check_positive_ms("connect_timeout_ms", self.connect_timeout_ms)?;
        Ok(())
    }

    /// The driver's configuration.
    pub fn config(&self) -> RobotiqConfig {
        RobotiqConfig {
            slave_id: self.slave_id,
            status_read: match self.status_read {
                RobotiqStatusRead::InputRegisters => StatusRead::InputRegisters,
                RobotiqStatusRead::HoldingRegisters => StatusRead::HoldingRegisters,
            },
            poll_interval: ms(self.poll_interval_ms),
            reply_timeout: ms(self.reply_timeout_ms),
            write_retries: self.write_retries,
            stale_after: ms(self.stale_after_ms),
            activation_timeout: ms(self.activation_timeout_ms),
            connect_timeout: ms(self.connect_timeout_ms),
            ..RobotiqConfig::default()
        }
    }

    /// Where the gripper is, for messages.
    pub fn endpoint(&self) -> String {
        match (&self.serial, &self.tcp) {
            (Some(p), _) => p.display().to_string(),
            (None, Some(a)) => format!("tcp://{a}"),
            (None, None) => "(nowhere)".into(),
        }
    }

    /// Opens the link, waits for a first status, and activates if asked.
    pub fn connect(&self, clock: SharedClock) -> Result<Box<dyn Gripper>, String> {
        let what = format!("Robotiq 2F-85 on {}", self.endpoint());
        let transport: Box<dyn Transport> = match (&self.serial, &self.tcp) {
            (Some(path), _) => Box::new(
                SerialTransport::open(path, self.baud)
                    .map_err(|e| format!("{what}: cannot open the serial device: {e}"))?,
            ),
            (None, Some(addr)) => Box::new(
                TcpTransport::connect_to(addr.as_str(), ms(self.connect_timeout_ms))
                    .map_err(|e| format!("{what}: cannot connect: {e}"))?,
            ),
            (None, None) => return Err(format!("{what}: no `serial` or `tcp` given")),
        };
        let mut g = RobotiqGripper::connect(transport, self.config(), clock)
            .map_err(|e| format!("{what}: {e}"))?;
        if self.activate {
            g.activate()
                .map_err(|e| format!("{what}: activation: {e}"))?;
        }
        Ok(Box::new(g))
    }
}
