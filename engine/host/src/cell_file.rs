//! Cell description files (`bt-run --cell FILE`): which driver serves each device, the devices'
//! parameters, where the arms stand, the tool stack, and the objects with their nominal poses.
//!
//! Trees name devices by role (`left`, `right`), never by driver, so one tree runs on any cell.

use crate::cell::{Cell, SafetyLimits, SharedCell};
use crate::runner::World;
use driver_sim::{SimCell, SimConfig};
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// A cell description.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "Cell description")]
pub struct CellFile {
    /// A name for logs and summaries.
    pub name: String,
    /// Which driver serves each device. Every device defaults to the simulator.
    #[serde(default)]
    pub devices: Devices,
    /// The simulated devices and scene: arm placement, tool stack, compliance, contact, gripper,
    /// F/T sensor, tracker error, table, pin and stick. Left out: the paper's cell.
    #[serde(default)]
    pub sim: Option<SimConfig>,
    /// Cell-wide safety limits, on top of each device's declared limits.
    #[serde(default)]
    pub limits: Option<LimitsConfig>,
}

/// The drivers of one arm's devices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmDevices {
    #[serde(default)]
    pub arm: Driver,
    #[serde(default)]
    pub gripper: Driver,
    #[serde(default)]
    pub ft: Driver,
}

impl Default for ArmDevices {
    fn default() -> Self {
        Self {
            arm: Driver::Sim,
            gripper: Driver::Sim,
            ft: Driver::Sim,
        }
    }
}

/// Which driver serves each device, by role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Devices {
    #[serde(default)]
    pub left: ArmDevices,
    #[serde(default)]
    pub right: ArmDevices,
    #[serde(default)]
    pub tracker: Driver,
}

/// A device driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Driver {
    /// The deterministic simulated cell (`driver-sim`).
    #[default]
    Sim,
    /// The scriptable mock (`driver-mock`), unscripted: for dry runs of a tree's structure.
    Mock,
    /// Denso RC8 over b-CAP (not built yet).
    DensoBcap,
    /// Robotiq 2F-85 over Modbus RTU (the driver is `driver-robotiq`; not wired into cell files yet).
    RobotiqModbus,
    /// ATI Net F/T over RDT/UDP (the driver is `driver-netft`; not wired into cell files yet).
    AtiNetft,
    /// OptiTrack over NatNet (not built yet).
    OptitrackNatnet,
}

impl Driver {
    fn name(self) -> &'static str {
        match self {
            Driver::Sim => "sim",
            Driver::Mock => "mock",
            Driver::DensoBcap => "denso_bcap",
            Driver::RobotiqModbus => "robotiq_modbus",
            Driver::AtiNetft => "ati_netft",
            Driver::OptitrackNatnet => "optitrack_natnet",
        }
    }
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

/// A cell file that cannot be used, with where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {message}", location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
pub struct CellFileError {
    pub file: String,
    pub location: Option<(usize, usize)>,
    pub message: String,
}

/// A cell ready to run: the host cell, the world that steps it, and what to call it.
pub struct BuiltCell {
    pub shared: SharedCell,
    pub world: Box<dyn World>,
    pub label: String,
}

impl CellFile {
    /// The paper's simulated cell, used when no `--cell` is given.
    pub fn paper() -> Self {
        Self {
            name: "paper bimanual cell (simulated)".into(),
            devices: Devices::default(),
            sim: None,
            limits: None,
        }
    }

