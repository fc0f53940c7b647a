//! Insert against the mocks, in-process through the rlib.

use bt_core::{Literal, NodeDef, Status};
use cell_assembly::testing::TestHost;
use driver_api::{AxisMask, Wrench};
use driver_mock::{ArmCommand, MockCell, SensorFault, Side, Trigger, WrenchScript};
use nalgebra::Vector3;
use std::time::Duration;

fn z0() -> f64 {
    MockCell::home_pose().translation.z
}

/// The pin at the entry of the hole: 2 N of wall friction once inside, the bottom `bottom` below
/// the entry (100 kN/m), and an optional hard obstacle (25 N) at `obstacle`. Reported in
/// the tool frame, like a wrist sensor.
fn hole(bottom: f64, obstacle: Option<f64>) -> WrenchScript {
    let top = z0();
    WrenchScript::Custom(Box::new(move |i| {
        let p = i.tool_pose.expect("coupled");
        let z = p.translation.z;
        let mut f = 0.0;
        if z < top - 0.0001 {
            f += 2.0;
        }
        if z < top - bottom {
            f += 1e5 * (top - bottom - z);
        }
        if obstacle.is_some_and(|o| z < top - o) {
            f += 25.0;
        }
        Wrench::new(
            p.rotation.inverse() * Vector3::new(0.0, 0.0, f),
            Vector3::zeros(),
        )
    }))
}

