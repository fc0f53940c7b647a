//! `arm-kinematics`: the shared kinematics of the cell's 6-axis arms, for the simulator, the real
//! arm driver and the planner.
//!
//! - [`ArmModel`]: a revolute serial chain built from URDF-style joint data ([`JointSpec`]), with
//!   a flange → tool transform ([`ToolStack`]); [`ArmModel::vs060`] is the Denso VS060.
//! - Forward kinematics ([`ArmModel::flange_pose`], [`ArmModel::tool_pose`],
//!   [`ArmModel::joint_frames`]) and the geometric Jacobian ([`ArmModel::jacobian`]).
//! - Inverse kinematics by damped least squares ([`ArmModel::inverse_kinematics`]), seeded by
//!   every closed-form branch when the arm has a spherical wrist and meeting shoulder axes.
//! - Yoshikawa manipulability and the paper's Dubey joint-limit penalty ([`index`]).
//! - Joint-space limit checks and a limited step ([`step_toward`]).
//! - Models from URDF ([`ArmModel::from_urdf`], [`UrdfArm`], with the links' collision
//!   elements); the VS060's is [`VS060_URDF`].
//!
//! Units: metres, radians, seconds. Poses are `nalgebra::Isometry3<f64>` in the arm's base
//! frame. Jacobians are 6×6, linear rows first, in the base frame. See `docs/kinematics.md`.
//!
//! ```
//! use arm_kinematics::{ArmModel, IkParams, JointVector, ToolStack};
//!
//! let arm = ArmModel::vs060().with_tool_stack(&ToolStack::lab_default());
//! let q = JointVector::new(0.1, 0.4, 1.3, 0.2, -0.9, 0.3);
//! let target = arm.tool_pose(&q);
//! let seed = q.add_scalar(0.2);
//! let sol = arm.inverse_kinematics(&target, &seed, &IkParams::default()).unwrap();
//! assert!((arm.tool_pose(&sol.q).translation.vector - target.translation.vector).norm() < 1e-6);
//! assert!(arm.manipulability(&sol.q) > 0.0);
//! ```

mod analytic;
pub mod dh;
mod fk;
mod ik;
pub mod index;
mod joint_space;
mod model;
pub mod urdf;

pub use fk::{JointFrames, jacobian_from_frames};
pub use ik::{ClosedFormSolutions, IkError, IkParams, IkSolution, pose_error};
pub use index::{dubey_penalty, exponential_penalty, manipulability, modified_manipulability};
pub use joint_space::{LimitError, step_joint, step_toward};
pub use model::{
    ArmModel, JointLimits, JointSpec, ModelError, Origin, ToolSegment, ToolStack, Vs060Limits,
    vs060_joints,
};
pub use urdf::{UrdfArm, UrdfError, VS060_URDF};

/// Number of joints.
pub const DOF: usize = 6;
/// Joint values (rad), velocities (rad/s) or accelerations (rad/s²).
pub type JointVector = nalgebra::Vector6<f64>;
/// A 6×6 geometric Jacobian: rows 0–2 linear, rows 3–5 angular, base frame.
pub type Jacobian = nalgebra::Matrix6<f64>;
/// A rigid pose; the same type as `driver_api::Pose`.
pub type Pose = nalgebra::Isometry3<f64>;
