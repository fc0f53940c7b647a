//! SlideExplore against the mocks, in-process through the rlib.

use bt_core::{Literal, NodeDef, Status};
use cell_assembly::testing::TestHost;
use driver_api::{DeviceError, Wrench, pose_from_xyz_rpy};
use driver_mock::{
    ArmCommand, MockCell, SensorFault, Side, Spring, Trigger, WrenchFrame, WrenchScript,
};
use nalgebra::Vector3;
use std::time::Duration;

/// The tool starts at x = 0.35, z = z0, pointing down.
fn z0() -> f64 {
    MockCell::home_pose().translation.z
}

/// The top of the stick, 1 mm below the tool, 10 kN/m.
fn top() -> f64 {
    z0() - 0.001
}

/// A stick whose top ends at x = 0.37 (its edge).
fn stick_with_edge() -> WrenchScript {
    WrenchScript::Spring(
        Spring::new(top(), 1e4, WrenchFrame::Tool).with_extent(-1.0, 0.37, -1.0, 1.0),
    )
}

/// A surface of height `h(x, y)` (m, base frame), as a 10 kN/m spring in the tool frame.
fn surface(h: impl Fn(f64, f64) -> f64 + Send + 'static) -> WrenchScript {
    WrenchScript::Custom(Box::new(move |i| {
        let p = i.tool_pose.expect("coupled");
        let t = p.translation.vector;
        let pen = h(t.x, t.y) - t.z;
        let f = if pen > 0.0 { 1e4 * pen } else { 0.0 };
        Wrench::new(
            p.rotation.inverse() * Vector3::new(0.0, 0.0, f),
            Vector3::zeros(),
        )
    }))
}

/// The 8.1 mm hole, centred at x = 0.37, 10 mm deep.
fn stick_with_hole() -> WrenchScript {
    surface(|x, y| {
        if ((x - 0.37).powi(2) + y * y).sqrt() < 0.00405 {
            top() - 0.01
        } else {
            top()
        }
    })
}

