//! The grasp's physics (issue 9 §2): the pads square what they close on, a held object pivots
//! about the closing axis when the torque on it beats the pads' friction, and not before.

use driver_api::{Gripper, Pose};
use driver_sim::{ObjectId, Side, SimCell, SimConfig};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_2;
use std::time::Duration;

/// The world pose of `in_tool` in the left arm's current tool frame.
fn in_left_tool(cell: &SimCell, in_tool: &Pose) -> Pose {
    cell.actual_tool_pose(Side::Left) * in_tool
}

/// The pin's axis in the left tool frame.
fn pin_axis_in_tool(cell: &SimCell) -> Vector3<f64> {
    let tool = cell.actual_tool_pose(Side::Left);
    tool.rotation.inverse() * (cell.object_pose(ObjectId::Pin).rotation * Vector3::z())
}

/// A pin presented to the open pads yawed by `yaw` about the approach axis (its axis across the
/// closing direction, its middle 20 mm in front of the tool point), closed on at 40 N.
fn close_on_yawed_pin(yaw: f64) -> (SimCell, f64) {
    let cell = SimCell::new(SimConfig::paper(), 1).expect("paper");
    let length = cell.config().pin.length;
    let turn = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw)
        * UnitQuaternion::from_euler_angles(-FRAC_PI_2, 0.0, 0.0);
    let middle = Vector3::new(0.0, 0.0, -0.02);
    let origin = middle - turn * Vector3::new(0.0, 0.0, length / 2.0);
    let in_tool = Isometry3::from_parts(Translation3::from(origin), turn);
    cell.set_object_pose(ObjectId::Pin, &in_left_tool(&cell, &in_tool));
    let mut g = cell.gripper(Side::Left);
    let id = g.move_to(0.0, 0.05, 40.0).expect("close");
    for _ in 0..300 {
        cell.advance(Duration::from_millis(10));
        if g.status(id).is_finished() {
            break;
        }
    }
    assert!(g.status(id).is_done(), "{:?}", g.status(id));
    let width = g.state().expect("state").width;
    (cell, width)
}

#[test]
fn the_pads_square_a_yawed_pin_and_close_on_its_true_width() {
    let diameter = 2.0 * SimConfig::paper().pin.radius;
    for yaw in [0.0, 0.05, -0.1] {
        let (cell, width) = close_on_yawed_pin(yaw);
        assert_eq!(cell.holder(ObjectId::Pin), Some(Side::Left), "yaw {yaw}");
        let axis = pin_axis_in_tool(&cell);
        assert!(
            axis.x.abs() < 1e-9,
            "yaw {yaw}: the axis {axis:?} still crosses the pads"
        );
        assert!(
            (width - diameter).abs() < 1e-6,
            "yaw {yaw}: closed at {width}, the pin is {diameter} wide"
        );
    }
}

/// The stick held 70 mm from its middle, long axis across the closing direction: its weight
/// is 0.16 kg x 9.81 x 0.07 = 0.11 N m about the closing axis. The pads' friction torque is
/// 2 x 0.4 x F x ~8 mm: 0.064 N m at 10 N (it turns), 0.64 N m at 100 N (it holds).
fn stick_turn_after_one_second(force: f64) -> f64 {
    let cell = SimCell::new(SimConfig::paper(), 1).expect("paper");
    let in_tool = Isometry3::from_parts(
        Translation3::new(0.0, 0.07, -0.02),
        UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2),
    );
    cell.place_in_gripper(Side::Left, ObjectId::Stick, &in_tool, force);
    let before = cell.object_pose(ObjectId::Stick).rotation;
    cell.advance(Duration::from_secs(1));
    let after = cell.object_pose(ObjectId::Stick).rotation;
    (after * before.inverse()).angle()
}

#[test]
fn a_held_object_pivots_only_when_the_torque_beats_the_pads_friction() {
    let loose = stick_turn_after_one_second(10.0);
    assert!(loose > 0.05, "at 10 N the stick turned only {loose} rad");
    let firm = stick_turn_after_one_second(100.0);
    assert!(firm < 1e-12, "at 100 N the stick turned {firm} rad");
}
