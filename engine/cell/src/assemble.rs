//! Building the host cell from a parsed cell file: each device from its backend.

use crate::backends::{mock, sim};
use crate::file::*;
use crate::guard::CellGuard;
use crate::wall::WallWorld;
use crate::{CellFile, CellFileError};
use arm_kinematics::ToolStack;
use bt_host::{Cell, SafetyLimits, SharedCell, Workspace};
use driver_api::{SharedClock, WallClock, World};
use driver_mock::MockCell;
use driver_sim::{SimCell, SimConfig};
use force_control::Payload;
use nalgebra::Vector3;
use std::sync::{Arc, Mutex};

/// A cell ready to run: the host cell, the world that steps it, and what to call it.
pub struct BuiltCell {
    pub shared: SharedCell,
    /// Steps the simulated devices (the simulator or the mocks); with real devices it paces the
    /// run by the wall clock.
    pub world: Box<dyn World>,
    pub label: String,
    /// True when a device is real hardware: time is the wall clock.
    pub wall_clock: bool,
    /// The cell file's runtime settings, for the run's configuration.
    pub runtime: RuntimeConfig,
    /// The simulator, when every device is simulated: its ground truth judges a run, not the
    /// tree's own verdict.
    pub sim: Option<SimCell>,
}

impl CellFile {
    /// Builds the cell: connects to every real device (bounded by each driver's timeouts).
    /// `seed` draws the simulator's perception errors and noise.
    pub fn build(&self, seed: u64) -> Result<BuiltCell, CellFileError> {
        let err = |message: String| CellFileError {
            file: self.path.clone().unwrap_or_else(|| self.name.clone()),
            location: None,
            message,
        };
        let mut built = if self.is_simulated() {
            let config = self.sim.clone().unwrap_or_else(SimConfig::paper);
            let sim = SimCell::new(config, seed).map_err(|e| err(format!("sim: {e}")))?;
            BuiltCell {
                shared: Arc::new(Mutex::new(sim::cell_from_sim(&sim))),
                sim: Some(sim.clone()),
                world: Box::new(sim),
                label: format!("{} (seed {seed})", self.name),
                wall_clock: false,
                runtime: self.runtime,
            }
        } else {
            self.build_devices().map_err(err)?
        };
        {
            let mut c = bt_host::lock_cell(&built.shared);
            if let Some(l) = self.limits {
                c.set_limits(SafetyLimits {
                    max_force: l.max_force,
                    max_torque: l.max_torque,
                });
            }
            for (role, a) in [("left", &self.devices.left), ("right", &self.devices.right)] {
                if let Some(p) = a.payload {
                    c.configure_force(role, |fc| fc.compensator.payload = p.payload())
                        .map_err(|e| err(format!("devices.{role}.payload: {e}")))?;
                }
            }
            c.set_staleness(self.runtime.staleness());
            c.set_control_period(self.runtime.control_period())
                .map_err(|e| err(format!("runtime.control_rate_hz: {e}")))?;
            if let Some(guard) = self.guard(&c).map_err(|e| err(format!("collision: {e}")))? {
                c.set_guard(Arc::new(guard));
            }
        }
        if built.wall_clock {
            built.label = format!("{} (hardware, wall clock)", self.name);
        }
        Ok(built)
    }

    /// Whether every motion is checked against the collision model: as the file says, else
    /// for simulated and real arms (a mock arm's joints are not a real arm's).
    pub fn checks_collisions(&self) -> bool {
        let mock_arm = [&self.devices.left.arm, &self.devices.right.arm]
            .iter()
            .any(|a| matches!(a, ArmBackend::Mock));
        self.collision
            .as_ref()
            .and_then(|c| c.check)
            .unwrap_or(!mock_arm)
    }

