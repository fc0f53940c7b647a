//! The cell file's structure as serde types. The schema (`schemas/cell.schema.json`) is
//! generated from them, so every setting documented here is what an editor completes.
//!
//! Each device names its driver backend as a YAML enum: a bare name for a backend without
//! settings (`arm: sim`), or a one-key map for one with settings
//! (`ft: {netft: {address: 192.168.1.10}}`). serde_yaml_ng reads externally tagged enums
//! without buffering, so a misspelt backend or a bad setting is reported at its own line and
//! column.

use crate::backends::{
    bcap::BcapSettings, natnet::NatNetSettings, netft::NetFtSettings, robotiq::RobotiqSettings,
};
use driver_sim::{PoseConfig, SimConfig};
use schemars::JsonSchema;
use serde::Deserialize;
use serde::de::{self, MapAccess, Visitor};
use std::fmt;

/// Deserializes a backend enum from a bare name (`sim`) or a one-key map of a name to its
/// settings (`{netft: {...}}`), reading straight from the document so errors keep their
/// positions. (serde_yaml_ng reads derived enums only from YAML tags, `!netft {...}`, which
/// editors' JSON Schemas do not understand.)
macro_rules! backend_deserialize {
    ($ty:ident, units: [$($u:ident = $un:literal),*], settings: [$($s:ident($st:ty) = $sn:literal),*]) => {
        impl<'de> Deserialize<'de> for $ty {
            fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                const NAMES: &[&str] = &[$($un,)* $($sn,)*];
                struct V;
                impl<'de> Visitor<'de> for V {
                    type Value = $ty;
                    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                        write!(f, "a driver backend: one of {}", NAMES.join(", "))
                    }
                    fn visit_str<E: de::Error>(self, name: &str) -> Result<$ty, E> {
                        match name {
                            $($un => Ok($ty::$u),)*
                            $($sn => Err(E::custom(format!(
                                "the `{}` backend needs its settings: `{{{}: {{...}}}}`", $sn, $sn
                            ))),)*
                            other => Err(E::unknown_variant(other, NAMES)),
                        }
                    }
                    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<$ty, A::Error> {
                        let Some(name) = map.next_key::<String>()? else {
                            return Err(de::Error::custom(format!(
                                "an empty map names no backend; use one of {}", NAMES.join(", ")
                            )));
                        };
                        let value = match name.as_str() {
                            $($sn => $ty::$s(map.next_value::<$st>()?),)*
                            $($un => {
                                map.next_value::<de::IgnoredAny>()?;
                                $ty::$u
                            })*
                            other => return Err(de::Error::unknown_variant(other, NAMES)),
                        };
                        if let Some(extra) = map.next_key::<String>()? {
                            return Err(de::Error::custom(format!(
                                "a device has one backend; `{extra}` is a second one"
                            )));
                        }
                        Ok(value)
                    }
                }
                d.deserialize_any(V)
            }
        }
    };
}

/// A cell description.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "Cell description")]
pub struct CellFile {
    /// A name for logs and summaries.
    pub name: String,
    /// Which driver backend serves each device, with its settings. Every device defaults to the
    /// simulator.
    #[serde(default)]
    pub devices: Devices,
    /// The simulated devices and scene: arm placement, tool stack, compliance, contact, gripper,
    /// F/T sensor, tracker error, table, pin, stick and the scene's tolerances. Merged over the
    /// paper's cell: every field, at every level, may be left out and keeps the paper's value
    /// (lists are replaced whole); `trees/cells/paper_sim_full.yaml` writes them all out. Used
    /// only when the devices are simulated.
    #[serde(default)]
    pub sim: Option<SimConfig>,
    /// The scripted world of the `mock` devices: the tracker's bodies, the objects the grippers
    /// close on, the surfaces the sensors feel. Used only by mock devices.
    #[serde(default)]
    pub mock: Option<crate::MockScene>,
    /// Cell-wide safety limits, on top of each device's declared limits.
    #[serde(default)]
    pub limits: Option<LimitsConfig>,
    /// How well the cell knows where its parts are: the tracker's declared accuracy, which a
    /// tree sizes its search windows from (a main-tree input `perception_error` is set to
    /// `position_error`). Without it, a simulated tracker declares its own error bounds and
    /// other trackers declare nothing.
    #[serde(default)]
    pub perception: Option<PerceptionConfig>,
    /// The cell's collision model: the host checks every arm motion against it, and moves
    /// with `plan: auto | always` plan around what it holds (fixed obstacles, the table, the
    /// held parts, the other arm).
    #[serde(default)]
    pub collision: Option<crate::guard::CollisionConfig>,
    /// The runtime's rates, deadlines and watchdog timeouts.
    #[serde(default)]
    pub runtime: RuntimeConfig,
    /// The file this was read from, for messages.
    #[serde(skip)]
    #[schemars(skip)]
    pub path: Option<String>,
}

