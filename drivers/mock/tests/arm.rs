use driver_api::{
    Arm, ArmLimits, CartesianProfile, Clock, CommandStatus, DeviceError, JointProfile, JointVector,
    Pose, SimClock, pose_from_xyz_rpy,
};
use driver_mock::{ArmCommand, ArmFault, MockArm, ServoLag, Trigger};
use nalgebra::Vector3;
use std::time::Duration;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn setup() -> (SimClock, MockArm) {
    let clock = SimClock::new();
    // Effectively unbounded acceleration, so constant-speed moves are easy to reason about.
    let limits = ArmLimits {
        max_linear_acceleration: 1.0e9,
        max_angular_acceleration: 1.0e9,
        ..ArmLimits::denso_vs060()
    };
    let arm = MockArm::new(clock.shared(), limits);
    arm.set_tool_pose(pose_from_xyz_rpy([0.3, 0.0, 0.3], [0.0; 3]));
    (clock, arm)
}

fn constant_speed(v: f64) -> CartesianProfile {
    CartesianProfile {
        max_linear_speed: v,
        max_angular_speed: 1.0,
        max_linear_acceleration: 1.0e9,
        max_angular_acceleration: 1.0e9,
    }
}

#[test]
fn cartesian_move_interpolates_at_profile_speed_and_finishes() {
    let (clock, mut arm) = setup();
    let target = pose_from_xyz_rpy([0.3, 0.0, 0.2], [0.0; 3]);
    let id = arm.move_cartesian(&target, &constant_speed(0.1)).unwrap();
    assert_eq!(arm.status(id), CommandStatus::Running);
    clock.advance(ms(500));
    let z = arm.tool_pose().unwrap().translation.z;
    assert!((z - 0.25).abs() < 1e-6, "halfway after 0.5 s, got z = {z}");
    assert_eq!(arm.status(id), CommandStatus::Running);
    clock.advance(ms(501));
    assert_eq!(arm.status(id), CommandStatus::Done);
    assert!(
        (arm.tool_pose().unwrap().translation.vector - target.translation.vector).norm() < 1e-12
    );
}

#[test]
fn trapezoidal_profile_takes_longer_than_constant_speed() {
    let (clock, mut arm) = setup();
    let target = pose_from_xyz_rpy([0.4, 0.0, 0.3], [0.0; 3]);
    let p = CartesianProfile {
        max_linear_speed: 0.1,
        max_linear_acceleration: 0.1,
        ..constant_speed(0.1)
    };
    // 0.1 m at 0.1 m/s with 0.1 m/s² ramps: 1 s + 1 s of ramps = 2 s.
    let id = arm.move_cartesian(&target, &p).unwrap();
    clock.advance(ms(1990));
    assert_eq!(arm.status(id), CommandStatus::Running);
    clock.advance(ms(10));
    assert_eq!(arm.status(id), CommandStatus::Done);
}

#[test]
fn new_command_cancels_the_running_one_and_everything_is_logged() {
    let (clock, mut arm) = setup();
    let a = arm
        .move_cartesian(
            &pose_from_xyz_rpy([0.3, 0.0, 0.1], [0.0; 3]),
            &constant_speed(0.1),
        )
        .unwrap();
    clock.advance(ms(100));
    let b = arm
        .move_joints(&JointVector::repeat(0.1), &JointProfile::new(0.5, 0.5))
        .unwrap();
    assert_eq!(arm.status(a), CommandStatus::Cancelled);
    assert_ne!(a, b);
    arm.stop().unwrap();
    assert_eq!(arm.status(b), CommandStatus::Cancelled);
    let log = arm.commands();
    assert_eq!(log.len(), 3);
    assert!(matches!(log[0].command, ArmCommand::MoveCartesian { .. }));
    assert_eq!(log[0].id, Some(a));
    assert_eq!(log[1].at, ms(100));
    assert!(matches!(log[1].command, ArmCommand::MoveJoints { .. }));
    assert_eq!(log[2].command, ArmCommand::Stop);
    assert!(log.iter().all(|l| l.refused.is_none()));
}

