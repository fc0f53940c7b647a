//! Standard Denavit–Hartenberg parameters: an independent description of the same chain, used to
//! cross-check the URDF model and for tools that expect DH.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::{DOF, JointVector, Pose};

/// One row of a standard DH table. The joint angle is `θ = sign·q + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhRow {
    /// Link length along x_i (m).
    pub a: f64,
    /// Link twist about x_i (rad).
    pub alpha: f64,
    /// Link offset along z_{i−1} (m).
    pub d: f64,
    /// `±1`: the direction of q relative to θ.
    pub sign: f64,
    /// θ offset (rad).
    pub offset: f64,
}

impl DhRow {
    /// `Rz(θ)·Tz(d)·Tx(a)·Rx(α)`.
    pub fn transform(&self, q: f64) -> Pose {
        let theta = self.sign * q + self.offset;
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
        ) * Translation3::new(self.a, 0.0, self.d)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha)
    }
}

/// The VS060's standard DH table (hardware-facts.md).
pub fn vs060_dh() -> [DhRow; DOF] {
    use std::f64::consts::FRAC_PI_2 as H;
    let row = |a, alpha, d, sign, offset| DhRow {
        a,
        alpha,
        d,
        sign,
        offset,
    };
    [
        row(0.0, H, 0.345, 1.0, 0.0),
        row(0.305, 0.0, 0.0, -1.0, H),
        row(0.010, H, 0.0, -1.0, H),
        row(0.0, H, 0.300, 1.0, 0.0),
        row(0.0, -H, 0.0, 1.0, 0.0),
        row(0.0, 0.0, 0.070, 1.0, 0.0),
    ]
}

/// The DH end frame `T_DH = Π_i A_i(q_i)`.
pub fn dh_pose(table: &[DhRow; DOF], q: &JointVector) -> Pose {
    (0..DOF).fold(Pose::identity(), |t, i| t * table[i].transform(q[i]))
}

/// The VS060 flange from the DH table: `T_DH·Rz(π)` (matches the URDF flange frame).
pub fn vs060_dh_flange(q: &JointVector) -> Pose {
    dh_pose(&vs060_dh(), q)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
}