    /// The collision model of the cell, when motions are checked: the arms where the cell
    /// places them, the simulator's tool stack (else the lab's), the `collision:` section.
    fn guard(&self, cell: &Cell) -> Result<Option<CellGuard>, String> {
        if !self.checks_collisions() {
            return Ok(None);
        }
        let bases = [
            cell.arm_base_pose("left").map_err(|e| e.to_string())?,
            cell.arm_base_pose("right").map_err(|e| e.to_string())?,
        ];
        let tool = match (&self.sim, self.is_simulated()) {
            (Some(sim), true) => sim.tool.clone(),
            _ => ToolStack::lab_default(),
        };
        let config = self.collision.clone().unwrap_or_default();
        let dir = self
            .path
            .as_deref()
            .and_then(|p| std::path::Path::new(p).parent())
            .map(std::path::Path::to_path_buf)
            .unwrap_or_default();
        let vs060 = arm_collision::ArmCollisionModel::vs060();
        let mut arms = [vs060.clone(), vs060.clone()];
        for (k, (role, file)) in [("left", &config.arms.left), ("right", &config.arms.right)]
            .into_iter()
            .enumerate()
        {
            let Some(file) = file else { continue };
            let arm =
                crate::guard::arm_from_urdf(&dir, file).map_err(|e| format!("arms.{role}: {e}"))?;
            // The simulator's arm is the VS060: a planned path for another arm would be run
            // on the wrong one.
            if self.is_simulated()
                && !crate::guard::same_kinematics(arm.kinematics(), vs060.kinematics())
            {
                return Err(format!(
                    "arms.{role}: {file} is not the simulated arm (the VS060): its flange \
                     lands elsewhere for the same joints"
                ));
            }
            arms[k] = arm;
        }
        CellGuard::with_arms(
            &config,
            bases,
            &tool,
            self.runtime.control_period().as_secs_f64(),
            arms,
        )
        .map(Some)
    }

    /// Mock and real devices, each from its backend.
    fn build_devices(&self) -> Result<BuiltCell, String> {
        let mock = MockCell::new();
        if let Some(scene) = &self.mock {
            scene.apply(&mock);
        }
        let wall = self.has_hardware().then(|| Arc::new(WallClock::new()));
        let clock: SharedClock = match &wall {
            Some(w) => w.clone(),
            None => mock.shared_clock(),
        };
        let mut cell = Cell::new(clock.clone());
        for (role, a) in [("left", &self.devices.left), ("right", &self.devices.right)] {
            let side = mock::side(role);
            let what = |dev: &str| format!("devices.{role}.{dev}");
            let ft = match &a.ft {
                FtBackend::Mock => mock.boxed_ft(side),
                FtBackend::Netft(s) => s
                    .connect(clock.clone())
                    .map_err(|e| format!("{}: {e}", what("ft")))?,
                FtBackend::Sim => unreachable!("validated: no sim device in a mock/real cell"),
            };
            cell.add_ft(role, ft);
            let arm = match &a.arm {
                ArmBackend::Mock => mock.boxed_arm(side),
                ArmBackend::Bcap(s) => s
                    .connect(clock.clone())
                    .map_err(|e| format!("{}: {e}", what("arm")))?,
                ArmBackend::Sim => unreachable!("validated: no sim device in a mock/real cell"),
            };
            let base = a
                .base
                .map_or_else(|| MockCell::base_pose(side), |b| b.pose());
            let workspace = a
                .workspace
                .map_or_else(Workspace::vs060_default, |w| Workspace {
                    min: Vector3::from(w.min),
                    max: Vector3::from(w.max),
                });
            cell.add_arm(role, arm, base, workspace);
            let gripper = match &a.gripper {
                GripperBackend::Mock => mock.boxed_gripper(side),
                GripperBackend::Robotiq(s) => s
                    .connect(clock.clone())
                    .map_err(|e| format!("{}: {e}", what("gripper")))?,
                GripperBackend::Sim => unreachable!("validated: no sim device in a mock/real cell"),
            };
            cell.add_gripper(role, gripper);
            if let Some(t) = a.tool {
                cell.configure_force(role, |fc| {
                    fc.tcp_in_sensor = t.tcp_in_sensor.pose();
                    fc.compensator.payload = Payload::point(t.mass, Vector3::from(t.com));
                })
                .map_err(|e| format!("{}: {e}", what("tool")))?;
            }
        }
        match &self.devices.tracker {
            TrackerBackend::Mock => cell.set_tracker(mock.boxed_tracker()),
            TrackerBackend::Natnet(s) => cell.set_tracker(
                s.connect(clock.clone())
                    .map_err(|e| format!("devices.tracker: {e}"))?,
            ),
            TrackerBackend::Sim => unreachable!("validated: no sim device in a mock/real cell"),
        }
        let (world, label): (Box<dyn World>, String) = match wall {
            Some(w) => (Box::new(WallWorld::new(w, Some(mock))), self.name.clone()),
            None => (
                Box::new(mock),
                format!("{} (scripted mock devices: no physics)", self.name),
            ),
        };
        Ok(BuiltCell {
            shared: Arc::new(Mutex::new(cell)),
            world,
            label,
            wall_clock: self.has_hardware(),
            runtime: self.runtime,
            sim: None,
        })
    }
}
