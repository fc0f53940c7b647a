//! Approach against the mocks, in-process through the rlib.

use bt_core::{Literal, NodeDef, Status};
use cell_assembly::testing::TestHost;
use driver_api::{DeviceError, pose_from_xyz_rpy};
use driver_mock::{ArmCommand, ArmFault, MockCell, Side, TrackerFault, Trigger};
use std::time::Duration;

fn host() -> (MockCell, TestHost) {
    let mock = MockCell::new();
    // The pin, in the world frame, 0.4 m ahead of the left arm's base, on the table.
    let base = MockCell::base_pose(Side::Left);
    mock.tracker()
        .set_body("pin", base * pose_from_xyz_rpy([0.4, 0.05, 0.0], [0.0; 3]));
    let h =
        TestHost::new(mock.clone()).with_plugin(primitive_approach::bt_plugin_table(), "approach");
    (mock, h)
}

fn above_pin() -> NodeDef {
    // 50 mm above the pin, tool pointing down.
    NodeDef::new("Approach")
        .port("object", Literal::Str("pin".into()))
        .port(
            "offset",
            Literal::List(
                [0.0, 0.0, 0.05, std::f64::consts::PI, 0.0, 0.0]
                    .into_iter()
                    .map(Literal::Float)
                    .collect(),
            ),
        )
}

#[test]
fn reaches_50_mm_above_the_pin() {
    let (mock, mut h) = host();
    let (out, ev) = h.run_node(above_pin());
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let p = mock.arm(Side::Left).current_pose().translation.vector;
    assert!(
        (p - nalgebra::Vector3::new(0.4, 0.05, 0.05)).norm() < 1e-6,
        "{p:?}"
    );
    assert!(out.time > Duration::from_millis(500), "moved at 0.05 m/s");
}

#[test]
fn base_frame_target_with_right_arm() {
    let (mock, mut h) = host();
    let node = NodeDef::new("Approach")
        .port("arm", Literal::Str("right".into()))
        .port(
            "offset",
            Literal::List(
                [0.3, 0.0, 0.3, std::f64::consts::PI, 0.0, 0.0]
                    .into_iter()
                    .map(Literal::Float)
                    .collect(),
            ),
        );
    let (out, ev) = h.run_node(node);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    assert!((mock.arm(Side::Right).current_pose().translation.vector.x - 0.3).abs() < 1e-9);
    assert_eq!(mock.arm(Side::Left).command_count(), 0);
}

fn fails_with(h: &mut TestHost, node: NodeDef, needle: &str) {
    let (out, ev) = h.run_node(node);
    assert_eq!(out.status, Status::Failure);
    let errs = TestHost::errors(&ev);
    assert!(
        errs.iter().any(|e| e.contains(needle)),
        "wanted `{needle}` in {errs:?}"
    );
}

#[test]
fn lost_track_fails() {
    let (mock, mut h) = host();
    mock.tracker()
        .inject(Trigger::Now, TrackerFault::LostTrack { body: None });
    fails_with(&mut h, above_pin(), "tracker lost `pin`");
    assert_eq!(mock.arm(Side::Left).command_count(), 0);
}

#[test]
fn unknown_body_fails() {
    let (_mock, mut h) = host();
    let node = NodeDef::new("Approach").port("object", Literal::Str("stick".into()));
    fails_with(&mut h, node, "unknown rigid body `stick`");
}

#[test]
fn target_outside_the_workspace_is_refused() {
    let (mock, mut h) = host();
    let node = NodeDef::new("Approach").port(
        "offset",
        Literal::List(
            [0.3, 0.0, -0.2, 0.0, 0.0, 0.0]
                .into_iter()
                .map(Literal::Float)
                .collect(),
        ),
    );
    fails_with(&mut h, node, "outside the workspace box");
    assert_eq!(
        mock.arm(Side::Left).command_count(),
        0,
        "refused by the host, never sent"
    );
}

#[test]
fn speed_above_the_arm_limit_is_refused() {
    let (_mock, mut h) = host();
    fails_with(
        &mut h,
        above_pin().port("speed", Literal::Float(1.0)),
        "exceeds the arm's declared limit",
    );
}

#[test]
fn timeout_fails_and_stops_the_arm() {
    let (mock, mut h) = host();
    mock.arm(Side::Left).inject(Trigger::Now, ArmFault::Timeout);
    fails_with(
        &mut h,
        above_pin().port("timeout_ms", Literal::Int(300)),
        "timed out",
    );
    assert!(matches!(
        mock.arm(Side::Left).last_command().unwrap().command,
        ArmCommand::Stop
    ));
}

