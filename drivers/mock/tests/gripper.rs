use driver_api::{
    CommandStatus, DeviceError, Gripper, GripperFault, GripperLimits, ObjectDetection, SimClock,
};
use driver_mock::{GripperCommand, GripperMockFault, MockGripper, Trigger};
use std::time::Duration;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn setup() -> (SimClock, MockGripper) {
    let clock = SimClock::new();
    let g = MockGripper::new(clock.shared(), GripperLimits::robotiq_2f85());
    (clock, g)
}

#[test]
fn closes_at_speed_and_stops_on_the_object() {
    let (clock, mut g) = setup();
    g.set_object_width(Some(0.008));
    let id = g.move_to(0.0, 0.05, 40.0).unwrap();
    clock.advance(ms(1000));
    let s = g.state().unwrap();
    assert!((s.width - 0.035).abs() < 1e-12);
    assert_eq!(s.object, ObjectDetection::Moving);
    assert_eq!(g.status(id), CommandStatus::Running);
    clock.advance(ms(1000));
    let s = g.state().unwrap();
    assert_eq!(s.width, 0.008);
    assert_eq!(s.object, ObjectDetection::ContactWhileClosing);
    assert!(!s.at_target);
    assert_eq!(g.status(id), CommandStatus::Done);
    assert_eq!(
        g.commands()[0].command,
        GripperCommand::MoveTo {
            width: 0.0,
            speed: 0.05,
            force: 40.0
        }
    );
}

#[test]
fn reaches_target_without_object_and_loses_a_held_object() {
    let (clock, mut g) = setup();
    let id = g.move_to(0.04, 0.15, 20.0).unwrap();
    clock.advance(ms(500));
    let s = g.state().unwrap();
    assert_eq!(
        (s.width, s.object, s.at_target),
        (0.04, ObjectDetection::AtTargetNoObject, true)
    );
    assert_eq!(g.status(id), CommandStatus::Done);
    // Grasp, then lose the object: the fingers close onto the target.
    g.set_object_width(Some(0.02));
    g.move_to(0.0, 0.1, 50.0).unwrap();
    clock.advance(ms(500));
    assert_eq!(
        g.state().unwrap().object,
        ObjectDetection::ContactWhileClosing
    );
    g.set_object_width(None);
    clock.advance(ms(500));
    let s = g.state().unwrap();
    assert_eq!(
        (s.width, s.object),
        (0.0, ObjectDetection::AtTargetNoObject)
    );
}

#[test]
fn contact_while_opening() {
    let (clock, mut g) = setup();
    g.set_width(0.01);
    g.set_opening_obstacle(Some(0.03));
    let id = g.move_to(0.085, 0.1, 30.0).unwrap();
    clock.advance(ms(1000));
    let s = g.state().unwrap();
    assert_eq!(
        (s.width, s.object),
        (0.03, ObjectDetection::ContactWhileOpening)
    );
    assert_eq!(g.status(id), CommandStatus::Done);
}

#[test]
fn stop_cancels_and_holds() {
    let (clock, mut g) = setup();
    let id = g.move_to(0.0, 0.02, 30.0).unwrap();
    clock.advance(ms(1000));
    g.stop().unwrap();
    clock.advance(ms(1000));
    assert_eq!(g.status(id), CommandStatus::Cancelled);
    let s = g.state().unwrap();
    assert!((s.width - 0.065).abs() < 1e-12);
    assert!(s.at_target);
    assert_eq!(g.last_command().unwrap().command, GripperCommand::Stop);
}

#[test]
fn out_of_limit_commands_are_refused_and_logged() {
    let (_clock, mut g) = setup();
    assert!(matches!(
        g.move_to(0.1, 0.05, 40.0),
        Err(DeviceError::OutOfLimits { .. })
    ));
    assert!(matches!(
        g.move_to(0.01, 0.2, 40.0),
        Err(DeviceError::OutOfLimits { .. })
    ));
    assert!(matches!(
        g.move_to(0.01, 0.05, 5.0),
        Err(DeviceError::OutOfLimits { .. })
    ));
    assert_eq!(g.commands().len(), 3);
    assert!(g.commands().iter().all(|c| c.refused.is_some()));
}

#[test]
fn gripper_fault_fails_the_move_and_is_reported() {
    let (clock, mut g) = setup();
    g.inject(
        Trigger::At(ms(200)),
        GripperMockFault::Fault(GripperFault::Overcurrent),
    );
    let id = g.move_to(0.0, 0.1, 100.0).unwrap();
    clock.advance(ms(1000));
    assert_eq!(
        g.status(id),
        CommandStatus::Failed(DeviceError::GripperFault(GripperFault::Overcurrent))
    );
    let s = g.state().unwrap();
    assert_eq!(s.fault, Some(GripperFault::Overcurrent));
    assert!(
        (s.width - 0.065).abs() < 1e-12,
        "halted where the fault hit"
    );
    assert_eq!(
        g.move_to(0.0, 0.1, 100.0),
        Err(DeviceError::GripperFault(GripperFault::Overcurrent))
    );
    g.clear_faults();
    assert!(g.move_to(0.0, 0.1, 100.0).is_ok());
    assert_eq!(g.state().unwrap().fault, None);
}

#[test]
fn timeout_by_call_count_and_disconnect() {
    let (clock, mut g) = setup();
    g.inject(Trigger::OnCall(1), GripperMockFault::Timeout);
    let id = g.move_to(0.0, 0.1, 100.0).unwrap();
    clock.advance(Duration::from_secs(30));
    assert_eq!(g.status(id), CommandStatus::Running);
    assert_eq!(g.state().unwrap().object, ObjectDetection::Moving);
    assert_eq!(g.state().unwrap().width, 0.085);
    g.inject(Trigger::Now, GripperMockFault::Disconnect);
    assert_eq!(
        g.status(id),
        CommandStatus::Failed(DeviceError::NotConnected)
    );
    assert_eq!(g.state(), Err(DeviceError::NotConnected));
    assert_eq!(g.stop(), Err(DeviceError::NotConnected));
}

#[test]
fn refusal_leaves_stop_working() {
    let (_clock, mut g) = setup();
    g.inject(
        Trigger::Now,
        GripperMockFault::Refuse(DeviceError::Refused("not activated".into())),
    );
    assert_eq!(
        g.move_to(0.0, 0.1, 100.0),
        Err(DeviceError::Refused("not activated".into()))
    );
    assert!(g.stop().is_ok());
}
