//! The device handles: thin `driver-api` trait objects over the shared world.

use crate::world::ObjectId;
use crate::{Shared, lock};
use driver_api::{
    Arm, ArmLimits, CartesianProfile, Clock, CommandId, CommandStatus, DeviceError,
    ForceTorqueSensor, ForceTorqueSpec, Gripper, GripperLimits, GripperState, JointProfile,
    JointState, JointVector, Pose, PoseTracker, TrackedPose, WrenchReading,
};
use nalgebra::Isometry3;
use std::fmt;

macro_rules! handle_debug {
    ($t:ident) => {
        impl fmt::Debug for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.debug_struct(stringify!($t)).finish_non_exhaustive()
            }
        }
    };
}

/// A simulated VS060 arm (position-controlled, joint-space servo with lag).
#[derive(Clone)]
pub struct SimArm {
    world: Shared,
    side: usize,
}
handle_debug!(SimArm);

impl SimArm {
    pub(crate) fn new(world: Shared, side: usize) -> Self {
        Self { world, side }
    }
}

impl Arm for SimArm {
    fn limits(&self) -> ArmLimits {
        lock(&self.world).arms[self.side].limits
    }

    fn move_cartesian(
        &mut self,
        target: &Pose,
        profile: &CartesianProfile,
    ) -> Result<CommandId, DeviceError> {
        lock(&self.world).arms[self.side].move_cartesian(target, profile)
    }

    fn move_joints(
        &mut self,
        target: &JointVector,
        profile: &JointProfile,
    ) -> Result<CommandId, DeviceError> {
        lock(&self.world).arms[self.side].move_joints(target, profile)
    }

    fn servo_cartesian(&mut self, setpoint: &Pose) -> Result<(), DeviceError> {
        lock(&self.world).arms[self.side].servo_cartesian(setpoint)
    }

    /// The arm aims at `q` (rad) from the next period on, velocity- and acceleration-limited
    /// at its full joint limits, with the servo lag, like `servo_cartesian` without the IK.
    /// Refused (with the arm unchanged) outside the joint limits, with the tool outside the
    /// workspace, or in a protective stop. What an RC8's slave mode (`slvMove` joint targets)
    /// does to the arm; `bt-cell emulate --sim` and `bt-cell identify run` drive it.
    fn servo_joints(&mut self, q: &JointVector) -> Result<(), DeviceError> {
        lock(&self.world).arms[self.side].servo_joints(q)
    }

    fn status(&self, id: CommandId) -> CommandStatus {
        lock(&self.world).arms[self.side].status(id)
    }

    fn stop(&mut self) -> Result<(), DeviceError> {
        lock(&self.world).arms[self.side].stop();
        Ok(())
    }

    fn joint_state(&self) -> Result<JointState, DeviceError> {
        let w = lock(&self.world);
        let a = &w.arms[self.side];
        Ok(JointState {
            positions: a.q,
            velocities: a.qd,
            stamp: w.now(),
        })
    }

    fn tool_pose(&self) -> Result<Pose, DeviceError> {
        Ok(lock(&self.world).arms[self.side].tool_pose())
    }
}

/// A simulated Robotiq 2F-85.
#[derive(Clone)]
pub struct SimGripper {
    world: Shared,
    side: usize,
}
handle_debug!(SimGripper);

impl SimGripper {
    pub(crate) fn new(world: Shared, side: usize) -> Self {
        Self { world, side }
    }

    /// The object held, if any.
    pub fn held(&self) -> Option<ObjectId> {
        lock(&self.world).grippers[self.side].held
    }
}

impl Gripper for SimGripper {
    fn limits(&self) -> GripperLimits {
        lock(&self.world).gripper_limits()
    }

    fn move_to(
        &mut self,
        width_m: f64,
        speed_m_s: f64,
        force_n: f64,
    ) -> Result<CommandId, DeviceError> {
        lock(&self.world).gripper_move(self.side, width_m, speed_m_s, force_n)
    }

    fn stop(&mut self) -> Result<(), DeviceError> {
        lock(&self.world).gripper_stop(self.side);
        Ok(())
    }

    fn status(&self, id: CommandId) -> CommandStatus {
        lock(&self.world).grippers[self.side].status(id)
    }

    fn state(&self) -> Result<GripperState, DeviceError> {
        let w = lock(&self.world);
        let g = &w.grippers[self.side];
        Ok(GripperState {
            width: g.width,
            object: g.object,
            at_target: g.at_target(),
            fault: None,
            stamp: w.now(),
        })
    }
}

/// A simulated ATI Gamma SI-32-2.5, read in its own frame.
#[derive(Clone)]
pub struct SimForceTorque {
    world: Shared,
    side: usize,
}
handle_debug!(SimForceTorque);

impl SimForceTorque {
    pub(crate) fn new(world: Shared, side: usize) -> Self {
        Self { world, side }
    }
}

impl ForceTorqueSensor for SimForceTorque {
    fn spec(&self) -> ForceTorqueSpec {
        lock(&self.world).sensors[self.side].spec
    }

    fn read(&self) -> Result<WrenchReading, DeviceError> {
        let w = lock(&self.world);
        let s = &w.sensors[self.side];
        Ok(WrenchReading {
            wrench: s.sample.raw - s.software_bias,
            stamp: s.sample.stamp,
            status: s.sample.status,
        })
    }

    fn bias(&mut self) -> Result<(), DeviceError> {
        let mut w = lock(&self.world);
        let s = &mut w.sensors[self.side];
        s.software_bias = s.sample.raw;
        Ok(())
    }

    fn clear_bias(&mut self) -> Result<(), DeviceError> {
        lock(&self.world).sensors[self.side].software_bias = driver_api::Wrench::ZERO;
        Ok(())
    }
}

/// The simulated motion-capture system: bodies `pin` and `stick`, world frame, 50 Hz.
#[derive(Clone)]
pub struct SimTracker {
    world: Shared,
}
handle_debug!(SimTracker);

impl SimTracker {
    pub(crate) fn new(world: Shared) -> Self {
        Self { world }
    }
}

impl PoseTracker for SimTracker {
    fn bodies(&self) -> Vec<String> {
        ObjectId::ALL.iter().map(|o| o.name().to_string()).collect()
    }

    fn pose(&self, body: &str) -> Result<TrackedPose, DeviceError> {
        let Some(id) = ObjectId::ALL.into_iter().find(|o| o.name() == body) else {
            return Err(DeviceError::UnknownBody {
                body: body.to_string(),
                known: "pin, stick".into(),
            });
        };
        let w = lock(&self.world);
        let s = w.tracked[id.index()];
        debug_assert!(s.stamp <= w.clock.now());
        Ok(TrackedPose {
            pose: Isometry3::from(s.pose),
            valid: true,
            stamp: s.stamp,
        })
    }
}
