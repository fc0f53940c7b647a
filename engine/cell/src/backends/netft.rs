//! The `netft` backend: an ATI Net F/T box over RDT/UDP (`driver-netft`).

use super::{SettingsError, check_positive_ms};
use driver_api::{ForceTorqueSensor, SharedClock};
use driver_netft::{Calibration, CalibrationSetting, NetFtConfig, NetFtSensor, StreamMode};
use schemars::JsonSchema;
use serde::Deserialize;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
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
    /// Where the counts-per-unit factors come from: `auto` (READCALINFO, then
    /// `netftapi2.xml`), `calinfo`, `xml`, or `given` (then `counts_per_force` and
    /// `counts_per_torque`, N and N·m units, from a commissioning record; nothing is read).
    #[serde(default)]
    pub calibration: NetFtCalibration,
    /// With `calibration: given`: counts per N.
    #[serde(default)]
    pub counts_per_force: Option<u32>,
    /// With `calibration: given`: counts per N·m.
    #[serde(default)]
    pub counts_per_torque: Option<u32>,
    /// The local address of the UDP socket. Default: 127.0.0.1 for a box on loopback (an
    /// emulator), any interface otherwise, on an ephemeral port.
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub local: Option<SocketAddr>,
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum NetFtCalibration {
    /// TCP READCALINFO, then `netftapi2.xml` if that fails.
    #[default]
    Auto,
    /// TCP READCALINFO only.
    Calinfo,
    /// `GET /netftapi2.xml` only.
    Xml,
    /// `counts_per_force` and `counts_per_torque` as given; nothing is read.
    Given,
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
        match (
            self.calibration,
            self.counts_per_force,
            self.counts_per_torque,
        ) {
            (NetFtCalibration::Given, Some(f), Some(t)) if f > 0 && t > 0 => {}
            (NetFtCalibration::Given, Some(0), _) => {
                return Err(SettingsError::new("counts_per_force", "must be > 0"));
            }
            (NetFtCalibration::Given, _, Some(0)) => {
                return Err(SettingsError::new("counts_per_torque", "must be > 0"));
            }
            (NetFtCalibration::Given, _, _) => {
                return Err(SettingsError::new(
                    "calibration",
                    "`given` needs `counts_per_force` and `counts_per_torque`",
                ));
            }
            (_, None, None) => {}
            _ => {
                return Err(SettingsError::new(
                    "calibration",
                    "`counts_per_force`/`counts_per_torque` are only read with `calibration: given`",
                ));
            }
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
            NetFtCalibration::Given => CalibrationSetting::Given(Calibration::si(
                self.counts_per_force.unwrap_or(1),
                self.counts_per_torque.unwrap_or(1),
            )),
        };
        c.local = self.local.unwrap_or_else(|| {
            let ip: IpAddr = match self.address {
                IpAddr::V4(a) if a.is_loopback() => Ipv4Addr::LOCALHOST.into(),
                IpAddr::V4(_) => Ipv4Addr::UNSPECIFIED.into(),
                IpAddr::V6(a) if a.is_loopback() => Ipv6Addr::LOCALHOST.into(),
                IpAddr::V6(_) => Ipv6Addr::UNSPECIFIED.into(),
            };
            SocketAddr::new(ip, 0)
        });
        c.stale_after = Duration::from_secs_f64(self.stale_after_ms / 1000.0);
        c.io_timeout = Duration::from_secs_f64(self.io_timeout_ms / 1000.0);
        c.mode = match self.mode {
            NetFtMode::Realtime => StreamMode::RealTime,
            NetFtMode::Buffered => StreamMode::Buffered,
        };
        c
    }

    /// Connects: reads the calibration, starts the stream, and waits for the first record, so
    /// the watchdog never sees a stream that has not started.
    pub fn connect(&self, clock: SharedClock) -> Result<Box<dyn ForceTorqueSensor>, String> {
        let config = self.config();
        let first_record = config.io_timeout;
        let sensor = NetFtSensor::connect(config, clock)
            .map_err(|e| format!("Net F/T at {}: {e}", self.address))?;
        sensor
            .wait_for_record(first_record)
            .map_err(|e| format!("Net F/T at {}: no RDT record: {e}", self.address))?;
        Ok(Box::new(sensor))
    }
}
