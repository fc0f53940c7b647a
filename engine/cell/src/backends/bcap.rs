//! The `bcap` backend: a Denso RC8 arm over b-CAP, in slave mode (`driver-bcap`).

use super::{SettingsError, check_positive_ms};
use arm_kinematics::{ArmModel, ToolStack};
use driver_api::{Arm, SharedClock};
use driver_bcap::{Rc8Arm, Rc8Config, Transport};
use driver_sim::PoseConfig;
use schemars::JsonSchema;
use serde::Deserialize;
use std::net::IpAddr;
use std::time::Duration;

/// How to reach one RC8 controller. Defaults are the controller's and the driver's.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BcapSettings {
    /// The controller's IP address.
    #[schemars(with = "String")]
    pub address: IpAddr,
    /// b-CAP port.
    #[serde(default = "default_port")]
    pub port: u16,
    /// `tcp` or `udp` (UDP retries lost calls with the reserve field).
    #[serde(default)]
    pub transport: BcapTransport,
    /// Bound on one call's reply, ms.
    #[serde(default = "default_call_ms")]
    pub call_timeout_ms: f64,
    /// Bound on connecting, ms.
    #[serde(default = "default_connect_ms")]
    pub connect_timeout_ms: f64,
    /// The controller's watchdog (Service_Start's WDT), ms: it stops the arm when the client
    /// goes silent this long. 0 turns it off (not advised).
    #[serde(default = "default_wdt_ms")]
    pub wdt_ms: f64,
    /// The robot's name on the controller (GetRobot).
    #[serde(default = "default_robot")]
    pub robot_name: String,
    /// ExtSpeed: speed, acceleration and deceleration, % of the controller's maxima.
    #[serde(default = "default_ext_speed")]
    pub ext_speed: [f64; 3],
    /// Bound on one `slvMove` reply in slave mode, ms: a later reply ends the stream with a
    /// fault (the arm stops). The cycle is 8 ms.
    #[serde(default = "default_slave_call_ms")]
    pub slave_call_timeout_ms: f64,
    /// The joint state is stale (the watchdog latches a protective stop) after this long
    /// without a `slvMove` reply, ms.
    #[serde(default = "default_stale_ms")]
    pub stale_after_ms: f64,
    /// A move is done when every measured joint is within this of its goal, degrees (the
    /// in-position band: the servo lags the streamed targets).
    #[serde(default = "default_in_position_deg")]
    pub in_position_deg: f64,
    /// A move not in position this long after its interpolation ended fails, ms.
    #[serde(default = "default_settle_ms")]
    pub settle_timeout_ms: f64,
    /// The flange-to-tool-point transform the driver's kinematics use (the sensor, couplers and
    /// gripper). Default: the lab's stack, 0.183 m along the flange's z.
    #[serde(default)]
    pub flange_to_tcp: Option<PoseConfig>,
}

/// The b-CAP transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BcapTransport {
    #[default]
    Tcp,
    Udp,
}

fn default_port() -> u16 {
    driver_bcap::protocol::DEFAULT_PORT
}
fn default_call_ms() -> f64 {
    1000.0
}
fn default_connect_ms() -> f64 {
    2000.0
}
fn default_wdt_ms() -> f64 {
    400.0
}
fn default_robot() -> String {
    "Arm".into()
}
fn default_ext_speed() -> [f64; 3] {
    [100.0, 100.0, 100.0]
}
fn default_stale_ms() -> f64 {
    50.0
}
fn default_slave_call_ms() -> f64 {
    16.0
}

fn default_in_position_deg() -> f64 {
    0.001
}
fn default_settle_ms() -> f64 {
    2000.0
}

fn ms(x: f64) -> Duration {
    Duration::from_secs_f64(x / 1000.0)
}

impl BcapSettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        if self.port == 0 {
            return Err(SettingsError::new("port", "port 0 is not a port"));
        }
        check_positive_ms("call_timeout_ms", self.call_timeout_ms)?;
        check_positive_ms("connect_timeout_ms", self.connect_timeout_ms)?;
        check_positive_ms("stale_after_ms", self.stale_after_ms)?;
        check_positive_ms("slave_call_timeout_ms", self.slave_call_timeout_ms)?;
        check_positive_ms("settle_timeout_ms", self.settle_timeout_ms)?;
        if !(self.in_position_deg.is_finite()
            && self.in_position_deg > 0.0
            && self.in_position_deg <= 1.0)
        {
            return Err(SettingsError::new(
                "in_position_deg",
                format!("must be in (0, 1] degrees, got {}", self.in_position_deg),
            ));
        }
        if !(self.wdt_ms == 0.0
            || (self.wdt_ms.is_finite() && (1.0..=60_000.0).contains(&self.wdt_ms)))
        {
            return Err(SettingsError::new(
                "wdt_ms",
                format!("must be 0 (off) or in [1, 60000] ms, got {}", self.wdt_ms),
            ));
        }
        if let Some(i) = self
            .ext_speed
            .iter()
            .position(|v| !(v.is_finite() && *v > 0.0 && *v <= 100.0))
        {
            return Err(SettingsError::new(
                "ext_speed",
                format!(
                    "element {i} must be a percentage in (0, 100], got {}",
                    self.ext_speed[i]
                ),
            ));
        }
        if self.robot_name.is_empty() {
            return Err(SettingsError::new("robot_name", "must not be empty"));
        }
        if let Some(t) = &self.flange_to_tcp
            && !t
                .xyz
                .iter()
                .chain(&t.rpy)
                .all(|v| v.is_finite() && v.abs() <= 10.0)
        {
            return Err(SettingsError::new(
                "flange_to_tcp",
                "must be finite, within 10 m and 10 rad",
            ));
        }
        Ok(())
    }

    /// The driver's configuration.
    pub fn config(&self) -> Rc8Config {
        let mut c = Rc8Config::new(self.address);
        c.port = self.port;
        c.transport = match self.transport {
            BcapTransport::Tcp => Transport::Tcp,
            BcapTransport::Udp => Transport::Udp,
        };
        c.call_timeout = ms(self.call_timeout_ms);
        c.connect_timeout = ms(self.connect_timeout_ms);
        c.wdt = (self.wdt_ms > 0.0).then(|| ms(self.wdt_ms));
        c.robot_name = self.robot_name.clone();
        c.ext_speed = self.ext_speed;
        c.stale_after = ms(self.stale_after_ms);
        c.slave_call_timeout = ms(self.slave_call_timeout_ms);
        c.in_position = self.in_position_deg.to_radians();
        c.settle_timeout = ms(self.settle_timeout_ms);
        c
    }

    /// The VS060 with this arm's tool.
    pub fn model(&self) -> ArmModel {
        match &self.flange_to_tcp {
            Some(t) => ArmModel::vs060().with_tool(t.pose()),
            None => ArmModel::vs060().with_tool_stack(&ToolStack::lab_default()),
        }
    }

    /// Connects: the RC8 call sequence up to slave mode (motor on).
    pub fn connect(&self, clock: SharedClock) -> Result<Box<dyn Arm>, String> {
        let arm = Rc8Arm::connect(self.config(), self.model(), clock)
            .map_err(|e| format!("RC8 at {}:{}: {e}", self.address, self.port))?;
        Ok(Box::new(arm))
    }
}
