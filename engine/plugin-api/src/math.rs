//! The small amount of rigid-body math a primitive needs, on the ABI types themselves.
//!
//! `Vec3`, `Quat`, `Pose` and `Wrench` are the `#[repr(C)]` types of the ABI, so nothing is
//! converted at the boundary. Enable the `nalgebra` feature for `From` conversions.

use crate::abi::{BtPose, BtQuat, BtVec3, BtWrench};
use std::ops::{Add, Mul, Neg, Sub};

pub type Vec3 = BtVec3;
pub type Quat = BtQuat;
pub type Pose = BtPose;
pub type Wrench = BtWrench;

impl BtVec3 {
    pub const ZERO: BtVec3 = BtVec3::new(0.0, 0.0, 0.0);

    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }

    pub fn dot(&self, o: &BtVec3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    pub fn cross(&self, o: &BtVec3) -> BtVec3 {
        BtVec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    pub fn norm(&self) -> f64 {
        self.dot(self).sqrt()
    }

    pub fn scale(&self, k: f64) -> BtVec3 {
        BtVec3::new(self.x * k, self.y * k, self.z * k)
    }

    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }

    pub fn to_array(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

impl Add for BtVec3 {
    type Output = BtVec3;
    fn add(self, o: BtVec3) -> BtVec3 {
        BtVec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for BtVec3 {
    type Output = BtVec3;
    fn sub(self, o: BtVec3) -> BtVec3 {
        BtVec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Neg for BtVec3 {
    type Output = BtVec3;
    fn neg(self) -> BtVec3 {
        self.scale(-1.0)
    }
}

impl BtQuat {
    pub const IDENTITY: BtQuat = BtQuat {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// From roll, pitch, yaw (rad, XYZ fixed axes: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`).
    pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Self {
        let (sr, cr) = (roll / 2.0).sin_cos();
        let (sp, cp) = (pitch / 2.0).sin_cos();
        let (sy, cy) = (yaw / 2.0).sin_cos();
        BtQuat {
            w: cr * cp * cy + sr * sp * sy,
            x: sr * cp * cy - cr * sp * sy,
            y: cr * sp * cy + sr * cp * sy,
            z: cr * cp * sy - sr * sp * cy,
        }
    }

    /// A rotation of `angle` rad about `axis` (need not be unit; zero axis gives identity).
    pub fn from_axis_angle(axis: BtVec3, angle: f64) -> Self {
        let n = axis.norm();
        if n == 0.0 {
            return Self::IDENTITY;
        }
        let (s, c) = (angle / 2.0).sin_cos();
        let a = axis.scale(s / n);
        BtQuat {
            w: c,
            x: a.x,
            y: a.y,
            z: a.z,
        }
    }

    pub fn conjugate(&self) -> BtQuat {
        BtQuat {
            w: self.w,
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }

    pub fn norm(&self) -> f64 {
        (self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z).sqrt()
    }

    /// The same rotation with unit norm (identity for a zero quaternion).
    pub fn normalized(&self) -> BtQuat {
        let n = self.norm();
        if n == 0.0 || !n.is_finite() {
            return Self::IDENTITY;
        }
        BtQuat {
            w: self.w / n,
            x: self.x / n,
            y: self.y / n,
            z: self.z / n,
        }
    }

    /// Rotates a vector.
    pub fn rotate(&self, v: &BtVec3) -> BtVec3 {
        let u = BtVec3::new(self.x, self.y, self.z);
        let t = u.cross(v).scale(2.0);
        *v + t.scale(self.w) + u.cross(&t)
    }

    /// The angle (rad, in [0, π]) of the rotation taking `self` to `other`.
    pub fn angle_to(&self, other: &BtQuat) -> f64 {
        let d = (self.w * other.w + self.x * other.x + self.y * other.y + self.z * other.z).abs();
        2.0 * d.min(1.0).acos()
    }

    pub fn is_finite(&self) -> bool {
        self.w.is_finite() && self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

impl Mul for BtQuat {
    type Output = BtQuat;
    fn mul(self, q: BtQuat) -> BtQuat {
        let p = self;
        BtQuat {
            w: p.w * q.w - p.x * q.x - p.y * q.y - p.z * q.z,
            x: p.w * q.x + p.x * q.w + p.y * q.z - p.z * q.y,
            y: p.w * q.y - p.x * q.z + p.y * q.w + p.z * q.x,
            z: p.w * q.z + p.x * q.y - p.y * q.x + p.z * q.w,
        }
    }
}

impl BtPose {
    pub const IDENTITY: BtPose = BtPose {
        position: BtVec3::ZERO,
        orientation: BtQuat::IDENTITY,
    };

    pub fn new(position: BtVec3, orientation: BtQuat) -> Self {
        Self {
            position,
            orientation,
        }
    }

    /// A pure translation.
    pub fn translation(x: f64, y: f64, z: f64) -> Self {
        Self::new(BtVec3::new(x, y, z), BtQuat::IDENTITY)
    }

    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self::new(
            BtVec3::new(xyz[0], xyz[1], xyz[2]),
            BtQuat::from_rpy(rpy[0], rpy[1], rpy[2]),
        )
    }

    pub fn inverse(&self) -> BtPose {
        let q = self.orientation.conjugate();
        BtPose::new(-q.rotate(&self.position), q)
    }

    /// Maps a point from this pose's frame to the parent frame.
    pub fn transform_point(&self, p: &BtVec3) -> BtVec3 {
        self.orientation.rotate(p) + self.position
    }

    /// Distance between positions (m).
    pub fn distance_to(&self, other: &BtPose) -> f64 {
        (self.position - other.position).norm()
    }

    /// Angle between orientations (rad).
    pub fn angle_to(&self, other: &BtPose) -> f64 {
        self.orientation.angle_to(&other.orientation)
    }

    pub fn is_finite(&self) -> bool {
        self.position.is_finite() && self.orientation.is_finite()
    }
}

impl Mul for BtPose {
    type Output = BtPose;
    /// Composition: `a * b` is `b` expressed in `a`'s parent frame.
    fn mul(self, b: BtPose) -> BtPose {
        BtPose::new(
            self.transform_point(&b.position),
            (self.orientation * b.orientation).normalized(),
        )
    }
}

impl BtWrench {
    pub fn new(force: BtVec3, torque: BtVec3) -> Self {
        Self { force, torque }
    }

    pub fn to_array(&self) -> [f64; 6] {
        [
            self.force.x,
            self.force.y,
            self.force.z,
            self.torque.x,
            self.torque.y,
            self.torque.z,
        ]
    }

    pub fn from_array(a: [f64; 6]) -> Self {
        Self::new(BtVec3::new(a[0], a[1], a[2]), BtVec3::new(a[3], a[4], a[5]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &BtVec3, b: &BtVec3) -> bool {
        (*a - *b).norm() < 1e-12
    }

    #[test]
    fn rotation_and_composition() {
        let q = BtQuat::from_rpy(std::f64::consts::PI, 0.0, 0.0);
        assert!(close(
            &q.rotate(&BtVec3::new(0.0, 0.0, 1.0)),
            &BtVec3::new(0.0, 0.0, -1.0)
        ));
        let a = BtPose::from_xyz_rpy([0.1, 0.2, 0.3], [0.3, -0.2, 1.0]);
        let id = a * a.inverse();
        assert!(id.position.norm() < 1e-12);
        assert!(id.orientation.angle_to(&BtQuat::IDENTITY) < 1e-7);
        let b = BtPose::translation(0.0, 0.0, 0.05);
        let c = a * b;
        assert!((c.distance_to(&a) - 0.05).abs() < 1e-12);
        let yaw = BtQuat::from_axis_angle(BtVec3::new(0.0, 0.0, 2.0), 0.5);
        assert!((yaw.angle_to(&BtQuat::from_rpy(0.0, 0.0, 0.5))) < 1e-7);
    }
}
