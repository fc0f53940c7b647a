use driver_api::{
    ArmLimits, DeviceError, Pose, PoseTracker, SimClock, TrackedPose, pose_from_xyz_rpy,
};
use driver_mock::{MockArm, MockTracker, TrackerFault, Trigger};
use nalgebra::Vector3;
use std::time::Duration;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn setup() -> (SimClock, MockTracker) {
    let clock = SimClock::new();
    let t = MockTracker::new(clock.shared());
    t.set_body("pin", pose_from_xyz_rpy([0.4, 0.1, 0.0], [0.0; 3]));
    t.set_body("stick", pose_from_xyz_rpy([0.5, -0.1, 0.0], [0.0; 3]));
    (clock, t)
}

#[test]
fn scripted_poses_with_perception_error() {
    let (clock, t) = setup();
    assert_eq!(t.bodies(), vec!["pin".to_string(), "stick".to_string()]);
    clock.advance(ms(20));
    let p = t.pose("pin").unwrap();
    assert_eq!((p.valid, p.stamp), (true, ms(20)));
    assert_eq!(p.pose.translation.vector, Vector3::new(0.4, 0.1, 0.0));
    t.set_perception_error(
        "pin",
        pose_from_xyz_rpy([0.003, 0.0, 0.0], [0.0, 0.0, 0.05]),
    );
    let p = t.pose("pin").unwrap();
    assert!((p.pose.translation.x - 0.403).abs() < 1e-12);
    assert!((p.pose.rotation.angle() - 0.05).abs() < 1e-12);
    assert_eq!(t.true_pose("pin").unwrap().translation.x, 0.4);
}

#[test]
fn unknown_body_names_the_known_ones() {
    let (_clock, t) = setup();
    match t.pose("peg") {
        Err(DeviceError::UnknownBody { body, known }) => {
            assert_eq!(body, "peg");
            assert_eq!(known, "pin, stick");
        }
        other => panic!("expected UnknownBody, got {other:?}"),
    }
}

#[test]
fn lost_track_as_invalid_flag_or_error() {
    let (clock, t) = setup();
    let good = t.pose("pin").unwrap();
    t.inject(
        Trigger::At(ms(100)),
        TrackerFault::LostTrack {
            body: Some("pin".into()),
        },
    );
    clock.advance(ms(100));
    t.set_body("pin", Pose::identity());
    let p = t.pose("pin").unwrap();
    assert_eq!(
        p,
        TrackedPose {
            pose: good.pose,
            valid: false,
            stamp: ms(100)
        },
        "invalid, repeating the last good pose"
    );
    assert!(t.pose("stick").unwrap().valid, "other bodies unaffected");
    t.clear_faults();
    t.inject(
        Trigger::OnCall(4),
        TrackerFault::LostTrackError { body: None },
    );
    assert_eq!(
        t.pose("stick"),
        Err(DeviceError::LostTrack {
            body: "stick".into()
        })
    );
}

#[test]
fn stale_track_and_tracker_error() {
    let (clock, t) = setup();
    let first = t.pose("stick").unwrap();
    t.inject(Trigger::Now, TrackerFault::Stale { body: None });
    clock.advance(ms(500));
    assert_eq!(t.pose("stick").unwrap(), first);
    t.inject(Trigger::Now, TrackerFault::Error(DeviceError::NotConnected));
    assert_eq!(t.pose("stick"), Err(DeviceError::NotConnected));
    assert_eq!(t.read_count(), 3);
}

#[test]
fn a_body_attached_to_the_tool_follows_the_arm() {
    let (_clock, t) = setup();
    let arm = MockArm::new(SimClock::new().shared(), ArmLimits::denso_vs060());
    arm.set_tool_pose(pose_from_xyz_rpy([0.3, 0.0, 0.2], [0.0; 3]));
    let base = pose_from_xyz_rpy([0.0, 0.521, 0.0], [0.0; 3]);
    let offset = pose_from_xyz_rpy([0.0, 0.0, 0.01], [0.0; 3]);
    t.attach_to_tool("pin", arm.clone(), base, offset);
    let p = t.pose("pin").unwrap().pose.translation.vector;
    assert!((p - Vector3::new(0.3, 0.521, 0.21)).norm() < 1e-12);
}
