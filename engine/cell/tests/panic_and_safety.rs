//! Panics, logs and the safety layer, with in-process test primitives.

use bt_core::{Literal, NodeDef, RecordedKind, Status as CoreStatus};
use bt_plugin_api::prelude::*;
use cell_assembly::testing::TestHost;
use driver_mock::{ArmCommand, MockCell, Side};

/// Starts a force task on the left arm, logs, then panics on its second tick.
struct Panicky {
    ticks: u32,
}

impl Primitive for Panicky {
    fn manifest() -> Manifest {
        Manifest::action("Panicky")
            .taxonomy(&[99])
            .control_mode(ControlMode::Compliant)
    }
    fn create(_: &Config) -> Result<Self, String> {
        Ok(Panicky { ticks: 0 })
    }
    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        self.ticks += 1;
        if self.ticks == 1 {
            ctx.info("starting force task");
            let frame = ctx.arm("left").tool_pose().unwrap();
            ctx.force("left")
                .start(&ForceTask::new(frame).force(2, -5.0))
                .unwrap();
            return Status::Running;
        }
        panic!("boom");
    }
}

/// Asks for a force setpoint beyond the sensor range.
struct TooStrong;

impl Primitive for TooStrong {
    fn manifest() -> Manifest {
        Manifest::action("TooStrong").port(
            PortDecl::input("force", PortType::Float)
                .default(-150.0)
                .doc("N"),
        )
    }
    fn create(_: &Config) -> Result<Self, String> {
        Ok(TooStrong)
    }
    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        let f = ctx.input_f64("force").unwrap();
        let frame = ctx.arm("left").tool_pose().unwrap();
        match ctx.force("left").start(&ForceTask::new(frame).force(2, f)) {
            Ok(()) => Status::Success,
            Err(e) => {
                assert_eq!(e.code, BtCode::SAFETY_LIMIT);
                ctx.error(&e.to_string());
                Status::Failure
            }
        }
    }
}

bt_plugin_api::export_primitives!(Panicky, TooStrong, SlowLift, Jumper, Forgetful);

fn host() -> (MockCell, TestHost) {
    let mock = MockCell::new();
    let h = TestHost::new(mock.clone()).with_plugin(bt_plugin_table(), "test");
    (mock, h)
}

#[test]
fn a_panic_is_failure_with_an_error_event_and_a_safe_cell() {
    let (mock, mut h) = host();
    // The tree's own failure handling carries on after the panic.
    let node = NodeDef::new("Fallback")
        .child(NodeDef::new("Panicky"))
        .child(NodeDef::new("AlwaysSuccess"));
    let (out, ev) = h.run_node(node);
    assert_eq!(out.status, CoreStatus::Success);
    let errs = TestHost::errors(&ev);
    assert!(
        errs.iter().any(|e| e.contains("panicked in tick: boom")),
        "{errs:?}"
    );
    assert!(
        errs.iter()
            .any(|e| e.contains("cell made safe: stopped arm(s) left")),
        "{errs:?}"
    );
    assert!(!bt_host::lock_cell(&h.cell).force_active("left"));
    assert!(matches!(
        mock.arm(Side::Left).last_command().unwrap().command,
        ArmCommand::Stop
    ));
    // The plugin's log line reached the event stream.
    assert!(ev.events.iter().any(|e| matches!(&e.kind,
        RecordedKind::Log { message, .. } if message == "starting force task")));
}

#[test]
fn setpoints_beyond_the_sensor_range_are_refused() {
    let (_mock, mut h) = host();
    let (out, ev) = h.run_node(NodeDef::new("TooStrong"));
    assert_eq!(out.status, CoreStatus::Failure);
    assert!(
        TestHost::errors(&ev)
            .iter()
            .any(|e| e.contains("exceeds the limit"))
    );
    // Within range it is accepted.
    let (out, _) = h.run_node(NodeDef::new("TooStrong").port("force", Literal::Float(-5.0)));
    assert_eq!(out.status, CoreStatus::Success);
}

#[test]
fn list_primitives_shows_manifests() {
    let mut set = bt_host::PluginSet::default();
    set.add_static(bt_plugin_table(), "test").unwrap();
    let l = set.list_primitives();
    assert_eq!(
        l.iter().map(|p| p.name.as_str()).collect::<Vec<_>>(),
        ["Forgetful", "Jumper", "Panicky", "SlowLift", "TooStrong"]
    );
    assert_eq!(l[2].control_mode, Some("compliant"));
    assert_eq!(
        bt_host::PrimitiveInfo::default_text(&l[4].ports[0]),
        "-150.0"
    );
}

/// Moves the left tool 10 cm up at 1 cm/s and waits for the move to finish.
#[derive(Default)]
struct SlowLift {
    id: Option<CommandId>,
}

