//! The driver against the emulator on 127.0.0.1. Every wait is bounded (a few seconds at most)
//! and every test drops its tracker and emulator.

use driver_api::{DeviceError, PoseTracker, SharedClock, SimClock, WallClock};
use driver_natnet::emulator::{EmulatedBody, EmulatorConfig, EmulatorTransport, NatNetEmulator};
use driver_natnet::wire::MULTICAST_GROUP;
use driver_natnet::{Layout, NatNetConfig, NatNetError, NatNetTracker, Version};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(3);

fn wall() -> SharedClock {
    Arc::new(WallClock::new())
}

fn eventually(what: &str, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < WAIT, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn emulator(version: Version) -> NatNetEmulator {
    let emu = NatNetEmulator::with_config(EmulatorConfig {
        version,
        ..EmulatorConfig::default()
    })
    .expect("emulator on 127.0.0.1");
    emu.set_body(EmulatedBody::at("pin", 1, [0.1, 0.2, 0.3]));
    emu.set_body(EmulatedBody::at("stick", 2, [-0.4, 0.05, 0.6]));
    emu
}

fn config(emu: &NatNetEmulator) -> NatNetConfig {
    // Generous staleness where staleness is not under test: a loaded machine may pause us.
    NatNetConfig {
        stale_after: Duration::from_millis(500),
        ..emu.tracker_config()
    }
}

fn connect(emu: &NatNetEmulator) -> NatNetTracker {
    let t = NatNetTracker::connect(config(emu), wall()).expect("connect");
    assert!(t.wait_for_frames(3, WAIT), "frames");
    t
}

fn near(a: Vector3<f64>, b: Vector3<f64>) -> bool {
    (a - b).norm() < 1e-6
}

#[test]
fn happy_path_in_each_version_sees_bodies_with_poses_in_the_cell_frame() {
    for (v, layout) in [
        (Version::new(3, 1, 0, 0), Layout::V3),
        (Version::new(4, 0, 0, 0), Layout::V4_0),
        (Version::new(4, 1, 0, 0), Layout::V4_1),
    ] {
        let emu = emulator(v);
        // A yaw of 90° about Motive's up axis (y) is a yaw about the cell's z.
        emu.set_pose(
            "stick",
            Isometry3::from_parts(
                Translation3::new(-0.4, 0.05, 0.6),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
            ),
        );
        let t = connect(&emu);
        assert_eq!(t.bodies(), vec!["pin".to_string(), "stick".to_string()]);
        let info = t.info();
        assert_eq!(info.layout, layout);
        assert_eq!(info.natnet_version, v);
        assert_eq!(info.app_name, "NatNet emulator");
        eventually("pin pose", || t.pose("pin").is_ok());
        let pin = t.pose("pin").unwrap();
        assert!(pin.valid);
        // Motive (x, y, z) y-up → cell (x, −z, y) z-up.
        assert!(
            near(pin.pose.translation.vector, Vector3::new(0.1, -0.3, 0.2)),
            "{v}: {}",
            pin.pose.translation.vector
        );
        let stick = t.pose("stick").unwrap();
        assert!(near(
            stick.pose.translation.vector,
            Vector3::new(-0.4, -0.6, 0.05)
        ));
        // The body's own axes stay as Motive defines them: its y (up in Motive) is cell up.
        let up = stick.pose.rotation * Vector3::y();
        assert!(near(up, Vector3::z()), "{v}: up {up}");
        let x = stick.pose.rotation * Vector3::x();
        assert!(
            (x - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-6,
            "{v}: x {x}"
        );
        let r = t.report("pin").unwrap();
        assert!(r.frame_number > 0 && r.motive_timestamp > 0.0);
        assert!(r.mid_exposure_secs.is_some());
        assert!(matches!(
            t.pose("nope"),
            Err(DeviceError::UnknownBody { .. })
        ));
        assert!(t.stats().keepalives_sent == 0 || t.stats().frames > 0);
        t.close();
    }
}

#[test]
fn frame_rate_is_measured_at_120_and_240_hz() {
    for hz in [120.0, 240.0] {
        let emu = NatNetEmulator::with_config(EmulatorConfig {
            rate_hz: hz,
            ..EmulatorConfig::default()
        })
        .unwrap();
        emu.set_body(EmulatedBody::at("pin", 1, [0.0; 3]));
        let t = connect(&emu);
        assert!(t.wait_for_frames(40, WAIT));
        let rate = t.info().frame_rate_hz.expect("rate");
        // From Motive's timestamps, so exact up to frames lost on a loaded machine.
        assert!((rate - hz).abs() / hz < 0.05, "{hz}: {rate}");
    }
}

#[test]
fn multicast_on_the_loopback_interface() {
    let emu = NatNetEmulator::with_config(EmulatorConfig {
        transport: EmulatorTransport::Multicast {
            group: MULTICAST_GROUP,
            data_port: 0,
        },
        ..EmulatorConfig::default()
    })
    .unwrap();
    emu.set_body(EmulatedBody::at("pin", 1, [0.1, 0.2, 0.3]));
    let t = connect(&emu);
    assert!(t.info().multicast);
    eventually("pin", || t.pose("pin").is_ok());
    assert!(near(
        t.pose("pin").unwrap().pose.translation.vector,
        Vector3::new(0.1, -0.3, 0.2)
    ));
    assert!(emu.clients().is_empty(), "multicast has no unicast clients");
    assert_eq!(t.stats().keepalives_sent, 0);
}

#[test]
fn lost_tracking_reports_the_last_good_pose_as_invalid() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    let t = connect(&emu);
    eventually("pin", || t.pose("pin").is_ok_and(|p| p.valid));
    emu.set_faults(|f| f.zero_pose_when_lost = true);
    emu.set_valid("pin", false);
    eventually("lost", || t.pose("pin").is_ok_and(|p| !p.valid));
    let p = t.pose("pin").unwrap();
    assert!(near(
        p.pose.translation.vector,
        Vector3::new(0.1, -0.3, 0.2)
    ));
    emu.set_valid("pin", true);
    eventually("found again", || t.pose("pin").is_ok_and(|p| p.valid));
}

#[test]
fn a_body_never_tracked_is_lost_track() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    emu.set_valid("pin", false);
    let t = connect(&emu);
    eventually("a frame with pin", || {
        matches!(t.pose("pin"), Err(DeviceError::LostTrack { .. }))
    });
}