fn host(script: WrenchScript) -> (MockCell, TestHost) {
    let mock = MockCell::new();
    mock.ft(Side::Left).set_script(script);
    let h = TestHost::new(mock.clone())
        .with_plugin(primitive_slide_explore::bt_plugin_table(), "slide-explore");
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

fn slide() -> NodeDef {
    NodeDef::new("SlideExplore")
}

fn tool(mock: &MockCell) -> Vector3<f64> {
    mock.arm(Side::Left).current_pose().translation.vector
}

#[test]
fn finds_the_edge_of_the_stick() {
    let (mock, mut h) = host(stick_with_edge());
    let (out, ev) = h.run_node(slide());
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let p = tool(&mock);
    assert!(p.x > 0.37 && p.x < 0.3703, "stopped at the edge: {}", p.x);
    // Slid 20 mm at 6 mm/s after ~0.7 s of contacting.
    assert!(out.time < Duration::from_secs(5), "{:?}", out.time);
    assert!(force_released(&h));
}

#[test]
fn a_bevel_is_an_edge_by_the_tool_dropping() {
    // Flat to x = 0.36, then a 10 % slope down: the force is held, the tool sinks.
    let (mock, mut h) = host(surface(|x, _| top() - (x - 0.36).max(0.0) * 0.1));
    let (out, ev) = h.run_node(slide());
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let x = tool(&mock).x;
    assert!(x > 0.3648 && x < 0.3660, "0.5 mm drop after ~5 mm: {x}");
    assert!(
        ev.events.iter().any(|e| matches!(&e.kind,
            bt_core::RecordedKind::Log { message, .. } if message.contains("tool dropped"))),
        "reported as a drop"
    );
}

#[test]
fn finds_the_hole_and_sinks_into_it() {
    let (mock, mut h) = host(stick_with_hole());
    let (out, ev) = h.run_node(slide().port("event", Literal::Str("hole".into())));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let p = tool(&mock);
    assert!(
        (p.x - 0.37).abs() < 0.00405,
        "stopped over the hole: {}",
        p.x
    );
    assert!(top() - p.z >= 0.001, "1 mm into it: {}", top() - p.z);
    assert!(force_released(&h));
}

#[test]
fn a_shallow_scratch_is_not_a_hole() {
    // A 0.3 mm dent at x in [0.36, 0.362], then the hole at 0.37.
    let (mock, mut h) = host(surface(|x, y| {
        if ((x - 0.37).powi(2) + y * y).sqrt() < 0.00405 {
            top() - 0.01
        } else if (0.36..0.362).contains(&x) {
            top() - 0.0003
        } else {
            top()
        }
    }));
    let (out, ev) = h.run_node(slide().port("event", Literal::Str("hole".into())));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    assert!((tool(&mock).x - 0.37).abs() < 0.00405);
}

#[test]
fn slides_in_a_tracked_frame() {
    // The stick turned 90° about z: its x axis is the arm's +y; its edge at y = 0.02.
    let (mock, mut h) = host(WrenchScript::Spring(
        Spring::new(top(), 1e4, WrenchFrame::Tool).with_extent(-1.0, 1.0, -1.0, 0.02),
    ));
    let base = MockCell::base_pose(Side::Left);
    mock.tracker().set_body(
        "stick",
        base * pose_from_xyz_rpy([0.35, 0.0, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]),
    );
    let (out, ev) = h.run_node(slide().port("frame", Literal::Str("stick".into())));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let p = tool(&mock);
    assert!(p.y > 0.02 && p.y < 0.0203, "{}", p.y);
    assert!((p.x - 0.35).abs() < 1e-6, "x held: {}", p.x);
}

#[test]
fn no_edge_within_max_distance_fails() {
    let (_mock, mut h) = host(WrenchScript::Spring(Spring::new(
        top(),
        1e4,
        WrenchFrame::Tool,
    )));
    fails_with(
        &mut h,
        slide().port("max_distance", Literal::Float(0.01)),
        "no edge within 10.0 mm of sliding",
    );
    assert!(force_released(&h));
}

#[test]
fn no_surface_times_out() {
    let (_mock, mut h) = host(WrenchScript::Constant(Wrench::ZERO));
    fails_with(
        &mut h,
        slide().port("timeout_ms", Literal::Int(1000)),
        "no contact with the surface after 1000 ms",
    );
    assert!(force_released(&h));
}

#[test]
fn timeout_while_sliding_fails() {
    let (_mock, mut h) = host(stick_with_edge());
    fails_with(
        &mut h,
        slide().port("timeout_ms", Literal::Int(2000)),
        "timed out after 2000 ms",
    );
}

#[test]
fn sensor_fault_fails() {
    let (mock, mut h) = host(stick_with_edge());
    mock.ft(Side::Left).inject(
        Trigger::At(Duration::from_millis(1500)),
        SensorFault::Error(DeviceError::NotConnected),
    );
    fails_with(&mut h, slide(), "F/T sensor fault");
    assert!(force_released(&h));
}

#[test]
fn halt_mid_slide_releases_and_stops() {
    let (mock, mut h) = host(stick_with_edge());
    let node = NodeDef::new("Timeout")
        .port("msec", Literal::Int(1800))
        .child(slide());
    let (out, _) = h.run_node(node);
    assert_eq!(out.status, Status::Failure);
    assert!(force_released(&h));
    let arm = mock.arm(Side::Left);
    assert!(matches!(
        arm.last_command().unwrap().command,
        ArmCommand::Stop
    ));
    let p = tool(&mock);
    assert!(p.x > 0.351 && p.x < 0.37, "mid-slide: {}", p.x);
    h.advance(Duration::from_millis(500));
    assert_eq!(tool(&mock), p);
}

#[test]
fn bad_literals_are_load_errors() {
    let (_mock, h) = host(stick_with_edge());
    for (port, v, needle) in [
        (
            "event",
            Literal::Str("corner".into()),
            "must be one of `edge`, `hole`",
        ),
        (
            "normal_force",
            Literal::Float(8.0),
            "must be in [1, 5], found 8",
        ),
        (
            "edge_fraction",
            Literal::Float(1.5),
            "must be in (0, 1), found 1.5",
        ),
    ] {
        let err = h.build(slide().port(port, v)).unwrap_err();
        assert!(format!("{err:?}").contains(needle), "{err:?}");
    }
}

#[test]
fn yaml_tree_writes_the_edge_position() {
    let (_mock, mut h) = host(stick_with_edge());
    let yaml = r#"
main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - SlideExplore:
              name: first_edge
              direction: [1, 0, 0]
              normal_force: 3.0
              speed: 0.006
              event: edge
              event_position: "{edge}"
              distance: "{slid}"
"#;
    let mut loaded = bt_yaml::load_str(yaml, "edge.yaml", &h.registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let bb = loaded.tree.blackboard();
    match bb.get(bb.root_slot("edge").unwrap()) {
        Some(bt_core::Value::Vec3(p)) => assert!((p.x - 0.37).abs() < 0.0003, "{p:?}"),
        other => panic!("{other:?}"),
    }
    match bb.get(bb.root_slot("slid").unwrap()) {
        Some(bt_core::Value::Float(d)) => assert!((d - 0.02).abs() < 0.0005, "{d}"),
        other => panic!("{other:?}"),
    }
}

/// A small pocket (0.4 mm radius) 0.8 mm beside the slide's line: a point tool finds it only
/// from a lane within 0.4 mm of it.
fn pocket_beside_the_line() -> WrenchScript {
    let y0 = MockCell::home_pose().translation.y + 0.0008;
    surface(move |x, y| {
        if ((x - 0.365).powi(2) + (y - y0).powi(2)).sqrt() < 0.0004 {
            top() - 0.01
        } else {
            top()
        }
    })
}

/// A pocket 0.1 mm deep from x = 0.366 whose far wall, at x = 0.37, blocks the slide: a pin
/// tilted against its hole dips in only that far before its leading edge meets the wall. The
/// surface has sliding friction 0.6 everywhere (1.8 N at 3 N, below the catch force).
fn pocket_with_a_wall() -> WrenchScript {
    WrenchScript::Custom(Box::new(|i| {
        let p = i.tool_pose.expect("coupled");
        let t = p.translation.vector;
        let floor = if (0.366..0.37).contains(&t.x) {
            top() - 0.0001
        } else {
            top()
        };
        let pen = floor - t.z;
        let normal = if pen > 0.0 { 1e4 * pen } else { 0.0 };
        // Below the rim and past the wall: the wall pushes back along -x.
        let wall = if t.x > 0.37 && t.z < top() {
            1e4 * (t.x - 0.37)
        } else {
            0.0
        };
        Wrench::new(
            p.rotation.inverse() * Vector3::new(-0.6 * normal - wall, 0.0, normal),
            Vector3::zeros(),
        )
    }))
}

#[test]
fn a_pin_caught_by_the_holes_wall_is_a_hole() {
    let (mock, mut h) = host(pocket_with_a_wall());
    let (out, ev) = h.run_node(slide().port("event", Literal::Str("hole".into())));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let x = tool(&mock).x;
    assert!(x > 0.37 && x < 0.3709, "stopped against the wall: {x}");
    assert!(
        ev.events.iter().any(|e| matches!(&e.kind,
            bt_core::RecordedKind::Log { message, .. } if message.contains("caught by its wall"))),
        "reported as a catch"
    );
    assert!(force_released(&h));
}

#[test]
fn without_the_catch_the_wall_is_a_force_limit() {
    // A catch force above the force limit: the slide pushes on until the limit stops it.
    let (_mock, mut h) = host(pocket_with_a_wall());
    fails_with(
        &mut h,
        slide()
            .port("event", Literal::Str("hole".into()))
            .port("hole_catch_force", Literal::Float(20.0)),
        "force limit",
    );
    assert!(force_released(&h));
}

fn hole_search(lanes: i64) -> NodeDef {
    slide()
        .port("event", Literal::Str("hole".into()))
        .port("max_distance", Literal::Float(0.03))
        .port("lanes", Literal::Int(lanes))
        .port("lane_spacing", Literal::Float(0.0005))
}

#[test]
fn one_lane_misses_a_hole_beside_the_line() {
    let (_mock, mut h) = host(pocket_beside_the_line());
    fails_with(&mut h, hole_search(1), "no hole within 30.0 mm of sliding");
    assert!(force_released(&h));
}

#[test]
fn lanes_find_a_hole_beside_the_line_and_say_where() {
    let (mock, mut h) = host(pocket_beside_the_line());
    let (out, ev) = h.run_node(hole_search(3));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    // Lane 1 is +0.5 mm, slid back towards -x: 0.3 mm from the pocket's centre.
    let p = tool(&mock);
    let y0 = MockCell::home_pose().translation.y;
    assert!(
        ((p.y - y0) - 0.0005).abs() < 0.0001,
        "found from lane +0.5 mm: {} mm",
        (p.y - y0) * 1e3
    );
    assert!((p.x - 0.365).abs() < 0.0004, "over the pocket: {}", p.x);
    assert!(top() - p.z >= 0.001, "sank into it");
    // Five lanes would have failed saying so; three were enough.
    assert!(force_released(&h));
}

#[test]
fn all_lanes_without_the_event_fail_naming_the_band() {
    let (_mock, mut h) = host(stick_with_edge());
    fails_with(
        &mut h,
        slide()
            .port("event", Literal::Str("hole".into()))
            .port("max_distance", Literal::Float(0.01))
            .port("lanes", Literal::Int(3)),
        "no hole within 10.0 mm of sliding in each of 3 lanes 0.50 mm apart",
    );
}

/// A surface that pushes the tool sideways, towards y0 + 1 mm, with 2 N/mm (a rim's slope):
/// with lateral compliance the tool goes there; without, the position axis holds the line.
fn sideways_push() -> WrenchScript {
    let y_rim = MockCell::home_pose().translation.y + 0.001;
    WrenchScript::Custom(Box::new(move |i| {
        let p = i.tool_pose.expect("coupled");
        let t = p.translation.vector;
        let pen = top() - t.z;
        let fz = if pen > 0.0 { 1e4 * pen } else { 0.0 };
        // The force on the tool is towards the rim while in contact; the sensor reads it.
        let fy = if pen > 0.0 {
            2000.0 * (y_rim - t.y)
        } else {
            0.0
        };
        Wrench::new(
            p.rotation.inverse() * Vector3::new(0.0, fy, fz),
            Vector3::zeros(),
        )
    }))
}

#[test]
fn lateral_compliance_lets_the_tool_follow_a_sideways_push() {
    let y0 = MockCell::home_pose().translation.y;
    let node = |compliant: bool| {
        slide()
            .port("event", Literal::Str("hole".into()))
            .port("max_distance", Literal::Float(0.01))
            .port("lateral_compliance", Literal::Bool(compliant))
    };
    let (mock, mut h) = host(sideways_push());
    let _ = h.run_node(node(false));
    let stiff = tool(&mock).y - y0;
    let (mock, mut h) = host(sideways_push());
    let _ = h.run_node(node(true));
    let compliant = tool(&mock).y - y0;
    assert!(stiff.abs() < 0.0001, "position-controlled across: {stiff}");
    assert!(
        compliant > 0.0005,
        "compliant across, drawn towards the rim: {} mm",
        compliant * 1e3
    );
}