impl Primitive for SlowLift {
    fn manifest() -> Manifest {
        Manifest::action("SlowLift")
    }
    fn create(_: &Config) -> Result<Self, String> {
        Ok(SlowLift::default())
    }
    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        let arm = ctx.arm("left");
        let id = match self.id {
            Some(id) => id,
            None => {
                let mut target = arm.tool_pose().unwrap();
                target.position.z += 0.1;
                match arm.move_cartesian(&target, &CartesianProfile::speed(0.01)) {
                    Ok(id) => {
                        self.id = Some(id);
                        return Status::Running;
                    }
                    Err(e) => {
                        ctx.error(&e.to_string());
                        return Status::Failure;
                    }
                }
            }
        };
        match arm.status(id) {
            Ok(CommandStatus::Done) => Status::Success,
            Ok(CommandStatus::Failed(e)) => {
                ctx.error(&format!("lift failed: {e}"));
                Status::Failure
            }
            Ok(s) if !s.is_finished() => Status::Running,
            other => {
                ctx.error(&format!("lift ended: {other:?}"));
                Status::Failure
            }
        }
    }
}

#[test]
fn a_saturated_sensor_stops_the_arm_in_any_mode_and_latches_a_protective_stop() {
    let mock = MockCell::new();
    // A collision during a plain position move: the wrist sensor saturates on Fz at 2 s.
    let t = mock.now() + std::time::Duration::from_secs(2);
    mock.ft(Side::Left).inject(
        driver_mock::Trigger::At(t),
        driver_mock::SensorFault::Saturated(driver_api::AxisMask(0b100)),
    );
    let mut h = TestHost::new(mock.clone()).with_plugin(bt_plugin_table(), "slow-lift");
    let (out, ev) = h.run_node(NodeDef::new("SlowLift"));
    assert_eq!(out.status, CoreStatus::Failure);
    let errors = TestHost::errors(&ev);
    assert!(
        errors
            .iter()
            .any(|e| e.contains("saturated") && e.contains("overload or collision")),
        "{errors:?}"
    );
    // Stopped at the collision, well before the 10 s the lift would take.
    assert!(
        out.time < std::time::Duration::from_secs(3),
        "{:?}",
        out.time
    );
    let last = mock.arm(Side::Left).last_command().expect("commands");
    assert!(matches!(last.command, ArmCommand::Stop), "{last:?}");
    // Latched: a new move is refused until someone clears it.
    mock.ft(Side::Left).clear_faults();
    let (again, ev) = h.run_node(NodeDef::new("SlowLift"));
    assert_eq!(again.status, CoreStatus::Failure);
    assert!(
        TestHost::errors(&ev)
            .iter()
            .any(|e| e.contains("protective stop")),
        "{:?}",
        TestHost::errors(&ev)
    );
}

/// Starts a force task, then on the next tick moves its reference 0.3 m at once.
#[derive(Default)]
struct Jumper {
    ticks: u32,
}

impl Primitive for Jumper {
    fn manifest() -> Manifest {
        Manifest::action("Jumper")
    }
    fn create(_: &Config) -> Result<Self, String> {
        Ok(Jumper::default())
    }
    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        self.ticks += 1;
        let force = ctx.force("left");
        match self.ticks {
            1 => {
                let frame = ctx.arm("left").tool_pose().unwrap();
                force.start(&ForceTask::new(frame).force(2, -2.0)).unwrap();
                Status::Running
            }
            2 => {
                let mut far = ctx.arm("left").tool_pose().unwrap();
                far.position.x += 0.3;
                // Inside the workspace box, so only the speed check can catch it.
                force.set_reference(&far).unwrap();
                Status::Running
            }
            _ => {
                let st = force.state().unwrap();
                if st.stop == BtStopKind::HOST_SAFETY {
                    ctx.error("stopped by the host");
                    Status::Failure
                } else if self.ticks > 50 {
                    Status::Success
                } else {
                    Status::Running
                }
            }
        }
    }
}

/// Starts a force task and returns Success without releasing it.
struct Forgetful;

impl Primitive for Forgetful {
    fn manifest() -> Manifest {
        Manifest::action("Forgetful")
    }
    fn create(_: &Config) -> Result<Self, String> {
        Ok(Forgetful)
    }
    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        let frame = ctx.arm("left").tool_pose().unwrap();
        ctx.force("left")
            .start(&ForceTask::new(frame).force(2, -2.0))
            .unwrap();
        Status::Success
    }
}

