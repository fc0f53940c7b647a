//! The `natnet` backend: OptiTrack Motive over NatNet 3.x / 4.x (`driver-natnet`).

use super::{SettingsError, check_positive_ms};
use driver_api::{PoseTracker, SharedClock};
use driver_natnet::{NatNetConfig, NatNetTracker, Transport};
use driver_sim::PoseConfig;
use schemars::JsonSchema;
use serde::Deserialize;
use std::net::Ipv4Addr;
use std::time::Duration;

/// How to reach Motive. Defaults are Motive's.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NatNetSettings {
    /// The Motive host's IPv4 address.
    #[schemars(with = "String")]
    pub server: Ipv4Addr,
    /// Command port (CONNECT, SERVERINFO, MODELDEF).
    #[serde(default = "default_command_port")]
    pub command_port: u16,
    /// Data port (FRAMEOFDATA).
    #[serde(default = "default_data_port")]
    pub data_port: u16,
    /// A multicast group to join for the data; left out, unicast (with KEEPALIVE).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub multicast: Option<Ipv4Addr>,
    /// The local interface for multicast. Default: 127.0.0.1 for a server on loopback, any
    /// interface otherwise.
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub local_interface: Option<Ipv4Addr>,
    /// A body's pose older than this is stale (never reported as fresh), ms.
    #[serde(default = "default_stale_ms")]
    pub stale_after_ms: f64,
    /// Motive's frame in the cell's (the ground-plane calibration). Default: only the axis
    /// convention, Motive's y-up to the cell's z-up (+90° about x).
    #[serde(default)]
    pub motive_to_cell: Option<PoseConfig>,
}

fn default_command_port() -> u16 {
    1510
}
fn default_data_port() -> u16 {
    1511
}
fn default_stale_ms() -> f64 {
    100.0
}

impl NatNetSettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (field, port) in [
            ("command_port", self.command_port),
            ("data_port", self.data_port),
        ] {
            if port == 0 {
                return Err(SettingsError::new(field, "port 0 is not a port"));
            }
        }
        if let Some(g) = self.multicast
            && !g.is_multicast()
        {
            return Err(SettingsError::new(
                "multicast",
                format!("{g} is not a multicast group (224.0.0.0/4)"),
            ));
        }
        check_positive_ms("stale_after_ms", self.stale_after_ms)?;
        if let Some(t) = &self.motive_to_cell
            && !t
                .xyz
                .iter()
                .chain(&t.rpy)
                .all(|v| v.is_finite() && v.abs() <= 100.0)
        {
            return Err(SettingsError::new(
                "motive_to_cell",
                "must be finite, within 100 m and 100 rad",
            ));
        }
        Ok(())
    }

    /// The driver's configuration.
    pub fn config(&self) -> NatNetConfig {
        let mut c = NatNetConfig::new(self.server);
        c.command_port = self.command_port;
        c.data_port = self.data_port;
        if let Some(group) = self.multicast {
            c.transport = Transport::Multicast { group };
        }
        c.local_interface = self
            .local_interface
            .unwrap_or(if self.server.is_loopback() {
                Ipv4Addr::LOCALHOST
            } else {
                Ipv4Addr::UNSPECIFIED
            });
        c.stale_after = Duration::from_secs_f64(self.stale_after_ms / 1000.0);
        if let Some(t) = &self.motive_to_cell {
            c.motive_to_cell = t.pose();
        }
        c
    }

    /// Connects (CONNECT, SERVERINFO, MODELDEF) and waits for the first frames, so a run never
    /// starts on a silent server.
    pub fn connect(&self, clock: SharedClock) -> Result<Box<dyn PoseTracker>, String> {
        let t = NatNetTracker::connect(self.config(), clock)
            .map_err(|e| format!("NatNet server {}: {e}", self.server))?;
        if !t.wait_for_frames(2, Duration::from_secs(2)) {
            return Err(format!(
                "NatNet server {}: no frames within 2 s after the handshake",
                self.server
            ));
        }
        Ok(Box::new(t))
    }
}
