//! ContactHold against the mocks, in-process through the rlib.

use bt_core::{Literal, NodeDef, Registry, Status};
use cell_assembly::testing::TestHost;
use driver_api::{AxisMask, DeviceError, Wrench};
use driver_mock::{ArmCommand, MockCell, SensorFault, Side, Spring, Trigger, WrenchFrame};
use nalgebra::Vector3;
use std::time::Duration;

fn z0() -> f64 {
    MockCell::home_pose().translation.z
}

/// The table 4 mm below the tool, 10 kN/m, reported in the tool frame like a wrist sensor.
fn host() -> (MockCell, TestHost) {
    let mock = MockCell::new();
    mock.ft(Side::Left)
        .set_spring(Spring::new(z0() - 0.004, 1e4, WrenchFrame::Tool));
    let h = TestHost::new(mock.clone())
        .with_plugin(primitive_contact_hold::bt_plugin_table(), "contact-hold");
    (mock, h)
}

fn node(hold_ms: i64) -> NodeDef {
    NodeDef::new("ContactHold").port("hold_ms", Literal::Int(hold_ms))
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
fn contacts_the_table_and_holds_5_n() {
    let (mock, mut h) = host();
    // A raw offset (tool weight, drift) the tare removes.
    mock.ft(Side::Left)
        .set_raw_offset(Wrench::new(Vector3::new(0.0, 0.0, 3.0), Vector3::zeros()));
    let (out, ev) = h.run_node(node(500));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    // 4 mm at 2 mm/s, then the 500 ms hold.
    assert!(
        out.time > Duration::from_millis(2400) && out.time < Duration::from_millis(3500),
        "{:?}",
        out.time
    );
    // Holding 5 N on a 10 kN/m table: 0.5 mm into it.
    let z = mock.arm(Side::Left).current_pose().translation.z;
    let pen = z0() - 0.004 - z;
    assert!((pen - 0.0005).abs() < 0.00005, "penetration {pen}");
    assert!(force_released(&h));
}

#[test]
fn no_contact_within_max_travel_fails() {
    let (mock, mut h) = host();
    mock.ft(Side::Left).set_constant(Wrench::ZERO);
    fails_with(
        &mut h,
        node(500).port("max_travel", Literal::Float(0.002)),
        "no contact within 2.0 mm",
    );
    assert!(force_released(&h));
    let z = mock.arm(Side::Left).current_pose().translation.z;
    assert!((z0() - z - 0.002).abs() < 1e-4, "stopped after 2 mm: {z}");
}

#[test]
fn no_contact_before_the_timeout_fails() {
    let (_mock, mut h) = host();
    fails_with(
        &mut h,
        node(500).port("timeout_ms", Literal::Int(800)),
        "no contact after 800 ms",
    );
    assert!(force_released(&h));
}

#[test]
fn saturated_sensor_fails() {
    let (mock, mut h) = host();
    mock.ft(Side::Left).inject(
        Trigger::At(Duration::from_millis(500)),
        SensorFault::Saturated(AxisMask::FZ),
    );
    // The host refuses the reading and latches the role's protective stop, naming the axis.
    fails_with(
        &mut h,
        node(500),
        "protective stop on `left`: F/T sensor `left` saturated on fz",
    );
    assert!(force_released(&h));
}

#[test]
fn disconnected_sensor_fails() {
    let (mock, mut h) = host();
    mock.ft(Side::Left).inject(
        Trigger::At(Duration::from_millis(500)),
        SensorFault::Error(DeviceError::NotConnected),
    );
    fails_with(&mut h, node(500), "F/T sensor fault");
    assert!(force_released(&h));
}

#[test]
fn frozen_sensor_stream_fails() {
    let (mock, mut h) = host();
    mock.ft(Side::Left)
        .inject(Trigger::At(Duration::from_millis(500)), SensorFault::Frozen);
    // Stale by the cell's bound (runtime.ft_stale_ms, 50 ms by default), judged by the host.
    fails_with(
        &mut h,
        node(500),
        "protective stop on `left`: F/T sensor `left`: the latest reading is",
    );
    assert!(force_released(&h));
}

#[test]
fn hitting_something_hard_is_a_force_limit_failure() {
    let (mock, mut h) = host();
    // A rigid obstacle 1 mm down: 25 N as soon as the tool reaches it.
    let top = z0() - 0.001;
    mock.ft(Side::Left)
        .set_script(driver_mock::WrenchScript::Custom(Box::new(move |i| {
            let p = i.tool_pose.expect("coupled");
            if p.translation.z < top {
                Wrench::new(
                    p.rotation.inverse() * Vector3::new(0.0, 0.0, 25.0),
                    Vector3::zeros(),
                )
            } else {
                Wrench::ZERO
            }
        })));
    fails_with(&mut h, node(500), "force limit");
    assert!(force_released(&h));
}

#[test]
fn a_setpoint_beyond_the_cell_limit_is_refused() {
    let (_mock, mut h) = host();
    fails_with(
        &mut h,
        node(500)
            .port("force", Literal::Float(40.0))
            .port("force_limit", Literal::Float(50.0)),
        "force task refused",
    );
}

#[test]
fn halt_while_holding_releases_the_force_and_stops_the_arm() {
    let (mock, mut h) = host();
    let node = NodeDef::new("Timeout")
        .port("msec", Literal::Int(3500))
        .child(node(-1));
    let (out, _) = h.run_node(node);
    assert_eq!(out.status, Status::Failure);
    assert!(force_released(&h));
    let cmds = mock.arm(Side::Left).commands();
    assert!(
        cmds.iter()
            .any(|c| matches!(c.command, ArmCommand::Servo { .. })),
        "the force controller was servoing"
    );
    assert!(matches!(cmds.last().unwrap().command, ArmCommand::Stop));
    let z = mock.arm(Side::Left).current_pose().translation.z;
    assert!(z < z0() - 0.004, "it was in contact when halted");
    h.advance(Duration::from_millis(500));
    assert_eq!(mock.arm(Side::Left).current_pose().translation.z, z);
    assert_eq!(mock.arm(Side::Left).commands().len(), cmds.len());
}

#[test]
fn bad_literals_are_load_errors() {
    let (_mock, h) = host();
    for (port, v, needle) in [
        (
            "arm",
            Literal::Str("middle".into()),
            "must be one of `left`, `right`, found `middle`",
        ),
        (
            "hold_ms",
            Literal::Int(-2),
            "port `hold_ms` (int) must be >= -1, found -2",
        ),
        (
            "force",
            Literal::Float(-5.0),
            "must be in (0, 500], found -5",
        ),
        (
            "force",
            Literal::Float(1e308),
            "port `force` (float) must be in (0, 500], found 1e308",
        ),
        (
            "approach_speed",
            Literal::Float(1e308),
            "port `approach_speed` (float) must be in (0, 0.01], found 1e308",
        ),
        (
            "axis",
            Literal::List(vec![
                Literal::Float(0.0),
                Literal::Float(0.0),
                Literal::Float(0.0),
            ]),
            "port `axis` (vec3) must be a non-zero vector, found [0, 0, 0]",
        ),
    ] {
        let err = h
            .build(NodeDef::new("ContactHold").port(port, v))
            .unwrap_err();
        assert!(format!("{err:?}").contains(needle), "{err:?}");
    }
}

#[test]
fn yaml_tree_with_outputs_on_the_blackboard() {
    let (mock, mut h) = host();
    let yaml = r#"
main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - ContactHold:
              name: contact_table
              arm: left
              axis: [0, 0, -1]
              force: 5.0
              hold_ms: 200
              contact_pose: "{contact}"
              travel: "{travel}"
"#;
    let reg: &Registry = &h.registry;
    let mut loaded = bt_yaml::load_str(yaml, "contact.yaml", reg)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let bb = loaded.tree.blackboard();
    let travel = bb.get(bb.root_slot("travel").unwrap()).unwrap();
    match travel {
        bt_core::Value::Float(t) => assert!((t - 0.004).abs() < 0.0005, "{t}"),
        other => panic!("{other:?}"),
    }
    match bb.get(bb.root_slot("contact").unwrap()).unwrap() {
        bt_core::Value::Pose(p) => {
            assert!((p.translation.z - (z0() - 0.004)).abs() < 0.0005)
        }
        other => panic!("{other:?}"),
    }
    // The host tares the force controller's compensation, not the device (see Cell::ft_bias).
    assert_eq!(
        mock.ft(Side::Left).commands().len(),
        0,
        "the device is not biased"
    );
}

#[test]
fn starting_in_contact_without_tare() {
    let (mock, mut h) = host();
    // The tool already 0.2 mm into the table (2 N).
    mock.ft(Side::Left)
        .set_spring(Spring::new(z0() + 0.0002, 1e4, WrenchFrame::Tool));
    let (out, ev) = h.run_node(node(300).port("tare", Literal::Bool(false)));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    assert!(mock.ft(Side::Left).commands().is_empty(), "no bias call");
    let z = mock.arm(Side::Left).current_pose().translation.z;
    assert!(
        (z0() + 0.0002 - z - 0.0005).abs() < 0.00005,
        "5 N held: {z}"
    );
}

#[test]
fn a_host_stop_names_its_reason_on_the_leaf() {
    let (_mock, mut h) = host();
    // The workspace floor 2 mm above the table: the guarded move reaches it before contact.
    let home = MockCell::home_pose().translation.vector;
    bt_host::lock_cell(&h.cell)
        .set_workspace(
            "left",
            bt_host::Workspace {
                min: Vector3::new(home.x - 0.5, home.y - 0.5, z0() - 0.002),
                max: Vector3::new(home.x + 0.5, home.y + 0.5, z0() + 0.5),
            },
        )
        .expect("arm");
    fails_with(
        &mut h,
        node(500),
        "the host stopped the force task on `left`: commanded pose",
    );
    assert!(force_released(&h));
}

/// The staleness bound is the cell's, stated once (`runtime.ft_stale_ms`), not a constant in
/// the primitive: at 200 ms, a reading 60 ms old is still used and one 201 ms old is refused.
#[test]
fn the_cells_staleness_bound_is_the_one_that_applies() {
    let (mock, mut h) = host();
    {
        let mut c = bt_host::lock_cell(&h.cell);
        let mut s = c.staleness();
        s.ft = Duration::from_millis(200);
        c.set_staleness(s);
    }
    mock.ft(Side::Left)
        .inject(Trigger::At(Duration::from_millis(500)), SensorFault::Frozen);
    let (out, ev) = h.run_node(node(500));
    assert_eq!(out.status, Status::Failure);
    let errs = TestHost::errors(&ev);
    assert!(
        errs.iter().any(|e| e.contains("(limit 200 ms)")),
        "{errs:?}"
    );
    // It ran on for the 200 ms the cell allows, not 50.
    assert!(out.time >= Duration::from_millis(700), "{:?}", out.time);
}