/// The runtime's rates, deadlines and watchdog timeouts (docs/ARCHITECTURE.md, "Runtime").
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RuntimeConfig {
    /// The force loop's rate (every arm's controller and the watchdogs), Hz: 1000/N for a whole
    /// N, at most 1000 (the simulator steps at 1 kHz).
    #[serde(default = "default_control_rate")]
    pub control_rate_hz: f64,
    /// Wall clock: a force-loop cycle that starts later than this after its release time
    /// misses its deadline, µs.
    #[serde(default = "default_tolerance_us")]
    pub deadline_tolerance_us: f64,
    /// Wall clock: more consecutive misses than this latch a protective stop on every arm (20
    /// at 1 kHz: a 20 ms stall, while the arms hold their last setpoint).
    #[serde(default = "default_max_misses")]
    pub max_consecutive_misses: u64,
    /// Wall clock: SCHED_FIFO priority (1..=99) for the force loop's thread; left out, normal
    /// scheduling. Needs CAP_SYS_NICE (or root); refused, the run goes on with a warning.
    #[serde(default)]
    pub force_loop_priority: Option<i32>,
    /// The watchdogs' staleness limits, ms: the wrist F/T stream, the gripper's status, the
    /// arm's joint state. A reading older than its limit latches a protective stop.
    #[serde(default = "default_ft_stale")]
    pub ft_stale_ms: f64,
    #[serde(default = "default_gripper_stale")]
    pub gripper_stale_ms: f64,
    #[serde(default = "default_arm_stale")]
    pub arm_stale_ms: f64,
    /// A tracked body's pose older than this is an error when it is read, ms.
    #[serde(default = "default_tracker_stale")]
    pub tracker_stale_ms: f64,
}

fn default_control_rate() -> f64 {
    1000.0
}
fn default_tolerance_us() -> f64 {
    500.0
}
fn default_max_misses() -> u64 {
    20
}
fn default_ft_stale() -> f64 {
    50.0
}
fn default_gripper_stale() -> f64 {
    500.0
}
fn default_arm_stale() -> f64 {
    100.0
}
fn default_tracker_stale() -> f64 {
    100.0
}

impl Default for RuntimeConfig {
    fn default() -> Self {
        Self {
            control_rate_hz: default_control_rate(),
            deadline_tolerance_us: default_tolerance_us(),
            max_consecutive_misses: default_max_misses(),
            force_loop_priority: None,
            ft_stale_ms: default_ft_stale(),
            gripper_stale_ms: default_gripper_stale(),
            arm_stale_ms: default_arm_stale(),
            tracker_stale_ms: default_tracker_stale(),
        }
    }
}

impl RuntimeConfig {
    /// The control period (valid after [`crate::CellFile::parse`]).
    pub fn control_period(&self) -> std::time::Duration {
        std::time::Duration::from_millis((1000.0 / self.control_rate_hz).round() as u64)
    }

    /// What the host's runtime and watchdogs take.
    pub fn apply(&self, run: &mut bt_host::RunConfig) {
        run.control_period = self.control_period();
        run.deadline_tolerance =
            std::time::Duration::from_secs_f64(self.deadline_tolerance_us / 1e6);
        run.max_consecutive_misses = self.max_consecutive_misses;
        run.force_loop_priority = self.force_loop_priority;
    }