    pub fn load(path: &Path) -> Result<Self, CellFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CellFileError {
            file: file.clone(),
            location: None,
            message: format!("cannot read the cell file: {e}"),
        })?;
        Self::parse(&text, &file)
    }

    pub fn parse(text: &str, file: &str) -> Result<Self, CellFileError> {
        let cell: CellFile = serde_yaml_ng::from_str(text).map_err(|e| CellFileError {
            file: file.to_string(),
            location: e.location().map(|l| (l.line(), l.column())),
            message: e.to_string(),
        })?;
        if let Some(sim) = &cell.sim {
            sim.validate().map_err(|e| CellFileError {
                file: file.to_string(),
                location: None,
                message: format!("sim: {e}"),
            })?;
        }
        if let Some(l) = cell.limits
            && !(l.max_force > 0.0
                && l.max_force.is_finite()
                && l.max_torque > 0.0
                && l.max_torque.is_finite())
        {
            return Err(CellFileError {
                file: file.to_string(),
                location: None,
                message: "limits: max_force and max_torque must be positive".into(),
            });
        }
        cell.backend().map_err(|message| CellFileError {
            file: file.to_string(),
            location: None,
            message,
        })?;
        Ok(cell)
    }

    /// The one backend all devices use. Mixing backends, or a driver not built yet, is an error.
    fn backend(&self) -> Result<Driver, String> {
        let d = &self.devices;
        let all = [
            ("left.arm", d.left.arm),
            ("left.gripper", d.left.gripper),
            ("left.ft", d.left.ft),
            ("right.arm", d.right.arm),
            ("right.gripper", d.right.gripper),
            ("right.ft", d.right.ft),
            ("tracker", d.tracker),
        ];
        for (dev, drv) in all {
            if let Some(krate) = match drv {
                Driver::AtiNetft => Some("driver-netft"),
                Driver::RobotiqModbus => Some("driver-robotiq"),
                _ => None,
            } {
                return Err(format!(
                    "devices.{dev}: the `{}` driver exists ({krate}) but cell files cannot select it yet; use `sim` or `mock`",
                    drv.name()
                ));
            }
            if !matches!(drv, Driver::Sim | Driver::Mock) {
                return Err(format!(
                    "devices.{dev}: the `{}` driver is not built yet; use `sim` or `mock`",
                    drv.name()
                ));
            }
        }
        let first = all[0].1;
        if let Some((dev, drv)) = all.iter().find(|(_, drv)| *drv != first) {
            return Err(format!(
                "devices.{dev} uses `{}` but devices.left.arm uses `{}`: one cell runs on one backend for now",
                drv.name(),
                first.name()
            ));
        }
        Ok(first)
    }

    /// Builds the cell; `seed` draws the simulator's perception errors and noise.
    pub fn build(&self, seed: u64) -> Result<BuiltCell, CellFileError> {
        let err = |message: String| CellFileError {
            file: self.name.clone(),
            location: None,
            message,
        };
        let backend = self.backend().map_err(err)?;
        let (mut cell, world, label): (Cell, Box<dyn World>, String) = match backend {
            Driver::Mock => {
                let mock = driver_mock::MockCell::new();
                (
                    Cell::from_mock(&mock),
                    Box::new(mock),
                    format!("{} (scripted mock devices: no physics)", self.name),
                )
            }
            _ => {
                let config = self.sim.clone().unwrap_or_else(SimConfig::paper);
                let sim = SimCell::new(config, seed).map_err(|e| err(format!("sim: {e}")))?;
                (
                    Cell::from_sim(&sim),
                    Box::new(sim),
                    format!("{} (seed {seed})", self.name),
                )
            }
        };
        if let Some(l) = self.limits {
            cell.set_limits(SafetyLimits {
                max_force: l.max_force,
                max_torque: l.max_torque,
            });
        }
        Ok(BuiltCell {
            shared: Arc::new(Mutex::new(cell)),
            world,
            label,
        })
    }
}

/// The JSON Schema (draft-07) of cell files.
pub fn cell_schema_text() -> String {
    let generator = schemars::generate::SchemaSettings::draft07().into_generator();
    let schema = generator.into_root_schema_for::<CellFile>();
    let mut s = serde_json::to_string_pretty(&schema).unwrap_or_default();
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_cell_builds_on_the_simulator() {
        let b = CellFile::paper().build(7).expect("builds");
        assert!(b.label.contains("seed 7"));
        assert_eq!(crate::lock_cell(&b.shared).roles(), vec!["left", "right"]);
    }

    #[test]
    fn errors_say_where_and_why() {
        let e = CellFile::parse(
            "name: x\ndevices: {left: {arm: sim, grip: sim}}\n",
            "c.yaml",
        )
        .unwrap_err();
        assert_eq!(e.location.map(|l| l.0), Some(2), "{e}");
        assert!(e.message.contains("unknown field `grip`"), "{e}");
        let e = CellFile::parse("name: x\ndevices: {right: {arm: denso_bcap}}\n", "c.yaml")
            .unwrap_err();
        assert!(e.message.contains("not built yet"), "{e}");
        let e = CellFile::parse("name: x\ndevices: {tracker: mock}\n", "c.yaml").unwrap_err();
        assert!(e.message.contains("one backend"), "{e}");
        let e = CellFile::parse(
            "name: x\nlimits: {max_force: -1, max_torque: 1}\n",
            "c.yaml",
        )
        .unwrap_err();
        assert!(e.message.contains("positive"), "{e}");
    }

    #[test]
    fn the_paper_scene_round_trips_through_a_cell_file() {
        let yaml = format!(
            "name: x\nsim: {}\n",
            serde_json::to_string(&SimConfig::paper()).unwrap()
        );
        let c = CellFile::parse(&yaml, "c.yaml").expect("parses");
        assert_eq!(c.sim, Some(SimConfig::paper()));
    }
}