#[test]
fn joint_move_is_synchronous_and_reports_velocities() {
    let (clock, mut arm) = setup();
    let target = JointVector::from([0.5, -0.5, 0.2, 0.0, 0.1, 1.0]);
    let id = arm
        .move_joints(&target, &JointProfile::new(0.5, 1.0))
        .unwrap();
    clock.advance(ms(100));
    let js = arm.joint_state().unwrap();
    assert_eq!(js.stamp, ms(100));
    // All joints at the same fraction of their travel.
    let frac = js.positions[0] / target[0];
    for k in [1, 2, 4, 5] {
        assert!((js.positions[k] / target[k] - frac).abs() < 1e-9);
    }
    assert!(js.velocities.norm() > 0.0);
    clock.advance(Duration::from_secs(5));
    assert_eq!(arm.status(id), CommandStatus::Done);
    assert_eq!(arm.joint_state().unwrap().positions, target);
    assert_eq!(arm.joint_state().unwrap().velocities, JointVector::zeros());
}

#[test]
fn forward_kinematics_moves_the_tool_on_joint_moves() {
    let (clock, mut arm) = setup();
    arm.set_forward_kinematics(|q| pose_from_xyz_rpy([q[0], 0.0, 1.0], [0.0; 3]));
    arm.move_joints(
        &JointVector::from([0.2, 0.0, 0.0, 0.0, 0.0, 0.0]),
        &JointProfile::new(1.0, 1.0),
    )
    .unwrap();
    clock.advance(Duration::from_secs(2));
    assert!((arm.tool_pose().unwrap().translation.x - 0.2).abs() < 1e-12);
}

#[test]
fn limits_are_enforced() {
    let (_clock, mut arm) = setup();
    let mut q = JointVector::zeros();
    q[1] = 3.0;
    assert!(matches!(
        arm.move_joints(&q, &JointProfile::default()),
        Err(DeviceError::OutOfLimits { .. })
    ));
    let fast = constant_speed(1.0);
    assert!(matches!(
        arm.move_cartesian(&Pose::identity(), &fast),
        Err(DeviceError::OutOfLimits { .. })
    ));
    arm.set_workspace(Vector3::new(0.0, -0.5, 0.0), Vector3::new(0.6, 0.5, 0.8));
    assert!(matches!(
        arm.move_cartesian(
            &pose_from_xyz_rpy([1.0, 0.0, 0.3], [0.0; 3]),
            &constant_speed(0.1)
        ),
        Err(DeviceError::Unreachable(_))
    ));
    let log = arm.commands();
    assert_eq!(log.len(), 3);
    assert!(log.iter().all(|l| l.refused.is_some() && l.id.is_none()));
    assert_eq!(
        arm.status(driver_api::CommandId(99)),
        CommandStatus::Failed(DeviceError::UnknownCommand(driver_api::CommandId(99)))
    );
}

#[test]
fn the_mock_arm_does_not_stream_joint_targets() {
    // The trait's default: a clear refusal, the arm unchanged.
    let (_clock, mut arm) = setup();
    let before = arm.tool_pose().unwrap();
    match arm.servo_joints(&JointVector::zeros()) {
        Err(DeviceError::Unsupported(m)) => assert!(m.contains("does not stream joint targets")),
        other => panic!("expected Unsupported, got {other:?}"),
    }
    assert_eq!(arm.tool_pose().unwrap(), before);
}

#[test]
fn servo_sets_the_pose_immediately_or_one_period_later() {
    let (clock, mut arm) = setup();
    let sp = pose_from_xyz_rpy([0.3, 0.0, 0.29], [0.0; 3]);
    arm.servo_cartesian(&sp).unwrap();
    assert_eq!(arm.tool_pose().unwrap(), sp);
    arm.set_servo_lag(ServoLag::OnePeriod);
    let sp2 = pose_from_xyz_rpy([0.3, 0.0, 0.28], [0.0; 3]);
    arm.servo_cartesian(&sp2).unwrap();
    assert_eq!(arm.tool_pose().unwrap(), sp);
    clock.advance(ms(1));
    assert_eq!(arm.tool_pose().unwrap(), sp2);
    assert!(matches!(
        arm.last_command().unwrap().command,
        ArmCommand::Servo { .. }
    ));
}

