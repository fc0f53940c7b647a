//! The `netft` backend: an ATI Net F/T box over RDT/UDP (`driver-netft`).

use super::{SettingsError, check_positive_ms};
use driver_api::{ForceTorqueSensor, SharedClock};
use driver_netft::{Calibration, CalibrationSetting, NetFtConfig, NetFtSensor, StreamMode};
use schemars::JsonSchema;
use serde::Deserialize;
use std::net::IpAddr;
use std::time::Duration;

/// How to reach one Net F/T box. Defaults are the box's factory settings and the Gamma
/// SI-32-2.5's calibration sheet.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NetFtSettings {
    /// The box's IP address (factory default 192.168.1.1).
    #[schemars(with = "String")]
    pub address: IpAddr,
    /// RDT UDP port.
    #[serde(default = "default_rdt_port")]
    pub rdt_port: u16,
    /// READCALINFO TCP port.
    #[serde(default = "default_calinfo_port")]
    pub calinfo_port: u16,
    /// HTTP port of `netftapi2.xml`.
    #[serde(default = "default_http_port")]
    pub http_port: u16,
    /// Where the counts-per-unit factors come from.
    #[serde(default)]
    pub calibration: NetFtCalibration,
    /// A reading older than this is stale: the watchdog latches a protective stop (ms).
    #[serde(default = "default_stale_ms")]
    pub stale_after_ms: f64,
    /// Bound on each step of the calibration read (ms).
    #[serde(default = "default_io_timeout_ms")]
    pub io_timeout_ms: f64,
    /// `realtime`: one record per datagram (RDT 0x0002); `buffered`: several (0x0003).
    #[serde(default)]
    pub mode: NetFtMode,
}

/// The calibration source of a Net F/T.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum NetFtCalibration {
    /// TCP READCALINFO, then `netftapi2.xml` if that fails.
    #[default]
    Auto,
    /// TCP READCALINFO only.
    Calinfo,
    /// `GET /netftapi2.xml` only.
    Xml,
    /// These factors, read from a commissioning record (N and N·m units); nothing is read.
    Given {
        counts_per_force: u32,
        counts_per_torque: u32,
    },
}

/// RDT streaming mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum NetFtMode {
    #[default]
    Realtime,
    Buffered,
}

fn default_rdt_port() -> u16 {
    driver_netft::protocol::RDT_PORT
}
fn default_calinfo_port() -> u16 {
    driver_netft::protocol::CALIBRATION_PORT
}
fn default_http_port() -> u16 {
    80
}
fn default_stale_ms() -> f64 {
    50.0
}
fn default_io_timeout_ms() -> f64 {
    1000.0
}

impl NetFtSettings {
    /// Checks what serde cannot: positive durations, ports that are not 0, factors that are not 0.
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (field, port) in [
            ("rdt_port", self.rdt_port),
            ("calinfo_port", self.calinfo_port),
            ("http_port", self.http_port),
        ] {
            if port == 0 {
                return Err(SettingsError::new(field, "port 0 is not a port"));
            }
        }
        check_positive_ms("stale_after_ms", self.stale_after_ms)?;
        check_positive_ms("io_timeout_ms", self.io_timeout_ms)?;
        if let NetFtCalibration::Given {
            counts_per_force,
            counts_per_torque,
        } = self.calibration
            && (counts_per_force == 0 || counts_per_torque == 0)
        {
            return Err(SettingsError::new(
                "calibration",
                "counts per unit must be > 0",
            ));
        }
        Ok(())
    }

    /// The driver's configuration.
    pub fn config(&self) -> NetFtConfig {
        let mut c = NetFtConfig::new(self.address);
        c.rdt_port = self.rdt_port;
        c.calinfo_port = self.calinfo_port;
        c.http_port = self.http_port;
        c.calibration = match self.calibration {
            NetFtCalibration::Auto => CalibrationSetting::Auto,
            NetFtCalibration::Calinfo => CalibrationSetting::CalInfo,
            NetFtCalibration::Xml => CalibrationSetting::Xml,
            NetFtCalibration::Given {
                counts_per_force,
                counts_per_torque,
            } => CalibrationSetting::Given(Calibration::si(counts_per_force, counts_per_torque)),
        };
        c.stale_after = Duration::from_secs_f64(self.stale_after_ms / 1000.0);
        c.io_timeout = Duration::from_secs_f64(self.io_timeout_ms / 1000.0);
        c.mode = match self.mode {
            NetFtMode::Realtime => StreamMode::RealTime,
            NetFtMode::Buffered => StreamMode::Buffered,
        };
        c
    }

    /// Connects: reads the calibration and starts the stream.
    pub fn connect(&self, clock: SharedClock) -> Result<Box<dyn ForceTorqueSensor>, String> {
        let sensor = NetFtSensor::connect(self.config(), clock)
            .map_err(|e| format!("Net F/T at {}: {e}", self.address))?;
        Ok(Box::new(sensor))
    }
}
