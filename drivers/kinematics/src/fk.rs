//! Forward kinematics and the geometric Jacobian.

use nalgebra::{Isometry3, Vector3};

use crate::{ArmModel, DOF, Jacobian, JointVector, Pose};

/// Every joint's frame in the base frame for one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFrames {
    /// `links[i]` is the child link frame of joint `i` (the joint frame rotated by `q[i]`).
    /// `links[5]` is the flange.
    pub links: [Pose; DOF],
    /// Joint `i`'s rotation axis, a unit vector in the base frame.
    pub axes: [Vector3<f64>; DOF],
    /// The tool point frame.
    pub tool: Pose,
}

impl JointFrames {
    /// The flange pose.
    pub fn flange(&self) -> &Pose {
        &self.links[DOF - 1]
    }

    /// Joint `i`'s origin (a point on its axis) in the base frame.
    pub fn origin(&self, i: usize) -> Vector3<f64> {
        self.links[i].translation.vector
    }
}

impl ArmModel {
    /// All joint frames, the joint axes and the tool frame. Allocation-free.
    pub fn joint_frames(&self, q: &JointVector) -> JointFrames {
        let mut links = [Pose::identity(); DOF];
        let mut axes = [Vector3::zeros(); DOF];
        let mut t = Isometry3::identity();
        for i in 0..DOF {
            t *= self.origins[i];
            axes[i] = t.rotation * self.axes[i].into_inner();
            t.rotation *= nalgebra::UnitQuaternion::from_axis_angle(&self.axes[i], q[i]);
            links[i] = t;
        }
        JointFrames {
            links,
            axes,
            tool: t * self.tool,
        }
    }

    /// The flange pose (URDF link 6) in the base frame.
    pub fn flange_pose(&self, q: &JointVector) -> Pose {
        let mut t = Isometry3::identity();
        for i in 0..DOF {
            t *= self.origins[i];
            t.rotation *= nalgebra::UnitQuaternion::from_axis_angle(&self.axes[i], q[i]);
        }
        t
    }

    /// The tool-point pose (flange · tool) in the base frame.
    pub fn tool_pose(&self, q: &JointVector) -> Pose {
        self.flange_pose(q) * self.tool
    }

    /// The geometric Jacobian of the tool point, in the base frame: rows 0–2 map joint rates to
    /// the tool point's linear velocity (m/s), rows 3–5 to the angular velocity (rad/s).
    pub fn jacobian(&self, q: &JointVector) -> Jacobian {
        let f = self.joint_frames(q);
        jacobian_from_frames(&f, &f.tool.translation.vector)
    }

    /// The geometric Jacobian of the flange origin, in the base frame (same layout).
    pub fn flange_jacobian(&self, q: &JointVector) -> Jacobian {
        let f = self.joint_frames(q);
        jacobian_from_frames(&f, &f.flange().translation.vector)
    }
}

/// The geometric Jacobian of a point `p` (base frame) rigidly attached to the flange.
pub fn jacobian_from_frames(frames: &JointFrames, p: &Vector3<f64>) -> Jacobian {
    let mut j = Jacobian::zeros();
    for i in 0..DOF {
        let z = frames.axes[i];
        let lin = z.cross(&(p - frames.origin(i)));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
    j
}
