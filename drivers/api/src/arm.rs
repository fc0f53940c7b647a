//! Position-controlled 6-axis arm.

use crate::command::{CommandId, CommandStatus};
use crate::error::DeviceError;
use crate::values::{Pose, Timestamp};
use nalgebra::SVector;

/// Number of joints of the arms this workspace drives (Denso VS060).
pub const ARM_DOF: usize = 6;

/// Joint-space vector (rad, rad/s or rad/s²): fixed size, so no allocation in the control loop.
pub type JointVector = SVector<f64, ARM_DOF>;

/// Measured joint state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    pub positions: JointVector,
    pub velocities: JointVector,
    pub stamp: Timestamp,
}

/// Declared limits of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    /// rad
    pub min: f64,
    /// rad
    pub max: f64,
    /// rad/s
    pub max_velocity: f64,
    /// rad/s²
    pub max_acceleration: f64,
}

impl JointLimit {
    pub const fn new(min: f64, max: f64, max_velocity: f64, max_acceleration: f64) -> Self {
        Self {
            min,
            max,
            max_velocity,
            max_acceleration,
        }
    }

    pub const fn symmetric(limit: f64, max_velocity: f64, max_acceleration: f64) -> Self {
        Self::new(-limit, limit, max_velocity, max_acceleration)
    }
}

/// What an arm declares it can do. Hosts and controllers read these; nobody assumes them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLimits {
    pub joints: [JointLimit; ARM_DOF],
    /// Tool-point linear speed, m/s.
    pub max_linear_speed: f64,
    /// Tool angular speed, rad/s.
    pub max_angular_speed: f64,
    /// Tool-point linear acceleration, m/s².
    pub max_linear_acceleration: f64,
    /// Tool angular acceleration, rad/s².
    pub max_angular_acceleration: f64,
}

impl ArmLimits {
    /// Denso VS060 joint limits from the public URDF and its MoveIt config
    /// (denso_robot_ros, vs060_description).
    ///
    /// The Cartesian limits (0.25 m/s, 1.0 rad/s, 1.0 m/s², 4.0 rad/s²) are this cell's policy for
    /// fine assembly, not vendor figures: 0.25 m/s is the ISO 10218 reduced speed.
    // 6.283185 etc. are the URDF's figures, not an approximation of TAU.
    #[allow(clippy::approx_constant)]
    pub const fn denso_vs060() -> Self {
        Self {
            joints: [
                JointLimit::symmetric(2.96706, 3.927, 19.73),
                JointLimit::symmetric(2.094395, 2.618, 16.84),
                JointLimit::new(-2.181662, 2.70526, 2.858, 20.71),
                JointLimit::symmetric(4.712389, 3.927, 20.97),
                JointLimit::symmetric(2.094395, 3.022, 23.72),
                JointLimit::symmetric(6.283185, 6.283, 33.51),
            ],
            max_linear_speed: 0.25,
            max_angular_speed: 1.0,
            max_linear_acceleration: 1.0,
            max_angular_acceleration: 4.0,
        }
    }

    /// The VS060 as the lab's own models narrow it: J5 ±1.6581 rad (±95°), J6 ±3.2288 rad (±185°).
    #[allow(clippy::approx_constant)]
    pub const fn denso_vs060_lab() -> Self {
        let mut l = Self::denso_vs060();
        l.joints[4] = JointLimit::symmetric(1.6581, 3.022, 23.72);
        l.joints[5] = JointLimit::symmetric(3.2288, 6.283, 33.51);
        l
    }

    /// Refuses a joint target outside the declared position limits.
    pub fn check_joint_positions(&self, q: &JointVector) -> Result<(), DeviceError> {
        for (i, (lim, &v)) in self.joints.iter().zip(q.iter()).enumerate() {
            DeviceError::check_range(&format!("joint {} position", i + 1), v, lim.min, lim.max)?;
        }
        Ok(())
    }

    /// Refuses a Cartesian profile faster than the declared limits, or non-positive.
    pub fn check_cartesian_profile(&self, p: &CartesianProfile) -> Result<(), DeviceError> {
        check_positive_at_most(
            "max linear speed",
            p.max_linear_speed,
            self.max_linear_speed,
        )?;
        check_positive_at_most(
            "max angular speed",
            p.max_angular_speed,
            self.max_angular_speed,
        )?;
        check_positive_at_most(
            "max linear acceleration",
            p.max_linear_acceleration,
            self.max_linear_acceleration,
        )?;
        check_positive_at_most(
            "max angular acceleration",
            p.max_angular_acceleration,
            self.max_angular_acceleration,
        )
    }

    /// Joint velocity limits as a vector.
    pub fn max_joint_velocities(&self) -> JointVector {
        JointVector::from_fn(|i, _| self.joints[i].max_velocity)
    }

    /// Joint acceleration limits as a vector.
    pub fn max_joint_accelerations(&self) -> JointVector {
        JointVector::from_fn(|i, _| self.joints[i].max_acceleration)
    }
}

fn check_positive_at_most(quantity: &str, value: f64, max: f64) -> Result<(), DeviceError> {
    if value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(DeviceError::out_of_limits(quantity, value, 0.0, max))
    }
}

/// Speed and acceleration bounds of one Cartesian motion (tool point, base frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianProfile {
    /// m/s
    pub max_linear_speed: f64,
    /// rad/s
    pub max_angular_speed: f64,
    /// m/s²
    pub max_linear_acceleration: f64,
    /// rad/s²
    pub max_angular_acceleration: f64,
}

