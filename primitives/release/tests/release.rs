//! Release against the mocks, in-process through the rlib.

use bt_core::{Literal, NodeDef, Status};
use cell_assembly::testing::TestHost;
use driver_api::{DeviceError, GripperFault};
use driver_mock::{
    ArmCommand, ArmFault, GripperCommand, GripperMockFault, MockCell, Side, Trigger,
};
use std::time::Duration;

fn z0() -> f64 {
    MockCell::home_pose().translation.z
}

/// The pin held at 8 mm.
fn host() -> (MockCell, TestHost) {
    let mock = MockCell::new();
    mock.gripper(Side::Left).set_width(0.008);
    let h =
        TestHost::new(mock.clone()).with_plugin(primitive_release::bt_plugin_table(), "release");
    (mock, h)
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
fn opens_then_retracts_along_the_approach_axis() {
    let (mock, mut h) = host();
    let (out, ev) = h.run_node(NodeDef::new("Release"));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    assert!((mock.gripper(Side::Left).current_width() - 0.085).abs() < 1e-9);
    // The tool points down, so back along its approach axis is up.
    let p = mock.arm(Side::Left).current_pose().translation.vector;
    assert!((p.z - (z0() + 0.05)).abs() < 1e-6, "{p:?}");
    assert!((p.x - 0.35).abs() < 1e-9);
    // The retract started only once the fingers were open.
    let opened = mock.gripper(Side::Left).commands()[0].at;
    let moved = mock.arm(Side::Left).commands()[0].at;
    assert!(
        moved >= opened + Duration::from_millis(1500),
        "{opened:?} {moved:?}"
    );
}

#[test]
fn retract_direction_in_the_base_frame() {
    let (mock, mut h) = host();
    let node = NodeDef::new("Release")
        .port("distance", Literal::Float(0.02))
        .port(
            "retract_direction",
            Literal::List(vec![
                Literal::Float(-1.0),
                Literal::Float(0.0),
                Literal::Float(0.0),
            ]),
        );
    let (out, ev) = h.run_node(node);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let p = mock.arm(Side::Left).current_pose().translation.vector;
    assert!(
        (p.x - 0.33).abs() < 1e-6 && (p.z - z0()).abs() < 1e-9,
        "{p:?}"
    );
}

#[test]
fn gripper_fault_fails_without_moving_the_arm() {
    let (mock, mut h) = host();
    mock.gripper(Side::Left).inject(
        Trigger::At(Duration::from_millis(200)),
        GripperMockFault::Fault(GripperFault::Overcurrent),
    );
    fails_with(&mut h, NodeDef::new("Release"), "gripper fault");
    // No motion was commanded (a failure stops the arm, which is harmless when it is still).
    let moves = mock
        .arm(Side::Left)
        .commands()
        .into_iter()
        .filter(|c| !matches!(c.command, driver_mock::ArmCommand::Stop))
        .count();
    assert_eq!(moves, 0);
}

#[test]
fn blocked_fingers_fail() {
    let (mock, mut h) = host();
    mock.gripper(Side::Left).set_opening_obstacle(Some(0.03));
    fails_with(
        &mut h,
        NodeDef::new("Release"),
        "blocked while opening at 30.0 mm",
    );
}

#[test]
fn a_refused_retract_fails() {
    let (mock, mut h) = host();
    mock.arm(Side::Left).inject(
        Trigger::Now,
        ArmFault::Refuse(DeviceError::Refused("brakes on".into())),
    );
    fails_with(&mut h, NodeDef::new("Release"), "retract refused");
}

#[test]
fn a_retract_outside_the_workspace_is_refused_by_the_host() {
    let (_mock, mut h) = host();
    fails_with(
        &mut h,
        NodeDef::new("Release").port("distance", Literal::Float(0.6)),
        "outside the workspace box",
    );
}

#[test]
fn timeout_fails() {
    let (mock, mut h) = host();
    mock.arm(Side::Left).inject(Trigger::Now, ArmFault::Timeout);
    fails_with(
        &mut h,
        NodeDef::new("Release").port("timeout_ms", Literal::Int(3000)),
        "timed out while retracting",
    );
}

#[test]
fn halt_mid_retract_stops_the_arm_and_the_fingers() {
    let (mock, mut h) = host();
    let node = NodeDef::new("Timeout")
        .port("msec", Literal::Int(2000))
        .child(NodeDef::new("Release"));
    let (out, _) = h.run_node(node);
    assert_eq!(out.status, Status::Failure);
    let arm = mock.arm(Side::Left);
    assert!(matches!(
        arm.last_command().unwrap().command,
        ArmCommand::Stop
    ));
    assert!(matches!(
        mock.gripper(Side::Left).last_command().unwrap().command,
        GripperCommand::Stop
    ));
    let z = arm.current_pose().translation.z;
    assert!(z > z0() && z < z0() + 0.05, "part-way: {z}");
    h.advance(Duration::from_millis(500));
    assert_eq!(arm.current_pose().translation.z, z);
}

#[test]
fn yaml_tree_writes_the_retracted_pose() {
    let (_mock, mut h) = host();
    let yaml = r#"
main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - Release: {name: release_pin, arm: left, width: 0.06, distance: 0.03, retracted: "{up}"}
"#;
    let mut loaded = bt_yaml::load_str(yaml, "release.yaml", &h.registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let bb = loaded.tree.blackboard();
    match bb.get(bb.root_slot("up").unwrap()) {
        Some(bt_core::Value::Pose(p)) => assert!((p.translation.z - (z0() + 0.03)).abs() < 1e-6),
        other => panic!("{other:?}"),
    }
}
