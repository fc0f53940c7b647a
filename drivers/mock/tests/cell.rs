use driver_api::{
    Arm, CartesianProfile, CommandStatus, ForceTorqueSensor, Gripper, ObjectDetection, PoseTracker,
    pose_from_xyz_rpy,
};
use driver_mock::{MockCell, Side, Spring, WrenchFrame};
use std::time::Duration;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

#[test]
fn host_holds_trait_objects_while_the_test_scripts_the_cell() {
    let cell = MockCell::new();
    let mut arm: Box<dyn Arm> = cell.boxed_arm(Side::Left);
    let ft: Box<dyn ForceTorqueSensor> = cell.boxed_ft(Side::Left);
    let mut gripper: Box<dyn Gripper> = cell.boxed_gripper(Side::Left);
    let tracker: Box<dyn PoseTracker> = cell.boxed_tracker();

    // Table 2 mm below the tool; grippers see an 8 mm pin.
    let home = MockCell::home_pose();
    cell.ft(Side::Left).set_spring(Spring::new(
        home.translation.z - 0.002,
        5000.0,
        WrenchFrame::Base,
    ));
    cell.gripper(Side::Left).set_object_width(Some(0.008));
    cell.tracker()
        .set_body("pin", pose_from_xyz_rpy([0.35, 0.521, 0.0], [0.0; 3]));

    let down = pose_from_xyz_rpy(
        [0.35, 0.0, home.translation.z - 0.003],
        [std::f64::consts::PI, 0.0, 0.0],
    );
    let id = arm
        .move_cartesian(&down, &CartesianProfile::with_speed(&arm.limits(), 0.01))
        .unwrap();
    let g = gripper.move_to(0.0, 0.1, 40.0).unwrap();
    assert_eq!(ft.read().unwrap().wrench.force.z, 0.0);
    cell.advance(Duration::from_secs(2));
    assert_eq!(arm.status(id), CommandStatus::Done);
    assert!((ft.read().unwrap().wrench.force.z - 5.0).abs() < 1e-6);
    assert_eq!(gripper.status(g), CommandStatus::Done);
    assert_eq!(
        gripper.state().unwrap().object,
        ObjectDetection::ContactWhileClosing
    );
    assert!(tracker.pose("pin").unwrap().valid);
    // The other side is untouched.
    assert_eq!(cell.arm(Side::Right).command_count(), 0);
    assert_eq!(cell.arm(Side::Left).command_count(), 1);
}

#[test]
fn scheduled_events_run_at_their_time() {
    let cell = MockCell::new();
    let mut gripper = cell.boxed_gripper(Side::Right);
    cell.gripper(Side::Right).set_object_width(Some(0.02));
    gripper.move_to(0.0, 0.15, 50.0).unwrap();
    // The pin slips out at t = 3 s.
    cell.at(Duration::from_secs(3), |c| {
        c.gripper(Side::Right).set_object_width(None)
    });
    cell.advance_to(Duration::from_secs(2));
    assert_eq!(
        gripper.state().unwrap().object,
        ObjectDetection::ContactWhileClosing
    );
    cell.advance(ms(1200)); // 20 mm at 0.15 m/s takes 133 ms
    let s = gripper.state().unwrap();
    assert_eq!(s.object, ObjectDetection::AtTargetNoObject);
    assert_eq!(s.width, 0.0);
    assert_eq!(cell.now(), ms(3200));
}

#[test]
fn same_script_same_result() {
    let run = || {
        let cell = MockCell::new();
        let mut arm = cell.boxed_arm(Side::Right);
        let target = pose_from_xyz_rpy([0.3, 0.1, 0.2], [std::f64::consts::PI, 0.0, 0.3]);
        arm.move_cartesian(&target, &CartesianProfile::with_speed(&arm.limits(), 0.05))
            .unwrap();
        let mut poses = Vec::new();
        for _ in 0..50 {
            cell.advance(ms(37));
            poses.push(arm.tool_pose().unwrap());
        }
        poses
    };
    assert_eq!(run(), run());
}

#[test]
fn base_poses_are_the_papers_distance_apart() {
    let d = MockCell::base_pose(Side::Left).translation.vector
        - MockCell::base_pose(Side::Right).translation.vector;
    assert!((d.norm() - 1.042).abs() < 1e-12);
}
