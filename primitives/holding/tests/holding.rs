//! Holding against the mock gripper, alone and as a reactive guard.

use bt_core::{Literal, NodeDef, Status};
use cell_assembly::testing::TestHost;
use driver_mock::{MockCell, Side};
use std::time::Duration;

fn host(mock: &MockCell) -> TestHost {
    TestHost::new(mock.clone()).with_plugin(primitive_holding::bt_plugin_table(), "holding")
}

fn grasp(mock: &MockCell, width: Option<f64>) {
    let g = mock.gripper(Side::Left);
    g.set_object_width(width);
    let mut gripper = mock.boxed_gripper(Side::Left);
    gripper.move_to(0.0, 0.1, 40.0).expect("close");
    mock.advance(Duration::from_secs(1));
}

#[test]
fn true_while_the_object_is_held() {
    let mock = MockCell::new();
    grasp(&mock, Some(0.008));
    let (out, ev) = host(&mock).run_node(NodeDef::new("Holding"));
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
}

#[test]
fn false_with_an_empty_hand_and_says_why() {
    let mock = MockCell::new();
    grasp(&mock, None);
    let (out, ev) = host(&mock).run_node(NodeDef::new("Holding"));
    assert_eq!(out.status, Status::Failure);
    let errors = TestHost::errors(&ev);
    assert!(
        errors
            .iter()
            .any(|e| e.contains("no longer holds an object")),
        "{errors:?}"
    );
}

#[test]
fn width_bounds_are_checked() {
    let mock = MockCell::new();
    grasp(&mock, Some(0.008));
    let node = NodeDef::new("Holding").port("min_width", Literal::Float(0.015));
    let (out, ev) = host(&mock).run_node(node);
    assert_eq!(out.status, Status::Failure);
    assert!(
        TestHost::errors(&ev)
            .iter()
            .any(|e| e.contains("8.0 mm wide"))
    );
}

#[test]
fn a_reactive_guard_halts_the_carrying_action_when_the_object_slips() {
    let mock = MockCell::new();
    grasp(&mock, Some(0.008));
    let t_lose = mock.now() + Duration::from_millis(300);
    mock.at(t_lose, |c| c.gripper(Side::Left).set_object_width(None));
    let node = NodeDef::new("ReactiveSequence")
        .child(NodeDef::new("Holding"))
        .child(
            NodeDef::new("Sleep")
                .named("carry")
                .port("msec", Literal::Int(2000)),
        );
    let (out, ev) = host(&mock).run_node(node);
    assert_eq!(out.status, Status::Failure);
    assert!(
        out.time < Duration::from_secs(2),
        "stopped early, at {:?}",
        out.time
    );
    assert!(
        TestHost::errors(&ev)
            .iter()
            .any(|e| e.contains("no longer holds an object"))
    );
}
