//! Extract against the mocks, in-process through the rlib.

use bt_core::{Literal, NodeDef, Status};
use cell_assembly::testing::TestHost;
use driver_api::{AxisMask, Wrench};
use driver_mock::{ArmCommand, MockCell, SensorFault, Side, Trigger, WrenchScript};
use nalgebra::Vector3;
use std::time::Duration;

fn z0() -> f64 {
    MockCell::home_pose().translation.z
}

/// The gripped pin held in its hole: a 10 kN/m grip up to `release` N of friction over the first
/// `free_after` m, then free. The hold pulls the tool down; tool frame, like a wrist sensor.
fn stuck_pin(release: f64, free_after: f64) -> WrenchScript {
    let start = z0();
    WrenchScript::Custom(Box::new(move |i| {
        let p = i.tool_pose.expect("coupled");
        let up = p.translation.z - start;
        let f = if up < free_after {
            (1e4 * up.max(0.0)).min(release)
        } else {
            0.0
        };
        Wrench::new(
            p.rotation.inverse() * Vector3::new(0.0, 0.0, -f),
            Vector3::zeros(),
        )
    }))
}

fn host(script: WrenchScript) -> (MockCell, TestHost) {
    let mock = MockCell::new();
    mock.ft(Side::Left).set_script(script);
    let h =
        TestHost::new(mock.clone()).with_plugin(primitive_extract::bt_plugin_table(), "extract");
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

fn force_released(h: &TestHost) -> bool {
    !bt_host::lock_cell(&h.cell).force_active("left")
}

#[test]
fn pulls_the_pin_free() {
    let (mock, mut h) = host(stuck_pin(8.0, 0.003));
    let yaml = r#"
main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - Extract: {name: pull_pin, distance: 0.01, pulled: "{pulled}", peak_force: "{peak}"}
"#;
    let mut loaded = bt_yaml::load_str(yaml, "extract.yaml", &h.registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let z = mock.arm(Side::Left).current_pose().translation.z;
    assert!((z - z0() - 0.01).abs() < 0.0003, "{}", z - z0());
    assert!(force_released(&h));
    let bb = loaded.tree.blackboard();
    match bb.get(bb.root_slot("peak").unwrap()) {
        // The tool complied with the 8 N hold rather than fighting it.
        Some(bt_core::Value::Float(f)) => assert!(*f > 7.0 && *f < 9.0, "{f}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_pin_that_does_not_come_free_is_stuck() {
    let (_mock, mut h) = host(stuck_pin(f64::INFINITY, 1.0));
    fails_with(&mut h, NodeDef::new("Extract"), "over the limit 20.0 N");
    assert!(force_released(&h));
}

#[test]
fn timeout_fails() {
    let (_mock, mut h) = host(WrenchScript::Constant(Wrench::ZERO));
    fails_with(
        &mut h,
        NodeDef::new("Extract").port("timeout_ms", Literal::Int(500)),
        "timed out after 500 ms",
    );
    assert!(force_released(&h));
}

#[test]
fn saturated_sensor_fails() {
    let (mock, mut h) = host(stuck_pin(8.0, 0.003));
    mock.ft(Side::Left).inject(
        Trigger::At(Duration::from_millis(300)),
        SensorFault::Saturated(AxisMask::TZ),
    );
    fails_with(
        &mut h,
        NodeDef::new("Extract"),
        "protective stop on `left`: F/T sensor `left` saturated on tz",
    );
    assert!(force_released(&h));
}

#[test]
fn halt_mid_pull_releases_and_stops() {
    let (mock, mut h) = host(stuck_pin(8.0, 0.003));
    let node = NodeDef::new("Timeout")
        .port("msec", Literal::Int(1000))
        .child(NodeDef::new("Extract"));
    let (out, _) = h.run_node(node);
    assert_eq!(out.status, Status::Failure);
    assert!(force_released(&h));
    let arm = mock.arm(Side::Left);
    assert!(matches!(
        arm.last_command().unwrap().command,
        ArmCommand::Stop
    ));
    let z = arm.current_pose().translation.z;
    assert!(z > z0() && z < z0() + 0.01, "part-way: {}", z - z0());
    h.advance(Duration::from_millis(500));
    assert_eq!(arm.current_pose().translation.z, z);
}

/// The speed range is declared, so a literal outside it is a load error, and a blackboard value
/// outside it fails the read when the action starts, naming the port and the range.
#[test]
fn a_speed_outside_its_declared_range_is_refused_at_load_and_at_run_time() {
    let (_mock, mut h) = host(stuck_pin(0.0, 0.0));
    let err = h
        .build(NodeDef::new("Extract").port("speed", Literal::Float(0.5)))
        .unwrap_err();
    assert!(
        format!("{err:?}").contains("port `speed` (float) must be in (0, 0.01], found 0.5"),
        "{err:?}"
    );
    let yaml = r#"
trees:
  Main:
    root:
      Sequence:
        children:
          - SetBlackboard: {output_key: "{v}", value: 0.5}
          - Extract: {speed: "{v}"}
"#;
    let mut loaded = bt_yaml::load_str(yaml, "extract.yaml", &h.registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Failure);
    let errs = TestHost::errors(&ev);
    assert!(
        errs.iter().any(|e| e.contains(
            "port `speed` must be in (0, 0.01], found 0.5 (read from blackboard entry `v`)"
        )),
        "{errs:?}"
    );
}