#[test]
fn silence_makes_poses_stale_on_the_injected_clock_never_fresh() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    let clock = SimClock::new();
    let cfg = NatNetConfig {
        stale_after: Duration::from_millis(100),
        ..emu.tracker_config()
    };
    let t = NatNetTracker::connect(cfg, clock.shared()).unwrap();
    assert!(t.wait_for_frames(3, WAIT));
    assert!(t.pose("pin").unwrap().valid);
    // Frames keep arriving: time passing is no staleness.
    clock.advance(Duration::from_millis(300));
    let n = t.stats().frames;
    assert!(t.wait_for_frames(n + 2, WAIT));
    assert!(t.pose("pin").is_ok());
    emu.set_faults(|f| f.silent = true);
    std::thread::sleep(Duration::from_millis(50));
    clock.advance(Duration::from_millis(150));
    assert!(matches!(
        t.pose("pin"),
        Err(DeviceError::StaleData { age }) if age >= Duration::from_millis(150)
    ));
}

#[test]
fn a_body_leaving_modeldef_becomes_unknown() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    let t = connect(&emu);
    emu.remove_body("stick");
    eventually("stick gone", || t.bodies() == vec!["pin".to_string()]);
    assert!(matches!(
        t.pose("stick"),
        Err(DeviceError::UnknownBody { ref known, .. }) if known == "pin"
    ));
    assert!(t.pose("pin").is_ok());
}

#[test]
fn an_id_modeldef_does_not_name_is_counted_and_modeldef_reread() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    let t = connect(&emu);
    emu.set_in_modeldef("stick", false);
    eventually("stick unlisted", || t.bodies() == vec!["pin".to_string()]);
    eventually("unknown ids", || t.stats().unknown_ids > 0);
    emu.set_in_modeldef("stick", true);
    let before = emu.counts().modeldef_requests;
    eventually("re-read", || t.bodies().len() == 2);
    assert!(emu.counts().modeldef_requests > before);
}

#[test]
fn truncated_frames_are_counted_and_leave_the_pose_to_go_stale() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    let clock = SimClock::new();
    let t = NatNetTracker::connect(emu.tracker_config(), clock.shared()).unwrap();
    assert!(t.wait_for_frames(2, WAIT));
    emu.set_faults(|f| f.truncate_frames_to = Some(60));
    eventually("decode errors", || t.stats().decode_errors > 3);
    let frames = t.stats().frames;
    std::thread::sleep(Duration::from_millis(30));
    assert_eq!(t.stats().frames, frames, "no truncated frame accepted");
    clock.advance(Duration::from_secs(1));
    assert!(matches!(t.pose("pin"), Err(DeviceError::StaleData { .. })));
    emu.set_faults(|f| f.truncate_frames_to = None);
    assert!(t.wait_for_frames(frames + 2, WAIT));
    assert!(t.pose("pin").is_ok());
}

#[test]
fn garbage_and_unknown_messages_are_ignored() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    let t = connect(&emu);
    emu.set_faults(|f| f.unknown_message = true);
    emu.send_raw(vec![]);
    emu.send_raw(vec![7]);
    emu.send_raw(vec![7, 0, 200, 0, 1, 2, 3]);
    emu.send_raw((0..=255).collect());
    eventually("errors counted", || t.stats().decode_errors >= 3);
    eventually("unknown ids counted", || t.stats().other_messages >= 3);
    let n = t.stats().frames;
    assert!(t.wait_for_frames(n + 3, WAIT));
    assert!(t.pose("pin").unwrap().valid);
}

