use driver_api::{
    Arm, ArmLimits, AxisMask, DeviceError, ForceTorqueSensor, ForceTorqueSpec, SensorStatus,
    SimClock, Wrench, pose_from_xyz_rpy,
};
use driver_mock::{
    FtCommand, MockArm, MockForceTorque, SensorFault, Spring, Trigger, WrenchFrame, WrenchScript,
};
use nalgebra::Vector3;
use std::time::Duration;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn fz(v: f64) -> Wrench {
    Wrench::new(Vector3::new(0.0, 0.0, v), Vector3::zeros())
}

fn setup() -> (SimClock, MockForceTorque) {
    let clock = SimClock::new();
    let s = MockForceTorque::new(clock.shared(), ForceTorqueSpec::ati_gamma_si_32_2_5());
    (clock, s)
}

#[test]
fn constant_timeline_and_per_read_scripts() {
    let (clock, s) = setup();
    s.set_constant(fz(3.0));
    let r = s.read().unwrap();
    assert_eq!(
        (r.wrench, r.status, r.stamp),
        (fz(3.0), SensorStatus::Ok, Duration::ZERO)
    );
    s.set_script(WrenchScript::Timeline(vec![
        (ms(10), fz(1.0)),
        (ms(20), fz(2.0)),
    ]));
    assert_eq!(s.read().unwrap().wrench, Wrench::ZERO);
    clock.advance(ms(15));
    assert_eq!(s.read().unwrap().wrench, fz(1.0));
    clock.advance(ms(10));
    assert_eq!(s.read().unwrap().wrench, fz(2.0));
    assert_eq!(s.read().unwrap().stamp, ms(25));
    let (_c, s) = setup();
    s.set_script(WrenchScript::PerRead(vec![fz(1.0), fz(2.0)]));
    let v: Vec<f64> = (0..3).map(|_| s.read().unwrap().wrench.force.z).collect();
    assert_eq!(v, vec![1.0, 2.0, 2.0]);
    assert_eq!(s.read_count(), 3);
}

#[test]
fn spring_rises_with_penetration_below_the_surface() {
    let (clock, s) = setup();
    let limits = ArmLimits {
        max_linear_acceleration: 1e9,
        ..ArmLimits::denso_vs060()
    };
    let mut arm = MockArm::new(clock.shared(), limits);
    arm.set_tool_pose(pose_from_xyz_rpy([0.3, 0.0, 0.101], [0.0; 3]));
    s.couple_to_arm(arm.clone());
    s.set_spring(Spring::new(0.1, 5000.0, WrenchFrame::Base));
    assert_eq!(s.read().unwrap().wrench, Wrench::ZERO);
    arm.servo_cartesian(&pose_from_xyz_rpy([0.3, 0.0, 0.099], [0.0; 3]))
        .unwrap();
    assert!((s.read().unwrap().wrench.force.z - 5.0).abs() < 1e-9);
    // Tool pointing down: in the tool frame the reaction is along -z.
    s.set_spring(Spring::new(0.1, 5000.0, WrenchFrame::Tool));
    arm.servo_cartesian(&pose_from_xyz_rpy(
        [0.3, 0.0, 0.099],
        [std::f64::consts::PI, 0.0, 0.0],
    ))
    .unwrap();
    assert!((s.read().unwrap().wrench.force.z + 5.0).abs() < 1e-9);
    // Off the surface's extent: an edge, no force.
    s.set_spring(Spring::new(0.1, 5000.0, WrenchFrame::Base).with_extent(0.0, 0.25, -1.0, 1.0));
    assert_eq!(s.read().unwrap().wrench, Wrench::ZERO);
}

#[test]
fn bias_removes_the_raw_offset() {
    let (_clock, mut s) = setup();
    s.set_raw_offset(fz(-2.1));
    s.set_constant(fz(1.0));
    assert!((s.read().unwrap().wrench.force.z + 1.1).abs() < 1e-12);
    s.bias().unwrap();
    assert_eq!(s.read().unwrap().wrench, Wrench::ZERO);
    s.set_constant(fz(3.0));
    assert!((s.read().unwrap().wrench.force.z - 2.0).abs() < 1e-12);
    s.clear_bias().unwrap();
    assert!((s.read().unwrap().wrench.force.z - 0.9).abs() < 1e-12);
    let cmds: Vec<_> = s.commands().into_iter().map(|c| c.command).collect();
    assert_eq!(cmds, vec![FtCommand::Bias, FtCommand::ClearBias]);
}

#[test]
fn over_range_saturates_and_clips() {
    let (_clock, s) = setup();
    s.set_constant(Wrench::new(
        Vector3::new(40.0, 0.0, -150.0),
        Vector3::zeros(),
    ));
    let r = s.read().unwrap();
    assert_eq!(
        r.status,
        SensorStatus::Saturated(AxisMask::FX | AxisMask::FZ)
    );
    assert_eq!(r.wrench.force, Vector3::new(32.0, 0.0, -100.0));
}

#[test]
fn injected_saturation_by_read_count() {
    let (_clock, s) = setup();
    s.set_constant(fz(-5.0));
    s.inject(Trigger::OnCall(2), SensorFault::Saturated(AxisMask::FZ));
    assert_eq!(s.read().unwrap().status, SensorStatus::Ok);
    let r = s.read().unwrap();
    assert_eq!(r.status, SensorStatus::Saturated(AxisMask::FZ));
    assert_eq!(r.wrench.force.z, -100.0);
}

#[test]
fn stale_and_frozen_streams() {
    let (clock, s) = setup();
    s.set_constant(fz(1.0));
    clock.advance(ms(10));
    s.read().unwrap();
    s.inject(Trigger::At(ms(15)), SensorFault::Stale);
    clock.advance(ms(10));
    s.set_constant(fz(9.0));
    let r = s.read().unwrap();
    assert_eq!(
        (r.stamp, r.status, r.wrench),
        (ms(10), SensorStatus::Stale, fz(1.0))
    );
    s.clear_faults();
    assert_eq!(s.read().unwrap().stamp, ms(20), "fresh again");
    s.inject(Trigger::Now, SensorFault::Frozen);
    clock.advance(ms(10));
    let r = s.read().unwrap();
    assert_eq!((r.stamp, r.status), (ms(20), SensorStatus::Ok));
    clock.advance(ms(10));
    let r2 = s.read().unwrap();
    assert_eq!(r2, r, "frozen: same stamp, status still Ok");
    assert!(matches!(
        r2.checked(clock_now(&clock), ms(5)),
        Err(DeviceError::StaleData { .. })
    ));
}

fn clock_now(c: &SimClock) -> Duration {
    use driver_api::Clock;
    c.now()
}

#[test]
fn error_fault_fails_read_and_bias() {
    let (clock, mut s) = setup();
    s.inject(
        Trigger::At(ms(5)),
        SensorFault::Error(DeviceError::NotConnected),
    );
    assert!(s.read().is_ok());
    clock.advance(ms(5));
    assert_eq!(s.read(), Err(DeviceError::NotConnected));
    assert_eq!(s.bias(), Err(DeviceError::NotConnected));
    assert_eq!(s.commands()[0].refused, Some(DeviceError::NotConnected));
}

#[test]
fn quantization_to_resolution() {
    let (_clock, s) = setup();
    s.set_quantize(true);
    s.set_constant(fz(0.02));
    assert_eq!(s.read().unwrap().wrench.force.z, 2.0 / 80.0);
}