    pub fn staleness(&self) -> bt_host::Staleness {
        let ms = |x: f64| std::time::Duration::from_secs_f64(x / 1e3);
        bt_host::Staleness {
            ft: ms(self.ft_stale_ms),
            gripper: ms(self.gripper_stale_ms),
            arm: ms(self.arm_stale_ms),
            tracker: ms(self.tracker_stale_ms),
        }
    }
}

/// The devices of the cell, by role. Trees name roles (`left`, `right`), never drivers.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Devices {
    #[serde(default)]
    pub left: ArmDevices,
    #[serde(default)]
    pub right: ArmDevices,
    #[serde(default)]
    pub tracker: TrackerBackend,
}

/// The devices of one arm, and what the host must know about its tool when the devices are
/// not simulated (the simulator knows its own).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmDevices {
    #[serde(default)]
    pub arm: ArmBackend,
    #[serde(default)]
    pub gripper: GripperBackend,
    #[serde(default)]
    pub ft: FtBackend,
    /// The tool stack after the wrist sensor, for gravity compensation and the force
    /// controller's tool point. Ignored on a simulated arm (the `sim` section says it).
    #[serde(default)]
    pub tool: Option<ToolConfig>,
    /// The payload's inertial parameters as `bt-cell identify run` writes them (its
    /// `payload:` section): the force controller compensates their weight and inertia. Overrides
    /// `tool`'s mass and centre of mass; on a simulated arm, the simulator's own figures (in the
    /// compensation only).
    #[serde(default)]
    pub payload: Option<crate::PayloadConfig>,
    /// The arm's base in the world (tracker) frame. Default: the paper's placement for the role.
    #[serde(default)]
    pub base: Option<PoseConfig>,
    /// The box (in the arm's base frame, m) the tool point must stay in. Default: the VS060's.
    #[serde(default)]
    pub workspace: Option<BoxConfig>,
}

/// What is mounted after the wrist sensor.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ToolConfig {
    /// The tool point (between the fingertips) in the sensor frame.
    pub tcp_in_sensor: PoseConfig,
    /// Mass after the sensor (gripper, fingers, adapters), kg.
    pub mass: f64,
    /// Its centre of mass in the sensor frame, m.
    pub com: [f64; 3],
}

/// An axis-aligned box, m.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoxConfig {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// The arm's driver.
#[derive(Debug, Clone, PartialEq, Default, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ArmBackend {
    /// The deterministic simulated cell (`driver-sim`).
    #[default]
    Sim,
    /// The mock arm (`driver-mock`): follows its commands exactly, no physics. For bench tests
    /// of real grippers and sensors without an arm.
    Mock,
    /// A Denso RC8 (the VS060) over b-CAP, in slave mode (`driver-bcap`).
    Bcap(BcapSettings),
}

/// The gripper's driver.
#[derive(Debug, Clone, PartialEq, Default, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GripperBackend {
    /// The simulated 2F-85.
    #[default]
    Sim,
    /// The mock gripper: reaches any commanded width, detects nothing unless scripted.
    Mock,
    /// A Robotiq 2F-85 over Modbus RTU (`driver-robotiq`).
    Robotiq(RobotiqSettings),
}

/// The wrist F/T sensor's driver.
#[derive(Debug, Clone, PartialEq, Default, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FtBackend {
    /// The simulated ATI Gamma.
    #[default]
    Sim,
    /// The mock sensor: reads zero unless scripted (coupled to a mock arm).
    Mock,
    /// An ATI Net F/T box over RDT/UDP (`driver-netft`).
    Netft(NetFtSettings),
}

/// The motion-capture tracker's driver.
#[derive(Debug, Clone, PartialEq, Default, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TrackerBackend {
    /// The simulated OptiTrack (50 Hz, seeded perception error).
    #[default]
    Sim,
    /// The mock tracker: knows no bodies unless scripted.
    Mock,
    /// OptiTrack Motive over NatNet (`driver-natnet`).
    Natnet(NatNetSettings),
}