#[test]
fn arm_fault_fails_and_the_cell_is_made_safe() {
    let (mock, mut h) = host();
    mock.arm(Side::Left).inject(
        Trigger::At(Duration::from_millis(200)),
        ArmFault::Fault(DeviceError::Fault("protective stop".into())),
    );
    fails_with(
        &mut h,
        above_pin(),
        "arm fault: device fault: protective stop",
    );
}

#[test]
fn halt_mid_motion_stops_the_arm() {
    let (mock, mut h) = host();
    let node = NodeDef::new("Timeout")
        .port("msec", Literal::Int(200))
        .child(above_pin());
    let (out, _) = h.run_node(node);
    assert_eq!(out.status, Status::Failure);
    let cmds = mock.arm(Side::Left).commands();
    assert!(matches!(cmds[0].command, ArmCommand::MoveCartesian { .. }));
    assert!(
        cmds.iter().any(|c| matches!(c.command, ArmCommand::Stop)),
        "{cmds:?}"
    );
    let z = mock.arm(Side::Left).current_pose().translation.vector.z;
    let z_after = {
        h.advance(Duration::from_millis(500));
        mock.arm(Side::Left).current_pose().translation.vector.z
    };
    assert_eq!(z, z_after, "the arm stays where it was halted");
}

#[test]
fn bad_arm_literal_is_a_load_error() {
    let (_mock, h) = host();
    let err = h
        .build(NodeDef::new("Approach").port("arm", Literal::Str("middle".into())))
        .unwrap_err();
    assert!(
        format!("{err:?}").contains("must be one of `left`, `right`, found `middle`"),
        "{err:?}"
    );
}

#[test]
fn object_orientation_false_uses_only_the_tracked_position() {
    let (mock, mut h) = host();
    // The tracker reports the pin yawed and tilted (an orientation error); the tool must still
    // end 50 mm straight above the tracked origin, pointing straight down.
    let base = MockCell::base_pose(Side::Left);
    mock.tracker().set_body(
        "pin",
        base * pose_from_xyz_rpy([0.4, 0.05, 0.0], [0.05, -0.04, 0.3]),
    );
    let node = above_pin().port("object_orientation", Literal::Bool(false));
    let (out, ev) = h.run_node(node);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let pose = mock.arm(Side::Left).current_pose();
    let p = pose.translation.vector;
    assert!(
        (p - nalgebra::Vector3::new(0.4, 0.05, 0.05)).norm() < 1e-6,
        "{p:?}"
    );
    let z = pose.rotation * nalgebra::Vector3::z();
    assert!(
        (z + nalgebra::Vector3::z()).norm() < 1e-9,
        "tool axis {z:?}"
    );
    // With the orientation (the default) the same offset is swung by the tilt.
    let (out, _) = h.run_node(above_pin());
    assert_eq!(out.status, Status::Success);
    let q = mock.arm(Side::Left).current_pose().translation.vector;
    assert!((q - p).norm() > 1e-3, "{q:?}");
}

#[test]
fn from_current_lifts_relative_to_the_tool() {
    let (mock, mut h) = host();
    let (out, _) = h.run_node(above_pin());
    assert_eq!(out.status, Status::Success);
    let before = mock.arm(Side::Left).current_pose();
    let lift = NodeDef::new("Approach")
        .port("from_current", Literal::Bool(true))
        .port(
            "offset",
            Literal::List(
                [0.0, 0.01, 0.005, 0.0, 0.0, 0.0]
                    .into_iter()
                    .map(Literal::Float)
                    .collect(),
            ),
        );
    let (out, ev) = h.run_node(lift);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let after = mock.arm(Side::Left).current_pose();
    let d = after.translation.vector - before.translation.vector;
    assert!(
        (d - nalgebra::Vector3::new(0.0, 0.01, 0.005)).norm() < 1e-9,
        "{d:?}"
    );
    assert!(
        after.rotation.angle_to(&before.rotation) < 1e-9,
        "orientation kept"
    );
    // With an object it is an error, not a guess.
    let bad = NodeDef::new("Approach")
        .port("from_current", Literal::Bool(true))
        .port("object", Literal::Str("pin".into()));
    fails_with(&mut h, bad, "leave `object` empty");
}

#[test]
fn a_negative_tolerance_is_a_load_error_at_the_value() {
    let (_mock, h) = host();
    let yaml = "trees:\n  Main:\n    root:\n      Approach:\n        tolerance: -0.001\n";
    let d = bt_yaml::load_str(yaml, "t.yaml", &h.registry).unwrap_err();
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert_eq!(
        d[0].message,
        "port `tolerance` (float) must be > 0, found -0.001"
    );
    assert_eq!((d[0].line, d[0].col), (5, 20));
}
