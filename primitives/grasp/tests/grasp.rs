//! Grasp against the mocks, in-process through the rlib, and the compliant grasp composition.

use bt_core::{Literal, NodeDef, Status};
use cell_assembly::testing::TestHost;
use driver_api::GripperFault;
use driver_mock::{
    ArmCommand, GripperCommand, GripperMockFault, MockCell, Side, Spring, Trigger, WrenchFrame,
};
use std::time::Duration;

fn host() -> (MockCell, TestHost) {
    let mock = MockCell::new();
    // The pin: 8 mm across.
    mock.gripper(Side::Left).set_object_width(Some(0.008));
    let h = TestHost::new(mock.clone()).with_plugin(primitive_grasp::bt_plugin_table(), "grasp");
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
fn grasps_the_pin_and_reports_its_width() {
    let (mock, mut h) = host();
    let (out, ev) = h.run_node(NodeDef::new("Grasp").port("force", Literal::Float(60.0)));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    assert!((mock.gripper(Side::Left).current_width() - 0.008).abs() < 1e-9);
    // 77 mm at 50 mm/s.
    assert!(out.time > Duration::from_millis(1400), "{:?}", out.time);
    match mock.gripper(Side::Left).commands()[0].command {
        GripperCommand::MoveTo {
            width,
            speed,
            force,
        } => {
            assert_eq!((width, speed, force), (0.0, 0.05, 60.0))
        }
        ref other => panic!("{other:?}"),
    }
    assert_eq!(
        mock.arm(Side::Left).command_count(),
        0,
        "the arm is not used"
    );
}

#[test]
fn no_object_fails_with_object_not_detected() {
    let (mock, mut h) = host();
    mock.gripper(Side::Left).set_object_width(None);
    fails_with(&mut h, NodeDef::new("Grasp"), "object not detected");
}

#[test]
fn object_narrower_than_min_width_fails() {
    let (_mock, mut h) = host();
    fails_with(
        &mut h,
        NodeDef::new("Grasp").port("min_width", Literal::Float(0.015)),
        "object too narrow",
    );
}

#[test]
fn gripper_fault_fails() {
    let (mock, mut h) = host();
    mock.gripper(Side::Left).inject(
        Trigger::At(Duration::from_millis(300)),
        GripperMockFault::Fault(GripperFault::Overcurrent),
    );
    fails_with(&mut h, NodeDef::new("Grasp"), "gripper fault");
}

#[test]
fn timeout_fails_and_stops_the_fingers() {
    let (mock, mut h) = host();
    mock.gripper(Side::Left)
        .inject(Trigger::Now, GripperMockFault::Timeout);
    fails_with(
        &mut h,
        NodeDef::new("Grasp").port("timeout_ms", Literal::Int(400)),
        "timed out",
    );
    assert!(matches!(
        mock.gripper(Side::Left).last_command().unwrap().command,
        GripperCommand::Stop
    ));
}

#[test]
fn out_of_range_force_is_refused_by_the_host() {
    let (_mock, mut h) = host();
    // Inside the port's declared (0, 235] but below this gripper's 20 N minimum: the host's
    // device limits refuse it at run time (above 235 is a load error, tested below).
    fails_with(
        &mut h,
        NodeDef::new("Grasp").port("force", Literal::Float(10.0)),
        "gripper refused the command",
    );
}

#[test]
fn halt_mid_close_stops_the_fingers() {
    let (mock, mut h) = host();
    let node = NodeDef::new("Timeout")
        .port("msec", Literal::Int(500))
        .child(NodeDef::new("Grasp"));
    let (out, _) = h.run_node(node);
    assert_eq!(out.status, Status::Failure);
    let g = mock.gripper(Side::Left);
    assert!(matches!(
        g.last_command().unwrap().command,
        GripperCommand::Stop
    ));
    let w = g.current_width();
    assert!(w > 0.05, "stopped part-way: {w}");
    h.advance(Duration::from_millis(500));
    assert_eq!(g.current_width(), w);
}

#[test]
fn yaml_tree_writes_the_width() {
    let (_mock, mut h) = host();
    let yaml = r#"
main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - Grasp: {name: grasp_pin, arm: left, width: 0.0, speed: 0.1, force: 40, width_out: "{w}"}
"#;
    // Ports are checked at load: a misspelt output is a located error naming the port.
    let err = bt_yaml::load_str(yaml, "grasp.yaml", &h.registry)
        .err()
        .unwrap();
    assert!(bt_yaml::render(&err).contains("width_out"));
    let yaml = yaml.replace("width_out", "measured_width");
    let mut loaded = bt_yaml::load_str(&yaml, "grasp.yaml", &h.registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let bb = loaded.tree.blackboard();
    match bb.get(bb.root_slot("w").unwrap()).unwrap() {
        bt_core::Value::Float(w) => assert!((w - 0.008).abs() < 1e-9),
        other => panic!("{other:?}"),
    }
}

/// The paper's compliant grasp (Table II, 9-12 s): contact is held with the table while the
/// gripper closes; when the grasp succeeds the Parallel halts the contact-hold, which releases
/// the force control.
#[test]
fn compliant_grasp_holds_contact_while_closing() {
    let mock = MockCell::new();
    let z0 = MockCell::home_pose().translation.z;
    mock.ft(Side::Left)
        .set_spring(Spring::new(z0 - 0.002, 1e4, WrenchFrame::Tool));
    mock.gripper(Side::Left).set_object_width(Some(0.008));
    let mut h = TestHost::new(mock.clone())
        .with_plugin(primitive_grasp::bt_plugin_table(), "grasp")
        .with_plugin(primitive_contact_hold::bt_plugin_table(), "contact-hold");
    let yaml = r#"
main: CompliantGrasp
trees:
  CompliantGrasp:
    root:
      Sequence:
        children:
          - ContactHold: {name: contact_table, hold_ms: 0}
          - Parallel:
              name: close_holding_contact
              success_count: 1
              children:
                - ContactHold: {name: hold_contact, hold_ms: -1, tare: false}
                - Sequence:
                    children:
                      - Grasp: {name: grasp_pin, force: 40, measured_width: "{pin_width}"}
"#;
    let mut loaded = bt_yaml::load_str(yaml, "compliant_grasp.yaml", &h.registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));

    // The contact was held while the fingers closed: the force controller servoed the arm
    // during the whole close, and the tool stayed pressed into the table.
    let arm = mock.arm(Side::Left);
    let g = mock.gripper(Side::Left).commands();
    let close_at = g[0].at;
    let servo_during_close = arm
        .commands()
        .iter()
        .filter(|c| c.at > close_at && matches!(c.command, ArmCommand::Servo { .. }))
        .count();
    assert!(
        servo_during_close > 1000,
        "force control held the contact while closing ({servo_during_close} setpoints)"
    );
    let z = arm.current_pose().translation.z;
    let pen = z0 - 0.002 - z;
    assert!((pen - 0.0005).abs() < 0.0001, "held 5 N: {pen}");
    // Then the grasp succeeded, the Parallel halted the contact-hold, and the force control was
    // released with the arm stopped.
    assert!(!bt_host::lock_cell(&h.cell).force_active("left"));
    assert!(matches!(
        arm.last_command().unwrap().command,
        ArmCommand::Stop
    ));
    let bb = loaded.tree.blackboard();
    assert!(matches!(
        bb.get(bb.root_slot("pin_width").unwrap()),
        Some(bt_core::Value::Float(w)) if (w - 0.008).abs() < 1e-9
    ));
}

/// Declared ranges: a bad literal is refused at load, located at its value.
#[test]
fn out_of_range_literals_are_load_errors_at_the_value() {
    let (_mock, h) = host();
    for (line, col, needle) in [
        (
            "width: -1",
            16,
            "port `width` (float) must be >= 0, found -1",
        ),
        (
            "force: 1e308",
            16,
            "port `force` (float) must be in (0, 235], found 1e308",
        ),
        (
            "arm: middle",
            14,
            "port `arm` (string) must be one of `left`, `right`, found `middle`",
        ),
    ] {
        let yaml = format!("trees:\n  Main:\n    root:\n      Grasp:\n        {line}\n");
        let d = bt_yaml::load_str(&yaml, "t.yaml", &h.registry).unwrap_err();
        assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
        assert!(d[0].message.contains(needle), "{}", d[0]);
        assert_eq!((d[0].line, d[0].col), (5, col), "{line}");
    }
}