/// The perception error a cell declares: a bound on how far a tracked pose may be from the
/// truth.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PerceptionConfig {
    /// Per-axis position error bound, m (the paper's OptiTrack: 0.5-3 mm).
    pub position_error: f64,
    /// Orientation error bound, rad (the paper's: 0.01-0.05 rad).
    pub orientation_error: f64,
}

/// Cell-wide force and torque limits.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LimitsConfig {
    /// Largest force a force task may command or reach, N (capped by the sensor's range).
    pub max_force: f64,
    /// Largest torque a force task may command, N·m (capped by the sensor's range).
    pub max_torque: f64,
}

backend_deserialize!(ArmBackend, units: [Sim = "sim", Mock = "mock"], settings: [Bcap(BcapSettings) = "bcap"]);
backend_deserialize!(GripperBackend, units: [Sim = "sim", Mock = "mock"], settings: [Robotiq(RobotiqSettings) = "robotiq"]);
backend_deserialize!(FtBackend, units: [Sim = "sim", Mock = "mock"], settings: [Netft(NetFtSettings) = "netft"]);
backend_deserialize!(TrackerBackend, units: [Sim = "sim", Mock = "mock"], settings: [Natnet(NatNetSettings) = "natnet"]);

/// Which family a backend belongs to: the simulator couples its devices through physics, so it
/// serves all of them or none; mock and real devices mix freely.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    Sim,
    Mock,
    Real,
}

impl ArmBackend {
    pub fn name(&self) -> &'static str {
        match self {
            ArmBackend::Sim => "sim",
            ArmBackend::Mock => "mock",
            ArmBackend::Bcap(_) => "bcap",
        }
    }

    pub fn family(&self) -> Family {
        match self {
            ArmBackend::Sim => Family::Sim,
            ArmBackend::Mock => Family::Mock,
            ArmBackend::Bcap(_) => Family::Real,
        }
    }
}

impl GripperBackend {
    pub fn name(&self) -> &'static str {
        match self {
            GripperBackend::Sim => "sim",
            GripperBackend::Mock => "mock",
            GripperBackend::Robotiq(_) => "robotiq",
        }
    }

    pub fn family(&self) -> Family {
        match self {
            GripperBackend::Sim => Family::Sim,
            GripperBackend::Mock => Family::Mock,
            GripperBackend::Robotiq(_) => Family::Real,
        }
    }
}

impl FtBackend {
    pub fn name(&self) -> &'static str {
        match self {
            FtBackend::Sim => "sim",
            FtBackend::Mock => "mock",
            FtBackend::Netft(_) => "netft",
        }
    }

    pub fn family(&self) -> Family {
        match self {
            FtBackend::Sim => Family::Sim,
            FtBackend::Mock => Family::Mock,
            FtBackend::Netft(_) => Family::Real,
        }
    }
}

impl TrackerBackend {
    pub fn name(&self) -> &'static str {
        match self {
            TrackerBackend::Sim => "sim",
            TrackerBackend::Mock => "mock",
            TrackerBackend::Natnet(_) => "natnet",
        }
    }

    pub fn family(&self) -> Family {
        match self {
            TrackerBackend::Sim => Family::Sim,
            TrackerBackend::Mock => Family::Mock,
            TrackerBackend::Natnet(_) => Family::Real,
        }
    }
}

impl Devices {
    /// Every device with its path in the file (`devices.left.ft`), its backend and family.
    pub fn all(&self) -> Vec<(String, &'static str, Family)> {
        let mut v = Vec::new();
        for (role, a) in [("left", &self.left), ("right", &self.right)] {
            v.push((format!("devices.{role}.arm"), a.arm.name(), a.arm.family()));
            v.push((
                format!("devices.{role}.gripper"),
                a.gripper.name(),
                a.gripper.family(),
            ));
            v.push((format!("devices.{role}.ft"), a.ft.name(), a.ft.family()));
        }
        v.push((
            "devices.tracker".into(),
            self.tracker.name(),
            self.tracker.family(),
        ));
        v
    }
}