#[test]
fn a_reference_jump_under_force_control_is_stopped_by_the_speed_check() {
    let mock = MockCell::new();
    let mut h = TestHost::new(mock.clone()).with_plugin(bt_plugin_table(), "test");
    let (out, ev) = h.run_node(NodeDef::new("Jumper"));
    assert_eq!(
        out.status,
        CoreStatus::Failure,
        "{:?}",
        TestHost::errors(&ev)
    );
    // No servo setpoint ever jumped: each one is within the arm's speed over a control period.
    let servo: Vec<_> = mock
        .arm(Side::Left)
        .commands()
        .into_iter()
        .filter_map(|c| match c.command {
            ArmCommand::Servo { setpoint } => Some(setpoint.translation.vector),
            _ => None,
        })
        .collect();
    for w in servo.windows(2) {
        assert!(
            (w[1] - w[0]).norm() < 0.001,
            "a servo step of {} m",
            (w[1] - w[0]).norm()
        );
    }
}

#[test]
fn a_force_task_left_behind_by_a_finished_primitive_is_released_by_the_host() {
    let mock = MockCell::new();
    let mut h = TestHost::new(mock.clone()).with_plugin(bt_plugin_table(), "test");
    let (out, ev) = h.run_node(NodeDef::new("Forgetful"));
    assert_eq!(out.status, CoreStatus::Success);
    let warned = ev.events.iter().any(|e| matches!(&e.kind, RecordedKind::Log { message, .. } if message.contains("still active")));
    assert!(warned, "the host says what it cleaned up");
    assert!(!bt_host::lock_cell(&h.cell).force_active("left"));
}

/// Runs `SlowLift` (a 10 s position move, no force control) with a fault injected at 2 s, and
/// returns the errors; asserts the protective stop: failure before 3 s, the arm's last command a
/// stop, and a second run refused.
fn lift_with_fault(
    mock: &MockCell,
    inject: impl FnOnce(&MockCell, std::time::Duration),
) -> Vec<String> {
    let t = mock.now() + std::time::Duration::from_secs(2);
    inject(mock, t);
    let mut h = TestHost::new(mock.clone()).with_plugin(bt_plugin_table(), "slow-lift");
    let (out, ev) = h.run_node(NodeDef::new("SlowLift"));
    assert_eq!(out.status, CoreStatus::Failure);
    assert!(
        out.time < std::time::Duration::from_secs(3),
        "stopped at the fault, not at the end of the lift: {:?}",
        out.time
    );
    let last = mock.arm(Side::Left).last_command().expect("commands");
    assert!(matches!(last.command, ArmCommand::Stop), "{last:?}");
    let (again, ev2) = h.run_node(NodeDef::new("SlowLift"));
    assert_eq!(again.status, CoreStatus::Failure);
    assert!(
        TestHost::errors(&ev2)
            .iter()
            .any(|e| e.contains("protective stop")),
        "latched: {:?}",
        TestHost::errors(&ev2)
    );
    TestHost::errors(&ev)
}

#[test]
fn a_dead_sensor_stream_in_position_mode_latches_a_protective_stop() {
    // Before: the watchdog dropped read errors (`read().ok()`), so a dead F/T stream silently
    // turned collision detection off during position moves.
    let mock = MockCell::new();
    let errors = lift_with_fault(&mock, |m, t| {
        m.ft(Side::Left).inject(
            driver_mock::Trigger::At(t),
            driver_mock::SensorFault::Error(driver_api::DeviceError::NotConnected),
        )
    });
    assert!(
        errors
            .iter()
            .any(|e| e.contains("protective stop on `left`") && e.contains("read failed")),
        "{errors:?}"
    );
}

#[test]
fn a_frozen_or_stale_sensor_stream_latches_a_protective_stop() {
    let mock = MockCell::new();
    let errors = lift_with_fault(&mock, |m, t| {
        m.ft(Side::Left).inject(
            driver_mock::Trigger::At(t),
            driver_mock::SensorFault::Frozen,
        )
    });
    assert!(
        errors.iter().any(|e| e.contains("ms old (limit 50 ms)")),
        "{errors:?}"
    );
    let mock = MockCell::new();
    let errors = lift_with_fault(&mock, |m, t| {
        m.ft(Side::Left)
            .inject(driver_mock::Trigger::At(t), driver_mock::SensorFault::Stale)
    });
    assert!(
        errors.iter().any(|e| e.contains("stream is stale")),
        "{errors:?}"
    );
}

#[test]
fn a_gripper_that_stops_answering_latches_a_protective_stop() {
    let mock = MockCell::new();
    let errors = lift_with_fault(&mock, |m, t| {
        m.gripper(Side::Left).inject(
            driver_mock::Trigger::At(t),
            driver_mock::GripperMockFault::Disconnect,
        )
    });
    assert!(
        errors
            .iter()
            .any(|e| e.contains("gripper `left`: status read failed")),
        "{errors:?}"
    );
}