impl CartesianProfile {
    /// A profile with the given linear speed and the arm's other limits.
    pub fn with_speed(limits: &ArmLimits, linear_speed: f64) -> Self {
        Self {
            max_linear_speed: linear_speed,
            ..Self::from_limits(limits)
        }
    }

    /// The fastest profile the arm declares.
    pub fn from_limits(limits: &ArmLimits) -> Self {
        Self {
            max_linear_speed: limits.max_linear_speed,
            max_angular_speed: limits.max_angular_speed,
            max_linear_acceleration: limits.max_linear_acceleration,
            max_angular_acceleration: limits.max_angular_acceleration,
        }
    }
}

/// Joint motion bounds as fractions (0, 1] of each joint's declared velocity and acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointProfile {
    pub velocity_scaling: f64,
    pub acceleration_scaling: f64,
}

impl JointProfile {
    pub const fn new(velocity_scaling: f64, acceleration_scaling: f64) -> Self {
        Self {
            velocity_scaling,
            acceleration_scaling,
        }
    }

    /// Refuses scalings outside (0, 1].
    pub fn check(&self) -> Result<(), DeviceError> {
        check_positive_at_most("joint velocity scaling", self.velocity_scaling, 1.0)?;
        check_positive_at_most("joint acceleration scaling", self.acceleration_scaling, 1.0)
    }
}

impl Default for JointProfile {
    /// 10 %: a cautious default for motion near parts.
    fn default() -> Self {
        Self::new(0.1, 0.1)
    }
}

/// A position-controlled arm. Poses are of the tool point in the arm's base frame.
///
/// Commands (`&mut self`) return at once; poll their handle with [`Arm::status`]. A new motion
/// command or `servo_cartesian` cancels the running motion. Queries (`&self`) read the latest state.
pub trait Arm: Send {
    /// The arm's declared kinematic limits.
    fn limits(&self) -> ArmLimits;
    /// Moves the tool to `target` (base frame) within `profile`.
    fn move_cartesian(
        &mut self,
        target: &Pose,
        profile: &CartesianProfile,
    ) -> Result<CommandId, DeviceError>;
    /// Moves the joints to `target` (rad) within `profile`.
    fn move_joints(
        &mut self,
        target: &JointVector,
        profile: &JointProfile,
    ) -> Result<CommandId, DeviceError>;
    /// Streams one Cartesian setpoint, consumed at the next control period. For the force controller.
    fn servo_cartesian(&mut self, setpoint: &Pose) -> Result<(), DeviceError>;
    /// Streams one joint-space setpoint (rad), consumed at the next control period: for
    /// executing a joint trajectory point by point (the identification's excitation). It
    /// cancels a running motion like `servo_cartesian`. An arm whose driver cannot stream joint
    /// targets keeps this default and refuses.
    fn servo_joints(&mut self, q: &JointVector) -> Result<(), DeviceError> {
        let _ = q;
        Err(DeviceError::Unsupported(
            "this arm does not stream joint targets".into(),
        ))
    }
    /// Progress of a command this arm issued.
    fn status(&self, id: CommandId) -> CommandStatus;
    /// Stops any motion and holds the current pose. The running command becomes `Cancelled`.
    fn stop(&mut self) -> Result<(), DeviceError>;
    /// Measured joint positions and velocities.
    fn joint_state(&self) -> Result<JointState, DeviceError>;
    /// Measured tool pose in the base frame.
    fn tool_pose(&self) -> Result<Pose, DeviceError>;

    /// For a driver that streams setpoints to a controller on its own cycle (an RC8's 8 ms
    /// slvMove): the time from each new `servo_cartesian` setpoint to its dispatch on the
    /// wire. `None` for a driver that applies setpoints directly.
    fn stream_latency(&self) -> Option<crate::LatencyHistogram> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::approx_constant)]
    fn vs060_limits_match_the_urdf() {
        let l = ArmLimits::denso_vs060();
        assert_eq!(l.joints[2].min, -2.181662);
        assert_eq!(l.joints[2].max, 2.70526);
        assert_eq!(l.max_joint_velocities()[5], 6.283);
        assert_eq!(l.max_joint_accelerations()[0], 19.73);
        let lab = ArmLimits::denso_vs060_lab();
        assert_eq!(lab.joints[4].max, 1.6581);
        assert_eq!(lab.joints[0], l.joints[0]);
    }

    #[test]
    fn joint_targets_outside_limits_are_refused() {
        let l = ArmLimits::denso_vs060();
        assert!(l.check_joint_positions(&JointVector::zeros()).is_ok());
        let mut q = JointVector::zeros();
        q[2] = -2.5;
        match l.check_joint_positions(&q) {
            Err(DeviceError::OutOfLimits { quantity, .. }) => {
                assert_eq!(quantity, "joint 3 position")
            }
            other => panic!("expected OutOfLimits, got {other:?}"),
        }
    }

    #[test]
    fn profiles_are_checked_against_limits() {
        let l = ArmLimits::denso_vs060();
        assert!(
            l.check_cartesian_profile(&CartesianProfile::from_limits(&l))
                .is_ok()
        );
        assert!(
            l.check_cartesian_profile(&CartesianProfile::with_speed(&l, 0.5))
                .is_err()
        );
        assert!(
            l.check_cartesian_profile(&CartesianProfile::with_speed(&l, 0.0))
                .is_err()
        );
        assert!(JointProfile::default().check().is_ok());
        assert!(JointProfile::new(1.5, 0.5).check().is_err());
        assert!(JointProfile::new(0.5, 0.0).check().is_err());
    }
}
