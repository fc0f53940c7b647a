//! Value types that cross driver boundaries.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use std::time::Duration;

/// A rigid-body pose: position in metres plus a unit-quaternion orientation.
pub type Pose = Isometry3<f64>;

/// Builds a pose from a position and roll-pitch-yaw angles (radians, XYZ fixed axes).
pub fn pose_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// A force (N) and torque (N·m) pair, expressed in some frame the caller names.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
}

impl Wrench {
    pub const ZERO: Wrench = Wrench {
        force: Vector3::new(0.0, 0.0, 0.0),
        torque: Vector3::new(0.0, 0.0, 0.0),
    };

    pub fn new(force: Vector3<f64>, torque: Vector3<f64>) -> Self {
        Self { force, torque }
    }

    /// `[fx, fy, fz, tx, ty, tz]`.
    pub fn to_vector6(&self) -> Vector6<f64> {
        Vector6::new(
            self.force.x,
            self.force.y,
            self.force.z,
            self.torque.x,
            self.torque.y,
            self.torque.z,
        )
    }

    pub fn from_vector6(v: &Vector6<f64>) -> Self {
        Self {
            force: Vector3::new(v[0], v[1], v[2]),
            torque: Vector3::new(v[3], v[4], v[5]),
        }
    }
}

impl std::ops::Add for Wrench {
    type Output = Wrench;
    fn add(self, rhs: Wrench) -> Wrench {
        Wrench::new(self.force + rhs.force, self.torque + rhs.torque)
    }
}

impl std::ops::Sub for Wrench {
    type Output = Wrench;
    fn sub(self, rhs: Wrench) -> Wrench {
        Wrench::new(self.force - rhs.force, self.torque - rhs.torque)
    }
}

/// Time as read from the one injected clock (simulated or wall), since the run started.
pub type Timestamp = Duration;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrench_vector6_round_trip_and_arithmetic() {
        let a = Wrench::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.1, 0.2, 0.3));
        assert_eq!(Wrench::from_vector6(&a.to_vector6()), a);
        assert_eq!(a.to_vector6()[2], 3.0);
        assert_eq!(a.to_vector6()[5], 0.3);
        assert_eq!(a - a, Wrench::ZERO);
        assert_eq!((a + a).force.y, 4.0);
    }

    #[test]
    fn pose_from_rpy() {
        let p = pose_from_xyz_rpy([0.1, 0.2, 0.3], [std::f64::consts::PI, 0.0, 0.0]);
        assert_eq!(p.translation.vector, Vector3::new(0.1, 0.2, 0.3));
        let z = p.rotation * Vector3::z();
        assert!((z - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }
}