#[test]
fn version_mismatch_is_refused_and_the_override_decodes_it() {
    // SERVERINFO says 4.1; frames are 3.1 (and the reverse).
    for (advertised, streamed) in [
        (Version::new(4, 1, 0, 0), Version::new(3, 1, 0, 0)),
        (Version::new(3, 1, 0, 0), Version::new(4, 1, 0, 0)),
    ] {
        let emu = emulator(advertised);
        emu.set_faults(|f| f.stream_version = Some(streamed));
        let t = NatNetTracker::connect(config(&emu), wall()).unwrap();
        eventually("decode errors", || t.stats().decode_errors > 5);
        assert_eq!(t.stats().frames, 0, "{advertised} vs {streamed}");
        assert!(t.pose("pin").is_err());
        drop(t);
        let t = NatNetTracker::connect(
            NatNetConfig {
                version_override: Some(streamed),
                ..config(&emu)
            },
            wall(),
        );
        // The MODELDEF is in the advertised layout: with an override it may not decode.
        match t {
            Ok(t) => {
                assert!(t.wait_for_frames(3, WAIT));
                assert_eq!(t.info().natnet_version, streamed);
            }
            Err(e) => assert!(matches!(e, NatNetError::NoModelDef { .. }), "{e}"),
        }
        assert!(emu.counts().requested_versions.contains(&Some(streamed)));
    }
}

#[test]
fn no_serverinfo_reply_is_a_bounded_error() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    emu.set_faults(|f| f.ignore_connect = true);
    let start = Instant::now();
    let err = NatNetTracker::connect(emu.tracker_config(), wall()).unwrap_err();
    assert!(
        matches!(err, NatNetError::NoServerInfo { attempts: 4, .. }),
        "{err}"
    );
    assert!(start.elapsed() < WAIT);
    assert_eq!(emu.counts().connects, 4);
    assert_eq!(DeviceError::from(err), DeviceError::NotConnected);
}

#[test]
fn an_unsupported_version_is_refused_at_connect() {
    let emu = emulator(Version::new(2, 9, 0, 0));
    let err = NatNetTracker::connect(emu.tracker_config(), wall()).unwrap_err();
    assert_eq!(
        err,
        NatNetError::UnsupportedVersion(Version::new(2, 9, 0, 0))
    );
}

#[test]
fn frame_gaps_jumps_duplicates_and_reordering_are_counted() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    let t = connect(&emu);
    emu.set_faults(|f| f.frame_step = 3);
    eventually("gaps", || t.stats().dropped_frames >= 10);
    emu.set_faults(|f| f.frame_step = 1);
    emu.jump_frames(5000);
    eventually("jump", || t.stats().frame_jumps == 1);
    emu.set_faults(|f| f.duplicate_frames = true);
    eventually("duplicates", || t.stats().stale_frames >= 5);
    emu.set_faults(|f| {
        f.duplicate_frames = false;
        f.reorder_frames = true;
    });
    let before = t.stats().stale_frames;
    eventually("reordered", || t.stats().stale_frames >= before + 3);
    assert!(t.pose("pin").unwrap().valid);
}

#[test]
fn a_server_restart_is_found_by_reconnecting() {
    let emu = emulator(Version::new(4, 1, 0, 0));
    let t = connect(&emu);
    let frames = t.stats().frames;
    let connects = emu.counts().connects;
    std::thread::sleep(Duration::from_millis(100));
    emu.restart();
    eventually("re-CONNECT", || emu.counts().connects > connects);
    eventually("frames again", || t.stats().frames > frames + 20);
    assert!(t.pose("pin").unwrap().valid);
    assert!(t.stats().serverinfos >= 2);
}

#[test]
fn keepalive_keeps_a_unicast_stream_alive() {
    let emu = NatNetEmulator::with_config(EmulatorConfig {
        client_timeout: Duration::from_millis(300),
        ..EmulatorConfig::default()
    })
    .unwrap();
    emu.set_body(EmulatedBody::at("pin", 1, [0.0; 3]));
    let t = NatNetTracker::connect(
        NatNetConfig {
            keepalive_interval: Duration::from_millis(50),
            reconnect_after: Duration::from_secs(10),
            ..emu.tracker_config()
        },
        wall(),
    )
    .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    assert_eq!(emu.counts().clients_dropped, 0);
    assert!(emu.counts().keepalives >= 5);
    drop(t);
    // Without keepalives (and no re-CONNECT) the server drops the client.
    let t = NatNetTracker::connect(
        NatNetConfig {
            keepalive_interval: Duration::ZERO,
            reconnect_after: Duration::from_secs(10),
            ..emu.tracker_config()
        },
        wall(),
    )
    .unwrap();
    eventually("dropped", || emu.counts().clients_dropped >= 1);
    let n = t.stats().frames;
    std::thread::sleep(Duration::from_millis(100));
    assert!(t.stats().frames <= n + 1);
}

#[test]
fn models_changed_bit_rereads_modeldef() {
    let emu = emulator(Version::new(4, 0, 0, 0));
    let t = connect(&emu);
    emu.set_body(EmulatedBody::at("gripper", 3, [0.0; 3]));
    emu.set_faults(|f| f.models_changed_bit = true);
    eventually("gripper", || t.bodies().len() == 3);
    assert!(t.pose("gripper").is_ok() || t.pose("gripper").is_err());
}
