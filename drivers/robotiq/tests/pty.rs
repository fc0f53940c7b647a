//! The driver over a pseudo-terminal: the serial transport (raw termios, 115200 8N1, poll) on the
//! slave side, the emulator on the master side. Bounded waits; skipped if no pty is available.
#![cfg(unix)]

use driver_api::{CommandStatus, Gripper, ObjectDetection, WallClock};
use driver_robotiq::emulator::GripperEmulator;
use driver_robotiq::serial::{ROBOTIQ_BAUD, pty_pair};
use driver_robotiq::{RobotiqConfig, RobotiqGripper};
use std::sync::Arc;
use std::time::Duration;

#[test]
fn activate_and_grip_over_a_pty() {
    let (master, slave) = match pty_pair(ROBOTIQ_BAUD) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("no pty here ({e}); skipped");
            return;
        }
    };
    assert_eq!(slave.speed().unwrap(), ROBOTIQ_BAUD);
    let emu = GripperEmulator::start(master);
    emu.set_object_width(Some(0.040));
    let config = RobotiqConfig {
        stale_after: Duration::from_millis(500),
        activation_timeout: Duration::from_secs(3),
        ..RobotiqConfig::default()
    };
    let mut g = RobotiqGripper::connect(slave, config, Arc::new(WallClock::new())).unwrap();
    g.activate().unwrap();
    let id = g.move_to(0.0, 0.15, 60.0).unwrap();
    assert_eq!(
        g.wait_for_command(id, Duration::from_secs(3)),
        CommandStatus::Done
    );
    let st = g.state().unwrap();
    assert_eq!(st.object, ObjectDetection::ContactWhileClosing);
    assert!((st.width - 0.040).abs() < 0.0004);
    assert!(g.stats().replies > 3);
    assert_eq!(g.stats().crc_errors, 0);
    drop(g);
    drop(emu);
}
