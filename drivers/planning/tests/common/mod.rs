// Shared by the planning tests (`mod common;`).
#![allow(dead_code)]

use arm_collision::CellCollisionModel;
use arm_kinematics::{JointVector, Pose};
use nalgebra::{Translation3, UnitQuaternion};

/// A tool-point pose pointing down.
pub fn down_at(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
    )
}

/// A tool-point pose pointing along world −y (`toward_minus_y`, the left arm facing the
/// right) or +y.
pub fn sideways_at(x: f64, y: f64, z: f64, toward_minus_y: bool) -> Pose {
    let roll = if toward_minus_y { 1.0 } else { -1.0 } * std::f64::consts::FRAC_PI_2;
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, 0.0, 0.0),
    )
}

/// IK for a world tool pose, from the home configuration.
pub fn solve(cell: &CellCollisionModel, arm: usize, target: Pose) -> JointVector {
    let seed = cell.paper_home().unwrap();
    cell.inverse_kinematics(arm, &target, &seed).unwrap()
}