fn host(script: WrenchScript) -> (MockCell, TestHost) {
    let mock = MockCell::new();
    mock.ft(Side::Left).set_script(script);
    let h = TestHost::new(mock.clone()).with_plugin(primitive_insert::bt_plugin_table(), "insert");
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
fn inserts_the_pin_to_depth() {
    let (mock, mut h) = host(hole(0.02, None));
    let (out, ev) = h.run_node(NodeDef::new("Insert").port("depth", Literal::Float(0.01)));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let z = mock.arm(Side::Left).current_pose().translation.z;
    assert!((z0() - z - 0.01).abs() < 0.0003, "depth {}", z0() - z);
    assert!(out.time < Duration::from_secs(8), "{:?}", out.time);
    assert!(force_released(&h));
}

#[test]
fn bottoming_out_early_is_a_jam() {
    let (_mock, mut h) = host(hole(0.003, None));
    fails_with(
        &mut h,
        NodeDef::new("Insert").port("depth", Literal::Float(0.01)),
        "jammed at 3.0 mm of 10.0 mm: no progress for 1000 ms",
    );
    assert!(force_released(&h));
}

/// The gripper meets the part at 8 mm (the pin was grasped nearer its tip): past
/// `seated_depth` that is the paper's "until the gripper touches the stick", a success.
#[test]
fn stopping_past_the_seated_depth_is_seated() {
    let (mock, mut h) = host(hole(0.008, None));
    let (out, ev) = h.run_node(
        NodeDef::new("Insert")
            .port("depth", Literal::Float(0.012))
            .port("seated_depth", Literal::Float(0.006)),
    );
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let z = mock.arm(Side::Left).current_pose().translation.z;
    assert!((z0() - z - 0.008).abs() < 0.0003, "depth {}", z0() - z);
    assert!(
        ev.events.iter().any(|e| matches!(&e.kind,
            bt_core::RecordedKind::Log { message, .. } if message.starts_with("seated at 8."))),
        "reported as seated"
    );
    assert!(force_released(&h));
}

/// Stopping short of `seated_depth` is still a jam.
#[test]
fn stopping_before_the_seated_depth_is_a_jam() {
    let (_mock, mut h) = host(hole(0.003, None));
    fails_with(
        &mut h,
        NodeDef::new("Insert")
            .port("depth", Literal::Float(0.012))
            .port("seated_depth", Literal::Float(0.006)),
        "jammed at 3.0 mm of 12.0 mm",
    );
    assert!(force_released(&h));
}

/// A peg wedged at 0.3 mm: a hard stop there until the tool has backed off 0.2 mm above it,
/// after which the hole is free (the peg settled back into line), 20 mm deep.
fn wedge_at_the_mouth() -> WrenchScript {
    use std::sync::atomic::{AtomicBool, Ordering};
    let top = z0();
    let (reached, freed) = (AtomicBool::new(false), AtomicBool::new(false));
    WrenchScript::Custom(Box::new(move |i| {
        let p = i.tool_pose.expect("coupled");
        let z = p.translation.z;
        let wedge = top - 0.0003;
        if z < wedge + 0.00001 {
            reached.store(true, Ordering::Relaxed);
        }
        if reached.load(Ordering::Relaxed) && z > wedge + 0.0002 {
            freed.store(true, Ordering::Relaxed);
        }
        let mut f = 0.0;
        if !freed.load(Ordering::Relaxed) && z < wedge {
            f += 1e5 * (wedge - z);
        }
        if z < top - 0.02 {
            f += 1e5 * (top - 0.02 - z);
        }
        Wrench::new(
            p.rotation.inverse() * Vector3::new(0.0, 0.0, f),
            Vector3::zeros(),
        )
    }))
}

#[test]
fn backing_off_frees_a_wedged_peg() {
    let (mock, mut h) = host(wedge_at_the_mouth());
    let (out, ev) = h.run_node(
        NodeDef::new("Insert")
            .port("depth", Literal::Float(0.01))
            .port("unjam_tries", Literal::Int(1)),
    );
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let z = mock.arm(Side::Left).current_pose().translation.z;
    assert!((z0() - z - 0.01).abs() < 0.0003, "depth {}", z0() - z);
    assert!(
        ev.events.iter().any(|e| matches!(&e.kind,
            bt_core::RecordedKind::Log { message, .. } if message.contains("backing off"))),
        "it backed off"
    );
    assert!(force_released(&h));
}

#[test]
fn without_backing_off_the_wedge_is_a_jam() {
    let (_mock, mut h) = host(wedge_at_the_mouth());
    fails_with(
        &mut h,
        NodeDef::new("Insert").port("depth", Literal::Float(0.01)),
        "jammed at 0.3 mm of 10.0 mm",
    );
    assert!(force_released(&h));
}

#[test]
fn a_force_spike_before_the_depth_is_a_jam() {
    let (_mock, mut h) = host(hole(0.02, Some(0.004)));
    fails_with(
        &mut h,
        NodeDef::new("Insert").port("depth", Literal::Float(0.01)),
        "over the limit 15.0 N",
    );
    assert!(force_released(&h));
}

#[test]
fn timeout_fails() {
    // No hole contact at all: the pin moves at the approach speed (2 mm/s).
    let (_mock, mut h) = host(WrenchScript::Constant(Wrench::ZERO));
    fails_with(
        &mut h,
        NodeDef::new("Insert").port("timeout_ms", Literal::Int(1000)),
        "timed out after 1000 ms at 2.0 mm of 10.0 mm",
    );
    assert!(force_released(&h));
}

#[test]
fn saturated_sensor_fails() {
    let (mock, mut h) = host(hole(0.02, None));
    mock.ft(Side::Left).inject(
        Trigger::At(Duration::from_millis(200)),
        SensorFault::Saturated(AxisMask::FX),
    );
    fails_with(
        &mut h,
        NodeDef::new("Insert"),
        "protective stop on `left`: F/T sensor `left` saturated on fx",
    );
    assert!(force_released(&h));
}

#[test]
fn halt_mid_insertion_releases_and_stops() {
    let (mock, mut h) = host(hole(0.02, None));
    let node = NodeDef::new("Timeout")
        .port("msec", Literal::Int(2000))
        .child(NodeDef::new("Insert").port("depth", Literal::Float(0.015)));
    let (out, _) = h.run_node(node);
    assert_eq!(out.status, Status::Failure);
    assert!(force_released(&h));
    let arm = mock.arm(Side::Left);
    assert!(matches!(
        arm.last_command().unwrap().command,
        ArmCommand::Stop
    ));
    let z = arm.current_pose().translation.z;
    assert!(z < z0() - 0.001 && z > z0() - 0.015, "part-way: {z}");
    h.advance(Duration::from_millis(500));
    assert_eq!(arm.current_pose().translation.z, z);
}

#[test]
fn yaml_tree_reports_the_depth() {
    let (_mock, mut h) = host(hole(0.02, None));
    let yaml = r#"
main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - Insert: {name: insert_pin, axis: [0, 0, -1], force: 5.0, depth: 0.008, depth_reached: "{depth}"}
"#;
    let mut loaded = bt_yaml::load_str(yaml, "insert.yaml", &h.registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let bb = loaded.tree.blackboard();
    match bb.get(bb.root_slot("depth").unwrap()) {
        Some(bt_core::Value::Float(d)) => assert!((d - 0.008).abs() < 0.0003, "{d}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_literals_are_load_errors() {
    let (_mock, h) = host(hole(0.02, None));
    let err = h
        .build(NodeDef::new("Insert").port("depth", Literal::Float(-0.01)))
        .unwrap_err();
    assert!(format!("{err:?}").contains("port `depth` (float) must be > 0"));
}

/// The hole's walls push a tilted peg straight: a torque about the tool's x while the peg is
/// inside (0.05 N·m per 0.01 rad of the tool's turn from its start, a restoring wall contact).
/// With angular compliance the tool turns with it; without, it keeps its orientation.
fn tilting_walls() -> WrenchScript {
    let top = z0();
    let start = MockCell::home_pose().rotation;
    WrenchScript::Custom(Box::new(move |i| {
        let p = i.tool_pose.expect("coupled");
        let inside = p.translation.z < top - 0.0001;
        let f = if inside { 2.0 } else { 0.0 };
        // Turn about base x from the start: the walls push towards +0.02 rad about x.
        let turned = (start.inverse() * p.rotation).scaled_axis().x;
        let tx = if inside { 5.0 * (0.02 - turned) } else { 0.0 };
        Wrench::new(
            p.rotation.inverse() * Vector3::new(0.0, 0.0, f),
            p.rotation.inverse() * Vector3::new(tx, 0.0, 0.0),
        )
    }))
}

#[test]
fn angular_compliance_lets_the_walls_turn_the_peg() {
    let turned = |compliant: bool| {
        let (mock, mut h) = host(tilting_walls());
        let _ = h.run_node(
            NodeDef::new("Insert")
                .port("depth", Literal::Float(0.005))
                .port("angular_compliance", Literal::Bool(compliant)),
        );
        let r =
            MockCell::home_pose().rotation.inverse() * mock.arm(Side::Left).current_pose().rotation;
        r.scaled_axis().x
    };
    let stiff = turned(false);
    let compliant = turned(true);
    assert!(
        stiff.abs() < 1e-4,
        "orientation held without angular compliance: {stiff}"
    );
    assert!(
        compliant > 0.005,
        "turned by the walls with angular compliance: {compliant} rad"
    );
}