#[test]
fn timeout_fault_by_call_count_never_finishes() {
    let (clock, mut arm) = setup();
    arm.inject(Trigger::OnCall(2), ArmFault::Timeout);
    let target = pose_from_xyz_rpy([0.3, 0.0, 0.29], [0.0; 3]);
    let first = arm.move_cartesian(&target, &constant_speed(0.1)).unwrap();
    clock.advance(Duration::from_secs(1));
    assert_eq!(arm.status(first), CommandStatus::Done);
    let back = pose_from_xyz_rpy([0.3, 0.0, 0.3], [0.0; 3]);
    let second = arm.move_cartesian(&back, &constant_speed(0.1)).unwrap();
    clock.advance(Duration::from_secs(60));
    assert_eq!(arm.status(second), CommandStatus::Running);
    assert_eq!(arm.tool_pose().unwrap(), target);
    arm.clear_faults();
    clock.advance(Duration::from_secs(1));
    assert_eq!(arm.status(second), CommandStatus::Done);
}

#[test]
fn timeout_fault_by_time_stalls_the_running_motion() {
    let (clock, mut arm) = setup();
    arm.inject(Trigger::At(ms(300)), ArmFault::Timeout);
    let id = arm
        .move_cartesian(
            &pose_from_xyz_rpy([0.3, 0.0, 0.2], [0.0; 3]),
            &constant_speed(0.1),
        )
        .unwrap();
    clock.advance(Duration::from_secs(10));
    assert_eq!(arm.status(id), CommandStatus::Running);
    let z = arm.tool_pose().unwrap().translation.z;
    assert!(
        (z - 0.27).abs() < 1e-9,
        "stalled where the fault hit, z = {z}"
    );
}

#[test]
fn protective_stop_fails_the_command_and_refuses_new_ones() {
    let (clock, mut arm) = setup();
    let err = DeviceError::Fault("protective stop".into());
    arm.inject(Trigger::At(ms(200)), ArmFault::Fault(err.clone()));
    let id = arm
        .move_cartesian(
            &pose_from_xyz_rpy([0.3, 0.0, 0.2], [0.0; 3]),
            &constant_speed(0.1),
        )
        .unwrap();
    clock.advance(ms(500));
    assert_eq!(arm.status(id), CommandStatus::Failed(err.clone()));
    assert!((arm.tool_pose().unwrap().translation.z - 0.28).abs() < 1e-9);
    assert_eq!(
        arm.move_joints(&JointVector::zeros(), &JointProfile::default()),
        Err(err.clone())
    );
    assert_eq!(arm.servo_cartesian(&Pose::identity()), Err(err));
    assert!(arm.stop().is_ok(), "stop always works");
}

#[test]
fn refusal_and_disconnect() {
    let (_clock, mut arm) = setup();
    arm.inject(
        Trigger::Now,
        ArmFault::Refuse(DeviceError::Refused("teach mode".into())),
    );
    assert_eq!(
        arm.servo_cartesian(&Pose::identity()),
        Err(DeviceError::Refused("teach mode".into()))
    );
    assert!(arm.tool_pose().is_ok());
    arm.clear_faults();
    assert!(arm.servo_cartesian(&Pose::identity()).is_ok());
    arm.inject(Trigger::Now, ArmFault::Disconnect);
    assert_eq!(arm.tool_pose(), Err(DeviceError::NotConnected));
    assert_eq!(arm.joint_state(), Err(DeviceError::NotConnected));
    assert_eq!(arm.stop(), Err(DeviceError::NotConnected));
}

#[test]
fn a_boxed_arm_and_the_test_handle_share_state() {
    let (clock, arm) = setup();
    let mut host: Box<dyn Arm> = Box::new(arm.clone());
    let id = host
        .move_cartesian(
            &pose_from_xyz_rpy([0.3, 0.0, 0.25], [0.0; 3]),
            &constant_speed(0.1),
        )
        .unwrap();
    clock.advance(Duration::from_secs(1));
    assert_eq!(host.status(id), CommandStatus::Done);
    assert_eq!(arm.command_count(), 1);
    assert!((arm.current_pose().translation.z - 0.25).abs() < 1e-12);
    assert_eq!(clock.now(), Duration::from_secs(1));
}
